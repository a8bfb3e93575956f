//! shelfrelay-core: a simulator of non-communicating warehouse robots on rail tracks, after
//! "Cooperative planning of non-communicating warehouse robots" (Advances in Science and
//! Technology Research Journal, 2025). No Python here: the binding lives in `shelfrelay-py`.
//!
//! ```
//! use shelfrelay_core::{layout::named, config::Params, world::RunConfig, simulate};
//! let config = RunConfig {
//!     layout: named::get("paper-1").unwrap(),
//!     strategies: vec!["cooperative".into(); 4],
//!     seed: 1,
//!     params: Params::default(),
//!     trace: false,
//!     orders: Default::default(),
//! };
//! let result = simulate(&config).unwrap();
//! assert!(result.finished);
//! assert_eq!(result.delivered, 50);
//! ```

// The simulator has no unsafe code (the workspace denies it; here it cannot be allowed either).
#![forbid(unsafe_code)]

pub mod config;
pub mod env;
pub mod error;
pub mod graph;
pub mod layout;
pub mod metrics;
pub mod orders;
pub mod state;
pub mod strategy;
pub mod trace;
pub mod world;

use serde::Serialize;

pub use error::{Error, Result};

/// The result of one run: its inputs (layout, strategies, seed, parameters), its outcome, the
/// paper's metrics and per-robot counters.
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    pub layout: String,
    pub strategies: Vec<String>,
    pub robots: usize,
    pub seed: u64,
    /// Every parameter by its flat name (as `--param` takes them).
    pub params: serde_json::Map<String, serde_json::Value>,
    /// Every cargo delivered and every robot parked within the step budget.
    pub finished: bool,
    /// `finished` or `step_budget` (did not finish).
    pub outcome: world::Outcome,
    /// A sentence saying how the run ended.
    pub reason: String,
    /// Steps simulated.
    pub steps: u64,
    pub cargo: usize,
    pub delivered: usize,
    pub metrics: metrics::Metrics,
    pub robot_stats: Vec<metrics::RobotStats>,
    /// Robots that ended with no reachable free parking place.
    pub stranded: usize,
    /// Path searches the planner made, and nodes it settled.
    pub plans: u64,
    pub plan_nodes: u64,
    /// The lifelong metrics of a run with arriving orders (`None`: the batch model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orders: Option<metrics::OrderStats>,
    /// The time series, when the world recorded one ([`world::World::record_series`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<metrics::Series>,
}

/// Runs one simulation to its end (done, or the step budget).
///
/// Errors: the set-up errors of [`world::World::new`].
pub fn simulate(config: &world::RunConfig) -> Result<RunResult> {
    let mut w = world::World::new(config)?;
    w.run();
    Ok(result_of(&w, config))
}

