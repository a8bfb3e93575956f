//! The event trace of a run, in a versioned JSON form the web viewer replays step by step.
//!
//! Format `shelfrelay-trace`, version 1 (documented in `docs/trace.md`): a header with the layout,
//! the robots' start, the initial cargo and the parameters, then a list of events. Each event has
//! `t`, the step it begins on, and `r`, the robot (0-based). An operation that lasts `d` steps
//! occupies steps `t ..= t + d - 1`; a pick takes the cargo off its shelf, and a drop puts it on
//! its shelf or into its destination, at the end of that span (step `t + d - 1`).
//!
//! A trace records at most [`MAX_EVENTS`] events; a longer run's trace stops there and says so in
//! its top-level `truncated_at` field (the step of the first event left out).

use serde::Serialize;

/// The name of the trace format.
pub const FORMAT: &str = "shelfrelay-trace";
/// The version of the trace format this build writes.
pub const VERSION: u32 = 1;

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

/// Records `event` in `trace` when a trace is being recorded, up to the event cap
/// ([`MAX_EVENTS`]): the first event over it is replaced by an [`Event::Truncated`] marker and
/// every later one is dropped. Every event the world records goes through here.
#[inline]
pub fn record(trace: &mut Option<Vec<Event>>, event: Event) {
    let Some(events) = trace else { return };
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

    #[test]
    fn recording_stops_at_the_cap_and_says_where() {
        let mut trace = Some(Vec::new());
        with_max_events(3, || {
            for t in 1..=10 {
                record(&mut trace, wait(t));
            }
        });
        let events = trace.unwrap();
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
        let mut trace = Some(Vec::new());
        with_max_events(3, || {
            for t in 1..=3 {
                record(&mut trace, wait(t));
            }
        });
        let events = trace.unwrap();
        assert_eq!(split_truncated(&events), (&events[..], None));
        let mut none = None;
        record(&mut none, wait(1));
        assert!(none.is_none());
    }
}
