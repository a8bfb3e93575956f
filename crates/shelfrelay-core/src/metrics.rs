//! Plain-data counters of a run: per robot, and the paper's metrics `T_total`, `TR`, `TRtotal`
//! and `%EU` derived from them.

use serde::Serialize;

/// What one robot did during a run. A "step" is one simulation step (cycle); a "move" is one
/// primary operation (MOVE forward, straight across a turntable, a turn, a pick or a drop).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct RobotStats {
    /// The robot's id (0-based; shown as R1, R2, ... to people).
    pub id: u32,
    /// The strategy it ran (`ALGORITHM(R, B)`).
    pub strategy: String,
    /// Primary operations started.
    pub moves: u64,
    /// Moves made carrying a cargo (a drop counts as carrying, a pick as not).
    pub moves_loaded: u64,
    /// Moves made without cargo.
    pub moves_empty: u64,
    /// Steps spent executing moves: the robot's execution time.
    pub busy_steps: u64,
    /// Busy steps with a cargo on board.
    pub busy_loaded: u64,
    /// Busy steps without cargo: the empty runs of `%EU`.
    pub busy_empty: u64,
    /// Steps spent waiting for an occupied track.
    pub wait_steps: u64,
    /// Steps with nothing to do (parked, or no work left).
    pub idle_steps: u64,
    /// Times the robot found its next track occupied and started a random wait.
    pub waits: u64,
    /// Times it dropped its plan because a track was still occupied after the wait.
    pub replans: u64,
    /// Waits that closed a cycle of robots waiting on each other (a deadlock seen).
    pub deadlocks: u64,
    /// `WITHDRAWAL_MOVE`s performed.
    pub withdrawals: u64,
    /// Cargo picked up.
    pub picks: u64,
    /// Cargo left on a shelf for another robot (`DROP_RIGHT`).
    pub handovers: u64,
    /// Cargo dropped into its destination.
    pub deliveries: u64,
}

/// The run's outcome and the paper's metrics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// `T_total`: steps until the last cargo was delivered (`None` if not every cargo was).
    pub t_total: Option<u64>,
    /// Steps until every cargo was delivered and every robot was back on a parking place.
    pub t_parked: Option<u64>,
    /// `TR`: mean over robots of the busy steps (moves weighted by their cycles).
    pub tr: f64,
    /// `TRtotal`: the busy steps of all robots together.
    pub tr_total: u64,
    /// `%EU`: percentage of busy steps performed without cargo on board.
    pub eu: f64,
    /// Mean primary operations per robot (the other reading of `TR`: moves counted, not cycles).
    pub tr_moves: f64,
    /// Sums over robots.
    pub moves: u64,
    pub waits: u64,
    pub wait_steps: u64,
    pub replans: u64,
    pub withdrawals: u64,
    pub deadlocks: u64,
    pub handovers: u64,
    pub deliveries: u64,
}

impl Metrics {
    /// Derives the metrics from per-robot counters and the two completion times.
    pub fn new(robots: &[RobotStats], t_total: Option<u64>, t_parked: Option<u64>) -> Metrics {
        let n = robots.len().max(1) as f64;
        let sum = |f: fn(&RobotStats) -> u64| robots.iter().map(f).sum::<u64>();
        let busy = sum(|r| r.busy_steps);
        let empty = sum(|r| r.busy_empty);
        Metrics {
            t_total,
            t_parked,
            tr: busy as f64 / n,
            tr_total: busy,
            eu: if busy == 0 {
                0.0
            } else {
                100.0 * empty as f64 / busy as f64
            },
            tr_moves: sum(|r| r.moves) as f64 / n,
            moves: sum(|r| r.moves),
            waits: sum(|r| r.waits),
            wait_steps: sum(|r| r.wait_steps),
            replans: sum(|r| r.replans),
            withdrawals: sum(|r| r.withdrawals),
            deadlocks: sum(|r| r.deadlocks),
            handovers: sum(|r| r.handovers),
            deliveries: sum(|r| r.deliveries),
        }
    }
}
