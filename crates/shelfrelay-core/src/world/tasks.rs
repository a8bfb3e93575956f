//! Task planning: turning a strategy's choice into the robot's moves queue. "Once a new task is
//! taken out of this queue, a task planning routine is invoked, and places a series of primary
//! operations in Moves queue": [`World::plan`] asks the robot's [`Strategy`](crate::strategy::Strategy)
//! (through its [`Ctx`]) which cargo to pick and where to drop it, reserves the order and the
//! alley in the global orders list, finds the shortest path `P` on the graph, and queues its
//! operations for `GOTO_PICK(R, C)` (to `(xC + 1, yC)`), `GOTO_DROP(R, D)` (to `(xD - 1, yD)`) or
//! `DROP_RIGHT(R, C)` (to `(xa, ye)`), or, with no work, `RETURN_TO_ORIGIN(R)` to a free parking
//! place (or the depot). Replanning after a wait ("Go to: 1", "Go to: 12/17") comes here with the
//! blocked cell to avoid, and releases what a robot without cargo had reserved.

use super::robot::{Op, Task};
use super::World;
use crate::config::Parking;
use crate::graph::planner::Path;
use crate::graph::{EdgeKind, Node, Port};
use crate::layout::Pos;
use crate::state::{CargoId, Place, RobotId};
use crate::strategy::{self, Ctx, DropTarget};
use crate::trace::Event;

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

/// Nodes a flood fill from a free parking place may visit to prove it cut off (see
/// [`Planner::cut_off`](crate::graph::planner::Planner::cut_off)) before the robot searches for it.
const CUT_OFF_BUDGET: usize = 256;

impl World {
    /// Whether robot `i`'s strategy sees work it could take now (a cheap check, no path search).
    pub(super) fn has_work(&mut self, i: usize) -> bool {
        self.released(i)
            && self.without_given(i, |w| {
                let ctx = robot_ctx!(w, i, w.robots[i].node, None);
                w.strategies[i].has_work(&ctx)
            })
    }

    /// Plans the robot's next task into its moves queue: with cargo `GOTO_DROP` or `DROP_RIGHT`;
    /// without, back to line 1 of the algorithm: `GOTO_PICK` if the strategy chooses a cargo,
    /// else (holding its alley if the strategy says so) `RETURN_TO_ORIGIN`. `avoid` is the cell it
    /// found blocked after a wait: the plan goes around it, and when no plan can, the robot
    /// withdraws.
    pub(super) fn plan(&mut self, i: usize, avoid: Option<Pos>) {
        let rid = RobotId(i as u32);
        let at = self.robots[i].node;
        self.robots[i].moves.clear();
        if let Some(c) = self.robots[i].carrying {
            self.plan_drop(i, c, avoid);
            return;
        }
        // Not carrying: back to line 1 of the algorithm. Release what this robot had taken.
        self.release(i);
        if self.plan_pick(i, avoid) {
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
        self.return_to_origin(i, avoid);
    }

    /// `GOTO_DROP(R, D)` or `DROP_RIGHT(R, C)` for the cargo `c` the robot carries: the drop
    /// target chosen before, or the strategy's choice (`TRY_DROP_RIGHT` for a cooperative robot),
    /// then a shortest path to the node from which it drops there.
    fn plan_drop(&mut self, i: usize, c: CargoId, avoid: Option<Pos>) {
        let at = self.robots[i].node;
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
            DropTarget::Destination(d) => (self.env.layout.destinations()[d as usize], "GOTO_DROP"),
            DropTarget::Shelf(p) => (p, "DROP_RIGHT"),
        };
        let goals = self.env.handling_nodes(cell, -1);
        if self.path_off_parking(i, at, &goals, avoid) || self.path(i, at, &goals, avoid) {
            self.queue_planned(i);
            self.robots[i].moves.push_back(Op::Drop(c));
            self.robots[i].task = Task::GotoDrop(c);
            self.note_task(i, name, Some(cell), avoid.is_some());
        } else {
            self.withdraw(i, avoid);
        }
    }

