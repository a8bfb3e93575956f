//! The text's `WITHDRAWAL_MOVE`, a reading behind `withdrawal = deadlock` (the default,
//! `conflict`, is in [`World::try_start`] and [`World::withdraw`]): "WITHDRAWL_MOVE(RA) – In case
//! of deadlock, perform an evasive maneuver having a random number of steps, to make sure the
//! deadlock with other robot is resolved" and "withdrawal maneuvers are incorporated, for cases
//! when robots are unable to resolve a conflict of movement. In such a case, each robots drives
//! away from its destination by a random number of steps, and then plans the task at hand again".
//!
//! - *When*: a robot whose wait ends with its move still blocked, and whose wait closes a cycle
//!   of waiting robots (the robots ahead wait, in a chain, for it: a deadlock), withdraws instead
//!   of planning again. A robot blocked without a deadlock plans again, as many times as it takes.
//! - *Who*: "each robots": every robot of the cycle, the others when they next decide (their
//!   waits are cut short).
//! - *Where*: "away from its destination": the first step goes onto the free cell farthest (in
//!   grid steps) from the end of the robot's plan (ahead, behind or straight across a turntable;
//!   a turn only when none of those is free); the rest drives on straight, as any withdrawal.
//!   `withdraw_away = destination` gives this direction to the default's trigger too.

use super::robot::{Op, Task};
use super::World;
use crate::graph::{EdgeKind, Node};
use crate::layout::Pos;

impl World {
    /// The other robots of the deadlock robot `i` is in, waiting for `cell`: the chain of waiting
    /// robots from the one on `cell` that leads back to `i`; `None` when the chain ends (no
    /// deadlock).
    fn deadlock_cycle(&self, i: usize, cell: Pos) -> Option<Vec<usize>> {
        let mut ahead = self.state.occupant(&self.env, cell);
        let mut others = Vec::new();
        while let Some(o) = ahead {
            let o = o.0 as usize;
            if o == i {
                return Some(others);
            }
            let other = &self.robots[o];
            if other.wait == 0 || others.len() > self.robots.len() {
                return None;
            }
            others.push(o);
            ahead = other
                .blocked
                .and_then(|c| self.state.occupant(&self.env, c));
        }
        None
    }

    /// `withdrawal = deadlock`: robot `i`'s wait for `cell` is over and the move still blocked.
    /// In a deadlock it withdraws, and the other robots of the cycle are told to (their waits
    /// end now); returns whether it did (otherwise it plans again, as after any blocked wait).
    pub(super) fn deadlock_withdrawal(&mut self, i: usize, cell: Pos) -> bool {
        let Some(others) = self.deadlock_cycle(i, cell) else {
            return false;
        };
        for o in others {
            let r = &mut self.robots[o];
            if r.task != Task::Withdraw && !r.is_idle() {
                r.withdraw_now = true;
                r.wait = 0;
            }
        }
        self.robots[i].conflicts = 0;
        self.withdraw(i, Some(cell));
        true
    }

    /// A robot told to withdraw by another robot of its deadlock does so now. Returns whether
    /// it is done deciding this step (withdrawing, or waiting to).
    pub(super) fn deadlock_partner_withdraws(&mut self, i: usize) -> bool {
        if !std::mem::take(&mut self.robots[i].withdraw_now) {
            return false;
        }
        if self.robots[i].busy > 0 || self.robots[i].is_idle() {
            return false;
        }
        let blocked = self.robots[i].blocked;
        self.robots[i].waited = false;
        self.withdraw(i, blocked);
        self.robots[i].wait > 0 || !self.robots[i].moves.is_empty()
    }

    /// With `withdrawal = deadlock` or `withdraw_away = destination`, the first step of robot
    /// `i`'s withdrawal: of the moves off
    /// its node onto a free cell (ahead, straight across a turntable and on, turned and on; not
    /// onto `blocked`), the one ending farthest from its destination, the last cell of its plan
    /// (ties: the first in that order). `None` with the other reading, without a plan, or with
    /// no free cell: the withdrawal then starts as the default's does.
    pub(super) fn first_step_away(&self, i: usize, blocked: Pos) -> Option<(Vec<Op>, Node)> {
        if !self.env.params.withdraw_on_deadlock && !self.env.params.withdraw_from_destination {
            return None;
        }
        let g = &self.env.graph;
        let goal = self.robots[i].moves.iter().rev().find_map(|op| match op {
            Op::Forward(n) => Some(g.cell_of(*n)),
            _ => None,
        })?;
        let cur = self.robots[i].node;
        let here = g.cell_of(cur);
        let free = |n: Node| {
            let c = g.cell_of(n);
            c != blocked && c != here && self.state.occupant(&self.env, c).is_none()
        };
        let forward_from = |m: Node| {
            g.edges(m)
                .iter()
                .filter(|e| e.kind == EdgeKind::Forward && free(e.to))
                .map(|e| e.to)
                .collect::<Vec<_>>()
        };
        let mut options: Vec<(Vec<Op>, Node)> = forward_from(cur)
            .into_iter()
            .map(|n| (vec![Op::Forward(n)], n))
            .collect();
        // Straight across a turntable and on; turned only when nothing else is free (a turn costs
        // gt, and the default's withdrawal turns only when stuck too).
        for kind in [EdgeKind::Straight, EdgeKind::Turn] {
            if kind == EdgeKind::Turn && !options.is_empty() {
                break;
            }
            for e in g.edges(cur).iter().filter(|e| e.kind == kind) {
                for n in forward_from(e.to) {
                    let first = if kind == EdgeKind::Straight {
                        Op::Straight(e.to)
                    } else {
                        Op::Turn(e.to)
                    };
                    options.push((vec![first, Op::Forward(n)], n));
                }
            }
        }
        let dist = |n: Node| {
            let c = g.cell_of(n);
            c.x.abs_diff(goal.x) + c.y.abs_diff(goal.y)
        };
        // The farthest; among equals the first (a stable choice, as the default's order).
        let best = options.iter().map(|(_, n)| dist(*n)).max()?;
        options.into_iter().find(|(_, n)| dist(*n) == best)
    }
}
