//! Version 1 of the trace: the events kept in memory up to the event cap, and the one JSON
//! object they are written as ([`to_json`]).

use super::Event;

/// Most events one trace records: a trace at the cap is about 65 MB of JSON, and `shelfrelay run
/// --trace` writing it peaks at about 150 MB. A run that produces more stops recording at the
/// first event over the cap (the run itself goes on); the trace says so with `truncated_at`, the
/// step that event began on: every event of the steps before it is recorded.
pub const MAX_EVENTS: usize = 1_000_000;

thread_local! {
    pub(super) static CAP: std::cell::Cell<usize> = const { std::cell::Cell::new(MAX_EVENTS) };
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
