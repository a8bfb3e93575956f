//! The world `W = {R, T, S, C, D}` and its one `step()`: the only code that changes a simulation.
//! This file is the paper's simulation loop: "each simulation step executes run() methods of all
//! the cells", so [`World::step`] runs each robot once, in id order (`tick`): a robot busy
//! with an operation counts it down and, at its end, the pick or drop takes effect; a robot in a
//! random wait counts that down; a free robot decides (`decide`): replan after a wait
//! (`after_wait = replan`, "Go to: 1"), plan its next task when its moves queue is empty, and try
//! its next operation under the collision rule. After the robots, the step checks the run's end:
//! `T_total` (every cargo delivered), every robot parked, or a jam. The parts live beside it: the
//! map in [`crate::env`], the global orders list in [`crate::state`], a robot in `robot.rs`,
//! operations and collisions in `motion.rs`, task planning in `tasks.rs`; the strategies
//! ([`crate::strategy`]) see only the map and the orders list.

mod admission;
mod carry;
mod handover;
mod livelock;
mod motion;
mod one_way;
mod pockets;
mod priced;
mod robot;
mod series;
mod siding;
mod step_aside;
mod stranded;
mod tasks;
mod withdrawal;
mod zones;

use crate::config::{AfterWait, Params, Parking};
pub use crate::env::{Alley, Env};
use crate::error::{Error, Result};
use crate::graph::planner::{Path, Planner};
use crate::graph::Port;
use crate::layout::{Layout, Pos};
use crate::metrics::{Metrics, OrderStats, RobotStats, Series};
use crate::orders::{Arrivals, OrderSpec};
use crate::state::initial_orders;
pub use crate::state::{Cargo, CargoId, Place, RobotId, State};
use crate::strategy::{DropTarget, Strategy};
use crate::trace::{Event, EventSink, Recorder};
pub use carry::Carry;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use robot::Op;
pub use robot::{Activity, Robot, Task};
use serde::Serialize;

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every cargo delivered and every robot parked.
    Finished,
    /// The step budget ran out first ("did not finish").
    StepBudget,
    /// No progress for `jam_steps` steps: the robots are jammed ("did not finish").
    Jam,
    /// No cargo delivered for the livelock window, robots still on ("did not finish"; livelock.rs).
    Livelock,
    /// A run with arriving orders reached its `horizon` (its normal end).
    Horizon,
}

/// The full description of a run: a run is a pure function of this.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub layout: Layout,
    /// The strategy tag of each robot (its length is the number of robots).
    pub strategies: Vec<String>,
    pub seed: u64,
    pub params: Params,
    /// Whether to record the event trace.
    pub trace: bool,
    /// Where the cargo come from (the order model; `batch` by default, the paper's).
    pub orders: OrderSpec,
}

/// The world: the environment, the state, the robots and their strategies, one seeded RNG.
pub struct World {
    pub env: Env,
    pub state: State,
    pub robots: Vec<Robot>,
    strategies: Vec<Box<dyn Strategy>>,
    planner: Planner,
    /// The path of the plan being made (its node buffer reused from plan to plan).
    path_buf: Path,
    rng: ChaCha8Rng,
    seed: u64,
    trace: Option<Recorder>,
    t_total: Option<u64>,
    t_parked: Option<u64>,
    /// The last step a cargo was picked or dropped, or a robot parked.
    last_progress: u64,
    jammed: bool,
    livelock: livelock::Watch,   // the livelock check (`world/livelock.rs`)
    release: admission::Release, // release control (`world/admission.rs`)
    /// The time series, when asked for ([`World::record_series`]).
    series: Option<Series>,
    /// The arrival process of a run with arriving orders (`None`: the batch model).
    arrivals: Option<Box<Arrivals>>,
    /// The one-lane zones and the end each is entered by (`zone_control`).
    zones: zones::Zones,
    /// The pockets of the layout (`zone_control`): dead-end parts admitting few working robots.
    pockets: pockets::Pockets,
}

/// Largest fleet a run accepts.
pub const MAX_ROBOTS: usize = 100_000;

