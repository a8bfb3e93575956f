//! Carrying out primary operations and the collision rule. A robot starts the operation at the
//! front of its moves queue ([`World::start`]: `MOVE(R, T, T')` to the next track, straight ahead
//! `gs` or a 90° turn `gt` on a turntable, `PICK_CARGO`, `DROP_CARGO`); it takes its weight in
//! steps, and a pick or a drop takes effect when it ends ([`World::finish`]). The collision rule of
//! both algorithms ("if `T(P_i)` ≠ empty then wait (random(1–5) cycles)", 5–10 with cargo) is
//! [`World::try_start`] and [`World::start_wait`], which also counts deadlocks (a cycle of waiting
//! robots) and makes an idle robot in the way give way ([`World::give_way`]). When robots "are
//! unable to resolve a conflict of movement" a robot performs `WITHDRAWAL_MOVE`
//! ([`World::withdraw`]): it "drives away from its destination by a random number of steps, and
//! then plans the task at hand again".

use super::robot::{Op, Task};
use super::zones::is_pocket;
use super::World;
use crate::graph::{EdgeKind, Node, Port};
use crate::layout::{Cell, Pos};
use crate::state::{Place, RobotId};
use crate::strategy::DropTarget;
use crate::trace::Event;
use rand::Rng;

impl World {
    /// Tries to start the robot's next operation `op` under the collision rule: a `MOVE` into an
    /// occupied track starts a random wait instead, and the move still blocked after the wait
    /// makes the robot plan again around the blocked cell (a withdrawal after `withdraw_after`
    /// conflicts in a row); a drop onto a shelf another robot has filled meanwhile makes it
    /// `TRY_DROP_RIGHT` again. Returns whether the robot is done deciding this step (`false`: it
    /// planned again and should try its new first operation).
    pub(super) fn try_start(&mut self, i: usize, op: Op) -> bool {
        match op {
            Op::Forward(to) => {
                let cell = self.env.graph.cell_of(to);
                let other = self.state.occupant(&self.env, cell);
                if other.is_some_and(|o| o != RobotId(i as u32)) || !self.may_enter(i, cell) {
                    let r = &mut self.robots[i];
                    if r.waited {
                        r.waited = false;
                        // A robot with nothing to do boxed in by this one: step aside first,
                        // or hand the order over to it.
                        if self.step_aside(i, cell) || self.hand_over(i, cell) {
                            return self.robots[i].moves.is_empty();
                        }
                        let r = &mut self.robots[i];
                        // "Withdrawal maneuvers are incorporated, for cases when robots are
                        // unable to resolve a conflict of movement": the new path chosen to
                        // resolve a conflict ran into one again.
                        if self.env.params.withdraw_on_deadlock {
                            // The text's reading: a deadlock, not a second block, makes robots
                            // withdraw (see `withdrawal.rs`).
                            if r.task != Task::Withdraw && self.deadlock_withdrawal(i, cell) {
                                return self.robots[i].moves.is_empty();
                            }
                        } else if r.conflicts >= self.env.params.withdraw_after
                            && r.task != Task::Withdraw
                        {
                            r.conflicts = 0;
                            self.withdraw(i, Some(cell));
                            return self.robots[i].moves.is_empty();
                        }
                        let r = &mut self.robots[i];
                        r.conflicts += 1;
                        r.stats.replans += 1;
                        if self.robots[i].task == Task::Withdraw {
                            // A withdrawal blocked in turn: plan the task at hand again.
                            self.robots[i].moves.clear();
                            self.robots[i].task = Task::Idle;
                            self.plan(i, None);
                        } else {
                            self.plan(i, Some(cell));
                        }
                        // The new plan may start with a free move; if not, wait again.
                        if let Some(Op::Forward(n)) = self.robots[i].moves.front() {
                            let c = self.env.graph.cell_of(*n);
                            if self
                                .state
                                .occupant(&self.env, c)
                                .is_some_and(|o| o != RobotId(i as u32))
                                || !self.may_enter(i, c)
                            {
                                self.start_wait(i, c);
                                return true;
                            }
                        }
                        return false;
                    }
                    self.start_wait(i, cell);
                    return true;
                }
                self.robots[i].waited = false;
                self.start(i, op);
                true
            }
            Op::Drop(_) => {
                // TRY_DROP_RIGHT checks the shelf once more: another robot may have filled it.
                if let Some(DropTarget::Shelf(p)) = self.robots[i].drop_target {
                    if self.state.on_shelf(&self.env, p).is_some() {
                        self.robots[i].drop_target = None;
                        self.robots[i].moves.clear();
                        self.plan(i, None);
                        return false;
                    }
                }
                self.robots[i].waited = false;
                self.start(i, op);
                true
            }
            _ => {
                self.robots[i].waited = false;
                self.start(i, op);
                true
            }
        }
    }

