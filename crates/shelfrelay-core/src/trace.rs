//! The event trace of a run, in two versioned forms the web viewer replays step by step
//! (both documented in `docs/trace.md`).
//!
//! Version 1 (`shelfrelay run --trace FILE.json`, [`to_json`]): one JSON object with a header (the
//! layout, the robots' start, the initial cargo, the parameters), the list of events and the
//! result, built in memory. Each event has `t`, the step it begins on, and `r`, the robot
//! (0-based). An operation that lasts `d` steps occupies steps `t ..= t + d - 1`; a pick takes the
//! cargo off its shelf, and a drop puts it on its shelf or into its destination, at the end of
//! that span (step `t + d - 1`). It records at most [`MAX_EVENTS`] events; a longer run's trace
//! stops there and says so in its top-level `truncated_at` field.
//!
//! Version 2 ([`StreamWriter`]): gzip-compressed lines of JSON written as the run produces them
//! (memory stays constant, no cap): the header line (with the table of event [`KINDS`]), one line
//! per event as a compact array `[kind, dt, r, fields...]` (`dt`: steps since the event before),
//! and a last line with the result.

use serde::Serialize;
use std::io::{self, Write};
use std::time::{Duration, Instant};

/// The name of the trace format.
pub const FORMAT: &str = "shelfrelay-trace";
/// The version of the in-memory JSON trace ([`to_json`]).
pub const VERSION: u32 = 1;
/// The version of the streamed, gzip-compressed trace ([`StreamWriter`]).
pub const STREAM_VERSION: u32 = 2;

/// The event kinds of version 2 and their fields after `t` and `r`, in the order an event line
/// holds them: the line `[k, dt, r, f1, f2, ...]` is an event of kind `KINDS[k]` on step `dt`
/// after the event before it (after step 0 for the first). The header
/// carries this table, so a reader decodes by it and skips a kind it does not know; a new kind
/// is a new row at the end.
pub const KINDS: &[(&str, &[&str])] = &[
    ("move", &["x", "y", "port", "d"]),
    ("straight", &["port", "d"]),
    ("turn", &["port", "d"]),
    ("pick", &["c", "x", "y", "d"]),
    ("drop", &["c", "x", "y", "d", "into"]),
    ("wait", &["x", "y", "d"]),
    ("task", &["task", "x", "y", "replan"]),
    ("arrive", &["c", "x", "y", "to"]),
];

/// One thing a robot did.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "e", rename_all = "snake_case")]
pub enum Event {
    /// `MOVE`: the robot enters cell (x, y) (on side `port` of a turntable, else `null`).
    Move {
        t: u64,
        r: u32,
        x: u32,
        y: u32,
        port: Option<&'static str>,
        d: u32,
    },
    /// Straight across a turntable to side `port`.
    Straight {
        t: u64,
        r: u32,
        port: &'static str,
        d: u32,
    },
    /// A 90-degree turn to side `port`.
    Turn {
        t: u64,
        r: u32,
        port: &'static str,
        d: u32,
    },
    /// `PICK_CARGO`: cargo `c` off the shelf at (x, y).
    Pick {
        t: u64,
        r: u32,
        c: u32,
        x: u32,
        y: u32,
        d: u32,
    },
    /// `DROP_CARGO` into a destination (`into = "destination"`) or onto a shelf (`"shelf"`).
    Drop {
        t: u64,
        r: u32,
        c: u32,
        x: u32,
        y: u32,
        d: u32,
        into: &'static str,
    },
    /// A random wait of `d` steps in front of the occupied cell (x, y).
    Wait {
        t: u64,
        r: u32,
        d: u32,
        x: u32,
        y: u32,
    },
    /// A new task: `GOTO_PICK`, `GOTO_DROP`, `DROP_RIGHT`, `RETURN_TO_ORIGIN`,
    /// `WITHDRAWAL_MOVE` or `PARKED`, with its target cell when it has one.
    Task {
        t: u64,
        r: u32,
        task: &'static str,
        x: Option<u32>,
        y: Option<u32>,
        replan: bool,
    },
    /// A run with arriving orders: cargo `c` for destination `to` (0-based) appears on the
    /// shelf at (x, y) at the end of step `t`, as the cargo of the header are there before step 1
    /// (robots see it from step `t + 1`; no robot: `r` is absent).
    Arrive {
        t: u64,
        c: u32,
        x: u32,
        y: u32,
        to: u32,
    },
    /// Not an event: the marker [`record`] leaves where recording stopped at the event cap
    /// (written to the trace file as its `truncated_at` field, never in `events`).
    Truncated { t: u64 },
}

