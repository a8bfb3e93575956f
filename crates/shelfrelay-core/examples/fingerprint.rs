//! Prints the full result (JSON) of a fixed set of runs, one line each, so that a change meant to
//! be behaviour-preserving can be checked by diffing the output before and after:
//!
//! ```text
//! cargo run --release --example fingerprint > before.txt   # ... change ...
//! cargo run --release --example fingerprint > after.txt && diff before.txt after.txt
//! ```
//!
//! The set: the paper grid (2 layouts x 2 strategies x 1-5 robots x 10 seeds), mixed fleets,
//! parameter variants, traced runs (the whole event trace), family layouts up to 30 x 20, and
//! the strategies beyond the paper (`relay`, `adaptive`) on the paper's layouts and a family.

use shelfrelay_core::{
    config::Params,
    layout::{named, params::parse_toml, Layout},
    simulate, simulate_traced,
    world::RunConfig,
};

fn run(layout: &Layout, strategies: Vec<String>, seed: u64, params: Params, traced: bool) {
    let cfg = RunConfig {
        layout: layout.clone(),
        strategies,
        seed,
        params,
        trace: false,
        orders: Default::default(),
    };
    if traced {
        let (_, t) = simulate_traced(&cfg).unwrap();
        println!("{t}");
    } else {
        let r = simulate(&cfg).unwrap();
        println!("{}", serde_json::to_string(&r).unwrap());
    }
}

fn fleet(kind: &str, n: usize) -> Vec<String> {
    (0..n)
        .map(|i| match kind {
            "mixed" => if i % 2 == 0 {
                "cooperative"
            } else {
                "individual"
            }
            .to_string(),
            "mixed2" => if i % 3 == 0 {
                "individual"
            } else {
                "cooperative"
            }
            .to_string(),
            s => s.to_string(),
        })
        .collect()
}

fn main() {
    let d = Params::default();
    for name in ["paper-1", "paper-2"] {
        let l = named::get(name).unwrap();
        for s in ["individual", "cooperative"] {
            for n in 1..=5 {
                for seed in 1..=10 {
                    run(&l, fleet(s, n), seed, d, false);
                }
            }
        }
    }
    for name in ["paper-1", "paper-2", "figure-4"] {
        let l = named::get(name).unwrap();
        for s in ["mixed", "mixed2"] {
            for n in 1..=6.min(l.parking().len()) {
                for seed in 1..=3 {
                    run(&l, fleet(s, n), seed, d, false);
                }
            }
        }
        for (k, v) in [
            ("after_wait", "replan"),
            ("coop_pick", "nearest"),
            ("gt", "7"),
            ("withdraw_after", "0"),
            ("gs", "3"),
        ] {
            let mut p = d;
            p.set(k, v).unwrap();
            for s in ["individual", "cooperative", "mixed"] {
                for seed in 1..=3 {
                    run(&l, fleet(s, 4), seed, p, false);
                }
            }
        }
        for s in ["individual", "cooperative", "mixed"] {
            run(&l, fleet(s, 3), 5, d, true);
        }
    }
    for (t, pl, k, dest, n) in [
        (10, 10, 5, 8, 8),
        (6, 30, 10, 20, 5),
        (30, 20, 10, 15, 40),
        (20, 20, 10, 20, 20),
    ] {
        let text = format!("tables = {t}\nplaces = {pl}\ncorridor_every = {k}\ndestinations = {dest}\nparking = {}\n", 2 * t + 1);
        let l = parse_toml("family", "<fingerprint>", &text).unwrap();
        for s in ["individual", "cooperative", "mixed"] {
            for seed in 1..=2 {
                run(&l, fleet(s, n), seed, d, false);
            }
        }
    }
    // The strategies beyond the paper (appended last, so the lines above keep their places).
    for name in ["paper-1", "paper-2", "figure-4"] {
        let l = named::get(name).unwrap();
        for s in ["relay", "adaptive"] {
            for n in 1..=5.min(l.parking().len()) {
                for seed in 1..=3 {
                    run(&l, fleet(s, n), seed, d, false);
                }
            }
            run(&l, fleet(s, 3), 5, d, true);
        }
    }
    let text = "tables = 20\nplaces = 20\ncorridor_every = 10\ndestinations = 20\nparking = 41\n";
    let l = parse_toml("family", "<fingerprint>", text).unwrap();
    for s in ["relay", "adaptive"] {
        for n in [5, 20] {
            run(&l, fleet(s, n), 1, d, false);
        }
    }
}
