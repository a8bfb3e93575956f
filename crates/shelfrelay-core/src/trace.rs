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

mod event;
mod stream;
mod v1;

pub use event::Event;
pub use stream::{StreamWriter, BLOCK};
use v1::CAP;
pub use v1::{split_truncated, to_json, with_max_events, MAX_EVENTS};

use std::io;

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

#[cfg(test)]
mod tests;
