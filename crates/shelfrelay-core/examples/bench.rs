//! The Rust benchmark harness (no criterion): for each case, wall time, simulated steps,
//! robot-steps per second (wall and CPU), CPU per delivered cargo, plans made (and the share answered from the path cache) and mean plan
//! time, peak memory. The same cases as
//! `shelfrelay bench` (python/shelfrelay/bench.py), without the Python layer.
//!
//! ```text
//! cargo run --release --example bench               # every case
//! cargo run --release --example bench -- --quick    # a short version
//! cargo run --release --example bench -- --json out.json
//! cargo run --release --example bench -- --only large-100x50   # the cases whose name has it
//! cargo run --release --example bench -- --trace    # each run writes a version-2 trace
//! ```
//!
//! `--trace` streams every run's trace (`trace::StreamWriter`, gzip level 2 on its own thread)
//! into a sink that discards the bytes: the `cpu s` column is then the simulating thread with the
//! trace's encoding, the compressor's thread not counted (compare with a run without `--trace`).
//!
//! CPU time is the simulating thread's own (`/proc/thread-self/schedstat`, Linux; 0 elsewhere): the
//! machines are shared, and wall time counts the other work too. The kernel updates it at scheduler
//! ticks, so it is exact to a few milliseconds: meaningful for the larger cases.
//!
//! Peak memory is the process's resident high-water mark (`VmHWM`) during the case, reset before
//! it through `/proc/self/clear_refs` (Linux); the harness itself takes about 2 MB.

use shelfrelay_core::{
    config::Params,
    layout::{map, named, params, Layout},
    result_of,
    world::{RunConfig, World},
};
use std::time::Instant;

/// One benchmark case: a layout and a list of runs on it.
struct Case {
    name: String,
    /// Which growth series this case belongs to and what it doubles, for the growth table.
    group: &'static str,
    layout: Layout,
    runs: Vec<(Vec<String>, u64)>,
    /// Parameters set over the defaults (after the group's own).
    params: Vec<(&'static str, &'static str)>,
}

/// A family layout with only every `every`-th shelf stocked (reading order), so cargo can grow
/// without the warehouse.
fn family(name: &str, tables: u32, places: u32, robots: u32, every: usize) -> Layout {
    let text = format!(
        "tables = {tables}\nplaces = {places}\ncorridor_every = 10\ndestinations = {}\nparking = {}\n",
        places.min(20),
        (2 * tables + 1).max(robots)
    );
    let full = params::parse_toml(name, "<bench>", &text).unwrap();
    let mut k = 0usize;
    let drawn: String = full
        .to_map()
        .chars()
        .map(|c| {
            if c == 'S' {
                k += 1;
                if (k - 1) % every == 0 {
                    'S'
                } else {
                    's'
                }
            } else {
                c
            }
        })
        .collect();
    let mut l = map::parse_map(name, "<bench>", &drawn).unwrap();
    l.name = name.to_string();
    l
}

fn fleet(strategy: &str, n: usize) -> Vec<String> {
    (0..n)
        .map(|i| match strategy {
            "mixed" => if i % 2 == 0 {
                "cooperative"
            } else {
                "individual"
            }
            .to_string(),
            s => s.to_string(),
        })
        .collect()
}