    /// Starts an operation: a move takes the next cell at once; a pick or drop takes effect when
    /// it ends.
    fn start(&mut self, i: usize, op: Op) {
        self.robots[i].moves.pop_front();
        let w = self.env.params.weights;
        let t = self.state.t;
        let g = &self.env.graph;
        let port_name = |n: Node| -> &'static str {
            match g.port_of(n) {
                Port::N => "N",
                Port::E => "E",
                Port::S => "S",
                Port::W => "W",
            }
        };
        let d = match op {
            Op::Forward(to) => {
                let from = g.cell_of(self.robots[i].node);
                let cell = g.cell_of(to);
                if self.env.params.zone_control {
                    let robots = &self.robots;
                    let working = |o: RobotId| !robots[o.0 as usize].is_idle();
                    self.zones
                        .entered(&self.env, &self.state, from, cell, working);
                }
                if !self.robots[i].in_depot {
                    self.state.set_occupant(&self.env, from, None);
                }
                self.state
                    .set_occupant(&self.env, cell, Some(RobotId(i as u32)));
                self.robots[i].node = to;
                self.robots[i].in_depot = false;
                let port =
                    matches!(self.env.layout.cell(cell), Cell::Turntable).then(|| port_name(to));
                crate::trace::record(
                    &mut self.trace,
                    Event::Move {
                        t,
                        r: i as u32,
                        x: cell.x,
                        y: cell.y,
                        port,
                        d: w.gf,
                    },
                );
                w.gf
            }
            Op::Straight(to) | Op::Turn(to) => {
                self.robots[i].node = to;
                let turn = matches!(op, Op::Turn(_));
                let d = if turn { w.gt } else { w.gs };
                let port = port_name(to);
                crate::trace::record(
                    &mut self.trace,
                    if turn {
                        Event::Turn {
                            t,
                            r: i as u32,
                            port,
                            d,
                        }
                    } else {
                        Event::Straight {
                            t,
                            r: i as u32,
                            port,
                            d,
                        }
                    },
                );
                d
            }
            Op::Pick(c) => {
                let d = w.handling();
                if let Place::Shelf(p) = self.state.cargo(c).place {
                    crate::trace::record(
                        &mut self.trace,
                        Event::Pick {
                            t,
                            r: i as u32,
                            c: c.0,
                            x: p.x,
                            y: p.y,
                            d,
                        },
                    );
                }
                d
            }
            Op::Drop(c) => {
                let d = w.handling();
                let (cell, into) = match self.robots[i].drop_target {
                    Some(DropTarget::Shelf(p)) => (p, "shelf"),
                    Some(DropTarget::Destination(k)) => {
                        (self.env.layout.destinations()[k as usize], "destination")
                    }
                    None => unreachable!("a drop is planned with its target"),
                };
                crate::trace::record(
                    &mut self.trace,
                    Event::Drop {
                        t,
                        r: i as u32,
                        c: c.0,
                        x: cell.x,
                        y: cell.y,
                        d,
                        into,
                    },
                );
                d
            }
        };
        let r = &mut self.robots[i];
        r.stats.moves += 1;
        let loaded = match op {
            Op::Pick(_) => false,
            Op::Drop(_) => true,
            _ => r.carrying.is_some(),
        };
        match op {
            Op::Forward(_) => {
                r.stats.forwards += 1;
                r.stats.forwards_loaded += loaded as u64;
            }
            Op::Pick(_) => r.stats.pick_ops += 1,
            Op::Drop(_) => r.stats.drop_ops += 1,
            _ => {}
        }
        if loaded {
            r.stats.moves_loaded += 1;
        } else {
            r.stats.moves_empty += 1;
        }
        r.busy = d;
        r.current = Some(op);
    }

    /// The end of an operation: a pick or a drop takes effect.
    pub(super) fn finish(&mut self, i: usize, op: Op) {
        let rid = RobotId(i as u32);
        if matches!(op, Op::Pick(_) | Op::Drop(_)) {
            self.last_progress = self.state.t;
            self.robots[i].worked = true;
        }
        match op {
            Op::Pick(c) => {
                self.state.pick(&self.env, c, rid);
                let r = &mut self.robots[i];
                r.carrying = Some(c);
                r.conflicts = 0;
                r.drop_target = None;
                r.stats.picks += 1;
            }
            Op::Drop(c) => {
                match self.robots[i].drop_target.take() {
                    Some(DropTarget::Shelf(p)) => {
                        self.state.drop_on_shelf(&self.env, c, p);
                        self.robots[i].stats.handovers += 1;
                    }
                    Some(DropTarget::Destination(k)) => {
                        self.state.deliver(c, k);
                        self.note_delivery(c);
                        self.robots[i].stats.deliveries += 1;
                    }
                    None => unreachable!("a drop is planned with its target"),
                }
                let r = &mut self.robots[i];
                r.carrying = None;
                r.conflicts = 0;
                r.task = Task::Idle;
            }
            _ => {}
        }
    }

    /// The give-way rule: a robot with nothing to do that another robot waits for (see
    /// [`World::start_wait`]) drives off with a `WITHDRAWAL_MOVE` away from that robot when it next
    /// decides. Returns whether it is now withdrawing (or waiting to).
    ///
    /// Boxed in by other robots with nothing to do, it passes the request on to them and keeps
    /// its own while the robot that asked still waits for its cell (a line of idle robots clears
    /// from its far end).
    pub(super) fn give_way(&mut self, i: usize) -> bool {
        let Some(from) = self.robots[i].give_way.take() else {
            return false;
        };
        if !self.robots[i].moves.is_empty() || self.robots[i].carrying.is_some() {
            return false;
        }
        let here = self.env.graph.cell_of(self.robots[i].node);
        let still_asked = self.state.occupant(&self.env, from).is_some_and(|o| {
            let r = &self.robots[o.0 as usize];
            r.wait > 0 && r.blocked == Some(here)
        });
        if !still_asked {
            return false;
        }
        self.withdraw(i, Some(from));
        if self.robots[i].moves.is_empty() {
            // Boxed in: ask the idle robots beside it, and ask again when the wait is over.
            let g = &self.env.graph;
            let neighbours: Vec<Pos> = g
                .edges(self.robots[i].node)
                .iter()
                .filter(|e| e.kind == EdgeKind::Forward)
                .map(|e| g.cell_of(e.to))
                .filter(|&c| c != from)
                .collect();
            for c in neighbours {
                if let Some(o) = self.state.occupant(&self.env, c) {
                    let other = &mut self.robots[o.0 as usize];
                    if other.is_idle() && other.give_way.is_none() {
                        other.give_way = Some(here);
                    }
                }
            }
            self.robots[i].give_way = Some(from);
        }
        self.robots[i].wait > 0 || !self.robots[i].moves.is_empty()
    }

    /// The collision rule's wait: robot `i` found the track `cell` occupied and is immobilized for
    /// a random number of cycles (`wait_empty_min..=wait_empty_max`, or the `wait_loaded_*` range
    /// when it carries cargo: "delivering is more important than finding cargo"). A chain of
    /// waiting robots leading back to it counts as a deadlock; an idle robot on `cell` is told to
    /// give way.
    fn start_wait(&mut self, i: usize, cell: Pos) {
        let r = &mut self.robots[i];
        let (lo, hi) = if r.carrying.is_some() {
            (
                self.env.params.wait_loaded_min,
                self.env.params.wait_loaded_max,
            )
        } else {
            (
                self.env.params.wait_empty_min,
                self.env.params.wait_empty_max,
            )
        };
        let w = self.rng.random_range(lo..=hi);
        // A deadlock seen: the robots waiting ahead of this one wait, in a chain, for this one.
        let mut ahead = self.state.occupant(&self.env, cell);
        let mut hops = 0;
        let mut cycle = false;
        while let Some(o) = ahead {
            if o.0 as usize == i {
                cycle = true;
                break;
            }
            let other = &self.robots[o.0 as usize];
            if other.wait == 0 || hops > self.robots.len() {
                break;
            }
            ahead = other
                .blocked
                .and_then(|c| self.state.occupant(&self.env, c));
            hops += 1;
        }
        // A robot with nothing to do on the cell gives way (an idle robot on the only cell from
        // which a destination is served would otherwise hold it forever).
        if let Some(o) = self.state.occupant(&self.env, cell) {
            let here = self.env.graph.cell_of(self.robots[i].node);
            let asker = (RobotId(i as u32), self.robots[i].handlings());
            let other = &mut self.robots[o.0 as usize];
            if other.is_idle() {
                other.give_way = Some(here);
                other.yield_to = Some(asker);
            }
        }
        let r = &mut self.robots[i];
        if cycle {
            r.stats.deadlocks += 1;
        }
        r.wait = w;
        r.waited = false;
        r.blocked = Some(cell);
        r.stats.waits += 1;
        let t = self.state.t;
        crate::trace::record(
            &mut self.trace,
            Event::Wait {
                t,
                r: i as u32,
                d: w,
                x: cell.x,
                y: cell.y,
            },
        );
    }

    /// Whether a withdrawing robot on `cur_cell`, come from `prev`, may drive on into node `n`:
    /// its cell is neither of those two and free, and a robot giving way (`giving_way`: nothing to
    /// do) keeps out of pockets beside the cell `blocked` it makes room from (`zones::is_pocket`).
    /// Shared by the withdrawal's walk and `siding.rs`'s prediction of it.
    pub(super) fn may_withdraw_into(
        &self,
        n: Node,
        prev: Pos,
        cur_cell: Pos,
        blocked: Pos,
        giving_way: bool,
    ) -> bool {
        let c = self.env.graph.cell_of(n);
        c != prev
            && c != cur_cell
            && self.state.occupant(&self.env, c).is_none()
            && !(giving_way && is_pocket(&self.env, c, cur_cell, blocked))
    }

    /// `WITHDRAWAL_MOVE`: drive away from the blocked cell by a random number of cells, straight
    /// along the track (no turns), then plan the task at hand again. Without a blocked cell (a
    /// target no path reaches) the robot just waits and tries again.
    pub(super) fn withdraw(&mut self, i: usize, blocked: Option<Pos>) {
        let here = self.env.graph.cell_of(self.robots[i].node);
        // Giving way (nothing to do), it keeps out of pockets (WR-1, `zones::is_pocket`).
        let giving_way = self.robots[i].is_idle();
        if self.robots[i].in_depot {
            // Still in the depot, its entrance taken: give back the order, wait, plan again.
            if self.env.params.coop_hold_alley {
                self.release_cargo(i);
            } else {
                self.release(i);
            }
            self.robots[i].moves.clear();
            self.robots[i].task = Task::Idle;
            self.start_wait(i, here);
            return;
        }
        let Some(blocked) = blocked else {
            self.robots[i].task = Task::Idle;
            self.start_wait(i, here);
            return;
        };
        // Keep the reservations of a robot that carries cargo; a robot going to pick plans again
        // from line 1 after the maneuver anyway.
        if self.robots[i].carrying.is_none() {
            // With `coop_hold = alley` the robot keeps its alley through the maneuver.
            if self.env.params.coop_hold_alley {
                self.release_cargo(i);
            } else {
                self.release(i);
            }
        }
        // Off the way of the robot in its way, where straight on stays on it (`siding.rs`).
        if self.withdraw_off_path(i, blocked) {
            return;
        }
        let (lo, hi) = (self.env.params.withdraw_min, self.env.params.withdraw_max);
        let k = self.rng.random_range(lo..=hi);
        let g = &self.env.graph;
        let mut prev = blocked;
        let mut cur = self.robots[i].node;
        let mut ops = Vec::new();
        // `withdrawal = deadlock`: the first step drives away from the robot's own destination.
        let mut done = 0;
        if let Some((first, n)) = self.first_step_away(i, blocked) {
            ops.extend(first);
            prev = g.cell_of(cur);
            cur = n;
            done = 1;
        }
        for _ in done..k {
            let cur_cell = g.cell_of(cur);
            let free = |n: Node| self.may_withdraw_into(n, prev, cur_cell, blocked, giving_way);
            let fwd = g
                .edges(cur)
                .iter()
                .find(|e| e.kind == EdgeKind::Forward && free(e.to))
                .map(|e| e.to);
            if let Some(n) = fwd {
                ops.push(Op::Forward(n));
                prev = cur_cell;
                cur = n;
                continue;
            }
            let across = g
                .edges(cur)
                .iter()
                .find(|e| e.kind == EdgeKind::Straight)
                .map(|e| e.to);
            let then = across.and_then(|o| {
                g.edges(o)
                    .iter()
                    .find(|e| e.kind == EdgeKind::Forward && free(e.to))
                    .map(|e| (o, e.to))
            });
            match then {
                Some((o, n)) => {
                    ops.push(Op::Straight(o));
                    ops.push(Op::Forward(n));
                    prev = cur_cell;
                    cur = n;
                }
                // On a turntable with nothing straight ahead or behind: turn to a free side
                // (the cost of a turn, gt, as any turn) and drive away on it. Only as the first
                // step, where the robot is stuck.
                None if ops.is_empty() => {
                    let side = g
                        .edges(cur)
                        .iter()
                        .filter(|e| e.kind == EdgeKind::Turn)
                        .find_map(|e| {
                            g.edges(e.to)
                                .iter()
                                .find(|f| f.kind == EdgeKind::Forward && free(f.to))
                                .map(|f| (e.to, f.to))
                        });
                    match side {
                        Some((o, n)) => {
                            ops.push(Op::Turn(o));
                            ops.push(Op::Forward(n));
                            prev = cur_cell;
                            cur = n;
                        }
                        None => break,
                    }
                }
                None => break,
            }
        }
        self.robots[i].stats.withdrawals += 1;
        if ops.is_empty() {
            // Boxed in: nothing to drive away on. Wait, then plan again; wait for a cell it
            // would drive away onto (one a robot with nothing to do is on first), so that robot
            // is asked to give way in turn and, deciding, sees it still waiting (a line of
            // robots clears from its far end); with none, for the blocked cell.
            let onto = self.away_cells(self.robots[i].node, blocked);
            let onto = onto
                .iter()
                .find(|&&c| {
                    self.state
                        .occupant(&self.env, c)
                        .is_some_and(|o| self.robots[o.0 as usize].is_idle())
                })
                .or(onto.first())
                .copied()
                .unwrap_or(blocked);
            self.robots[i].moves.clear();
            self.robots[i].task = Task::Withdraw;
            self.start_wait(i, onto);
            return;
        }
        self.robots[i].moves = ops.into();
        self.robots[i].task = Task::Withdraw;
        self.note_task(i, "WITHDRAWAL_MOVE", Some(blocked), true);
    }
}

impl World {
    /// Whether robot `i` may move onto `cell` under zone control (always with `zone_control =
    /// off`): see [`super::zones::Zones::may_enter`].
    fn may_enter(&self, i: usize, cell: Pos) -> bool {
        if !self.env.params.zone_control || self.robots[i].in_depot {
            return true;
        }
        let here = self.env.graph.cell_of(self.robots[i].node);
        let working = |o: RobotId| !self.robots[o.0 as usize].is_idle();
        self.zones
            .may_enter(&self.env, &self.state, here, cell, working)
            && self
                .pockets
                .may_enter(&self.env, &self.state, here, cell, working)
    }
}
