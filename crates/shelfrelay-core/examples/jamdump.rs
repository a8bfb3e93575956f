//! Runs one configuration until it ends and, if it jammed, prints where every robot stands: the
//! map of the warehouse with each robot drawn by its task, then one line per robot (cell, task,
//! load, drop target, whether it waits). A debugging aid for the one-way family's jams.
//!
//! ```text
//! cargo run --release --example jamdump -- [--layout large-50x50] [--robots 100]
//!     [--strategy individual] [--flow one-way] (--layout: a preset, or a map/TOML file) [--avoid occupied] [--seed 1] [--jam-steps 50000]
//!     [--param NAME=VALUE ...]
//!     [--x0 0]
//! ```
//!
//! Robots on the map: `L` loaded, `p` going to pick, `r` returning to parking, `w` withdrawing,
//! `i` idle off a parking place, `o` parked, `s` stranded.

use shelfrelay_core::{
    config::Params,
    layout::{named, Layout, Pos},
    world::{RunConfig, Task, World},
};

fn arg(args: &[String], key: &str, default: &str) -> String {
    args.iter()
        .position(|a| a == key)
        .and_then(|i| args.get(i + 1))
        .map_or(default, String::as_str)
        .to_string()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = arg(&args, "--layout", "large-50x50");
    let n: usize = arg(&args, "--robots", "100").parse().expect("--robots N");
    let strategy = arg(&args, "--strategy", "individual");
    let flow = arg(&args, "--flow", "one-way");
    let x0: u32 = arg(&args, "--x0", "0").parse().expect("--x0 N");
    // A map or TOML file (a path): as drawn, or with `--flow` given over a family file.
    let layout = if name.contains('/') || name.contains('.') {
        let flow = args.iter().any(|a| a == "--flow").then_some(flow.as_str());
        Layout::from_file_with_flow(std::path::Path::new(&name), flow)
            .unwrap_or_else(|e| panic!("{e}"))
    } else {
        named::get_with_flow(&name, Some(&flow)).unwrap_or_else(|e| panic!("{e}"))
    };
    let mut params = Params::default();
    params
        .set("replan_avoid", &arg(&args, "--avoid", "occupied"))
        .unwrap();
    params
        .set("jam_steps", &arg(&args, "--jam-steps", "50000"))
        .unwrap();
    // Any other parameter: --param NAME=VALUE (repeatable).
    for (k, a) in args.iter().enumerate() {
        if a == "--param" {
            let (name, value) = args[k + 1].split_once('=').expect("--param NAME=VALUE");
            params.set(name, value).unwrap();
        }
    }
    let cfg = RunConfig {
        layout,
        strategies: vec![strategy; n],
        seed: arg(&args, "--seed", "1").parse().unwrap(),
        params,
        trace: false,
        orders: Default::default(),
    };
    let mut w = World::new(&cfg).unwrap();
    let outcome = w.run();
    println!(
        "{outcome:?} at step {}, delivered {}/{}, last progress {}",
        w.state.t,
        w.state.delivered(),
        w.state.cargo_count(),
        w.last_progress()
    );
    let l = &w.env.layout;
    let mut grid: Vec<Vec<char>> = l.to_map().lines().map(|s| s.chars().collect()).collect();
    let mut lines = Vec::new();
    for r in &w.robots {
        let p = w.env.graph.cell_of(r.node);
        let c = match (r.task, r.carrying.is_some()) {
            (_, true) => 'L',
            (Task::GotoPick(_), _) => 'p',
            (Task::ReturnToOrigin, _) => 'r',
            (Task::Withdraw, _) => 'w',
            (Task::Stranded, _) => 's',
            _ if r.is_parked(&w.env) => 'o',
            _ => 'i',
        };
        grid[p.y as usize][p.x as usize] = c;
        let to = r.carrying.map(|c| w.state.cargo(c).to);
        let dest = to.map(|d| w.env.layout.destinations()[d as usize]);
        lines.push(format!(
            "robot {:3} at ({:3},{:2}) {c} task {:?} carrying-to {:?} target {:?} waiting {} queued {} activity {:?}",
            r.id.0, p.x, p.y, r.task, dest.map(|d: Pos| (d.x, d.y)), r.drop_target, r.is_waiting(), r.queued_moves(), r.activity(&w.env)
        ));
    }
    for row in &grid {
        println!("{}", row[x0 as usize..].iter().collect::<String>());
    }
    for s in lines {
        println!("{s}");
    }
}