impl World {
    /// Sets up a run: cargo on every stocked shelf with a destination drawn from the seed, robots
    /// on the first parking places.
    ///
    /// Errors: [`Error::Parameter`] for no robots, more robots than parking places, or a bad
    /// parameter; [`Error::UnknownName`] for an unknown strategy.
    pub fn new(config: &RunConfig) -> Result<World> {
        World::with_carry(config, None)
    }

    /// As [`World::new`], with the robots' strategies given as objects (robot `i` runs
    /// `strategies[i]`; `config.strategies[i]` is only its label, as the results show it): how
    /// a binding runs a strategy written outside the core. A world is `Send` (a binding steps it
    /// with its interpreter's lock released).
    ///
    /// Errors: those of [`World::new`], and [`Error::Parameter`] when the two lists differ in
    /// length.
    pub fn with_strategies(
        config: &RunConfig,
        strategies: Vec<Box<dyn Strategy>>,
    ) -> Result<World> {
        World::build(config, strategies, None)
    }

    /// [`World::with_strategies`], with what an earlier run left (`world/carry.rs`).
    fn build(
        config: &RunConfig,
        strategies: Vec<Box<dyn Strategy>>,
        carry: Option<Carry>,
    ) -> Result<World> {
        config.params.check()?;
        let n = config.strategies.len();
        if strategies.len() != n {
            return Err(Error::param(
                "strategies",
                format!("{} strategies for {n} robot labels", strategies.len()),
            ));
        }
        if n == 0 {
            return Err(Error::param("robots", "0 robots; a run needs at least 1"));
        }
        if n > MAX_ROBOTS {
            return Err(Error::param(
                "robots",
                format!("{n} robots; at most {MAX_ROBOTS}"),
            ));
        }
        let places = config.layout.parking().len();
        if n > places {
            return Err(Error::param(
                "robots",
                format!(
                    "{n} robots but layout {:?} has only {places} parking places",
                    config.layout.name
                ),
            ));
        }
        let (env, pockets, planner) = carry::parts(config, carry);
        config.orders.check(&env)?;
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let (arrivals, cargo) = if config.orders.is_lifelong() {
            let (a, cargo) = Arrivals::new(&config.orders, &env, config.seed);
            (Some(Box::new(a)), cargo)
        } else {
            (None, initial_orders(&env, &mut rng))
        };
        let mut state = State::new(&env, cargo, n);
        if arrivals.is_some() {
            // A run with arriving orders keeps only the orders not yet behind the oldest one
            // still in the warehouse: its memory does not grow with the run (issue 25 item 6).
            state.retire_delivered();
        }
        let layout = &env.layout;
        let mut robots = Vec::new();
        let depot = env.params.parking == Parking::Depot;
        for (i, label) in config.strategies.iter().enumerate() {
            // In the depot every robot waits beside its entrance, the first parking place.
            let p = layout.parking()[if depot { 0 } else { i }];
            if !depot {
                state.set_occupant(&env, p, Some(RobotId(i as u32)));
            }
            // Robots start facing along x (the bottom corridor they park on).
            let node = env.graph.node(layout, p, Port::E);
            robots.push(Robot::new(RobotId(i as u32), node, label, depot));
        }
        let zones = zones::Zones::new(&env);
        let livelock = livelock::Watch::new(&env);
        let mut w = World {
            env,
            state,
            robots,
            strategies,
            planner,
            path_buf: Path::default(),
            rng,
            seed: config.seed,
            trace: config.trace.then(|| Recorder::Memory(Vec::new())),
            t_total: None,
            t_parked: None,
            last_progress: 0,
            jammed: false,
            livelock,
            release: Default::default(),
            series: None,
            arrivals,
            zones,
            pockets,
        };
        // A run with nothing to move and every robot parked is done before it starts.
        if w.arrivals.is_none()
            && w.state.cargo_list().is_empty()
            && w.robots.iter().all(|r| r.is_parked(&w.env))
        {
            w.t_total = Some(0);
            w.t_parked = Some(0);
        }
        Ok(w)
    }

    /// Whether every cargo is delivered and every robot parked.
    pub fn is_done(&self) -> bool {
        self.t_parked.is_some()
    }

