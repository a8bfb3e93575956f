//! The decision loop of the reinforcement-learning environments (`shelfrelay.rl`): a world whose
//! every robot runs [`Dispatched`], a strategy that hands each decision (what to pick, where to
//! drop) to Python and waits for the answer. The world runs in a coroutine (a stack of its own on
//! the caller's thread, `corosensei`): at each decision point the strategy suspends it, and
//! [`Dispatch::next`] resumes it with the answer, so a decision costs two stack switches rather
//! than two thread wake-ups. The simulation itself is untouched: a decision is the core's
//! `choose_pick` / `choose_drop` of that robot, with a fixed-size candidate list:
//!
//! - a pick: candidate 0 is the cargo the built-in `individual` strategy would take (the same
//!   search, so always answering 0 reproduces `individual` exactly), then the other free cargo
//!   nearest by path cost, up to `k`; action `k` is "no work: return to parking";
//! - a drop: candidate 0 is the cargo's destination (`DROP_CARGO`), then the nearest empty shelves
//!   on alleys' right sides between the robot and that destination (`DROP_RIGHT`, a hand-over).
//!
//! A decision with one allowed action is taken without asking. The observation is a fixed-shape
//! `f32` array of what the robot may observe (see `OBS_HEAD` in `dispatched.rs` and [`observation_size`]).
//!
//! The module's parts: this file holds the episode (the Python class [`Dispatch`] and the world's
//! coroutine); `dispatched.rs` the strategy that asks (its observation, its picture for `render`,
//! the work a parked robot declined); `candidates.rs` the candidate lists of a decision.

mod candidates;
mod dispatched;

use corosensei::stack::DefaultStack;
use corosensei::{Coroutine, CoroutineResult, Yielder};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use shelfrelay_core as core;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::Arc;

use core::env::Env;
use core::graph::planner::Planner;
use core::strategy::Strategy;
use dispatched::{observation_size, Dispatched};

/// A decision point handed to Python.
struct Decision {
    robot: u32,
    drop: bool,
    t: u64,
    delivered: usize,
    obs: Vec<f32>,
    mask: Vec<u8>,
    /// With frames on (a render mode): what a picture of the warehouse needs, see [`frame`].
    frame: Vec<u32>,
}

/// How an episode ended: the step, cargo delivered, the outcome, the result JSON.
struct End {
    t: u64,
    delivered: usize,
    outcome: &'static str,
    result: String,
}

/// The world's coroutine: resumed with an action, it suspends with the next [`Decision`] or
/// returns the [`End`].
type Run = Coroutine<u32, Decision, End, DefaultStack>;

/// The yielder of the running coroutine, shared by its robots' strategies: set when the coroutine
/// starts, used only on the coroutine's own stack (a strategy runs only inside `World::step`).
type Suspender = Arc<AtomicPtr<Yielder<u32, Decision>>>;

/// The stack of an episode's coroutine (mapped lazily; the world's thread used to have 2 MiB).
const STACK_BYTES: usize = 4 << 20;

/// One episode of a dispatched world (see the module's doc). Python drives it with `next`.
#[pyclass(module = "shelfrelay._core")]
pub struct Dispatch {
    /// The world's coroutine; `None` once the episode is over.
    run: Option<Episode>,
    /// The mask of the decision waiting for an answer.
    pending: Option<Vec<u8>>,
}

/// A running episode's coroutine, movable between threads.
struct Episode(Run);

// SAFETY: what a suspended coroutine keeps on its stack is the world's step down to a strategy's
// `suspend`: the `World` (which is `Send`), references into it, the strategy and its `Decision`
// (plain data). No thread-bound value (`Rc`, a lock guard, a thread-local's reference) is held
// across a suspension, so resuming it on another thread (Python may call from any) is sound, as
// corosensei's documentation of `Send` states.
#[allow(unsafe_code)]
unsafe impl Send for Episode {}

