//! Version 2 of the trace: the events as compact lines ([`Event::write_line`]), gzip-compressed
//! on a thread of their own as the run produces them ([`StreamWriter`]).

use super::{Event, EventSink, FORMAT, KINDS, STREAM_VERSION};
use std::io::{self, Write};
use std::time::{Duration, Instant};

/// Writes a version-2 trace as the run produces it: gzip-compressed lines of JSON, the header
/// first, then one line per event (`[k, dt, r, fields...]` by [`KINDS`], `dt` the steps since the
/// event before), then `{"result": ..., "events": N}` ([`StreamWriter::finish`]). The lines are
/// compressed and written on a thread of their own, so the run does not wait for the compressor
/// when a core is free. Memory stays a few blocks of lines (at most [`BLOCK`] bytes each) and the
/// compressor's window, however long the run. The first write error stops writing; `finish`
/// returns it.
pub struct StreamWriter<W: Write + Send + 'static> {
    tx: Option<std::sync::mpsc::SyncSender<Block>>,
    worker: Option<std::thread::JoinHandle<io::Result<W>>>,
    buf: Vec<u8>,
    events: u64,
    /// The step of the last event written (each line holds its step less this).
    last_t: u64,
    /// With [`StreamWriter::live`]: flush the compressed stream this often, so a reader of the
    /// growing file (the viewer's server) gets the events while the run goes on.
    flush_every: Option<Duration>,
    last_flush: Instant,
}

/// Bytes of lines handed to the compressing thread at once.
pub const BLOCK: usize = 1 << 18;
/// Blocks waiting for the compressing thread at most (then the run waits for it).
const QUEUED_BLOCKS: usize = 4;

/// Lines for the compressing thread, and whether to flush after them.
struct Block(Vec<u8>, bool);

impl<W: Write + Send + 'static> StreamWriter<W> {
    /// Starts a trace on `out` with the fields of `head` (layout, seed, params, robots, cargo)
    /// in its header line, `format`, `version` and `kinds` added.
    ///
    /// Errors: the compressing thread cannot be started.
    pub fn new(out: W, head: &serde_json::Map<String, serde_json::Value>) -> io::Result<Self> {
        let mut head = head.clone();
        head.insert("format".into(), FORMAT.into());
        head.insert("version".into(), STREAM_VERSION.into());
        let kinds: Vec<Vec<&str>> = KINDS
            .iter()
            .map(|(name, fields)| {
                std::iter::once(*name)
                    .chain(fields.iter().copied())
                    .collect()
            })
            .collect();
        head.insert("kinds".into(), serde_json::json!(kinds));
        let (tx, rx) = std::sync::mpsc::sync_channel::<Block>(QUEUED_BLOCKS);
        let worker = std::thread::Builder::new()
            .name("shelfrelay-trace".into())
            .spawn(move || {
                // Level 2: on the 50-robot large-100x50 run (6 million events) level 6 took
                // six times as long for a file 10% smaller (docs/trace.md).
                let mut enc = flate2::write::GzEncoder::new(out, flate2::Compression::new(2));
                for Block(bytes, flush) in rx {
                    enc.write_all(&bytes)?;
                    if flush {
                        enc.flush()?;
                    }
                }
                enc.finish()
            })?;
        let mut buf = Vec::with_capacity(BLOCK + 4096);
        buf.extend_from_slice(serde_json::Value::Object(head).to_string().as_bytes());
        buf.push(b'\n');
        Ok(StreamWriter {
            tx: Some(tx),
            worker: Some(worker),
            buf,
            events: 0,
            last_t: 0,
            flush_every: None,
            last_flush: Instant::now(),
        })
    }

    /// Flushes the compressed stream at least every `every` while events come (and now), so
    /// what is written so far can be read before the run ends.
    pub fn live(mut self, every: Duration) -> Self {
        self.flush_every = Some(every);
        self.send(true);
        self
    }

    /// Events written so far.
    pub fn events(&self) -> u64 {
        self.events
    }

    /// Hands the lines so far to the compressing thread (a failed thread ends the sending; its
    /// error comes out of `finish`).
    fn send(&mut self, flush: bool) {
        let bytes = std::mem::replace(&mut self.buf, Vec::with_capacity(BLOCK + 4096));
        if let Some(tx) = &self.tx {
            if tx.send(Block(bytes, flush)).is_err() {
                self.tx = None;
            }
        }
    }

    /// Ends the trace with its last line, `{"result": result, "events": N}`, and the gzip
    /// trailer; returns the writer.
    ///
    /// Errors: the first write error of the trace (a full disk, say).
    pub fn finish(mut self, result: &serde_json::Value) -> io::Result<W> {
        let last = serde_json::json!({"result": result, "events": self.events});
        self.buf.extend_from_slice(last.to_string().as_bytes());
        self.buf.push(b'\n');
        self.send(false);
        self.tx = None; // the thread finishes the gzip stream once the channel is closed
        let worker = self.worker.take().expect("finish runs once");
        let mut w = match worker.join() {
            Ok(r) => r?,
            Err(panic) => std::panic::resume_unwind(panic),
        };
        w.flush()?;
        Ok(w)
    }
}

