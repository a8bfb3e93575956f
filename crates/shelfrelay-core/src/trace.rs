//! The event trace of a run, in a versioned JSON form the web viewer replays step by step.
//!
//! Format `shelfrelay-trace`, version 1 (documented in `docs/trace.md`): a header with the layout,
//! the robots' start, the initial cargo and the parameters, then a list of events. Each event has
//! `t`, the step it begins on, and `r`, the robot (0-based). An operation that lasts `d` steps
//! occupies steps `t ..= t + d - 1`; a pick takes the cargo off its shelf, and a drop puts it on
//! its shelf or into its destination, at the end of that span (step `t + d - 1`).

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
}
