//! The decision loop of the reinforcement-learning environments (`shelfrelay.rl`): a world whose
//! every robot runs [`Dispatched`], a strategy that hands each decision (what to pick, where to
//! drop) to Python and waits for the answer. The world runs on a thread of its own and stops at
//! each decision point; [`Dispatch::next`] answers the pending decision and waits (GIL released)
//! for the next one. The simulation itself is untouched: a decision is the core's `choose_pick` /
//! `choose_drop` of that robot, with a fixed-size candidate list:
//!
//! - a pick: candidate 0 is the cargo the built-in `individual` strategy would take (the same
//!   search, so always answering 0 reproduces `individual` exactly), then the other free cargo
//!   nearest by path cost, up to `k`; action `k` is "no work: return to parking";
//! - a drop: candidate 0 is the cargo's destination (`DROP_CARGO`), then the nearest empty shelves
//!   on alleys' right sides between the robot and that destination (`DROP_RIGHT`, a hand-over).
//!
//! A decision with one allowed action is taken without asking. The observation is a fixed-shape
//! `f32` array of what the robot may observe (see `OBS_HEAD` and [`observation_size`]).

use pyo3::prelude::*;
use pyo3::types::PyBytes;
use shelfrelay_core as core;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use core::env::Env;
use core::graph::planner::Planner;
use core::graph::Node;
use core::layout::Pos;
use core::state::{CargoId, Place, State};
use core::strategy::{Ctx, DropTarget, PickChoice, Strategy};

/// Values before the neighbourhood and the candidates: decision kind (0 pick, 1 drop), x / width,
/// y / height, the robot's waits / 50 (at most 1), free cargo / all cargo, delivered / all cargo,
/// step / step budget.
const OBS_HEAD: usize = 7;
/// The 8 cells around the robot: 1 another robot is there, 0 a free track, -1 no track.
const OBS_AROUND: usize = 8;
/// Per candidate: allowed (0/1), path cost / scale (at most 1), its cell x / width and y / height,
/// its cargo's destination x / width and y / height.
const OBS_PER_CANDIDATE: usize = 6;

/// The length of the observation with `k` candidates.
pub fn observation_size(k: usize) -> usize {
    OBS_HEAD + OBS_AROUND + OBS_PER_CANDIDATE * k
}

/// A decision point handed to Python.
struct Decision {
    robot: u32,
    drop: bool,
    t: u64,
    delivered: usize,
    obs: Vec<f32>,
    mask: Vec<u8>,
}

/// What the world thread sends.
enum Msg {
    Decide(Decision),
    /// The episode is over: the step, `T_total` if every cargo was delivered, the outcome, the
    /// result JSON.
    End {
        t: u64,
        delivered: usize,
        outcome: &'static str,
        result: String,
    },
}

/// A candidate: its cell, its cargo's destination cell, its path cost.
#[derive(Clone, Copy)]
struct Candidate {
    cell: Pos,
    dest: Pos,
    cost: u32,
}

/// The strategy of every robot of a dispatched world.
struct Dispatched {
    k: usize,
    tx: SyncSender<Msg>,
    answers: Arc<Mutex<Receiver<u32>>>,
    aborted: Arc<AtomicBool>,
    env: Arc<Env>,
    own: Planner,
}

impl Dispatched {
    /// Sends the decision and waits for the action; `None` when the episode was abandoned.
    fn ask(&self, d: Decision) -> Option<u32> {
        if self.aborted.load(Ordering::Relaxed) || self.tx.send(Msg::Decide(d)).is_err() {
            self.aborted.store(true, Ordering::Relaxed);
            return None;
        }
        let rx = self.answers.lock().unwrap_or_else(|e| e.into_inner());
        match rx.recv() {
            Ok(a) => Some(a),
            Err(_) => {
                self.aborted.store(true, Ordering::Relaxed);
                None
            }
        }
    }

