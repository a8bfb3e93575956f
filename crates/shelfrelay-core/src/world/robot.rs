//! A robot `R` and what it is doing now. It stands on a node of the graph (a turntable cell is four
//! nodes, one per side it faces), may carry a cargo (`CARRYING(R, C)`), and runs one task at a
//! time ([`Task`]: `GOTO_PICK`, `GOTO_DROP` or `DROP_RIGHT`, `RETURN_TO_ORIGIN`,
//! `WITHDRAWAL_MOVE`) whose planning filled its moves queue with primary operations ([`Op`]:
//! `MOVE`, straight across or a turn on a turntable, `PICK_CARGO`, `DROP_CARGO`). As in the
//! paper's `run()`, "an additional counter is used to implement moves taking more than one
//! simulation iteration" (`busy`), and another counts down the random wait that follows a move into
//! an occupied track. Its counters ([`RobotStats`]) feed the metrics. The world's other modules
//! read and write these fields; only [`Robot`]'s public ones are visible outside the world.

use crate::config::Parking;
use crate::env::Env;
use crate::graph::{Node, Port};
use crate::layout::{Cell, Pos};
use crate::metrics::RobotStats;
use crate::state::{CargoId, RobotId};
use crate::strategy::DropTarget;
use serde::Serialize;
use std::collections::VecDeque;

/// A primary operation `O` in a robot's moves queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Op {
    /// `MOVE(R, T, T')` to the node of the next track cell.
    Forward(Node),
    /// Straight across a turntable.
    Straight(Node),
    /// A 90-degree turn on a turntable.
    Turn(Node),
    /// `PICK_CARGO(R, C)`.
    Pick(CargoId),
    /// `DROP_CARGO(R, D)` or the drop of `DROP_RIGHT`.
    Drop(CargoId),
}

/// The task a robot is executing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Task {
    /// Nothing to do (parked, or waiting for work).
    Idle,
    /// `GOTO_PICK(R, C)`.
    GotoPick(CargoId),
    /// `GOTO_DROP(R, D)` or `DROP_RIGHT(R, C)`.
    GotoDrop(CargoId),
    /// `RETURN_TO_ORIGIN(R)`.
    ReturnToOrigin,
    /// `WITHDRAWAL_MOVE(R)`.
    Withdraw,
    /// No work, and every free parking place is cut off by parked robots: it stops where it is
    /// and tries again each step.
    Stranded,
}

/// What a robot did during the last step (the time series and the snapshot of a world): the
/// operation it executed in that step, its wait, or nothing. A one-step `MOVE` counts as moving in
/// the step it took, although it is over when the step ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Activity {
    /// In a move: `MOVE`, straight across or a turn on a turntable.
    Moving,
    /// In a `PICK_CARGO` or `DROP_CARGO`.
    Handling,
    /// In a random wait after finding its next track occupied.
    Waiting,
    /// Nothing executed and not parked (no work, waiting for cargo, stranded).
    Idle,
    /// Resting on a parking place (or in the depot) with nothing to do.
    Parked,
}

impl Activity {
    /// Every activity, in the order of the time series' columns.
    pub const ALL: [Activity; 5] = [
        Activity::Moving,
        Activity::Handling,
        Activity::Waiting,
        Activity::Idle,
        Activity::Parked,
    ];
}