#[pymethods]
impl Dispatch {
    /// A new episode: `robots` robots on `layout`, seed, parameters, `k` candidates per
    /// decision, `frames`: whether each decision carries a picture of the world (for `render`).
    /// Nothing runs until the first `next`.
    #[new]
    fn new(
        py: Python<'_>,
        layout: &crate::Layout,
        robots: usize,
        seed: u64,
        params: Vec<(String, String)>,
        k: usize,
        frames: bool,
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
        let suspend: Suspender = Arc::new(AtomicPtr::new(std::ptr::null_mut()));
        let strategies: Vec<Box<dyn Strategy>> = (0..robots)
            .map(|_| {
                Box::new(Dispatched {
                    k,
                    suspend: suspend.clone(),
                    env: env.clone(),
                    own: Planner::new(env.graph.node_slots()),
                    declined: None,
                    frames,
                    robots,
                }) as Box<dyn Strategy>
            })
            .collect();
        let w = crate::enter(py, || core::world::World::with_strategies(&cfg, strategies))?;
        let stack = DefaultStack::new(STACK_BYTES).map_err(|e| {
            crate::InternalError::new_err(format!("no memory for an episode's stack: {e}"))
        })?;
        // Boxed: the closure is moved onto the coroutine's stack, which takes small values only.
        let (mut w, cfg) = (Box::new(w), Box::new(cfg));
        let run = Coroutine::with_stack(stack, move |yielder: &Yielder<u32, Decision>, _: u32| {
            suspend.store(yielder as *const _ as *mut _, Ordering::Relaxed);
            while !w.is_over() && w.t_total().is_none() {
                w.step();
            }
            let outcome = if w.t_total().is_some() {
                "finished"
            } else if w.is_jammed() {
                "jam"
            } else if w.is_livelocked() {
                "livelock"
            } else {
                "step_budget"
            };
            End {
                t: w.state.t,
                delivered: w.state.delivered(),
                outcome,
                result: serde_json::to_string(&core::result_of(&w, &cfg))
                    .expect("result serializes"),
            }
        });
        Ok(Dispatch {
            run: Some(Episode(run)),
            pending: None,
        })
    }

    /// Answers the pending decision with `action` (`None` before the first) and runs to the next
    /// one. Returns `("decide", robot, is_drop, t, delivered, obs_bytes, mask_bytes, frame_bytes)`
    /// (the arrays as little-endian `float32`, `uint8` and `uint32`; the frame is empty unless
    /// frames are on), or `("end", outcome, t, delivered, result_json)`.
    #[pyo3(signature = (action = None))]
    fn next<'py>(&mut self, py: Python<'py>, action: Option<i64>) -> PyResult<Bound<'py, PyAny>> {
        let Some(mut run) = self.run.take() else {
            return Err(crate::ShelfrelayError::new_err(
                "the episode is over; reset the environment to start another",
            ));
        };
        let answer = match (&self.pending, action) {
            (Some(mask), Some(a)) => {
                if a < 0 || a as usize >= mask.len() || mask[a as usize] == 0 {
                    let allowed: Vec<usize> = (0..mask.len()).filter(|&i| mask[i] == 1).collect();
                    self.run = Some(run);
                    return Err(crate::ParameterError::new_err(format!(
                        "invalid action {a}: not allowed now; allowed: {allowed:?} (the action mask)"
                    )));
                }
                a as u32
            }
            (Some(_), None) => {
                self.run = Some(run);
                return Err(crate::ParameterError::new_err(
                    "invalid action None: a decision is pending; allowed: an action the mask allows",
                ));
            }
            (None, Some(a)) => {
                self.run = Some(run);
                return Err(crate::ParameterError::new_err(format!(
                    "invalid action {a}: no decision is pending yet"
                )));
            }
            (None, None) => 0,
        };
        self.pending = None;
        // A panic in the world ends the episode (the coroutine is finished) as an InternalError.
        let out = crate::enter(py, || Ok((run.0.resume(answer), run)))?;
        match out {
            (CoroutineResult::Yield(d), run) => {
                self.run = Some(run);
                let obs: Vec<u8> = d.obs.iter().flat_map(|v| v.to_le_bytes()).collect();
                let frame_bytes: Vec<u8> = d.frame.iter().flat_map(|v| v.to_le_bytes()).collect();
                let out = (
                    "decide",
                    d.robot,
                    d.drop,
                    d.t,
                    d.delivered,
                    PyBytes::new(py, &obs),
                    PyBytes::new(py, &d.mask),
                    PyBytes::new(py, &frame_bytes),
                )
                    .into_pyobject(py)?
                    .into_any();
                self.pending = Some(d.mask);
                Ok(out)
            }
            (CoroutineResult::Return(e), _) => Ok(("end", e.outcome, e.t, e.delivered, e.result)
                .into_pyobject(py)?
                .into_any()),
        }
    }
}

/// The observation length for `k` candidates.
#[pyfunction]
pub fn dispatch_observation_size(k: usize) -> usize {
    observation_size(k)
}