/// Most events one trace records: a trace at the cap is about 65 MB of JSON, and `shelfrelay run
/// --trace` writing it peaks at about 150 MB. A run that produces more stops recording at the
/// first event over the cap (the run itself goes on); the trace says so with `truncated_at`, the
/// step that event began on: every event of the steps before it is recorded.
pub const MAX_EVENTS: usize = 1_000_000;

thread_local! {
    static CAP: std::cell::Cell<usize> = const { std::cell::Cell::new(MAX_EVENTS) };
}

/// Runs `f` with a different event cap on this thread (for tests of truncation that should not
/// need a million events); the cap in force before is restored afterwards.
#[doc(hidden)]
pub fn with_max_events<T>(cap: usize, f: impl FnOnce() -> T) -> T {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            CAP.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(CAP.with(|c| c.replace(cap)));
    f()
}

/// Where a world's events go while it runs.
pub enum Recorder {
    /// Kept in memory (version 1), up to the event cap ([`MAX_EVENTS`]).
    Memory(Vec<Event>),
    /// Handed to a sink as they happen (version 2: [`StreamWriter`]); nothing is kept.
    Stream(Box<dyn EventSink>),
}

/// What takes a world's events one by one as they happen (a [`StreamWriter`]).
pub trait EventSink: Send {
    /// Takes one event.
    fn event(&mut self, e: &Event);
    /// Ends the trace with the run's result (the last line); returns the first write error.
    fn end(self: Box<Self>, result: &serde_json::Value) -> io::Result<()>;
}

/// Records `event` when a trace is being recorded: into the sink of a streamed trace, or into
/// the list of an in-memory one up to the event cap ([`MAX_EVENTS`]), where the first event over
/// it is replaced by an [`Event::Truncated`] marker and every later one is dropped. Every event
/// the world records goes through here.
#[inline]
pub fn record(trace: &mut Option<Recorder>, event: Event) {
    let events = match trace {
        None => return,
        Some(Recorder::Stream(sink)) => return sink.event(&event),
        Some(Recorder::Memory(events)) => events,
    };
    if matches!(events.last(), Some(Event::Truncated { .. })) {
        return;
    }
    if events.len() < CAP.with(|c| c.get()) {
        events.push(event);
    } else {
        events.push(Event::Truncated { t: event.t() });
    }
}

/// The recorded events without the truncation marker, and the step recording stopped at (`None`
/// when every event was recorded).
pub fn split_truncated(events: &[Event]) -> (&[Event], Option<u64>) {
    match events.split_last() {
        Some((Event::Truncated { t }, rest)) => (rest, Some(*t)),
        _ => (events, None),
    }
}

/// The trace file's text: the fields of `head` and `"events"`, in the sorted key order a
/// `serde_json::Map` writes (the same text as one JSON value of them all), without holding every
/// event as a JSON value at once: a million events as values take about 1 GB, as text about 70 MB.
pub fn to_json(head: &serde_json::Map<String, serde_json::Value>, events: &[Event]) -> String {
    let mut fields: Vec<(&str, Option<&serde_json::Value>)> =
        head.iter().map(|(k, v)| (k.as_str(), Some(v))).collect();
    fields.push(("events", None));
    fields.sort_by_key(|&(k, _)| k);
    let mut out = String::from("{");
    for (i, (key, value)) in fields.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(&serde_json::Value::from(key).to_string());
        out.push(':');
        match value {
            Some(v) => out.push_str(&v.to_string()),
            None => {
                out.push('[');
                for (j, e) in events.iter().enumerate() {
                    if j > 0 {
                        out.push(',');
                    }
                    let v = serde_json::to_value(e).expect("an event is plain data");
                    out.push_str(&v.to_string());
                }
                out.push(']');
            }
        }
    }
    out.push('}');
    out
}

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

