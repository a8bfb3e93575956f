//! Plain-data counters of a run: per robot, and the paper's metrics `T_total`, `TR`, `TRtotal`
//! and `%EU` derived from them.

use crate::config::TrCount;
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
    /// `MOVE`s started: from one track cell to the next (not turns or straight across a turntable).
    pub forwards: u64,
    /// `MOVE`s started with a cargo on board.
    pub forwards_loaded: u64,
    /// Picks started.
    pub pick_ops: u64,
    /// Drops started (onto a shelf or into a destination).
    pub drop_ops: u64,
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

impl RobotStats {
    /// What the `count` reading counts for this robot: (all, without cargo on board). A pick
    /// counts as without cargo (the cargo is on board when it ends), a drop as with.
    pub fn count(&self, count: TrCount) -> (u64, u64) {
        match count {
            TrCount::Busy => (self.busy_steps, self.busy_empty),
            TrCount::Ops => (self.moves, self.moves_empty),
            TrCount::Move => (self.forwards, self.forwards - self.forwards_loaded),
            TrCount::MoveHandling => (
                self.forwards + 2 * (self.pick_ops + self.drop_ops),
                self.forwards - self.forwards_loaded + 2 * self.pick_ops,
            ),
        }
    }
}

/// The run's outcome and the paper's metrics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// `T_total`: steps until the last cargo was delivered (`None` if not every cargo was).
    pub t_total: Option<u64>,
    /// Steps until every cargo was delivered and every robot was back on a parking place.
    pub t_parked: Option<u64>,
    /// `TR`: the mean over robots of what the `tr_count` reading counts.
    pub tr: f64,
    /// `TRtotal`: the same count for all robots together.
    pub tr_total: u64,
    /// `%EU`: the percentage of that count performed without cargo on board.
    pub eu: f64,
    /// Mean busy steps per robot (`tr_count = busy`), whatever the reading.
    pub tr_busy: f64,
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
    /// Derives the metrics from per-robot counters and the two completion times; `count` says
    /// what `TR`, `TRtotal` and `%EU` count.
    pub fn new(
        robots: &[RobotStats],
        t_total: Option<u64>,
        t_parked: Option<u64>,
        count: TrCount,
    ) -> Metrics {
        let n = robots.len().max(1) as f64;
        let sum = |f: &dyn Fn(&RobotStats) -> u64| robots.iter().map(f).sum::<u64>();
        let total = sum(&|r| r.count(count).0);
        let empty = sum(&|r| r.count(count).1);
        Metrics {
            t_total,
            t_parked,
            tr: total as f64 / n,
            tr_total: total,
            eu: if total == 0 {
                0.0
            } else {
                100.0 * empty as f64 / total as f64
            },
            tr_busy: sum(&|r| r.busy_steps) as f64 / n,
            tr_moves: sum(&|r| r.moves) as f64 / n,
            moves: sum(&|r| r.moves),
            waits: sum(&|r| r.waits),
            wait_steps: sum(&|r| r.wait_steps),
            replans: sum(&|r| r.replans),
            withdrawals: sum(&|r| r.withdrawals),
            deadlocks: sum(&|r| r.deadlocks),
            handovers: sum(&|r| r.handovers),
            deliveries: sum(&|r| r.deliveries),
        }
    }
}

/// A time series of a run, one row every `every` steps (and at step 0): deliveries so far, the
/// robots by what they are doing at the end of the step, and the waits so far. Columns, not rows,
/// so a long run costs a few numbers per row. Recorded by
/// [`World::record_series`](crate::world::World::record_series), cheaply: counters at the end of
/// the steps it samples, no trace.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Series {
    /// Steps between rows.
    pub every: u64,
    /// The step of each row.
    pub t: Vec<u64>,
    /// Cargo delivered so far.
    pub delivered: Vec<u32>,
    /// Robots in a move (a `MOVE`, straight across or a turn on a turntable).
    pub moving: Vec<u32>,
    /// Robots picking or dropping a cargo.
    pub handling: Vec<u32>,
    /// Robots in a random wait after finding their next track occupied.
    pub waiting: Vec<u32>,
    /// Robots with nothing to do that are not parked (waiting for cargo, stranded, or between
    /// operations).
    pub idle: Vec<u32>,
    /// Robots parked.
    pub parked: Vec<u32>,
    /// Waits started so far (all robots).
    pub waits: Vec<u64>,
    /// Runs with arriving orders only (empty otherwise): orders arrived so far, and the backlog
    /// (arrived, not delivered yet).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub arrived: Vec<u64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub backlog: Vec<u64>,
}

