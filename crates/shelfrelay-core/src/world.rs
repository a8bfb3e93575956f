//! The world `W = {R, T, S, C, D}` and its one `step()`: the only code that changes a simulation.

mod motion;
mod robot;

use crate::config::{AfterWait, Params, Parking};
pub use crate::env::{Alley, Env};
use crate::error::{Error, Result};
use crate::graph::planner::{Path, Planner};
use crate::graph::{Node, Port};
use crate::layout::{Layout, Pos};
use crate::metrics::{Metrics, RobotStats};
use crate::state::initial_orders;
pub use crate::state::{Cargo, CargoId, Place, RobotId, State};
use crate::strategy::{self, Ctx, DropTarget, Strategy};
use crate::trace::Event;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use robot::Op;
pub use robot::{Robot, Task};
use serde::Serialize;

/// The [`Ctx`] robot `i` decides in (a macro, not a method: the strategy of robot `i` is borrowed
/// mutably beside it).
macro_rules! robot_ctx {
    ($w:expr, $i:expr, $at:expr, $avoid:expr) => {
        Ctx {
            env: &$w.env,
            state: &$w.state,
            planner: &mut $w.planner,
            robot: RobotId($i as u32),
            at: $at,
            avoid: $avoid,
            waits: $w.robots[$i].stats.waits,
        }
    };
}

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
}

/// The world: the environment, the state, the robots and their strategies, one seeded RNG.
pub struct World {
    pub env: Env,
    pub state: State,
    pub robots: Vec<Robot>,
    strategies: Vec<Box<dyn Strategy>>,
    planner: Planner,
    rng: ChaCha8Rng,
    seed: u64,
    trace: Option<Vec<Event>>,
    t_total: Option<u64>,
    t_parked: Option<u64>,
    /// The last step a cargo was picked or dropped, or a robot parked.
    last_progress: u64,
    jammed: bool,
}

/// Nodes a flood fill from a free parking place may visit to prove it cut off (see
/// [`Planner::cut_off`]) before the robot searches for it.
const CUT_OFF_BUDGET: usize = 256;

/// Largest fleet a run accepts.
pub const MAX_ROBOTS: usize = 100_000;