/// Appends `v` in decimal.
fn push_num(out: &mut Vec<u8>, v: u64) {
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

fn push_opt(out: &mut Vec<u8>, v: Option<u32>) {
    out.push(b',');
    match v {
        Some(v) => push_num(out, v.into()),
        None => out.extend_from_slice(b"null"),
    }
}

impl Event {
    /// The step the event begins on.
    pub fn t(&self) -> u64 {
        match *self {
            Event::Move { t, .. }
            | Event::Straight { t, .. }
            | Event::Turn { t, .. }
            | Event::Pick { t, .. }
            | Event::Drop { t, .. }
            | Event::Wait { t, .. }
            | Event::Task { t, .. }
            | Event::Arrive { t, .. }
            | Event::Truncated { t } => t,
        }
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    fn wait(t: u64) -> Event {
        Event::Wait {
            t,
            r: 0,
            d: 1,
            x: 0,
            y: 0,
        }
    }

    /// The events kept when waits of steps 1..=n are recorded in memory under a cap of `cap`.
    fn recorded(cap: usize, n: u64) -> Vec<Event> {
        let mut trace = Some(Recorder::Memory(Vec::new()));
        with_max_events(cap, || {
            for t in 1..=n {
                record(&mut trace, wait(t));
            }
        });
        let Some(Recorder::Memory(events)) = trace else {
            unreachable!()
        };
        events
    }

    #[test]
    fn recording_stops_at_the_cap_and_says_where() {
        let events = recorded(3, 10);
        assert_eq!(
            events.len(),
            4,
            "three events and the marker, nothing after"
        );
        let (kept, at) = split_truncated(&events);
        assert_eq!(kept, &[wait(1), wait(2), wait(3)]);
        assert_eq!(at, Some(4));
        // The cap is restored after the closure.
        assert_eq!(CAP.with(|c| c.get()), MAX_EVENTS);
    }

    #[test]
    fn the_text_is_that_of_one_json_value() {
        let head = serde_json::json!({"format": FORMAT, "version": VERSION, "cargo": [1], "z": {"b": 1, "a": null}});
        let events = [wait(1), wait(2)];
        let mut whole = head.clone();
        whole["events"] = serde_json::to_value(events.as_slice()).unwrap();
        assert_eq!(
            to_json(head.as_object().unwrap(), &events),
            whole.to_string()
        );
    }

    #[test]
    fn under_the_cap_nothing_is_marked_and_no_trace_records_nothing() {
        let events = recorded(3, 3);
        assert_eq!(split_truncated(&events), (&events[..], None));
        let mut none = None;
        record(&mut none, wait(1));
        assert!(none.is_none());
    }

    #[test]
    fn a_line_decoded_by_the_kind_table_is_the_event_as_version_1_writes_it() {
        let events = [
            Event::Move {
                t: 1,
                r: 2,
                x: 3,
                y: 4,
                port: Some("E"),
                d: 1,
            },
            Event::Move {
                t: 12_345_678_901,
                r: 0,
                x: 0,
                y: 0,
                port: None,
                d: 7,
            },
            Event::Straight {
                t: 5,
                r: 1,
                port: "W",
                d: 1,
            },
            Event::Turn {
                t: 5,
                r: 1,
                port: "N",
                d: 22,
            },
            Event::Pick {
                t: 9,
                r: 3,
                c: 17,
                x: 2,
                y: 5,
                d: 5,
            },
            Event::Drop {
                t: 9,
                r: 3,
                c: 17,
                x: 2,
                y: 5,
                d: 5,
                into: "destination",
            },
            Event::Drop {
                t: 9,
                r: 3,
                c: 0,
                x: 2,
                y: 5,
                d: 0,
                into: "shelf",
            },
            wait(10),
            Event::Task {
                t: 11,
                r: 0,
                task: "GOTO_PICK",
                x: Some(4),
                y: Some(1),
                replan: true,
            },
            Event::Task {
                t: 11,
                r: 0,
                task: "PARKED",
                x: None,
                y: None,
                replan: false,
            },
            Event::Arrive {
                t: 40,
                c: 51,
                x: 3,
                y: 2,
                to: 1,
            },
        ];
        let mut seen = std::collections::BTreeSet::new();
        for e in &events {
            let mut line = Vec::new();
            e.write_line(&mut line, 0);
            assert_eq!(line.last(), Some(&b'\n'), "one line each");
            let arr: Vec<serde_json::Value> = serde_json::from_slice(&line).unwrap();
            let k = arr[0].as_u64().unwrap() as usize;
            let (name, fields) = KINDS[k];
            seen.insert(k);
            assert_eq!(
                arr.len(),
                3 + fields.len(),
                "{name}: a value for each field"
            );
            let mut obj = serde_json::json!({"e": name, "t": arr[1]});
            if !arr[2].is_null() {
                // An event without a robot (an arrival) has no `r` in version 1.
                obj["r"] = arr[2].clone();
            }
            for (f, v) in fields.iter().zip(&arr[3..]) {
                obj[*f] = v.clone();
            }
            assert_eq!(obj, serde_json::to_value(e).unwrap());
        }
        assert_eq!(seen.len(), KINDS.len(), "every kind tried");
    }
}

#[cfg(test)]
mod delta_tests {
    use super::*;

    #[test]
    fn a_line_holds_the_steps_since_the_event_before() {
        let e = Event::Wait {
            t: 40,
            r: 1,
            d: 2,
            x: 3,
            y: 4,
        };
        let mut line = Vec::new();
        e.write_line(&mut line, 37);
        assert_eq!(line, b"[5,3,1,3,4,2]\n");
    }
}
