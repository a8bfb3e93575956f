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
    let cargo = w.state.cargo_list().len();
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

/// Runs one simulation with its trace and returns the result and the trace as JSON text
/// (format [`trace::FORMAT`], version [`trace::VERSION`]). A trace over [`trace::MAX_EVENTS`]
/// events stops there and has a `truncated_at` field (the run itself goes on to its end).
pub fn simulate_traced(config: &world::RunConfig) -> Result<(RunResult, String)> {
    let mut cfg = config.clone();
    cfg.trace = true;
    let mut w = world::World::new(&cfg)?;
    let mut head = trace_head(&w, &cfg);
    w.run();
    let result = result_of(&w, &cfg);
    let (events, truncated_at) = trace::split_truncated(w.events());
    head.insert("format".into(), trace::FORMAT.into());
    head.insert("version".into(), trace::VERSION.into());
    head.insert(
        "result".into(),
        serde_json::to_value(&result).expect("a result is plain data"),
    );
    if let Some(step) = truncated_at {
        head.insert("truncated_at".into(), step.into());
    }
    Ok((result, trace::to_json(&head, events)))
}

/// Runs one simulation and writes its trace, version 2 ([`trace::StreamWriter`]), to the file
/// at `path` as the run produces it: memory stays constant however long the run, and no event
/// is left out. With `live`, the file is flushed that often, so it can be read while it grows.
///
/// Errors: the set-up errors of [`world::World::new`]; [`Error::Io`] when the file cannot be
/// created or written (a missing folder, a full disk): [`Error::Write`], naming it.
pub fn simulate_to_file(
    config: &world::RunConfig,
    path: &std::path::Path,
    live: Option<std::time::Duration>,
) -> Result<RunResult> {
    let io_error = |e: std::io::Error| Error::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut cfg = config.clone();
    cfg.trace = false;
    let mut w = world::World::new(&cfg)?;
    let head = trace_head(&w, &cfg);
    let file = std::fs::File::create(path).map_err(io_error)?;
    let mut writer =
        trace::StreamWriter::new(std::io::BufWriter::with_capacity(1 << 16, file), &head)
            .map_err(io_error)?;
    if let Some(every) = live {
        writer = writer.live(every);
    }
    w.stream_trace(Box::new(writer));
    w.run();
    let result = result_of(&w, &cfg);
    if let Some(trace::Recorder::Stream(sink)) = w.take_trace() {
        sink.end(&serde_json::to_value(&result).expect("a result is plain data"))
            .map_err(io_error)?;
    }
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