fn cases(quick: bool) -> Vec<Case> {
    let mut out = Vec::new();
    let seeds: u64 = if quick { 1 } else { 10 };
    // The paper grid: 2 layouts x 2 strategies x 1-5 robots x 10 seeds = 200 runs (one layout per
    // case here; the Python bench sums them into one case).
    for name in ["paper-1", "paper-2"] {
        let mut runs = Vec::new();
        for s in ["individual", "cooperative"] {
            for n in 1..=5 {
                for seed in 1..=seeds {
                    runs.push((fleet(s, n), seed));
                }
            }
        }
        out.push(Case {
            name: format!("paper-grid/{name}"),
            group: "paper",
            layout: named::get(name).unwrap(),
            runs,
            params: vec![],
        });
    }
    for s in ["individual", "cooperative"] {
        out.push(Case {
            name: format!("paper-1/{s}/4"),
            group: "paper",
            layout: named::get("paper-1").unwrap(),
            runs: vec![(fleet(s, 4), 1)],
            params: vec![],
        });
    }
    // Growth: a base warehouse, then cells, robots and cargo each doubled in turn.
    let (t, p, r) = if quick { (10, 10, 5) } else { (20, 20, 10) };
    for s in ["individual", "cooperative"] {
        for (what, tables, robots, every) in [
            ("base", t, r, 2),
            ("cells x2", 2 * t, r, 4),
            ("robots x2", t, 2 * r, 2),
            ("cargo x2", t, r, 1),
        ] {
            let name = format!("grow/{s}/{what}");
            let layout = family(&name, tables, p, robots as u32, every);
            out.push(Case {
                name,
                group: "growth",
                layout,
                runs: vec![(fleet(s, robots), 1)],
                params: vec![],
            });
        }
    }
    // Large presets.
    let large: &[(&str, usize)] = if quick {
        &[("large-20x20", 20)]
    } else {
        &[
            ("large-20x20", 20),
            ("large-50x50", 50),
            ("large-100x50", 50),
            ("large-100x50", 100),
        ]
    };
    for &(name, robots) in large {
        for s in ["individual", "cooperative", "mixed"] {
            if s == "mixed" && robots != 100 && !quick {
                continue;
            }
            out.push(Case {
                name: format!("{name}/{s}/{robots}"),
                group: "large",
                layout: named::get(name).unwrap(),
                runs: vec![(fleet(s, robots), 1)],
                params: vec![],
            });
        }
    }
    if !quick {
        out.extend(scale_cases());
    }
    out
}

/// The scale cases (issue 25), with the defaults: 200 individual robots on large-100x50 (two-way
/// and one-way), and
/// 1,000 robots of each strategy on a one-way family of 500 tables x 20 places with 200
/// destinations along the bottom, its first 3,000 steps and its whole run (as `shelfrelay bench`).
fn scale_cases() -> Vec<Case> {
    let mut out = vec![Case {
        name: "large-100x50/individual/200/defaults".into(),
        group: "scale",
        layout: named::get("large-100x50").unwrap(),
        runs: vec![(fleet("individual", 200), 1)],
        params: vec![],
    }];
    // Issue 25's case: the same on the one-way reading of the layout.
    out.push(Case {
        name: "large-100x50/one-way/individual/200".into(),
        group: "scale",
        layout: named::get_with_flow("large-100x50", Some("one-way")).unwrap(),
        runs: vec![(fleet("individual", 200), 1)],
        params: vec![],
    });
    let text = "tables = 500\nplaces = 20\ncorridor_every = 10\ndestinations = 200\nparking = 1001\nflow = \"one-way\"\ndestination_side = \"bottom\"\n";
    let docks = params::parse_toml("docks-500x20", "<bench>", text).unwrap();
    for (suffix, limit) in [("/3000-steps", Some("3000")), ("", None)] {
        for s in ["individual", "cooperative"] {
            out.push(Case {
                name: format!("docks-500x20/{s}/1000{suffix}"),
                group: "scale",
                layout: docks.clone(),
                runs: vec![(fleet(s, 1000), 1)],
                params: limit.map(|l| vec![("max_steps", l)]).unwrap_or_default(),
            });
        }
    }
    out
}