    fn observation(&self, ctx: &Ctx, drop: bool, cands: &[Candidate]) -> Vec<f32> {
        let env = &self.env;
        let l = &env.layout;
        let (w, h) = (l.width() as f32, l.height() as f32);
        let at = env.graph.cell_of(ctx.at);
        let n = ctx.state.cargo_list().len().max(1) as f32;
        let wts = env.params.weights;
        let scale = (2 * (l.width() + l.height()) * (wts.gt + wts.gf)).max(1) as f32;
        let mut o = Vec::with_capacity(observation_size(self.k));
        o.extend([
            drop as u8 as f32,
            at.x as f32 / w,
            at.y as f32 / h,
            (ctx.waits as f32 / 50.0).min(1.0),
            ctx.state.free_on_shelves() as f32 / n,
            ctx.state.delivered() as f32 / n,
            (ctx.state.t as f32 / env.params.max_steps.max(1) as f32).min(1.0),
        ]);
        for (dx, dy) in [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let (x, y) = (at.x as i64 + dx, at.y as i64 + dy);
            let v = if x < 0 || y < 0 || x >= l.width() as i64 || y >= l.height() as i64 {
                -1.0
            } else {
                let p = Pos::new(x as u32, y as u32);
                if !l.cell(p).is_track() {
                    -1.0
                } else if ctx.state.occupant(env, p).is_some() {
                    1.0
                } else {
                    0.0
                }
            };
            o.push(v);
        }
        for i in 0..self.k {
            match cands.get(i) {
                Some(c) => o.extend([
                    1.0,
                    (c.cost as f32 / scale).min(1.0),
                    c.cell.x as f32 / w,
                    c.cell.y as f32 / h,
                    c.dest.x as f32 / w,
                    c.dest.y as f32 / h,
                ]),
                None => o.extend([0.0; OBS_PER_CANDIDATE]),
            }
        }
        o
    }

    /// The cheapest of `nodes` in the distance table (`u32::MAX`: none reachable).
    fn cheapest(dist: &[u32], nodes: &[Node]) -> u32 {
        nodes
            .iter()
            .map(|n| dist[n.0 as usize])
            .min()
            .unwrap_or(u32::MAX)
    }
}

/// The pick candidates from node `at`: `first` and then the other free cargo nearest by path cost
/// (ties: the smaller cargo id), `k` at most, each with its cost (the cheapest of its pick nodes,
/// obstacles ignored). One Dijkstra's search from `at`, stopped once `first` and `k - 1` others
/// are settled and every node at that last distance too (so a tie at the bound is sorted by id as
/// a whole-graph search would): the same list as sorting every free cargo by its cost (tested
/// against that), but it searches only the part of the graph nearer than the k-th cargo.
fn nearest_free(
    planner: &mut Planner,
    env: &Env,
    state: &State,
    at: Node,
    first: CargoId,
    k: usize,
) -> Vec<(u32, CargoId)> {
    let want = k - 1;
    let mut first_cost = u32::MAX;
    let mut others: Vec<(u32, CargoId)> = Vec::with_capacity(k + 4);
    let mut bound = u32::MAX;
    planner.settle_until(
        &env.graph,
        at,
        |n, d| {
            if d > bound {
                return true;
            }
            if let Some(c) = env.pick_shelf(n).and_then(|p| state.free_cargo_on(env, p)) {
                if c == first {
                    first_cost = first_cost.min(d);
                } else if !others.iter().any(|&(_, o)| o == c) {
                    others.push((d, c));
                }
            }
            if bound == u32::MAX && first_cost != u32::MAX && others.len() >= want {
                bound = d;
            }
            false
        },
        |_| false,
    );
    others.sort_unstable_by_key(|&(cost, c)| (cost, c.0));
    let mut chosen = vec![(first_cost, first)];
    chosen.extend(others.into_iter().take(want));
    chosen
}

fn shelf_of(state: &State, c: CargoId) -> Option<Pos> {
    match state.cargo(c).place {
        Place::Shelf(p) => Some(p),
        _ => None,
    }
}