/// The result of a world as it stands.
pub fn result_of(w: &world::World, config: &world::RunConfig) -> RunResult {
    let outcome = w.outcome();
    let m = w.metrics();
    let delivered = w.state.delivered();
    let cargo = w.state.cargo_count();
    let stranded = w.robots.iter().filter(|r| r.is_stranded()).count();
    let reason = match outcome {
        world::Outcome::Finished if stranded > 0 => format!(
            "all {cargo} cargo delivered; {stranded} robot(s) stranded: parked robots cut off every free parking place"
        ),
        world::Outcome::Finished => format!("all {cargo} cargo delivered and every robot parked"),
        world::Outcome::Jam => format!(
            "did not finish: jam detected, no cargo picked or dropped and no robot parked for {} steps (since step {}), {delivered} of {cargo} cargo delivered",
            config.params.jam_window(),
            w.last_progress()
        ),
        world::Outcome::Livelock => format!(
            "did not finish: livelock detected, no cargo delivered for {} steps (since step {}) while robots kept moving, {delivered} of {cargo} cargo delivered",
            w.livelock_window(),
            w.last_delivery()
        ),
        world::Outcome::Horizon => {
            let o = w.order_stats().expect("a horizon is a lifelong run's");
            format!(
                "ran to its horizon of {} steps: {} orders arrived, {delivered} delivered, {} waiting{}",
                o.horizon,
                o.arrived,
                o.backlog,
                if o.saturated { "; saturated: the backlog grew, the fleet cannot keep up" } else { "" }
            )
        }
        world::Outcome::StepBudget => format!(
            "did not finish: step budget of {} steps ran out with {delivered} of {cargo} cargo delivered",
            config.params.max_steps
        ),
    };
    let (plans, plan_nodes) = w.planner_work();
    RunResult {
        layout: config.layout.name.clone(),
        strategies: config.strategies.clone(),
        robots: config.strategies.len(),
        seed: config.seed,
        params: config.params.to_map(),
        finished: matches!(outcome, world::Outcome::Finished | world::Outcome::Horizon),
        outcome,
        reason,
        steps: w.state.t,
        cargo,
        delivered,
        metrics: m,
        stranded,
        robot_stats: w.robots.iter().map(|r| r.stats.clone()).collect(),
        plans,
        plan_nodes,
        orders: w.order_stats(),
        series: w.series(),
    }
}

/// Where a run's trace goes: kept in memory and given as version-1 JSON at the end, or
/// streamed to a file as version 2 (gzip-compressed lines) as the run produces it, flushed every
/// `live` if given (so the file can be read while it grows).
#[derive(Debug, Clone)]
pub enum TraceTo {
    /// Version 1, in memory (at most [`trace::MAX_EVENTS`] events).
    Memory,
    /// Version 2, written to this file as the run goes.
    File(std::path::PathBuf, Option<std::time::Duration>),
}

/// A trace being recorded: what [`start_trace`] began and [`finish_trace`] ends.
pub struct Tracing {
    head: serde_json::Map<String, serde_json::Value>,
    to: TraceTo,
}

