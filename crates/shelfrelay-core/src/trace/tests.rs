//! Tests of the trace: the event cap, version 1's text, version 2's lines.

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