impl Strategy for Dispatched {
    fn name(&self) -> &'static str {
        "dispatched"
    }

    fn has_work(&self, ctx: &Ctx) -> bool {
        ctx.state.free_on_shelves() > 0 && !self.aborted.load(Ordering::Relaxed)
    }

    fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
        if self.aborted.load(Ordering::Relaxed) {
            return None;
        }
        let env = self.env.clone();
        let dests = env.layout.destinations();
        // The built-in's search first (on the world's planner, so the world reuses its path as it
        // would), then the candidates' costs from the robot's own planner.
        let first = core::strategy::individual::Individual
            .choose_pick(ctx)?
            .cargo;
        let chosen = nearest_free(&mut self.own, &env, ctx.state, ctx.at, first, self.k);
        let cands: Vec<Candidate> = chosen
            .iter()
            .map(|&(cost, c)| Candidate {
                cell: shelf_of(ctx.state, c).expect("free cargo is on a shelf"),
                dest: dests[ctx.state.cargo(c).to as usize],
                cost,
            })
            .collect();
        let mut mask = vec![0u8; self.k + 1];
        mask[..cands.len()].iter_mut().for_each(|m| *m = 1);
        mask[self.k] = 1;
        let obs = self.observation(ctx, false, &cands);
        let a = self.ask(Decision {
            robot: ctx.robot.0,
            drop: false,
            t: ctx.state.t,
            delivered: ctx.state.delivered(),
            obs,
            mask,
        })? as usize;
        (a < chosen.len()).then(|| PickChoice {
            cargo: chosen[a].1,
            hold: None,
        })
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, _held: Option<usize>) -> DropTarget {
        let to = ctx.state.cargo(cargo).to;
        if self.aborted.load(Ordering::Relaxed) {
            return DropTarget::Destination(to);
        }
        let env = self.env.clone();
        let dest = env.layout.destinations()[to as usize];
        let at = env.graph.cell_of(ctx.at);
        let dist = self.own.distances(&env.graph, ctx.at);
        let mut cands = vec![Candidate {
            cell: dest,
            dest,
            cost: Self::cheapest(&dist, &env.handling_nodes(dest, -1)),
        }];
        let mut shelves: Vec<Candidate> = env
            .alleys
            .iter()
            .flat_map(|a| a.right.iter().copied())
            .filter(|p| p.x > at.x && p.x < dest.x && ctx.state.on_shelf(&env, *p).is_none())
            .filter(|&p| env.layout.handling_cell(p, -1) != ctx.avoid)
            .map(|p| Candidate {
                cell: p,
                dest,
                cost: Self::cheapest(&dist, &env.handling_nodes(p, -1)),
            })
            .filter(|c| c.cost != u32::MAX)
            .collect();
        shelves.sort_unstable_by_key(|c| (c.cost, c.cell.y, c.cell.x));
        cands.extend(shelves.into_iter().take(self.k - 1));
        if cands.len() == 1 {
            return DropTarget::Destination(to);
        }
        let mut mask = vec![0u8; self.k + 1];
        mask[..cands.len()].iter_mut().for_each(|m| *m = 1);
        let obs = self.observation(ctx, true, &cands);
        match self.ask(Decision {
            robot: ctx.robot.0,
            drop: true,
            t: ctx.state.t,
            delivered: ctx.state.delivered(),
            obs,
            mask,
        }) {
            Some(a) if a >= 1 && (a as usize) < cands.len() => {
                DropTarget::Shelf(cands[a as usize].cell)
            }
            _ => DropTarget::Destination(to),
        }
    }
}

/// One episode of a dispatched world (see the module's doc). Python drives it with `next`.
#[pyclass(module = "shelfrelay._core")]
pub struct Dispatch(Mutex<DispatchInner>);

struct DispatchInner {
    answers: Option<SyncSender<u32>>,
    msgs: Option<Receiver<Msg>>,
    aborted: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    /// The mask of the decision waiting for an answer.
    pending: Option<Vec<u8>>,
    ended: bool,
}