impl<W: Write + Send + 'static> EventSink for StreamWriter<W> {
    fn event(&mut self, e: &Event) {
        if matches!(e, Event::Truncated { .. }) {
            return;
        }
        e.write_line(&mut self.buf, self.last_t);
        self.last_t = e.t();
        self.events += 1;
        let due = match self.flush_every {
            Some(every) if self.events % 256 == 0 && self.last_flush.elapsed() >= every => {
                self.last_flush = Instant::now();
                true
            }
            _ => false,
        };
        if due || self.buf.len() >= BLOCK {
            self.send(due);
        }
    }

    fn end(self: Box<Self>, result: &serde_json::Value) -> io::Result<()> {
        self.finish(result).map(drop)
    }
}

/// Appends `v` in decimal. Most numbers of a line (kind, steps since the event before, robot,
/// cell, duration) have one to three digits: those are pushed byte by byte, without the call to
/// copy a slice of varying length that the general case makes.
#[inline(always)]
fn push_num(out: &mut Vec<u8>, v: u64) {
    if v < 10 {
        out.push(b'0' + v as u8);
        return;
    }
    if v < 100 {
        out.push(b'0' + (v / 10) as u8);
        out.push(b'0' + (v % 10) as u8);
        return;
    }
    if v < 1000 {
        out.push(b'0' + (v / 100) as u8);
        out.push(b'0' + (v / 10 % 10) as u8);
        out.push(b'0' + (v % 10) as u8);
        return;
    }
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    let mut v = v;
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[i..]);
}

/// Appends `,"name"` (the names written are the core's own: capitals, digits and `_`).
fn push_name(out: &mut Vec<u8>, name: &str) {
    debug_assert!(!name.contains(['"', '\\']));
    out.extend_from_slice(b",\"");
    out.extend_from_slice(name.as_bytes());
    out.push(b'"');
}

#[inline(always)]
fn push_opt(out: &mut Vec<u8>, v: Option<u32>) {
    out.push(b',');
    match v {
        Some(v) => push_num(out, v.into()),
        None => out.extend_from_slice(b"null"),
    }
}

impl Event {
    /// Appends the event's version-2 line and a newline: `[k,dt,r,fields...]` ([`KINDS`]), where
    /// `dt` is its step less `since` (the step of the event before it, 0 for the first).
    pub fn write_line(&self, out: &mut Vec<u8>, since: u64) {
        let (k, t, r) = match *self {
            Event::Move { t, r, .. } => (0, t, Some(r)),
            Event::Straight { t, r, .. } => (1, t, Some(r)),
            Event::Turn { t, r, .. } => (2, t, Some(r)),
            Event::Pick { t, r, .. } => (3, t, Some(r)),
            Event::Drop { t, r, .. } => (4, t, Some(r)),
            Event::Wait { t, r, .. } => (5, t, Some(r)),
            Event::Task { t, r, .. } => (6, t, Some(r)),
            // No robot: `r` is null.
            Event::Arrive { t, .. } => (7, t, None),
            Event::Truncated { .. } => return,
        };
        // One growth check for the line (at most about 100 bytes), so the pushes below find room.
        out.reserve(128);
        out.push(b'[');
        push_num(out, k);
        out.push(b',');
        push_num(out, t - since);
        match r {
            Some(r) => {
                out.push(b',');
                push_num(out, r.into());
            }
            None => out.extend_from_slice(b",null"),
        }
        match *self {
            Event::Move { x, y, port, d, .. } => {
                push_opt(out, Some(x));
                push_opt(out, Some(y));
                match port {
                    Some(p) => push_name(out, p),
                    None => out.extend_from_slice(b",null"),
                }
                push_opt(out, Some(d));
            }
            Event::Straight { port, d, .. } | Event::Turn { port, d, .. } => {
                push_name(out, port);
                push_opt(out, Some(d));
            }
            Event::Pick { c, x, y, d, .. } => {
                for v in [c, x, y, d] {
                    push_opt(out, Some(v));
                }
            }
            Event::Drop {
                c, x, y, d, into, ..
            } => {
                for v in [c, x, y, d] {
                    push_opt(out, Some(v));
                }
                push_name(out, into);
            }
            Event::Wait { x, y, d, .. } => {
                for v in [x, y, d] {
                    push_opt(out, Some(v));
                }
            }
            Event::Task {
                task, x, y, replan, ..
            } => {
                push_name(out, task);
                push_opt(out, x);
                push_opt(out, y);
                out.extend_from_slice(if replan { b",true" } else { b",false" });
            }
            Event::Arrive { c, x, y, to, .. } => {
                for v in [c, x, y, to] {
                    push_opt(out, Some(v));
                }
            }
            Event::Truncated { .. } => {}
        }
        out.extend_from_slice(b"]\n");
    }
}
