//! The reading `occupied_cost` (docs/model.md, "Collision avoidance, waits, withdrawals"): a
//! plan prices the tracks other robots are on (the paper's `EMPTY(T)`) with the mean of the wait
//! the collision rule would give the robot there, instead of ignoring them (a fresh plan) or
//! keeping out of them (a replan with `replan_avoid = occupied`).

use super::World;
use crate::config::OccupiedCost;
use crate::graph::Node;
use crate::layout::Pos;

impl World {
    /// Whether a plan (`avoid` is the cell found blocked, `None` for a fresh plan) prices the
    /// occupied tracks (`occupied_cost`) instead of ignoring or avoiding them.
    pub(super) fn prices_occupied(&self, avoid: Option<Pos>) -> bool {
        match self.env.params.occupied_cost {
            OccupiedCost::None => false,
            OccupiedCost::Plans => avoid.is_none(),
            OccupiedCost::All => true,
        }
    }

    /// `occupied_cost`: the cheapest path for robot `i` around the cell it found blocked, where
    /// a track another robot is on now costs, on top of its weights, the mean of the wait robot
    /// `i` would take there (`wait_loaded_*` when it carries cargo, else `wait_empty_*`; the
    /// planner counts half steps, so the mean is exact).
    pub(super) fn priced_path(
        &mut self,
        i: usize,
        from: Node,
        goals: &[Node],
        avoid: Option<Pos>,
    ) -> bool {
        let p = &self.env.params;
        let wait = if self.robots[i].carrying.is_some() {
            p.wait_loaded_min + p.wait_loaded_max
        } else {
            p.wait_empty_min + p.wait_empty_max
        };
        let (env, state) = (&self.env, &self.state);
        let price = |c: Pos| match state.occupant(env, c) {
            Some(o) if o.0 as usize != i => wait,
            _ => 0,
        };
        self.planner.priced_path_into(
            &env.graph,
            from,
            goals,
            |c| Some(c) == avoid,
            price,
            &mut self.path_buf,
        )
    }
}
