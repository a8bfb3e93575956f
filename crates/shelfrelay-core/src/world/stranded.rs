//! Not stranded by a blocked cell (beyond the paper; docs/model.md, "Crowds that never
//! gridlock"; issue 26 item 1). A robot without cargo whose move stayed blocked after its wait
//! plans again around the blocked cell ("Go to: 1"). Where that cell is its only way on (a queue
//! in a one-way alley, a crowd round it), it found no cargo and no parking place it could reach
//! around the cell and called itself `STRANDED` (no free parking place reachable at all); a pass
//! later in the same step it planned again without the blocked cell, took an order (or its way to
//! parking) on the plain path and waited there for the blocked cell. So it flipped `GOTO_PICK ->
//! STRANDED -> GOTO_PICK` (or `RETURN_TO_ORIGIN -> STRANDED -> RETURN_TO_ORIGIN`) within one
//! step, at every wait: 56,058 `STRANDED` events for 5,000 cargo with 50 individual robots on
//! one-way `large-100x50`, seed 1. Now it plans again without the blocked cell at once, as the
//! next pass did, so the run is the same (`examples/fingerprint` byte-identical) without the false
//! `STRANDED`: a robot is stranded only when no free parking place is reachable on the map itself.

use super::World;
use crate::layout::Pos;

impl World {
    /// For robot `i` without cargo that found neither cargo nor a free parking place around the
    /// blocked cell `avoid`: plans again without it (the plain path; the robot then waits for the
    /// blocked cell) and returns `true`; `false` without a blocked cell (it is stranded).
    pub(super) fn replan_past_blocked(&mut self, i: usize, avoid: Option<Pos>) -> bool {
        if avoid.is_none() {
            return false;
        }
        self.plan(i, None);
        true
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Params;
    use crate::layout::named;
    use crate::trace::Event;
    use crate::world::{RunConfig, World};

    /// One-way large-20x20 with 20 individual robots (seed 1): robots queue behind each other in
    /// the one-way alleys from the first steps on; none is stranded while cargo waits (before the
    /// rule: 2,207 `STRANDED` events in the run, each undone in the same step).
    #[test]
    fn a_queued_robot_with_work_is_not_stranded() {
        let cfg = RunConfig {
            layout: named::get_with_flow("large-20x20", Some("one-way")).unwrap(),
            strategies: vec!["individual".to_string(); 20],
            seed: 1,
            params: Params::default(),
            trace: true,
            orders: Default::default(),
        };
        let mut w = World::new(&cfg).unwrap();
        let mut waits = 0;
        for _ in 0..3000 {
            w.step();
        }
        for e in w.events() {
            match e {
                Event::Task { task, t, r, .. } => {
                    assert_ne!(*task, "STRANDED", "robot {r} stranded at step {t}")
                }
                Event::Wait { .. } => waits += 1,
                _ => {}
            }
        }
        assert!(waits > 100, "the robots queue: {waits} waits");
    }
}