    /// Advances the simulation by one step: each robot, in id order, runs once (the paper's
    /// `run()` of every cell): it continues its operation, waits, or starts its next operation.
    pub fn step(&mut self) {
        self.state.t += 1;
        for i in 0..self.robots.len() {
            self.tick(i);
        }
        // The orders of step t appear at its end, as those of step 0 are there before step 1:
        // robots see them from step t + 1 on.
        if self.arrivals.is_some() {
            self.arrive();
        }
        if let Some(mut a) = self.arrivals.take() {
            a.end_step(self.state.t, || self.series_counts().0);
            // Nothing to do is no jam: the jam clock runs only while orders wait.
            if a.backlog() == 0 {
                self.last_progress = self.state.t;
            }
            self.arrivals = Some(a);
        } else if self.t_total.is_none() && self.state.delivered() == self.state.cargo_count() {
            self.t_total = Some(self.state.t);
        }
        if self.t_total.is_some()
            && self.t_parked.is_none()
            && self
                .robots
                .iter()
                .all(|r| r.is_parked(&self.env) || r.is_stranded())
        {
            self.t_parked = Some(self.state.t);
        }
        let jam = self.env.params.jam_window();
        if jam > 0 && self.t_parked.is_none() && self.state.t - self.last_progress >= jam {
            self.jammed = true;
        }
        self.watch_livelock();
        if self
            .series
            .as_ref()
            .is_some_and(|s| self.state.t % s.every == 0)
        {
            self.push_series_row();
        }
    }

    /// Whether the run is over: done (every cargo delivered, every robot parked), jammed, or out
    /// of its step budget. [`World::run`] steps until this holds; a binding that steps the world
    /// itself stops here too.
    pub fn is_over(&self) -> bool {
        if let Some(h) = self.horizon() {
            return self.jammed || self.is_livelocked() || self.state.t >= h;
        }
        self.is_done()
            || self.jammed
            || self.is_livelocked()
            || self.state.t >= self.env.params.max_steps
    }

    /// The horizon of a run with arriving orders (`None`: the batch model, which ends when all
    /// is delivered).
    pub fn horizon(&self) -> Option<u64> {
        self.arrivals.as_ref().map(|a| a.horizon())
    }

    /// The orders that arrive in this step, put on their shelves at its end (or left at the
    /// dock while no shelf is free for them). A shelf a robot is about to hand a cargo over onto
    /// (its `DROP_RIGHT` target) is not free.
    fn arrive(&mut self) {
        let Some(mut a) = self.arrivals.take() else {
            return;
        };
        let t = self.state.t;
        let robots = &self.robots;
        let reserved = |p: Pos| {
            robots
                .iter()
                .any(|r| r.drop_target == Some(DropTarget::Shelf(p)))
        };
        let placed = a.arrive(t, &self.env, &mut self.state, &reserved);
        for (c, p) in placed {
            self.last_progress = t;
            let to = self.state.cargo(c).to;
            crate::trace::record(
                &mut self.trace,
                Event::Arrive {
                    t,
                    c: c.0,
                    x: p.x,
                    y: p.y,
                    to,
                },
            );
        }
        self.arrivals = Some(a);
    }

    /// The lifelong metrics so far (`None` for the batch model).
    pub fn order_stats(&self) -> Option<OrderStats> {
        self.arrivals
            .as_ref()
            .map(|a| a.stats(self.state.t, &self.state))
    }

    /// The arrival process, for a run with arriving orders.
    pub fn arrivals(&self) -> Option<&Arrivals> {
        self.arrivals.as_deref()
    }

    /// Records that cargo `c` reached its destination now (the lifelong metrics' lead time).
    pub(crate) fn note_delivery(&mut self, c: CargoId) {
        self.note_delivered_now();
        if let Some(a) = self.arrivals.as_mut() {
            a.delivered(c, self.state.t);
        }
    }

    /// `T_total` once every cargo is delivered.
    pub fn t_total(&self) -> Option<u64> {
        self.t_total
    }

    /// Steps until done or until the step budget runs out.
    pub fn run(&mut self) -> Outcome {
        while !self.is_over() {
            self.step();
        }
        self.outcome()
    }