fn write_error(path: &std::path::Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Starts recording the trace of `w`, a world at step 0 (its header is the start state): any
/// world, whatever its strategies (a binding's own included). Changes nothing in the run.
///
/// Errors: [`Error::Write`] when the file cannot be created (a missing folder), naming it.
pub fn start_trace(w: &mut world::World, cfg: &world::RunConfig, to: TraceTo) -> Result<Tracing> {
    let head = trace_head(w, cfg);
    match &to {
        TraceTo::Memory => w.record_trace(),
        TraceTo::File(path, live) => {
            let file = std::fs::File::create(path).map_err(write_error(path))?;
            let mut writer =
                trace::StreamWriter::new(std::io::BufWriter::with_capacity(1 << 16, file), &head)
                    .map_err(write_error(path))?;
            if let Some(every) = live {
                writer = writer.live(*every);
            }
            w.stream_trace(Box::new(writer));
        }
    }
    Ok(Tracing { head, to })
}

/// Ends the trace [`start_trace`] began on `w` with the run's `result` (the world's result as it
/// stands): the version-1 JSON text for [`TraceTo::Memory`] (with `truncated_at` when the events
/// were over the cap), `None` for a file, whose last line it writes.
///
/// Errors: [`Error::Write`] when the file's last part cannot be written (a full disk).
pub fn finish_trace(
    w: &mut world::World,
    tracing: Tracing,
    result: &RunResult,
) -> Result<Option<String>> {
    let Tracing { mut head, to } = tracing;
    let result = serde_json::to_value(result).expect("a result is plain data");
    match (to, w.take_trace()) {
        (TraceTo::Memory, Some(trace::Recorder::Memory(events))) => {
            let (events, truncated_at) = trace::split_truncated(&events);
            head.insert("format".into(), trace::FORMAT.into());
            head.insert("version".into(), trace::VERSION.into());
            head.insert("result".into(), result);
            if let Some(step) = truncated_at {
                head.insert("truncated_at".into(), step.into());
            }
            Ok(Some(trace::to_json(&head, events)))
        }
        (TraceTo::File(path, _), Some(trace::Recorder::Stream(sink))) => {
            sink.end(&result).map_err(write_error(&path))?;
            Ok(None)
        }
        _ => unreachable!("finish_trace ends the recording start_trace began"),
    }
}

/// Runs one simulation with its trace and returns the result and the trace as JSON text
/// (format [`trace::FORMAT`], version [`trace::VERSION`]). A trace over [`trace::MAX_EVENTS`]
/// events stops there and has a `truncated_at` field (the run itself goes on to its end).
pub fn simulate_traced(config: &world::RunConfig) -> Result<(RunResult, String)> {
    let mut cfg = config.clone();
    cfg.trace = false;
    let mut w = world::World::new(&cfg)?;
    let tracing = start_trace(&mut w, &cfg, TraceTo::Memory)?;
    w.run();
    let result = result_of(&w, &cfg);
    let text = finish_trace(&mut w, tracing, &result)?.expect("an in-memory trace");
    Ok((result, text))
}

/// Runs one simulation and writes its trace, version 2 ([`trace::StreamWriter`]), to the file
/// at `path` as the run produces it: memory stays constant however long the run, and no event
/// is left out. With `live`, the file is flushed that often, so it can be read while it grows.
///
/// Errors: the set-up errors of [`world::World::new`]; [`Error::Write`] when the file cannot be
/// created or written (a missing folder, a full disk), naming it.
pub fn simulate_to_file(
    config: &world::RunConfig,
    path: &std::path::Path,
    live: Option<std::time::Duration>,
) -> Result<RunResult> {
    let mut cfg = config.clone();
    cfg.trace = false;
    let mut w = world::World::new(&cfg)?;
    let tracing = start_trace(&mut w, &cfg, TraceTo::File(path.to_path_buf(), live))?;
    w.run();
    let result = result_of(&w, &cfg);
    finish_trace(&mut w, tracing, &result)?;
    Ok(result)
}

/// The header of a trace (both versions): the layout, seed, parameters, the robots' start and
/// the cargo at the start, of a world at step 0.
fn trace_head(
    w: &world::World,
    cfg: &world::RunConfig,
) -> serde_json::Map<String, serde_json::Value> {
    let initial: Vec<serde_json::Value> = w
        .state
        .cargo_list()
        .iter()
        .map(|c| {
            let p = match c.place {
                world::Place::Shelf(p) => p,
                _ => layout::Pos::new(0, 0),
            };
            serde_json::json!({"id": c.id.0, "x": p.x, "y": p.y, "to": c.to})
        })
        .collect();
    let starts: Vec<serde_json::Value> = w
        .robots
        .iter()
        .map(|r| {
            let p = w.env.graph.cell_of(r.node);
            serde_json::json!({
                "id": r.id.0, "strategy": r.stats.strategy, "x": p.x, "y": p.y,
                "port": r.port(&w.env).map(|p| format!("{p:?}")),
                "depot": r.in_depot,
            })
        })
        .collect();
    let l = &cfg.layout;
    let map: Vec<String> = l.to_map().lines().map(str::to_string).collect();
    let head = serde_json::json!({
        "layout": {
            "name": l.name,
            "width": l.width(),
            "height": l.height(),
            "map": map,
            "destinations": l.destinations().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            "parking": l.parking().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        },
        "seed": cfg.seed,
        "params": cfg.params.to_map(),
        "robots": starts,
        "cargo": initial,
    });
    let serde_json::Value::Object(mut head) = head else {
        unreachable!("json! of an object is an object")
    };
    if cfg.orders.is_lifelong() {
        head.insert(
            "orders".into(),
            serde_json::json!({
                "model": cfg.orders.get("orders"),
                "horizon": cfg.orders.horizon,
            }),
        );
    }
    head
}