    /// `GOTO_PICK(R, C)`: the strategy's choice of cargo (and of the alley it holds), taken in
    /// the global orders list once a path to its pick node is found. Returns whether the strategy
    /// chose a cargo (`false`: no work for this robot now).
    fn plan_pick(&mut self, i: usize, avoid: Option<Pos>) -> bool {
        let rid = RobotId(i as u32);
        let at = self.robots[i].node;
        let searches_before = self.planner.searches;
        let choice = self.without_given(i, |w| w.choose_released(i, at, avoid));
        if let Some(choice) = choice {
            let shelf = match self.state.cargo(choice.cargo).place {
                Place::Shelf(p) => p,
                _ => unreachable!("strategies choose cargo on shelves"),
            };
            let goals = self.env.handling_nodes(shelf, 1);
            // The strategy's search for the nearest cargo (same start, same avoided cell) has
            // found the path already when it was the only search since.
            let priced = self.prices_occupied(avoid);
            let reused = !priced && {
                let blocked = strategy::avoids(&self.env, &self.state, rid, avoid);
                self.planner.path_of_last_nearest_into(
                    &self.env.graph,
                    at,
                    &goals,
                    blocked,
                    searches_before,
                    &mut self.path_buf,
                )
            };
            if reused || self.path(i, at, &goals, avoid) {
                self.state.take(&self.env, choice.cargo, rid);
                if let Some(a) = choice.hold {
                    self.state.set_holder(a, Some(rid));
                    self.robots[i].hold = Some(a);
                }
                self.queue_planned(i);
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
            return true;
        }
        false
    }

    /// `RETURN_TO_ORIGIN(R)` with `parking = corridor`: back to a free parking place, or parked
    /// where it is, or stranded when parked robots cut every free place off.
    fn return_to_origin(&mut self, i: usize, avoid: Option<Pos>) {
        let rid = RobotId(i as u32);
        let at = self.robots[i].node;
        // Having given way, it stays off until the robot it gave way to has got on.
        if let Some((r, then)) = self.robots[i].yield_to {
            let other = &self.robots[r.0 as usize];
            // (Not once that robot has nothing to do either: parked, stranded or idle; nor on a
            // dead end, which it would wall off: see `zones::is_dead_end`, WR-1.)
            let here = self.env.graph.cell_of(at);
            if other.handlings() == then
                && !other.is_idle()
                && !other.is_parked(&self.env)
                && (self.robots[i].sided || !super::zones::is_dead_end(&self.env, here))
            {
                self.idle_in_place(i, here);
                return;
            }
            self.robots[i].yield_to = None;
            self.robots[i].sided = false;
        }
        // No work for this robot: RETURN_TO_ORIGIN, to the first parking place (in the layout's
        // order, from the bottom-left) that no other robot is on and that it can reach without
        // driving through a parked robot. Filling places in order keeps free places reachable.
        let here = self.env.graph.cell_of(at);
        let parking = self.env.layout.parking();
        // `return_to = own`: "robots return to their parking positions", each to its own (robot
        // `i` starts on place `i`); a robot without a place of its own returns as by default.
        let own = (self.env.params.return_own && i < parking.len()).then_some(i);
        let mine = parking
            .iter()
            .position(|&p| p == here)
            .filter(|&m| own.is_none_or(|o| o == m));
        let (env, state, robots) = (&self.env, &self.state, &self.robots);
        // A place another robot is on is taken; only a robot resting there (nothing to do) walls
        // it off: one driving over the parking corridor is gone in a step, and taking it for
        // parked made a robot behind it park on the corridor's far end or strand there.
        let taken = |c: Pos| state.occupant(env, c).is_some_and(|o| o != rid);
        let parked_cell = |c: Pos| {
            Some(c) == avoid
                || (env.is_parking(c)
                    && state
                        .occupant(env, c)
                        .is_some_and(|o| o != rid && robots[o.0 as usize].is_idle()))
        };
        // The free places in order, each tried with an A* search that also gives the path (its
        // heuristic the exact distance to the place, kept per place: the search closes little
        // more than the path); the first search that fails has closed everything the robot can
        // reach, which answers the rest. (A robot on a parking place stays unless a free place before its own is reachable.)
        let goals_of = |p: Pos| Port::ALL.map(|s| env.graph.node(&env.layout, p, s));
        let mut first_free: Option<(usize, Option<Path>)> = None;
        let mut exhausted = false;
        for (f, &p) in parking.iter().enumerate() {
            if mine.is_some_and(|m| f >= m) {
                break;
            }
            if own.is_some_and(|o| o != f) {
                continue;
            }
            if Some(p) == avoid || taken(p) {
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
            } else if let Some(path) =
                self.planner
                    .astar_to(&env.graph, at, &goals_of(p), parked_cell)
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
                // Every free parking place is cut off by robots resting on the corridor: it
                // drives to the nearest one through them, and the one in its way gives way (as
                // a robot with nothing to do in another's way does). Left where it stood, it
                // walled in whatever came behind it (the destinations' alley of a one-way
                // family ends on the parking corridor).
                if let Some(o) = own {
                    if self.closes_door(i, parking[o]) {
                        self.wait_for_door(i);
                        return;
                    }
                }
                let free = |n: Node| {
                    let c = env.graph.cell_of(n);
                    match own {
                        // Its own place, even with a robot on it now (it waits for it to leave).
                        Some(o) => c == parking[o] && Some(c) != avoid,
                        None => env.is_parking(c) && Some(c) != avoid && !taken(c),
                    }
                };
                let path = self
                    .planner
                    .shortest_path(&env.graph, at, free, |c| Some(c) == avoid);
                if let Some(path) = path {
                    let p = env.graph.cell_of(*path.nodes.last().expect("a path ends"));
                    self.queue_path(i, &path);
                    self.robots[i].task = Task::ReturnToOrigin;
                    self.note_task(i, "RETURN_TO_ORIGIN", Some(p), avoid.is_some());
                    return;
                }
                // Not stranded by the blocked cell: it plans again without it (`stranded.rs`).
                if self.replan_past_blocked(i, avoid) {
                    return;
                }
                // Stranded: no free parking place is reachable at all.
                if self.robots[i].task != Task::Stranded {
                    self.robots[i].task = Task::Stranded;
                    self.note_task(i, "STRANDED", Some(here), false);
                }
                return;
            }
        };
        let Some(target) = target else {
            // On its own place: it stays, unless it stands in the door of a place still to be
            // filled (it came while another robot closed the way round).
            if let (Some(o), Some(_)) = (own, mine) {
                if self.closes_door(i, parking[o]) {
                    self.wait_for_door(i);
                    return;
                }
            }
            if self.robots[i].task != Task::Idle {
                self.robots[i].task = Task::Idle;
                self.note_task(i, "PARKED", Some(here), false);
            }
            return;
        };
        if own.is_some() && self.closes_door(i, target) {
            self.wait_for_door(i);
            return;
        }
        let goals: Vec<Node> = Port::ALL
            .iter()
            .map(|&s| self.env.graph.node(&self.env.layout, target, s))
            .collect();
        let path = found_path
            .take()
            .or_else(|| self.planner.astar_to(&env.graph, at, &goals, parked_cell));
        match path {
            Some(path) => {
                self.queue_path(i, &path);
                self.robots[i].task = Task::ReturnToOrigin;
                self.note_task(i, "RETURN_TO_ORIGIN", Some(target), avoid.is_some());
            }
            None => self.withdraw(i, avoid),
        }
    }