impl Drop for DispatchInner {
    fn drop(&mut self) {
        // Abandon the episode: the world thread's next send or receive fails and it ends.
        self.aborted.store(true, Ordering::Relaxed);
        self.answers.take();
        self.msgs.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[pymethods]
impl Dispatch {
    /// A new episode: `robots` robots on `layout`, seed, parameters, `k` candidates per
    /// decision. The world starts on its own thread and runs to the first decision.
    #[new]
    fn new(
        py: Python<'_>,
        layout: &crate::Layout,
        robots: usize,
        seed: u64,
        params: Vec<(String, String)>,
        k: usize,
    ) -> PyResult<Dispatch> {
        if !(1..=64).contains(&k) {
            return Err(crate::ParameterError::new_err(format!(
                "invalid parameter candidates: {k}; allowed: 1 to 64"
            )));
        }
        let cfg = crate::enter(py, || {
            crate::config(layout, vec!["dispatched".to_string(); robots], seed, params)
        })?;
        let env = Arc::new(Env::new(cfg.layout.clone(), cfg.params));
        let (tx, msgs) = sync_channel::<Msg>(1);
        let (answers, rx) = sync_channel::<u32>(1);
        let rx = Arc::new(Mutex::new(rx));
        let aborted = Arc::new(AtomicBool::new(false));
        let strategies: Vec<Box<dyn Strategy>> = (0..robots)
            .map(|_| {
                Box::new(Dispatched {
                    k,
                    tx: tx.clone(),
                    answers: rx.clone(),
                    aborted: aborted.clone(),
                    env: env.clone(),
                    own: Planner::new(env.graph.node_slots()),
                }) as Box<dyn Strategy>
            })
            .collect();
        let mut w = crate::enter(py, || core::world::World::with_strategies(&cfg, strategies))?;
        let stop = aborted.clone();
        let thread = std::thread::spawn(move || {
            while !w.is_over() && w.t_total().is_none() && !stop.load(Ordering::Relaxed) {
                w.step();
            }
            let outcome = if w.t_total().is_some() {
                "finished"
            } else if w.is_jammed() {
                "jam"
            } else {
                "step_budget"
            };
            let result =
                serde_json::to_string(&core::result_of(&w, &cfg)).expect("result serializes");
            let _ = tx.send(Msg::End {
                t: w.state.t,
                delivered: w.state.delivered(),
                outcome,
                result,
            });
        });
        Ok(Dispatch(Mutex::new(DispatchInner {
            answers: Some(answers),
            msgs: Some(msgs),
            aborted,
            thread: Some(thread),
            pending: None,
            ended: false,
        })))
    }

    /// Answers the pending decision with `action` (`None` before the first) and runs to the next
    /// one. Returns `("decide", robot, is_drop, t, delivered, obs_bytes, mask_bytes)` (the arrays
    /// as little-endian `float32` and `uint8`), or `("end", outcome, t, delivered, result_json)`.
    #[pyo3(signature = (action = None))]
    fn next<'py>(&self, py: Python<'py>, action: Option<i64>) -> PyResult<Bound<'py, PyAny>> {
        let mut g = self
            .0
            .try_lock()
            .map_err(|_| crate::ShelfrelayError::new_err("this episode is busy in another call"))?;
        if g.ended {
            return Err(crate::ShelfrelayError::new_err(
                "the episode is over; reset the environment to start another",
            ));
        }
        match (&g.pending, action) {
            (Some(mask), Some(a)) => {
                if a < 0 || a as usize >= mask.len() || mask[a as usize] == 0 {
                    let allowed: Vec<usize> = (0..mask.len()).filter(|&i| mask[i] == 1).collect();
                    return Err(crate::ParameterError::new_err(format!(
                        "invalid action {a}: not allowed now; allowed: {allowed:?} (the action mask)"
                    )));
                }
                let tx = g
                    .answers
                    .as_ref()
                    .expect("answers open while running")
                    .clone();
                py.detach(|| tx.send(a as u32))
                    .map_err(|_| crate::InternalError::new_err("the world thread has stopped"))?;
                g.pending = None;
            }
            (Some(_), None) => return Err(crate::ParameterError::new_err(
                "invalid action None: a decision is pending; allowed: an action the mask allows",
            )),
            (None, Some(a)) => {
                return Err(crate::ParameterError::new_err(format!(
                    "invalid action {a}: no decision is pending yet"
                )))
            }
            (None, None) => {}
        }
        let rx = g.msgs.take().expect("messages open while running");
        let (rx, msg) = py.detach(move || {
            let m = rx.recv();
            (rx, m)
        });
        g.msgs = Some(rx);
        match msg {
            Ok(Msg::Decide(d)) => {
                let obs: Vec<u8> = d.obs.iter().flat_map(|v| v.to_le_bytes()).collect();
                let out = (
                    "decide",
                    d.robot,
                    d.drop,
                    d.t,
                    d.delivered,
                    PyBytes::new(py, &obs),
                    PyBytes::new(py, &d.mask),
                )
                    .into_pyobject(py)?
                    .into_any();
                g.pending = Some(d.mask);
                Ok(out)
            }
            Ok(Msg::End {
                t,
                delivered,
                outcome,
                result,
            }) => {
                g.ended = true;
                if let Some(th) = g.thread.take() {
                    py.detach(|| th.join())
                        .map_err(|_| crate::InternalError::new_err("internal error in shelfrelay (please report it): the world thread panicked"))?;
                }
                Ok(("end", outcome, t, delivered, result)
                    .into_pyobject(py)?
                    .into_any())
            }
            Err(_) => {
                g.ended = true;
                Err(crate::InternalError::new_err(
                    "internal error in shelfrelay (please report it): the world thread stopped without a result (a panic)",
                ))
            }
        }
    }
}

