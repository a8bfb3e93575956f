//! The events of a trace: one thing a robot did (or cargo that arrived), as both versions
//! record it.

use serde::Serialize;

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
    /// Not an event: the marker [`record`](super::record) leaves where recording stopped at the event cap
    /// (written to the trace file as its `truncated_at` field, never in `events`).
    Truncated { t: u64 },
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