impl World {
    /// Sets up a run: cargo on every stocked shelf with a destination drawn from the seed, robots
    /// on the first parking places.
    ///
    /// Errors: [`Error::Parameter`] for no robots, more robots than parking places, or a bad
    /// parameter; [`Error::UnknownName`] for an unknown strategy.
    pub fn new(config: &RunConfig) -> Result<World> {
        config.params.check()?;
        let n = config.strategies.len();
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
        let strategies = config
            .strategies
            .iter()
            .map(|s| strategy::by_name(s))
            .collect::<Result<Vec<_>>>()?;
        let env = Env::new(config.layout.clone(), config.params);
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut state = State::new(&env, initial_orders(&env, &mut rng), n);
        let layout = &env.layout;
        let mut robots = Vec::new();
        let depot = env.params.parking == Parking::Depot;
        for (i, s) in strategies.iter().enumerate() {
            // In the depot every robot waits beside its entrance, the first parking place.
            let p = layout.parking()[if depot { 0 } else { i }];
            if !depot {
                state.set_occupant(&env, p, Some(RobotId(i as u32)));
            }
            // Robots start facing along x (the bottom corridor they park on).
            let node = env.graph.node(layout, p, Port::E);
            robots.push(Robot::new(RobotId(i as u32), node, s.name(), depot));
        }
        let planner = Planner::new(env.graph.node_slots());
        Ok(World {
            env,
            state,
            robots,
            strategies,
            planner,
            rng,
            seed: config.seed,
            trace: config.trace.then(Vec::new),
            t_total: None,
            t_parked: None,
            last_progress: 0,
            jammed: false,
        })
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
        if self.t_total.is_none() && self.state.delivered() == self.state.cargo_list().len() {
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
    }

    /// Steps until done or until the step budget runs out.
    pub fn run(&mut self) -> Outcome {
        // A run with nothing to move and every robot parked is done before it starts.
        if self.state.cargo_list().is_empty() && self.robots.iter().all(|r| r.is_parked(&self.env))
        {
            self.t_total = Some(0);
            self.t_parked = Some(0);
        }
        while !self.is_done() && !self.jammed && self.state.t < self.env.params.max_steps {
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
        if self.is_done() {
            Outcome::Finished
        } else if self.jammed {
            Outcome::Jam
        } else {
            Outcome::StepBudget
        }
    }

    fn tick(&mut self, i: usize) {
        if self.robots[i].busy == 0 && self.robots[i].wait == 0 {
            self.decide(i);
        }
        let r = &mut self.robots[i];
        if r.busy > 0 {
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
            r.stats.wait_steps += 1;
            r.wait -= 1;
            if r.wait == 0 {
                r.waited = true;
            }
        } else {
            r.stats.idle_steps += 1;
        }
    }

    /// Starts the robot's next operation, or a wait; plans when its moves queue is empty.
    fn decide(&mut self, i: usize) {
        // An idle robot in another robot's way drives off (it returns to parking afterwards).
        if self.give_way(i) {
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

    fn has_work(&mut self, i: usize) -> bool {
        let ctx = robot_ctx!(self, i, self.robots[i].node, None);
        self.strategies[i].has_work(&ctx)
    }

    /// Plans the robot's next task into its moves queue. `avoid` is the cell it found blocked
    /// after a wait: the plan goes around it, and when no plan can, the robot withdraws.
    fn plan(&mut self, i: usize, avoid: Option<Pos>) {
        let rid = RobotId(i as u32);
        let at = self.robots[i].node;
        self.robots[i].moves.clear();
        if let Some(c) = self.robots[i].carrying {
            // "Go to: 17" keeps the drop, unless the blocked cell is where the robot would drop
            // onto a shelf from: then TRY_DROP_RIGHT again.
            if let (Some(DropTarget::Shelf(p)), Some(b)) = (self.robots[i].drop_target, avoid) {
                if self.env.layout.handling_cell(p, -1) == Some(b) {
                    self.robots[i].drop_target = None;
                }
            }
            let target = match self.robots[i].drop_target {
                Some(t) => t,
                None => {
                    let held = self.robots[i].hold;
                    let mut ctx = robot_ctx!(self, i, at, avoid);
                    let t = self.strategies[i].choose_drop(&mut ctx, c, held);
                    self.robots[i].drop_target = Some(t);
                    t
                }
            };
            let (cell, name) = match target {
                DropTarget::Destination(d) => {
                    (self.env.layout.destinations()[d as usize], "GOTO_DROP")
                }
                DropTarget::Shelf(p) => (p, "DROP_RIGHT"),
            };
            let goals = self.env.handling_nodes(cell, -1);
            match self.path(i, at, &goals, avoid) {
                Some(path) => {
                    self.queue_path(i, &path);
                    self.robots[i].moves.push_back(Op::Drop(c));
                    self.robots[i].task = Task::GotoDrop(c);
                    self.note_task(i, name, Some(cell), avoid.is_some());
                }
                None => self.withdraw(i, avoid),
            }
            return;
        }
        // Not carrying: back to line 1 of the algorithm. Release what this robot had taken.
        self.release(i);
        let searches_before = self.planner.searches;
        let choice = if self.strategies[i].has_work(&robot_ctx!(self, i, at, avoid)) {
            let mut ctx = robot_ctx!(self, i, at, avoid);
            self.strategies[i].choose_pick(&mut ctx)
        } else {
            None
        };
        if let Some(choice) = choice {
            let shelf = match self.state.cargo(choice.cargo).place {
                Place::Shelf(p) => p,
                _ => unreachable!("strategies choose cargo on shelves"),
            };
            let goals = self.env.handling_nodes(shelf, 1);
            // The strategy's search for the nearest cargo (same start, same avoided cell) has
            // found the path already when it was the only search since.
            let blocked = strategy::avoids(&self.env, &self.state, rid, avoid);
            let reused = self.planner.path_of_last_nearest(
                &self.env.graph,
                at,
                &goals,
                blocked,
                searches_before,
            );
            if let Some(path) = reused.or_else(|| self.path(i, at, &goals, avoid)) {
                self.state.take(&self.env, choice.cargo, rid);
                if let Some(a) = choice.hold {
                    self.state.set_holder(a, Some(rid));
                    self.robots[i].hold = Some(a);
                }
                self.queue_path(i, &path);
                self.robots[i].moves.push_back(Op::Pick(choice.cargo));
                self.robots[i].task = Task::GotoPick(choice.cargo);
                self.note_task(i, "GOTO_PICK", Some(shelf), avoid.is_some());
            } else {
                if let (Some(a), true) = (choice.hold, self.env.params.coop_hold_alley) {
                    self.state.set_holder(a, Some(rid));
                    self.robots[i].hold = Some(a);
                }
                self.withdraw(i, avoid);
            }
            return;
        }
        // No work now, but the strategy keeps its alley reserved (a cooperative robot while cargo
        // may still come to it): it holds the alley and waits on its parking place, out of the
        // other robots' way, until cargo arrives on its left.
        let stay = {
            let ctx = robot_ctx!(self, i, at, avoid);
            self.strategies[i].stay(&ctx)
        };
        if let Some(a) = stay {
            self.state.set_holder(a, Some(rid));
            self.robots[i].hold = Some(a);
            if !self.robots[i].staying {
                self.robots[i].staying = true;
                let here = self.env.graph.cell_of(at);
                self.note_task(i, "WAIT_FOR_CARGO", Some(here), false);
            }
        } else {
            self.robots[i].staying = false;
        }
        if self.env.params.parking == Parking::Depot {
            self.return_to_depot(i, avoid);
            return;
        }
        // No work for this robot: RETURN_TO_ORIGIN, to the first parking place (in the layout's
        // order, from the bottom-left) that no other robot is on and that it can reach without
        // driving through a parked robot. Filling places in order keeps free places reachable.
        let here = self.env.graph.cell_of(at);
        let parking = self.env.layout.parking();
        let mine = parking.iter().position(|&p| p == here);
        let (env, state) = (&self.env, &self.state);
        let parked_cell = |c: Pos| {
            Some(c) == avoid
                || (env.is_parking(c) && state.occupant(env, c).is_some_and(|o| o != rid))
        };
        // The free places in order, each tried with an A* search that also gives the path; the
        // first search that fails has closed everything the robot can reach, which answers the
        // rest. (A robot on a parking place stays unless a free place before its own is reachable.)
        let goals_of = |p: Pos| Port::ALL.map(|s| env.graph.node(&env.layout, p, s));
        let mut first_free: Option<(usize, Option<Path>)> = None;
        let mut exhausted = false;
        for (f, &p) in parking.iter().enumerate() {
            if mine.is_some_and(|m| f >= m) {
                break;
            }
            if parked_cell(p) {
                continue;
            }
            if exhausted {
                let reach = self.planner.closed_in_last_search();
                if goals_of(p).iter().any(|&n| reach(n)) {
                    first_free = Some((f, None));
                    break;
                }
            } else if self.planner.cut_off(
                &env.graph,
                &goals_of(p),
                here,
                parked_cell,
                CUT_OFF_BUDGET,
            ) == Some(true)
            {
                // A pocket between parked robots: proved unreachable without a search from here.
                continue;
            } else if let Some(path) = self
                .planner
                .astar(&env.graph, at, &goals_of(p), parked_cell)
            {
                first_free = Some((f, Some(path)));
                break;
            } else {
                exhausted = true;
            }
        }
        let (target, mut found_path) = match (mine, first_free) {
            (Some(_), None) => (None, None),
            (_, Some((f, path))) => (Some(parking[f]), path),
            (None, None) => {
                // Stranded: every free parking place is cut off by parked robots.
                if self.robots[i].task != Task::Stranded {
                    self.robots[i].task = Task::Stranded;
                    self.note_task(i, "STRANDED", Some(here), false);
                }
                return;
            }
        };
        let Some(target) = target else {
            if self.robots[i].task != Task::Idle {
                self.robots[i].task = Task::Idle;
                self.note_task(i, "PARKED", Some(here), false);
            }
            return;
        };
        let goals: Vec<Node> = Port::ALL
            .iter()
            .map(|&s| self.env.graph.node(&self.env.layout, target, s))
            .collect();
        let (env, state) = (&self.env, &self.state);
        let path = found_path.take().or_else(|| {
            self.planner.astar(&env.graph, at, &goals, |c| {
                Some(c) == avoid
                    || (env.is_parking(c) && state.occupant(env, c).is_some_and(|o| o != rid))
            })
        });
        match path {
            Some(path) => {
                self.queue_path(i, &path);
                self.robots[i].task = Task::ReturnToOrigin;
                self.note_task(i, "RETURN_TO_ORIGIN", Some(target), avoid.is_some());
            }
            None => self.withdraw(i, avoid),
        }
    }

    /// `RETURN_TO_ORIGIN` with `parking = depot`: drive to the depot's entrance, the first parking
    /// place, and enter the depot there (see [`World::park`]).
    fn return_to_depot(&mut self, i: usize, avoid: Option<Pos>) {
        let at = self.robots[i].node;
        if self.robots[i].in_depot {
            if self.robots[i].task != Task::Idle {
                self.robots[i].task = Task::Idle;
                let here = self.env.graph.cell_of(at);
                self.note_task(i, "PARKED", Some(here), false);
            }
            return;
        }
        let entrance = self.env.layout.parking()[0];
        if self.env.graph.cell_of(at) == entrance {
            self.park(i);
            return;
        }
        let goals = Port::ALL.map(|s| self.env.graph.node(&self.env.layout, entrance, s));
        match self.path(i, at, &goals, avoid) {
            Some(path) => {
                self.queue_path(i, &path);
                self.robots[i].task = Task::ReturnToOrigin;
                self.note_task(i, "RETURN_TO_ORIGIN", Some(entrance), avoid.is_some());
            }
            None => self.withdraw(i, avoid),
        }
    }

    /// The robot has reached its parking place: it is parked (with `parking = depot` it leaves
    /// the track for the depot and frees the entrance cell).
    fn park(&mut self, i: usize) {
        let here = self.env.graph.cell_of(self.robots[i].node);
        if self.env.params.parking == Parking::Depot {
            self.state.set_occupant(&self.env, here, None);
            self.robots[i].in_depot = true;
        }
        self.robots[i].task = Task::Idle;
        self.last_progress = self.state.t;
        self.note_task(i, "PARKED", Some(here), false);
    }

    fn path(&mut self, i: usize, from: Node, goals: &[Node], avoid: Option<Pos>) -> Option<Path> {
        let blocked = strategy::avoids(&self.env, &self.state, RobotId(i as u32), avoid);
        self.planner.astar(&self.env.graph, from, goals, blocked)
    }

    fn release(&mut self, i: usize) {
        let rid = RobotId(i as u32);
        if let Some(a) = self.robots[i].hold.take() {
            if self.state.alley_holder(a) == Some(rid) {
                self.state.set_holder(a, None);
            }
        }
        self.release_cargo(i);
    }

    /// Gives back the order the robot had taken but not picked yet.
    fn release_cargo(&mut self, i: usize) {
        let rid = RobotId(i as u32);
        if let Task::GotoPick(c) = self.robots[i].task {
            self.state.give_back(&self.env, c, rid);
        }
    }

    fn queue_path(&mut self, i: usize, path: &Path) {
        let g = &self.env.graph;
        let r = &mut self.robots[i];
        if r.in_depot {
            // Out of the depot onto its entrance cell first: a MOVE like any other.
            r.moves.push_back(Op::Forward(path.nodes[0]));
        }
        for w in path.nodes.windows(2) {
            let (a, b) = (w[0], w[1]);
            let op = if g.cell_of(a) != g.cell_of(b) {
                Op::Forward(b)
            } else if g.port_of(b) == g.port_of(a).opposite() {
                Op::Straight(b)
            } else {
                Op::Turn(b)
            };
            r.moves.push_back(op);
        }
    }

    fn note_task(&mut self, i: usize, task: &'static str, cell: Option<Pos>, replan: bool) {
        let t = self.state.t;
        crate::trace::record(
            &mut self.trace,
            Event::Task {
                t,
                r: i as u32,
                task,
                x: cell.map(|c| c.x),
                y: cell.map(|c| c.y),
                replan,
            },
        );
    }

    /// The run's seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The metrics so far.
    pub fn metrics(&self) -> Metrics {
        let stats: Vec<RobotStats> = self.robots.iter().map(|r| r.stats.clone()).collect();
        Metrics::new(
            &stats,
            self.t_total,
            self.t_parked,
            self.env.params.tr_count,
        )
    }

    /// The recorded events (empty when the trace was not asked for).
    pub fn events(&self) -> &[Event] {
        self.trace.as_deref().unwrap_or(&[])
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
