//! The Python class `World`: a run that Python steps (built-in tags or Python strategy objects),
//! its result, time series, snapshot and trace. Uses `args`, `errors`, `layout`, `interrupt`
//! and `pystrategy`.

use crate::args::{config, path_arg};
use crate::errors::{enter, enter_stoppable, InternalError, ShelfrelayError, StrategyError};
use crate::interrupt;
use crate::layout::Layout;
use crate::pystrategy;
use pyo3::prelude::*;
use pyo3::types::PyString;
use shelfrelay_core as core;
use std::sync::Arc;

/// What a task is called in a snapshot: the paper's name and the cargo it is for.
fn task_of(t: core::world::Task) -> (&'static str, Option<u32>) {
    use core::world::Task;
    match t {
        Task::Idle => ("IDLE", None),
        Task::GotoPick(c) => ("GOTO_PICK", Some(c.0)),
        Task::GotoDrop(c) => ("GOTO_DROP", Some(c.0)),
        Task::ReturnToOrigin => ("RETURN_TO_ORIGIN", None),
        Task::Withdraw => ("WITHDRAWAL_MOVE", None),
        Task::Stranded => ("STRANDED", None),
    }
}

/// The axis a robot on `node` faces along: `"x"` or `"y"`.
fn heading(env: &core::env::Env, node: core::graph::Node) -> &'static str {
    use core::layout::{Axis, Cell};
    match env.layout.cell(env.graph.cell_of(node)) {
        Cell::Track(Axis::Vertical, _) => "y",
        Cell::Turntable
            if matches!(
                env.graph.port_of(node),
                core::graph::Port::N | core::graph::Port::S
            ) =>
        {
            "y"
        }
        _ => "x",
    }
}

/// A world that Python steps: the core's `World` with its run configuration. Stepping releases
/// the GIL and loops in Rust (`step(100_000)` is one call). The core world is `Send` but not
/// `Sync` (its strategies), so it sits behind a mutex; a strategy of this world that calls back
/// into it while deciding gets an error, not a deadlock.
#[pyclass(module = "shelfrelay._core")]
pub struct World(std::sync::Mutex<WorldInner>);

struct WorldInner {
    w: core::world::World,
    cfg: core::world::RunConfig,
    /// Where its Python strategies report a failure; the step loop stops on one.
    shared: Arc<pystrategy::Shared>,
    /// The trace being recorded, until the run is over.
    tracing: Option<core::Tracing>,
    /// The version-1 trace JSON, once the run is over (a trace kept in memory).
    trace_text: Option<String>,
}

impl World {
    fn inner(&self) -> PyResult<std::sync::MutexGuard<'_, WorldInner>> {
        self.0.try_lock().map_err(|e| match e {
            std::sync::TryLockError::WouldBlock => ShelfrelayError::new_err(
                "the world is busy stepping (a strategy of this world may not call it back while it decides)",
            ),
            std::sync::TryLockError::Poisoned(_) => InternalError::new_err(
                "internal error in shelfrelay (please report it): the world panicked while stepping",
            ),
        })
    }
}

impl WorldInner {
    fn is_over(&self) -> bool {
        self.w.is_over() || self.shared.failed()
    }

    /// The `StrategyError` of a failed Python strategy, its Python exception chained.
    /// A Ctrl-C inside a Python strategy is that `KeyboardInterrupt`, not a strategy's failure.
    fn strategy_error(&self, py: Python<'_>) -> Option<PyErr> {
        let f = self.shared.take()?;
        if f.interrupt {
            return Some(f.cause.unwrap_or_else(|| {
                pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted (Ctrl-C)")
            }));
        }
        let e = StrategyError::new_err(f.message);
        e.set_cause(py, f.cause);
        Some(e)
    }

    fn over_error(&self, py: Python<'_>) -> PyErr {
        if let Some(e) = self.strategy_error(py) {
            return e;
        }
        ShelfrelayError::new_err(format!(
            "the world is over (it ended at step {}: {}); nothing is left to step: make a new World",
            self.w.state.t,
            self.outcome_name()
        ))
    }

    /// Steps up to `n` times with the GIL released, stopping at the end of the run or after the
    /// step in which a Python strategy failed.
    /// Once the run is over, a trace being recorded ends with its result.
    /// Ctrl-C stops it within about a second (`KeyboardInterrupt`; the world stays as it is).
    fn advance(&mut self, py: Python<'_>, n: u64) -> PyResult<u64> {
        let (w, shared, cfg) = (&mut self.w, &self.shared, &self.cfg);
        let tracing = &mut self.tracing;
        let trace_text = &mut self.trace_text;
        enter_stoppable(py, move || {
            let mut stop = interrupt::Stop::new(None);
            let made = interrupt::run(w, n, &mut stop, || shared.failed())?;
            if w.is_over() || shared.failed() {
                if let Some(t) = tracing.take() {
                    let result = core::result_of(w, cfg);
                    *trace_text = core::finish_trace(w, t, &result)?;
                }
            }
            Ok(made)
        })
    }

