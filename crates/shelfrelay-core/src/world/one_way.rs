//! A crowd rule of one-way layouts (beyond the paper; docs/model.md, "Crowds that never
//! gridlock"). In the one-way family the parking corridor is the one two-way corridor, and its far
//! end is the corner that every robot leaving the destinations' alley's last block drives
//! through. A loaded robot that took it as its way to a destination met, head on, every robot
//! driving back to park. Read from the map alone (which cells are parking places).

use super::World;
use crate::graph::Node;
use crate::layout::Pos;
use crate::state::RobotId;
use crate::strategy;

impl World {
    /// On a layout with a one-way track, loaded robot `i`'s path from `from` to one of `goals`
    /// that keeps off every parking place, around the cells [`strategy::avoids`] gives (the
    /// blocked cell, and with `replan_avoid = occupied` after a wait the occupied tracks); the path
    /// is in `path_buf`. `false` when there is none or no track is one-way: the caller then plans
    /// as before.
    pub(super) fn path_off_parking(
        &mut self,
        i: usize,
        from: Node,
        goals: &[Node],
        avoid: Option<Pos>,
    ) -> bool {
        if !self.env.layout.is_one_way() {
            return false;
        }
        let env = &self.env;
        let base = strategy::avoids(env, &self.state, RobotId(i as u32), avoid);
        // Often no such path (docks beside the parking corridor): a fill proves it first.
        self.planner.astar_into_unless_walled(
            &env.graph,
            from,
            goals,
            |c| env.is_parking(c) || base(c),
            &mut self.path_buf,
        )
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Params;
    use crate::layout::named;
    use crate::world::{RunConfig, World};

    fn world(flow: &str) -> World {
        let cfg = RunConfig {
            layout: named::get_with_flow("large-20x20", Some(flow)).unwrap(),
            strategies: vec!["individual".to_string()],
            seed: 1,
            params: Params::default(),
            trace: false,
            orders: Default::default(),
        };
        World::new(&cfg).unwrap()
    }

    /// From the first parking place to the lowest destination: the shortest path runs along the
    /// parking corridor; the one-way rule's path keeps off every parking place but its start.
    #[test]
    fn a_loaded_robots_path_keeps_off_the_parking_places_only_on_one_way_layouts() {
        let mut w = world("one-way");
        let from = w.robots[0].node;
        let dest = *w.env.layout.destinations().last().unwrap();
        let goals = w.env.handling_nodes(dest, -1);
        let on_parking = |w: &World| {
            let start = w.env.graph.cell_of(from);
            let cells = w.path_buf.nodes.iter().map(|&n| w.env.graph.cell_of(n));
            cells.filter(|&c| c != start && w.env.is_parking(c)).count()
        };
        assert!(w
            .planner
            .astar_avoiding_into(&w.env.graph, from, &goals, None, &mut w.path_buf));
        assert!(
            on_parking(&w) > 0,
            "the plain shortest path uses the corridor"
        );
        assert!(w.path_off_parking(0, from, &goals, None));
        assert_eq!(on_parking(&w), 0);
        let mut two = world("two-way");
        let from = two.robots[0].node;
        assert!(!two.path_off_parking(0, from, &goals, None));
    }
}
