//! What one run leaves for the next on the same map ([`Carry`]): the parts of a world that are a
//! function of the layout and the parameters alone (the [`Env`] with its graph, the pockets) and
//! the planner, whose path cache and distance fields to fixed goal sets are answers about that
//! graph only. A grid of short runs on one layout (the paper's 200 runs) then builds them once.

use super::pockets::Pockets;
use super::World;
use crate::env::Env;
use crate::graph::planner::Planner;
use crate::world::RunConfig;

/// What a finished [`World`] hands on to the next run ([`World::into_carry`],
/// [`World::with_carry`]). A run made with a carry is the run made without it, event for event
/// and counter for counter: its parts are reused only when the next run's layout and parameters
/// are those they were built for, and the planner keeps only answers about that graph.
pub struct Carry {
    env: Env,
    pockets: Pockets,
    planner: Planner,
}

impl World {
    /// Ends this world, keeping what the next run on the same layout and parameters can reuse.
    pub fn into_carry(self) -> Carry {
        Carry {
            env: self.env,
            pockets: self.pockets,
            planner: self.planner,
        }
    }

    /// As [`World::new`], reusing `carry` (from [`World::into_carry`]) when `config` has its
    /// layout and parameters (else it is dropped and everything is built anew): the same run.
    ///
    /// Errors: those of [`World::new`].
    pub fn with_carry(config: &RunConfig, carry: Option<Carry>) -> crate::error::Result<World> {
        let strategies = config
            .strategies
            .iter()
            .map(|s| crate::strategy::by_name(s))
            .collect::<crate::error::Result<Vec<_>>>()?;
        World::build(config, strategies, carry)
    }
}

/// The environment, pockets and planner of a run of `config`: `carry`'s when it was built for the
/// same layout and parameters (the planner readied for a new run), else new ones.
pub(super) fn parts(config: &RunConfig, carry: Option<Carry>) -> (Env, Pockets, Planner) {
    if let Some(mut c) = carry {
        if c.env.layout == config.layout && c.env.params == config.params {
            c.planner.next_run();
            return (c.env, c.pockets, c.planner);
        }
    }
    let env = Env::new(config.layout.clone(), config.params);
    let pockets = if env.params.zone_control {
        Pockets::new(&env)
    } else {
        Pockets::default()
    };
    let planner = Planner::new(env.graph.node_slots());
    (env, pockets, planner)
}
