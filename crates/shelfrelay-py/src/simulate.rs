//! The run functions: `simulate`, `simulate_to_file`, `simulate_many`, `simulate_many_timed`,
//! each a whole run in Rust with the GIL released, stoppable by Ctrl-C or a cancel. Uses `args`,
//! `errors`, `layout`, `interrupt`.

use crate::args::{config, path_arg};
use crate::errors::{enter, enter_stoppable, Halt};
use crate::interrupt;
use crate::layout::Layout;
use pyo3::prelude::*;
use shelfrelay_core as core;

thread_local! {
    /// What the last run on this thread left for the next ([`core::world::Carry`]: its graph,
    /// pockets and planner, reused when the next run has the same layout and parameters, so a
    /// grid of short runs on one layout builds them once; the same runs either way). At most one
    /// run's worth per thread, replaced by each run.
    static CARRY: std::cell::RefCell<Option<core::world::Carry>> = const { std::cell::RefCell::new(None) };
}

/// A world for `cfg`, with what the last run on this thread left ([`CARRY`]).
fn world_of(cfg: &core::world::RunConfig) -> core::error::Result<core::world::World> {
    core::world::World::with_carry(cfg, CARRY.with(|c| c.borrow_mut().take()))
}

/// Leaves `w`'s reusable parts for the next run on this thread.
fn keep_carry(w: core::world::World) {
    CARRY.with(|c| *c.borrow_mut() = Some(w.into_carry()));
}

/// One run to its end as `core::simulate`, `core::simulate_traced` or `core::simulate_to_file`
/// would make it (the same steps), stopped early by `stop`; `series_every` > 0 records the time
/// series. Returns the result JSON and the in-memory trace JSON, if one was asked for.
fn run_one(
    cfg: &core::world::RunConfig,
    trace: Option<core::TraceTo>,
    series_every: u64,
    stop: &mut interrupt::Stop,
) -> Result<(String, Option<String>), Halt> {
    let mut cfg = cfg.clone();
    cfg.trace = false;
    let mut w = world_of(&cfg)?;
    if series_every > 0 {
        w.record_series(series_every);
    }
    let tracing = trace
        .map(|to| core::start_trace(&mut w, &cfg, to))
        .transpose()?;
    interrupt::run(&mut w, u64::MAX, stop, || false)?;
    let r = core::result_of(&w, &cfg);
    let text = match tracing {
        Some(t) => core::finish_trace(&mut w, t, &r)?,
        None => None,
    };
    keep_carry(w);
    Ok((serde_json::to_string(&r).expect("result serializes"), text))
}

/// Runs one simulation; returns `(result_json, trace_json_or_None)`.
///
/// `strategies` has one tag per robot; `params` are `(name, text value)` pairs; with
/// `series_every > 0` (and no trace) the result has the time series every that many steps.
///
/// Ctrl-C stops it within about a second (`KeyboardInterrupt`), and so does `cancel.cancel()`
/// (a `ShelfrelayError`).
#[pyfunction]
#[pyo3(signature = (layout, strategies, seed, params, trace = false, series_every = 0, cancel = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate(
    py: Python<'_>,
    layout: &Layout,
    strategies: Vec<String>,
    seed: u64,
    params: Vec<(String, String)>,
    trace: bool,
    series_every: u64,
    cancel: Option<PyRef<'_, interrupt::Cancel>>,
) -> PyResult<(String, Option<String>)> {
    let layout = layout.clone();
    let cancel = cancel.map(|c| c.flag());
    enter_stoppable(py, move || {
        let cfg = config(&layout, strategies, seed, params)?;
        let mut stop = interrupt::Stop::new(cancel);
        let to = trace.then_some(core::TraceTo::Memory);
        run_one(&cfg, to, if trace { 0 } else { series_every }, &mut stop)
    })
}

/// Runs one simulation and writes its trace, version 2 (gzip-compressed lines of JSON), to the
/// file at `path` as it is produced; returns the result JSON. With `live_ms > 0` the file is
/// flushed that often, so it can be read while the run goes on.
/// Stopped early as `simulate` is (the file then has no last line: a cut trace).
#[pyfunction]
#[pyo3(signature = (layout, strategies, seed, params, path, live_ms = 0, cancel = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_to_file(
    py: Python<'_>,
    layout: &Layout,
    strategies: Vec<String>,
    seed: u64,
    params: Vec<(String, String)>,
    path: &Bound<'_, PyAny>,
    live_ms: u64,
    cancel: Option<PyRef<'_, interrupt::Cancel>>,
) -> PyResult<String> {
    let layout = layout.clone();
    let path = path_arg(path)?;
    let cancel = cancel.map(|c| c.flag());
    enter_stoppable(py, move || {
        let cfg = config(&layout, strategies, seed, params)?;
        let live = (live_ms > 0).then(|| std::time::Duration::from_millis(live_ms));
        let mut stop = interrupt::Stop::new(cancel);
        Ok(run_one(&cfg, Some(core::TraceTo::File(path, live)), 0, &mut stop)?.0)
    })
}

/// Runs many simulations of one layout in this thread with the GIL released; returns one result
/// JSON per `(strategies, seed, params)` job, in order. Ctrl-C or `interrupt_all()` stops it
/// (`KeyboardInterrupt`): any call after `epoch` (`interrupt_epoch()`, when the jobs were
/// handed out), or after the call began.
#[pyfunction]
#[pyo3(signature = (layout, jobs, epoch = None))]
pub(crate) fn simulate_many(
    py: Python<'_>,
    layout: &Layout,
    jobs: Vec<(Vec<String>, u64, Vec<(String, String)>)>,
    epoch: Option<u64>,
) -> PyResult<Vec<String>> {
    let layout = layout.clone();
    enter_stoppable(py, move || {
        let mut stop = match epoch {
            Some(e) => interrupt::Stop::since(e, None),
            None => interrupt::Stop::new(None),
        };
        jobs.into_iter()
            .map(|(s, seed, params)| {
                let cfg = config(&layout, s, seed, params)?;
                Ok(run_one(&cfg, None, 0, &mut stop)?.0)
            })
            .collect()
    })
}

/// As `simulate_many`, with the time spent in path searches measured: returns one
/// `(result_json, plan_nanoseconds)` per job. For `shelfrelay bench`.
#[pyfunction]
pub(crate) fn simulate_many_timed(
    py: Python<'_>,
    layout: &Layout,
    jobs: Vec<(Vec<String>, u64, Vec<(String, String)>)>,
) -> PyResult<Vec<(String, u64)>> {
    let layout = layout.clone();
    enter(py, move || {
        jobs.into_iter()
            .map(|(s, seed, params)| {
                let cfg = config(&layout, s, seed, params)?;
                let mut w = world_of(&cfg)?;
                w.set_plan_timing(true);
                w.run();
                let r = core::result_of(&w, &cfg);
                let ns = w.plan_time_ns();
                keep_carry(w);
                Ok((serde_json::to_string(&r).expect("result serializes"), ns))
            })
            .collect()
    })
}
