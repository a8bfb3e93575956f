//! The livelock check (beyond the paper). The jam check ends a run when nothing is picked,
//! dropped or parked for its window; robots that keep picking and dropping, handing cargo over or
//! withdrawing back and forth without a cargo ever reaching its destination escape it, and such a
//! run used to end `step_budget` a million steps later. A run is *livelocked* when no cargo has
//! been delivered for the livelock window while some are still to be delivered (in a run with
//! arriving orders: while orders wait). The window comes from the layout, not from a tuned
//! number: the steps one robot alone would need at most for one delivery, driving over every
//! track cell once at the cost of the run's longest operation (a turn, a handling), and never
//! shorter than the jam window; 0 (no check) when the jam check is off (`jam_steps = 0`).

use super::World;
use crate::env::Env;

/// The livelock check's state: its window and the step of the last delivery.
#[derive(Debug, Clone)]
pub(super) struct Watch {
    window: u64,
    last: u64,
    hit: bool,
}

impl Watch {
    /// The check for a run on `env` (window from its layout and parameters).
    pub(super) fn new(env: &Env) -> Watch {
        let jam = env.params.jam_window();
        let w = env.params.weights;
        let longest = [w.gt, w.gs, w.gf, w.handling()]
            .into_iter()
            .max()
            .unwrap_or(1) as u64;
        let l = &env.layout;
        let tracks = (0..l.height())
            .flat_map(|y| (0..l.width()).map(move |x| crate::layout::Pos::new(x, y)))
            .filter(|&p| l.cell(p).is_track())
            .count() as u64;
        let window = if jam == 0 {
            0
        } else {
            jam.max((tracks + 1) * longest)
        };
        Watch {
            window,
            last: 0,
            hit: false,
        }
    }
}

impl World {
    /// Notes a delivery now (the livelock check's clock starts again).
    pub(super) fn note_delivered_now(&mut self) {
        self.livelock.last = self.state.t;
    }

    /// The end of a step: the run is livelocked when no cargo was delivered for the livelock
    /// window while some are still to deliver, and the jam check has not ended it.
    pub(super) fn watch_livelock(&mut self) {
        let t = self.state.t;
        let waiting = match self.arrivals.as_ref() {
            Some(a) => a.backlog() > 0,
            None => self.t_total.is_none(),
        };
        if !waiting {
            self.livelock.last = t;
        }
        let w = self.livelock.window;
        if w > 0 && !self.jammed && t - self.livelock.last >= w {
            self.livelock.hit = true;
        }
    }

    /// Whether the livelock check has ended the run.
    pub fn is_livelocked(&self) -> bool {
        self.livelock.hit
    }

    /// The livelock check's window in steps (0: off): see the module.
    pub fn livelock_window(&self) -> u64 {
        self.livelock.window
    }

    /// The step of the last delivery (or the last step with nothing to deliver).
    pub fn last_delivery(&self) -> u64 {
        self.livelock.last
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Params;
    use crate::layout::named;
    use crate::state::CargoId;
    use crate::strategy::individual::Individual;
    use crate::strategy::{Ctx, DropTarget, PickChoice, Strategy};
    use crate::world::{Outcome, RunConfig, World};

    /// Picks as `individual` does, but drops every cargo back onto an empty shelf: picks and
    /// drops go on for ever and no cargo reaches its destination.
    struct Shuffler(Individual);

    impl Strategy for Shuffler {
        fn name(&self) -> &'static str {
            "shuffler"
        }
        fn has_work(&self, ctx: &Ctx) -> bool {
            self.0.has_work(ctx)
        }
        fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
            self.0.choose_pick(ctx)
        }
        fn choose_drop(&mut self, ctx: &mut Ctx, _c: CargoId, _held: Option<usize>) -> DropTarget {
            let shelves = ctx.env.layout.shelves();
            let empty = shelves
                .iter()
                .find(|&&p| ctx.state.on_shelf(ctx.env, p).is_none());
            DropTarget::Shelf(*empty.expect("the shelf it picked from is empty"))
        }
    }

    fn config(jam_steps: &str) -> RunConfig {
        let mut params = Params::default();
        params.set("jam_steps", jam_steps).unwrap();
        RunConfig {
            layout: named::get("paper-1").unwrap(),
            strategies: vec!["shuffler".to_string()],
            seed: 1,
            params,
            trace: false,
            orders: Default::default(),
        }
    }

    #[test]
    fn a_robot_that_never_delivers_ends_as_a_livelock_after_the_layouts_window() {
        let cfg = config("1000");
        let mut w = World::with_strategies(&cfg, vec![Box::new(Shuffler(Individual))]).unwrap();
        let l = &w.env.layout;
        let tracks = (0..l.height())
            .flat_map(|y| (0..l.width()).map(move |x| crate::layout::Pos::new(x, y)))
            .filter(|&p| l.cell(p).is_track())
            .count() as u64;
        // paper-1: one trip over every track cell at a turn's 22 steps is longer than the jam
        // window of 1,000 steps.
        assert_eq!(w.livelock_window(), (tracks + 1) * 22);
        assert!(w.livelock_window() > cfg.params.jam_window());
        assert_eq!(w.run(), Outcome::Livelock);
        assert_eq!(w.state.delivered(), 0);
        assert!(!w.is_jammed(), "picks and drops went on: no jam");
        assert_eq!(w.state.t, w.livelock_window());
        // The same run with the paper's strategy delivers and finishes.
        let mut ok = World::with_strategies(&cfg, vec![Box::new(Individual)]).unwrap();
        assert_eq!(ok.run(), Outcome::Finished);
        // With the jam check off, so is the livelock check.
        let off = World::with_strategies(&config("0"), vec![Box::new(Individual)]).unwrap();
        assert_eq!(off.livelock_window(), 0);
    }
}