    /// Whether the jam check has ended the run.
    pub fn is_jammed(&self) -> bool {
        self.jammed
    }

    /// The step of the last progress (a pick, a drop, a robot parked).
    pub fn last_progress(&self) -> u64 {
        self.last_progress
    }

    /// The outcome so far.
    pub fn outcome(&self) -> Outcome {
        let stuck = self.jammed || self.is_livelocked();
        if !stuck && self.horizon().is_some_and(|h| self.state.t >= h) {
            Outcome::Horizon
        } else if self.is_done() {
            Outcome::Finished
        } else if self.jammed {
            Outcome::Jam
        } else if self.is_livelocked() {
            Outcome::Livelock
        } else {
            Outcome::StepBudget
        }
    }

    /// The paper's `run()` of robot `i`: decide if free, then one step of its operation in
    /// progress (finishing it when it ends, parking at the end of `RETURN_TO_ORIGIN`) or of its
    /// wait, counting the step in its [`RobotStats`].
    fn tick(&mut self, i: usize) {
        if self.robots[i].busy == 0 && self.robots[i].wait == 0 {
            self.decide(i);
        }
        let r = &mut self.robots[i];
        if r.busy > 0 {
            r.last = match r.current {
                Some(Op::Pick(_) | Op::Drop(_)) => Activity::Handling,
                _ => Activity::Moving,
            };
            r.stats.busy_steps += 1;
            let loaded = match r.current {
                Some(Op::Pick(_)) => false,
                Some(Op::Drop(_)) => true,
                _ => r.carrying.is_some(),
            };
            if loaded {
                r.stats.busy_loaded += 1;
            } else {
                r.stats.busy_empty += 1;
            }
            r.busy -= 1;
            if r.busy == 0 {
                if let Some(op) = r.current.take() {
                    self.finish(i, op);
                }
                let r = &mut self.robots[i];
                if r.task == Task::ReturnToOrigin && r.moves.is_empty() {
                    self.park(i);
                }
            }
        } else if r.wait > 0 {
            r.last = Activity::Waiting;
            r.stats.wait_steps += 1;
            r.wait -= 1;
            if r.wait == 0 {
                r.waited = true;
            }
        } else {
            r.last = Activity::Idle;
            r.stats.idle_steps += 1;
        }
    }

    /// Starts the robot's next operation, or a wait; plans when its moves queue is empty (see
    /// `tasks.rs` for planning, `motion.rs` for the operations and the collision rule).
    fn decide(&mut self, i: usize) {
        // An idle robot in another robot's way drives off (it returns to parking afterwards).
        if self.give_way(i) {
            return;
        }
        // `withdrawal = deadlock`: another robot of its deadlock withdrew; so does it.
        if self.deadlock_partner_withdraws(i) {
            return;
        }
        // The pseudocode's reading: after every wait, plan again ("wait; Go to: 1").
        if self.robots[i].waited && self.env.params.after_wait == AfterWait::Replan {
            self.robots[i].waited = false;
            self.robots[i].stats.replans += 1;
            let blocked = self.robots[i].blocked;
            if self.robots[i].task == Task::Withdraw {
                self.robots[i].task = Task::Idle;
                self.plan(i, None);
            } else {
                self.plan(i, blocked);
            }
        }
        // Bounded: each pass either starts something or plans once more.
        for _ in 0..4 {
            if self.robots[i].wait > 0 {
                // Planning started a wait (a withdrawal with nowhere to go).
                return;
            }
            let r = &self.robots[i];
            let idle_like = matches!(r.task, Task::Idle | Task::ReturnToOrigin | Task::Stranded);
            if idle_like && r.carrying.is_none() && self.has_work(i) {
                self.robots[i].moves.clear();
                self.robots[i].task = Task::Idle;
            }
            if self.robots[i].moves.is_empty() {
                if self.robots[i].task == Task::Idle
                    && self.robots[i].is_parked(&self.env)
                    && !self.has_work(i)
                    && !self.parked_in_a_door(i)
                {
                    return;
                }
                self.plan(i, None);
                if self.robots[i].moves.is_empty() {
                    return;
                }
            }
            let op = *self.robots[i].moves.front().expect("planned moves");
            if self.try_start(i, op) {
                return;
            }
        }
    }