    /// `return_to = own`: whether robot `i` parking on its own place `p` now would wall off the
    /// own place of a robot not parked yet: that place would no longer connect, through parking
    /// places neither `p` nor taken by a parked robot, to a cell outside the parking places (the
    /// way in): the door rule. Places deeper in the parking corridor are filled first, so that no
    /// robot parks in the door of another's place (its end phase jammed otherwise: robots on each
    /// other's places, and each swap a chain of robots giving way).
    fn closes_door(&self, i: usize, p: Pos) -> bool {
        let env = &self.env;
        let parking = env.layout.parking();
        let mut blocked = vec![p];
        for (j, r) in self.robots.iter().enumerate() {
            if j != i && r.is_parked(env) {
                blocked.push(env.graph.cell_of(r.node));
            }
        }
        self.robots.iter().enumerate().any(|(j, r)| {
            j != i
                && j < parking.len()
                && !r.is_parked(env)
                && !blocked.contains(&parking[j])
                && !self.opens_out(parking[j], &blocked)
        })
    }

    /// `return_to = own`: whether parked robot `i` stands in the door of a place still to be
    /// filled (see [`World::closes_door`]); it then plans again and drives out.
    pub(super) fn parked_in_a_door(&self, i: usize) -> bool {
        let parking = self.env.layout.parking();
        self.env.params.return_own && i < parking.len() && self.closes_door(i, parking[i])
    }