fn status_kb(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Seconds of CPU this thread has run (the first field of `/proc/thread-self/schedstat`, in ns).
fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .map_or(0.0, |ns| ns as f64 / 1e9)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let traced = args.iter().any(|a| a == "--trace");
    let json_out = args
        .iter()
        .position(|a| a == "--json")
        .and_then(|i| args.get(i + 1).cloned());
    let mut rows = Vec::new();
    println!(
        "{:<38} {:>5} {:>9} {:>9} {:>11} {:>13} {:>11} {:>9} {:>6} {:>10} {:>8} {:>12} {:>12} {:>8}",
        "case",
        "runs",
        "wall s",
        "cpu s",
        "steps",
        "robot-steps",
        "M r-steps/s",
        "plans",
        "hits%",
        "plan us",
        "peak MB",
        "M r-st/cpu-s",
        "cpu ms/cargo",
        "finished"
    );
    // `--only TEXT`: the cases whose name contains TEXT.
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1).cloned());
    let wanted = |c: &Case| only.as_ref().is_none_or(|o| c.name.contains(o.as_str()));
    for case in cases(quick).into_iter().filter(wanted) {
        let _ = std::fs::write("/proc/self/clear_refs", "5");
        let rss0 = status_kb("VmRSS:").unwrap_or(0);
        let (mut steps, mut rsteps, mut plans, mut nodes, mut plan_ns, mut finished) =
            (0u64, 0u64, 0u64, 0u64, 0u64, 0usize);
        let mut delivered = 0u64;
        let mut hits = 0u64;
        let t0 = Instant::now();
        let c0 = thread_cpu_s();
        // What each run leaves for the next on this layout (`World::into_carry`): the same runs.
        let mut carry = None;
        for (strategies, seed) in &case.runs {
            let n = strategies.len() as u64;
            let mut params = Params::default();
            if case.group == "large" {
                // Crowds of individual robots gridlock under the default replan_avoid=occupied
                // (docs/model.md); the large cases measure the reading that lets them flow.
                params.set("replan_avoid", "blocked").unwrap();
            }
            for (k, v) in &case.params {
                params.set(k, v).unwrap();
            }
            let cfg = RunConfig {
                layout: case.layout.clone(),
                strategies: strategies.clone(),
                seed: *seed,
                params,
                trace: false,
                orders: Default::default(),
            };
            let mut w = World::with_carry(&cfg, carry.take()).unwrap();
            w.set_plan_timing(true);
            if traced {
                let head = serde_json::Map::new();
                let sink = shelfrelay_core::trace::StreamWriter::new(std::io::sink(), &head)
                    .expect("the trace thread starts");
                w.stream_trace(Box::new(sink));
            }
            w.run();
            if let Some(shelfrelay_core::trace::Recorder::Stream(sink)) = w.take_trace() {
                sink.end(&serde_json::Value::Null)
                    .expect("a sink does not fail");
            }
            let r = result_of(&w, &cfg);
            steps += r.steps;
            rsteps += r.steps * n;
            plans += r.plans;
            nodes += r.plan_nodes;
            plan_ns += w.plan_time_ns();
            hits += w.path_cache_hits();
            finished += r.finished as usize;
            delivered += r.delivered as u64;
            carry = Some(w.into_carry());
        }
        let wall = t0.elapsed().as_secs_f64();
        let cpu = thread_cpu_s() - c0;
        let peak_mb = status_kb("VmHWM:").unwrap_or(0) as f64 / 1024.0;
        let delta_mb = status_kb("VmHWM:").unwrap_or(0).saturating_sub(rss0) as f64 / 1024.0;
        let mean_us = plan_ns as f64 / plans.max(1) as f64 / 1e3;
        println!(
            "{:<38} {:>5} {:>9.3} {:>9.3} {:>11} {:>13} {:>11.2} {:>9} {:>6.1} {:>10.2} {:>8.1} {:>12.2} {:>12.3} {:>4}/{:<3}",
            case.name,
            case.runs.len(),
            wall,
            cpu,
            steps,
            rsteps,
            rsteps as f64 / wall / 1e6,
            plans,
            100.0 * hits as f64 / plans.max(1) as f64,
            mean_us,
            peak_mb,
            rsteps as f64 / cpu.max(1e-9) / 1e6,
            1e3 * cpu / delivered.max(1) as f64,
            finished,
            case.runs.len()
        );
        rows.push(serde_json::json!({
            "case": case.name, "group": case.group, "runs": case.runs.len(),
            "cells": case.layout.len(), "cargo": case.layout.shelves().iter().filter(|&&p| case.layout.cell(p) == (shelfrelay_core::layout::Cell::Shelf { stocked: true })).count(),
            "robots": case.runs[0].0.len(),
            "wall_s": wall, "cpu_s": cpu, "steps": steps, "robot_steps": rsteps, "robot_steps_per_s": rsteps as f64 / wall,
            "plans": plans, "path_cache_hits": hits, "plan_nodes": nodes, "mean_plan_us": mean_us, "plan_time_share": plan_ns as f64 / 1e9 / wall,
            "peak_mb": peak_mb, "peak_delta_mb": delta_mb, "finished": finished,
            "delivered": delivered, "robot_steps_per_cpu_s": rsteps as f64 / cpu.max(1e-9), "cpu_ms_per_cargo": 1e3 * cpu / delivered.max(1) as f64,
        }));
    }
    if let Some(path) = json_out {
        let doc = serde_json::json!({"tool": "shelfrelay-core examples/bench", "quick": quick, "cases": rows});
        std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
        println!("written {path}");
    }
}