/// The observation length for `k` candidates.
#[pyfunction]
pub fn dispatch_observation_size(k: usize) -> usize {
    observation_size(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference: every free cargo's cost from a whole-graph distance table, sorted.
    fn nearest_free_full(
        planner: &mut Planner,
        env: &Env,
        state: &State,
        at: Node,
        first: CargoId,
        k: usize,
    ) -> Vec<(u32, CargoId)> {
        let dist = planner.distances(&env.graph, at);
        let cost =
            |c: CargoId| Dispatched::cheapest(&dist, &env.pick_nodes(shelf_of(state, c).unwrap()));
        let mut others: Vec<(u32, CargoId)> = state
            .free_cargo()
            .iter()
            .filter(|&&c| c != first && shelf_of(state, c).is_some())
            .map(|&c| (cost(c), c))
            .filter(|&(d, _)| d != u32::MAX)
            .collect();
        others.sort_unstable_by_key(|&(d, c)| (d, c.0));
        let mut chosen = vec![(cost(first), first)];
        chosen.extend(others.into_iter().take(k - 1));
        chosen
    }

    #[test]
    fn bounded_candidates_equal_the_whole_graph_sort() {
        let mut compared = 0;
        for (name, robots) in [("paper-1", 4), ("large-20x20", 20)] {
            let cfg = core::world::RunConfig {
                layout: core::layout::named::get(name).unwrap(),
                strategies: vec!["individual".to_string(); robots],
                seed: 3,
                params: core::config::Params::default(),
                trace: false,
                orders: Default::default(),
            };
            let mut w = core::world::World::new(&cfg).unwrap();
            let mut p = Planner::new(w.env.graph.node_slots());
            let slots = w.env.graph.node_slots();
            for step in 0..400 {
                if step % 40 == 0 {
                    for i in (0..slots).step_by(41) {
                        let at = Node(i as u32);
                        if !w.env.graph.is_node(at) {
                            continue;
                        }
                        // `first`: as individual's choice could be any free cargo; take a far one
                        // too, so the bound must reach past the k nearest.
                        for first in [w.state.free_cargo().first(), w.state.free_cargo().last()]
                            .into_iter()
                            .flatten()
                            .copied()
                        {
                            for k in [1, 2, 4, 9] {
                                let got = nearest_free(&mut p, &w.env, &w.state, at, first, k);
                                let want =
                                    nearest_free_full(&mut p, &w.env, &w.state, at, first, k);
                                assert_eq!(got, want, "{name} step {step} node {i} k {k}");
                                compared += 1;
                            }
                        }
                    }
                }
                w.step();
            }
        }
        assert!(compared > 1000, "{compared}");
    }
}