    /// Whether a robot outside the parking places can drive to parking place `q` through parking
    /// places not in `blocked` (a flood fill backwards over the parking places from `q`).
    fn opens_out(&self, q: Pos, blocked: &[Pos]) -> bool {
        let (g, lay) = (&self.env.graph, &self.env.layout);
        let mut seen = vec![q];
        let mut stack = vec![q];
        while let Some(c) = stack.pop() {
            for s in Port::ALL {
                let n = g.node(lay, c, s);
                if !g.is_node(n) {
                    continue;
                }
                for e in g.edges_in(n) {
                    let d = g.cell_of(e.to);
                    if e.kind != EdgeKind::Forward || blocked.contains(&d) || seen.contains(&d) {
                        continue;
                    }
                    if !self.env.is_parking(d) {
                        return true;
                    }
                    seen.push(d);
                    stack.push(d);
                }
            }
        }
        false
    }

    /// `return_to = own`, its place's door to be left open (see [`World::closes_door`]): the robot
    /// waits with nothing to do where it is (a robot that needs its cell asks it to give way) and
    /// decides again.
    ///
    /// Standing in the pocket itself, on a parking place not its own, it first drives out of the
    /// parking places (to the nearest cell that is none, past no parked robot), so that the
    /// robot whose place is behind it can get in.
    fn wait_for_door(&mut self, i: usize) {
        let at = self.robots[i].node;
        let env = &self.env;
        if env.is_parking(env.graph.cell_of(at)) {
            let (state, robots) = (&self.state, &self.robots);
            let out = |n: Node| !env.is_parking(env.graph.cell_of(n));
            let parked = |c: Pos| {
                state
                    .occupant(env, c)
                    .is_some_and(|o| o.0 as usize != i && robots[o.0 as usize].is_parked(env))
            };
            if let Some(path) = self.planner.shortest_path(&env.graph, at, out, parked) {
                let p = env.graph.cell_of(*path.nodes.last().expect("a path ends"));
                self.queue_path(i, &path);
                self.robots[i].task = Task::ReturnToOrigin;
                self.note_task(i, "RETURN_TO_ORIGIN", Some(p), false);
                return;
            }
        }
        if self.robots[i].task != Task::Idle {
            self.robots[i].task = Task::Idle;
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
        if self.path(i, at, &goals, avoid) {
            self.queue_planned(i);
            self.robots[i].task = Task::ReturnToOrigin;
            self.note_task(i, "RETURN_TO_ORIGIN", Some(entrance), avoid.is_some());
        } else {
            self.withdraw(i, avoid);
        }
    }

    /// The robot has reached its parking place: it is parked (with `parking = depot` it leaves
    /// the track for the depot and frees the entrance cell).
    pub(super) fn park(&mut self, i: usize) {
        let here = self.env.graph.cell_of(self.robots[i].node);
        if self.env.params.parking == Parking::Depot {
            self.state.set_occupant(&self.env, here, None);
            self.robots[i].in_depot = true;
        }
        self.robots[i].task = Task::Idle;
        // Parking is progress after work; parking again after giving way is not (a robot that
        // gives way and parks, over and over, is no run going forward).
        if std::mem::take(&mut self.robots[i].worked) {
            self.last_progress = self.state.t;
        }
        self.note_task(i, "PARKED", Some(here), false);
    }

    /// A shortest path for robot `i` from `from` to one of `goals`, around the cells it avoids
    /// (see [`strategy::avoids`]). Where those are the blocked cell alone (a fresh plan, or
    /// `replan_avoid = blocked`), the path depends on nothing else and may come from the
    /// planner's cache ([`Planner::astar_avoiding`](crate::graph::planner::Planner::astar_avoiding));
    /// where it keeps out of occupied tracks, it is searched.
    ///
    /// Returns whether a path was found; the path is in `path_buf` (queue it with
    /// [`World::queue_planned`]).
    fn path(&mut self, i: usize, from: Node, goals: &[Node], avoid: Option<Pos>) -> bool {
        if self.prices_occupied(avoid) {
            return self.priced_path(i, from, goals, avoid);
        }
        let g = &self.env.graph;
        if avoid.is_none() || !self.env.params.replan_avoid_occupied {
            return self
                .planner
                .astar_avoiding_into(g, from, goals, avoid, &mut self.path_buf);
        }
        let blocked = strategy::avoids(&self.env, &self.state, RobotId(i as u32), avoid);
        // Goals walled in by robots: a small fill back from them proves it, where a search from
        // here would close everything the robot can reach. (Counted as the search it saves.)
        let searches = self.planner.searches;
        let walled = self
            .planner
            .cut_off(g, goals, g.cell_of(from), &blocked, CUT_OFF_BUDGET)
            == Some(true);
        self.planner.searches = searches;
        let found = if walled {
            self.planner.searches += 1;
            false
        } else {
            self.planner
                .astar_into(g, from, goals, blocked, &mut self.path_buf)
        };
        // Boxed in with no path around every occupied track (`boxed_replan = path`): a
        // withdrawal has nowhere to go, so plan around the blocked cell alone and wait on it.
        if found || !self.env.params.boxed_replan_path || self.can_drive_away(i, avoid) {
            return found;
        }
        self.planner
            .astar_avoiding_into(&self.env.graph, from, goals, avoid, &mut self.path_buf)
    }

    /// Queues the path of the last successful [`World::path`] (`path_buf`) as robot `i`'s moves.
    fn queue_planned(&mut self, i: usize) {
        let path = std::mem::take(&mut self.path_buf);
        self.queue_path(i, &path);
        self.path_buf = path;
    }

    /// Gives back the alley the robot holds and the order it had taken but not picked yet.
    pub(super) fn release(&mut self, i: usize) {
        let rid = RobotId(i as u32);
        if let Some(a) = self.robots[i].hold.take() {
            if self.state.alley_holder(a) == Some(rid) {
                self.state.set_holder(a, None);
            }
        }
        self.release_cargo(i);
    }

    /// Gives back the order the robot had taken but not picked yet.
    pub(super) fn release_cargo(&mut self, i: usize) {
        let rid = RobotId(i as u32);
        if let Task::GotoPick(c) = self.robots[i].task {
            self.state.give_back(&self.env, c, rid);
        }
    }

    /// Appends the primary operations that follow `path` to the robot's moves queue: a `MOVE`
    /// between cells, straight across or a 90° turn between the nodes of one turntable.
    pub(super) fn queue_path(&mut self, i: usize, path: &Path) {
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

    /// Records the start of a task (or `PARKED`, `STRANDED`, `WAIT_FOR_CARGO`) in the trace.
    pub(super) fn note_task(
        &mut self,
        i: usize,
        task: &'static str,
        cell: Option<Pos>,
        replan: bool,
    ) {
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
}