/// A robot: its place on the graph, its load, its task and moves queues, and its counters.
#[derive(Debug, Clone)]
pub struct Robot {
    pub id: RobotId,
    /// The node it stands on.
    pub node: Node,
    /// `CARRYING(R, C)`.
    pub carrying: Option<CargoId>,
    pub task: Task,
    /// Where it will drop the cargo it carries, once chosen.
    pub drop_target: Option<DropTarget>,
    /// The alley it holds in the global orders list.
    pub hold: Option<usize>,
    /// The counters of this robot.
    pub stats: RobotStats,
    pub(super) moves: VecDeque<Op>,
    /// Steps left of the operation in progress.
    pub(super) busy: u32,
    pub(super) current: Option<Op>,
    /// Steps left of a random wait.
    pub(super) wait: u32,
    /// The robot has just waited for the cell at the front of its plan.
    pub(super) waited: bool,
    /// The cell it last waited for.
    pub(super) blocked: Option<Pos>,
    /// Replans since the robot last finished a pick or a drop.
    pub(super) conflicts: u32,
    /// It stays where it is, holding its alley, until cargo comes (`WAIT_FOR_CARGO`).
    pub(super) staying: bool,
    /// With `parking = depot`: it is in the depot beside the first parking place, on no track.
    pub in_depot: bool,
    /// It has nothing to do and another robot, standing on this cell, waits for its cell: it
    /// gives way (a `WITHDRAWAL_MOVE` away from that robot) when it next decides.
    pub(super) give_way: Option<Pos>,
    /// After giving way: the robot it gave way to and that robot's picks and drops then. It
    /// stays off its parking place until that robot has picked or dropped once more (or parked),
    /// so that it does not drive straight back into its way.
    pub(super) yield_to: Option<(RobotId, u64)>,
    /// It gave way into a siding off the asker's way (`siding.rs`): it stays there, even on a
    /// dead end, until the asker has got on.
    pub(super) sided: bool,
    /// It gave this order back to the orders list for a robot with nothing to do that stood in
    /// its way (`handover.rs`), when the robots had made this many picks and drops in all: it
    /// does not choose that cargo again until one more pick or drop is made.
    pub(super) gave_away: Option<(CargoId, u64)>,
    /// The robot with nothing to do that last held it up on its way to pick, and the order it
    /// was going to pick then (`handover.rs`).
    pub(super) held_up: Option<(RobotId, CargoId)>,
    /// A pick or a drop finished since it last parked: parking again then counts as progress.
    pub(super) worked: bool,
    /// With `withdrawal = deadlock`: another robot of a deadlock it is in withdrew, and so does it
    /// when it next decides ("each robots drives away from its destination").
    pub(super) withdraw_now: bool,
    /// What it did in the last step (see [`Activity`]; `Idle` before the first).
    pub(super) last: Activity,
}

impl Robot {
    /// Whether it has nothing to do (idle or stranded, no moves queued, no cargo): such a robot
    /// gives way to a robot that waits for its cell.
    pub(super) fn is_idle(&self) -> bool {
        matches!(self.task, Task::Idle | Task::Stranded)
            && self.moves.is_empty()
            && self.carrying.is_none()
    }

    /// Picks and drops started: what tells whether a robot has got on with its work.
    pub(super) fn handlings(&self) -> u64 {
        self.stats.pick_ops + self.stats.drop_ops
    }

    /// A robot at the start of a run: on `node` (or in the depot), empty-handed, with nothing to do.
    pub(super) fn new(id: RobotId, node: Node, strategy: &str, in_depot: bool) -> Robot {
        Robot {
            id,
            node,
            carrying: None,
            task: Task::Idle,
            drop_target: None,
            hold: None,
            stats: RobotStats {
                id: id.0,
                strategy: strategy.to_string(),
                ..Default::default()
            },
            moves: VecDeque::new(),
            busy: 0,
            current: None,
            wait: 0,
            waited: false,
            blocked: None,
            conflicts: 0,
            staying: false,
            in_depot,
            give_way: None,
            yield_to: None,
            sided: false,
            gave_away: None,
            held_up: None,
            worked: false,
            withdraw_now: false,
            last: Activity::Idle,
        }
    }

    /// Whether the robot rests on a parking place with nothing to do.
    pub fn is_parked(&self, env: &Env) -> bool {
        self.task == Task::Idle
            && self.moves.is_empty()
            && self.busy == 0
            && self.carrying.is_none()
            && match env.params.parking {
                Parking::Corridor => {
                    let here = env.graph.cell_of(self.node);
                    // `return_to = own`: parked only on its own place (robot `i` on place `i`).
                    match env.layout.parking().get(self.id.0 as usize) {
                        Some(&own) if env.params.return_own => here == own,
                        _ => env.is_parking(here),
                    }
                }
                Parking::Depot => self.in_depot,
            }
    }

    /// Whether it has nothing to do but cannot reach a free parking place (parked robots cut
    /// every free place off).
    pub fn is_stranded(&self) -> bool {
        self.task == Task::Stranded && self.moves.is_empty() && self.busy == 0 && self.wait == 0
    }

    /// The turntable side it is on (`None` on a plain track).
    pub fn port(&self, env: &Env) -> Option<Port> {
        matches!(
            env.layout.cell(env.graph.cell_of(self.node)),
            Cell::Turntable
        )
        .then(|| env.graph.port_of(self.node))
    }

    /// Whether it is in a random wait.
    pub fn is_waiting(&self) -> bool {
        self.wait > 0
    }

    /// What it did in the last step: moving, handling, waiting, or nothing (idle, or parked when it
    /// rests on a parking place).
    pub fn activity(&self, env: &Env) -> Activity {
        match self.last {
            Activity::Idle | Activity::Parked if self.is_parked(env) => Activity::Parked,
            Activity::Parked => Activity::Idle,
            a => a,
        }
    }

    /// Primary operations left in its moves queue (the operation in progress not counted).
    pub fn queued_moves(&self) -> usize {
        self.moves.len()
    }
}