    fn outcome_name(&self) -> &'static str {
        if self.shared.failed() {
            return "strategy_error";
        }
        match self.w.outcome() {
            core::world::Outcome::Finished => "finished",
            core::world::Outcome::Jam => "jam",
            core::world::Outcome::Livelock => "livelock",
            core::world::Outcome::StepBudget => "step_budget",
            core::world::Outcome::Horizon => "horizon",
        }
    }
}

#[pymethods]
impl World {
    /// A world at step 0: `strategies` one per robot, a tag or a Python strategy object (with
    /// `choose_pick(view)` and `choose_drop(view, cargo)`, optionally `stay(view)`, checked by
    /// the caller), labelled by `labels`; `params` `(name, text value)` pairs; with
    /// `series_every > 0` it records the time series every that many steps; `trace`: `True`
    /// keeps the event trace in memory (`trace_json()` once the run is over), a path streams it
    /// to that file (version 2; flushed every `trace_flush_ms` if not 0).
    #[new]
    #[pyo3(signature = (layout, strategies, seed, params, series_every = 1, labels = None, trace = None, trace_flush_ms = 0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        layout: &Layout,
        strategies: Vec<Bound<'_, PyAny>>,
        seed: u64,
        params: Vec<(String, String)>,
        series_every: u64,
        labels: Option<Vec<String>>,
        trace: Option<Bound<'_, PyAny>>,
        trace_flush_ms: u64,
    ) -> PyResult<World> {
        let trace_to = match &trace {
            None => None,
            Some(t) if t.extract::<bool>().is_ok() => {
                t.extract::<bool>()?.then_some(core::TraceTo::Memory)
            }
            Some(t) => Some(core::TraceTo::File(
                path_arg(t)?,
                (trace_flush_ms > 0).then(|| std::time::Duration::from_millis(trace_flush_ms)),
            )),
        };
        enum Given {
            Tag(String),
            Object(Py<PyAny>, bool),
        }
        let mut given = Vec::with_capacity(strategies.len());
        for s in &strategies {
            if let Ok(t) = s.cast::<PyString>() {
                given.push(Given::Tag(t.to_str()?.to_owned()));
            } else {
                given.push(Given::Object(s.clone().unbind(), s.hasattr("stay")?));
            }
        }
        let labels: Vec<String> = match labels {
            Some(l) if l.len() == given.len() => l,
            _ => given
                .iter()
                .map(|g| match g {
                    Given::Tag(t) => t.clone(),
                    Given::Object(..) => "python".into(),
                })
                .collect(),
        };
        let layout = layout.clone();
        enter(py, move || {
            let cfg = config(&layout, labels, seed, params)?;
            let shared = Arc::new(pystrategy::Shared::default());
            let env = Arc::new(core::env::Env::new(cfg.layout.clone(), cfg.params));
            let objects = given
                .into_iter()
                .zip(&cfg.strategies)
                .map(|(g, label)| match g {
                    Given::Tag(t) => core::strategy::by_name(&t),
                    Given::Object(o, stay) => Ok(Box::new(pystrategy::PyStrategy::new(
                        o,
                        label.clone(),
                        stay,
                        env.clone(),
                        shared.clone(),
                    ))
                        as Box<dyn core::strategy::Strategy>),
                })
                .collect::<core::Result<Vec<_>>>()?;
            let mut w = core::world::World::with_strategies(&cfg, objects)?;
            if series_every > 0 {
                w.record_series(series_every);
            }
            let tracing = trace_to
                .map(|to| core::start_trace(&mut w, &cfg, to))
                .transpose()?;
            Ok(World(std::sync::Mutex::new(WorldInner {
                w,
                cfg,
                shared,
                tracing,
                trace_text: None,
            })))
        })
    }

    /// Steps up to `n` times, stopping early when the run ends; returns the steps made. Stepping a
    /// world that is already over is an error; a Python strategy's failure ends the step it
    /// happened in and raises `StrategyError`.
    fn step(&self, py: Python<'_>, n: u64) -> PyResult<u64> {
        let mut g = self.inner()?;
        if g.is_over() {
            return Err(g.over_error(py));
        }
        let made = g.advance(py, n)?;
        match g.strategy_error(py) {
            Some(e) => Err(e),
            None => Ok(made),
        }
    }

    /// Steps to the end of the run (no-op when it is over); returns the steps made. A Python
    /// strategy's failure raises `StrategyError`.
    fn run(&self, py: Python<'_>) -> PyResult<u64> {
        let mut g = self.inner()?;
        if let Some(e) = g.strategy_error(py) {
            return Err(e);
        }
        let made = g.advance(py, u64::MAX)?;
        match g.strategy_error(py) {
            Some(e) => Err(e),
            None => Ok(made),
        }
    }

    /// Whether the run is over (finished, jammed or out of its step budget).
    #[getter]
    fn done(&self) -> PyResult<bool> {
        Ok(self.inner()?.is_over())
    }

    /// `finished`, `jam`, `livelock` or `step_budget` once the run is over, else `None`.
    #[getter]
    fn outcome(&self) -> PyResult<Option<&'static str>> {
        let g = self.inner()?;
        Ok(g.is_over().then(|| g.outcome_name()))
    }

    /// The current step.
    #[getter]
    fn t(&self) -> PyResult<u64> {
        Ok(self.inner()?.w.state.t)
    }

    /// The version-1 trace (JSON) of a world made with `trace=True`, once its run is over; else
    /// `None`.
    fn trace_json(&self) -> PyResult<Option<String>> {
        Ok(self.inner()?.trace_text.clone())
    }

    /// The result so far, as `simulate` returns it (JSON).
    fn result(&self) -> PyResult<String> {
        let g = self.inner()?;
        let r = core::result_of(&g.w, &g.cfg);
        Ok(serde_json::to_string(&r).expect("result serializes"))
    }

    /// The time series so far (JSON of columns), or `None` when it is not recorded.
    fn series(&self) -> PyResult<Option<String>> {
        Ok(self
            .inner()?
            .w
            .series()
            .map(|s| serde_json::to_string(&s).expect("series serializes")))
    }

    /// The state now (JSON): robots, cargo and alley holders.
    fn snapshot(&self) -> PyResult<String> {
        use core::world::Place;
        let g = self.inner()?;
        let w = &g.w;
        let robots: Vec<serde_json::Value> = w
            .robots
            .iter()
            .map(|r| {
                let p = w.env.graph.cell_of(r.node);
                let (task, for_cargo) = task_of(r.task);
                serde_json::json!({
                    "id": r.id.0,
                    "strategy": r.stats.strategy,
                    "x": p.x, "y": p.y,
                    "port": r.port(&w.env).map(|p| format!("{p:?}")),
                    "heading": heading(&w.env, r.node),
                    "in_depot": r.in_depot,
                    "task": task,
                    "task_cargo": for_cargo,
                    "carrying": r.carrying.map(|c| c.0),
                    "activity": r.activity(&w.env),
                    "hold": r.hold,
                    "queued_moves": r.queued_moves(),
                    "moves": r.stats.moves,
                    "waits": r.stats.waits,
                    "wait_steps": r.stats.wait_steps,
                    "picks": r.stats.picks,
                    "deliveries": r.stats.deliveries,
                })
            })
            .collect();
        let cargo: Vec<serde_json::Value> = w
            .state
            .cargo_list()
            .iter()
            .map(|c| {
                let (place, x, y, robot) = match c.place {
                    Place::Shelf(p) => ("shelf", Some(p.x), Some(p.y), None),
                    Place::Robot(r) => {
                        let p = w.env.graph.cell_of(w.robots[r.0 as usize].node);
                        ("robot", Some(p.x), Some(p.y), Some(r.0))
                    }
                    Place::Delivered(d) => {
                        let p = w.env.layout.destinations()[d as usize];
                        ("delivered", Some(p.x), Some(p.y), None)
                    }
                };
                serde_json::json!({
                    "id": c.id.0, "place": place, "x": x, "y": y, "robot": robot,
                    "to": c.to, "taken_by": c.taken_by.map(|r| r.0),
                })
            })
            .collect();
        let alleys: Vec<serde_json::Value> = w
            .env
            .alleys
            .iter()
            .enumerate()
            .map(|(a, al)| serde_json::json!({"x": al.x, "holder": w.state.alley_holder(a).map(|r| r.0)}))
            .collect();
        Ok(serde_json::json!({
            "t": w.state.t,
            "delivered": w.state.delivered(),
            "robots": robots,
            "cargo": cargo,
            "alleys": alleys,
        })
        .to_string())
    }

    /// Checks the world's invariants (one robot per track cell, every cargo in one place);
    /// raises `InternalError` naming the broken one. For tests.
    fn check_invariants(&self) -> PyResult<()> {
        self.inner()?
            .w
            .check_invariants()
            .map_err(|e| InternalError::new_err(format!("broken invariant: {e}")))
    }
}