impl Series {
    /// An empty series sampled every `every` steps (at least 1).
    pub fn new(every: u64) -> Series {
        Series {
            every: every.max(1),
            ..Default::default()
        }
    }

    /// Appends a row: `counts` are the robots moving, handling, waiting, idle and parked.
    pub fn push(&mut self, t: u64, delivered: usize, counts: [u32; 5], waits: u64) {
        self.t.push(t);
        self.delivered.push(delivered as u32);
        self.moving.push(counts[0]);
        self.handling.push(counts[1]);
        self.waiting.push(counts[2]);
        self.idle.push(counts[3]);
        self.parked.push(counts[4]);
        self.waits.push(waits);
    }

    /// Adds the order columns to the row just pushed (runs with arriving orders).
    pub fn push_orders(&mut self, arrived: u64, backlog: u64) {
        self.arrived.push(arrived);
        self.backlog.push(backlog);
    }

    /// The step of the last row.
    pub fn last_t(&self) -> Option<u64> {
        self.t.last().copied()
    }
}

/// The share of robot-steps after the warm-up spent in each activity (as the time series counts
/// them): robot utilization by state. The five add up to 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Utilization {
    pub moving: f64,
    pub handling: f64,
    pub waiting: f64,
    pub idle: f64,
    pub parked: f64,
}

/// The metrics of a run whose orders arrive over time (beyond the paper: docs/model.md, "Orders
/// over time"), measured over the steps after the warm-up (`warmup < t <= horizon`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderStats {
    /// `poisson` or the order file's name.
    pub model: String,
    /// `poisson`: the rate asked for (cargo per 1000 steps) and the fraction stocked at step 0.
    pub order_rate: Option<f64>,
    pub initial_fill: Option<f64>,
    pub horizon: u64,
    pub warmup: u64,
    /// Orders arrived in the whole run (those stocked at step 0 included) and delivered.
    pub arrived: u64,
    pub delivered: u64,
    /// Orders arrived, and delivered, after the warm-up.
    pub window_arrived: u64,
    pub window_delivered: u64,
    /// Arrivals per 1000 steps after the warm-up (the offered load as it came).
    pub offered: f64,
    /// Deliveries per 1000 steps after the warm-up.
    pub throughput: f64,
    /// Lead time (steps from an order's arrival to its delivery) of the orders delivered after the
    /// warm-up and of the orders still waiting at the end (counted with their age then, a lower
    /// bound, so a starved order is not left out): mean, median, 95th percentile (nearest rank),
    /// longest; `None` without any.
    pub lead_mean: Option<f64>,
    pub lead_p50: Option<u32>,
    pub lead_p95: Option<u32>,
    pub lead_max: Option<u32>,
    /// Orders arrived and not delivered at the end (waiting at the dock, on shelves, on robots).
    pub backlog: u64,
    /// The age of the oldest order still waiting at the end (`None`: none waits).
    pub oldest_waiting: Option<u32>,
    /// Of those, orders still waiting for a free shelf.
    pub at_dock: u64,
    /// The largest and the mean backlog after the warm-up.
    pub backlog_max: u64,
    pub backlog_mean: f64,
    /// The fleet cannot keep up: the backlog grew after the warm-up by more than 10 orders and
    /// more than a tenth of the orders that arrived then.
    pub saturated: bool,
    pub utilization: Utilization,
}