    /// The run's seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The metrics so far.
    pub fn metrics(&self) -> Metrics {
        let stats: Vec<RobotStats> = self.robots.iter().map(|r| r.stats.clone()).collect();
        let mut m = Metrics::new(
            &stats,
            self.t_total,
            self.t_parked,
            self.env.params.tr_count,
        );
        if self.env.params.eu_steps {
            m.eu = Metrics::new(&stats, None, None, crate::config::TrCount::Busy).eu;
        }
        m
    }

    /// The events recorded in memory (empty when the trace was not asked for or is streamed).
    pub fn events(&self) -> &[Event] {
        match &self.trace {
            Some(Recorder::Memory(events)) => events,
            _ => &[],
        }
    }

    /// From now on, keeps every event in memory (a version-1 trace, up to the event cap), as
    /// `RunConfig::trace` does from the start. Changes nothing in the run.
    pub fn record_trace(&mut self) {
        self.trace = Some(Recorder::Memory(Vec::new()));
    }

    /// From now on, hands every event to `sink` as it happens instead of keeping it (a
    /// streamed, version-2 trace: [`crate::trace::StreamWriter`]). Changes nothing in the run.
    pub fn stream_trace(&mut self, sink: Box<dyn EventSink>) {
        self.trace = Some(Recorder::Stream(sink));
    }

    /// Takes the trace's recorder out of the world (recording stops).
    pub fn take_trace(&mut self) -> Option<Recorder> {
        self.trace.take()
    }

    /// The planner's counters: searches made and nodes settled.
    pub fn planner_work(&self) -> (u64, u64) {
        (self.planner.searches, self.planner.settled)
    }

    /// Turns timing of path searches on or off (off by default: two clock reads per search).
    /// For benchmarks; a run's result does not depend on it.
    pub fn set_plan_timing(&mut self, on: bool) {
        self.planner.timing = on;
    }

    /// Turns the planner's path cache on (the default) or off (see
    /// [`Planner::astar_avoiding`](crate::graph::planner::Planner::astar_avoiding)). A run's
    /// result, its trace and its `plans`/`plan_nodes` counters do not depend on it; for tests.
    pub fn set_path_cache(&mut self, on: bool) {
        self.planner.cache_on = on;
    }

    /// How many path questions the planner answered from its cache.
    pub fn path_cache_hits(&self) -> u64 {
        self.planner.cache_hits
    }

    /// Nanoseconds spent in path searches while timing was on (see [`World::set_plan_timing`]).
    pub fn plan_time_ns(&self) -> u64 {
        self.planner.time_ns
    }

    /// Checks the invariants of the world, for tests: one robot per track cell, every cargo in
    /// exactly one place, cargo conserved, occupancy matching robot positions.
    pub fn check_invariants(&self) -> std::result::Result<(), String> {
        let layout = &self.env.layout;
        let mut seen = vec![false; layout.len()];
        for r in self.robots.iter().filter(|r| !r.in_depot) {
            let c = self.env.graph.cell_of(r.node);
            let ci = layout.index(c);
            if !layout.cell(c).is_track() {
                return Err(format!("robot {} is off the track at {c}", r.id.0));
            }
            if seen[ci] {
                return Err(format!("two robots on {c}"));
            }
            seen[ci] = true;
            if self.state.occupant(&self.env, c) != Some(r.id) {
                return Err(format!("occupancy of {c} does not name robot {}", r.id.0));
            }
        }
        let on_track = self.robots.iter().filter(|r| !r.in_depot).count();
        let carrying: Vec<Option<CargoId>> = self.robots.iter().map(|r| r.carrying).collect();
        self.state
            .check_invariants(&self.env, on_track, &carrying)?;
        for r in &self.robots {
            if self.state.held_by(r.id)
                != r.hold.filter(|&a| self.state.alley_holder(a) == Some(r.id))
            {
                return Err(format!(
                    "robot {} holds an alley the counters do not show",
                    r.id.0
                ));
            }
        }
        Ok(())
    }
}
