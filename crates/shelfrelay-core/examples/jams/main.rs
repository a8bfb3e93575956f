//! The random-layout jam sweep (issue 10, W2): random small warehouse maps, every one the layout
//! checker accepts run with 1-4 robots and each strategy (individual, cooperative, and a mixed
//! fleet `individual,cooperative,...` from 2 robots), the default parameters but a small jam
//! window; every run that ends as a jam or on the step budget is classified from its end state.
//!
//! ```text
//! cargo run --release --example jams -- --layouts 7000 --seed 1 [--threads 2] [--jam-steps 5000]
//!     [--max-steps 100000] [--confirm 50000] [--show N] [--write DIR] [--param NAME=VALUE ...]
//! ```
//!
//! **Maps.** A member of the paper's family drawn as text (1-5 tables of 1-7 places, alleys with a
//! turntable at each corridor, a destination column on the right, parking on the bottom corridor;
//! sometimes a middle cross-corridor), then 0-4 random edits: a track cell walled off, the top
//! corridor removed (dead-end alleys), a turntable made a plain track, a cell made a shelf, an
//! empty shelf, a destination or a wall, a track made a parking place. At most 12 x 9 cells. Maps the
//! checker refuses are drawn again; every accepted map counts.
//!
//! **Runs.** `Params::default()` (each `--param NAME=VALUE` set over it, to sweep a reading) with
//! `jam_steps` (default 5,000) and `max_steps` (default 100,000); seeds derived from `--seed`, the
//! map's number, the robot count and the strategy, and printed, so every run is reproduced by
//! `shelfrelay run --layout MAP.txt --robots N --strategy S --seed X --param jam_steps=5000
//! --param max_steps=100000` (plus the sweep's `--param`s) (or with the defaults: the jam window
//! does not change what the robots do, only when the run is stopped). The world's invariants are
//! checked after every step; a panic or a broken invariant is reported and counted.
//!
//! **Classes.** A run that did not finish is run again, recording its trace, to the same end, and
//! its end state is read through the world's public state (robots' cells, tasks, cargo, drop
//! targets; the cell each robot last waited for, from the trace's `wait` events) and the events of
//! its last `WINDOW` (1,000) steps. "A waits for B": A's last wait, in the last 100 steps, was for
//! the cell B is on now. A robot "without work" carries nothing and is idle, parked, stranded or
//! returning to parking. The first class that fits, in this order:
//! - `give-way-loop`: the step budget ended the run with no pick or drop in the last window: the
//!   only "progress" the jam check saw was robots parking again after giving way, over and over;
//! - `budget`: the step budget ended a run that still picks and drops (cargo moved back and forth);
//! - `idle-chain`: a working robot waits for a robot without work that did not give way because
//!   another robot without work stands beside it (parked robots in a line);
//! - `idle-boxed`: a working robot waits for a robot without work that did not give way, with no
//!   other idle robot beside it (its only way off is the working robot's cell or target);
//! - `head-on`: two robots each wait for the other's cell (two working robots meeting on a
//!   single track);
//! - `ring`: a cycle of three or more robots, each waiting for the next one's cell;
//! - `dead-end`: a robot waits for a cell of a dead end (track cells that lead on to at most one
//!   junction) that robots fill;
//! - `livelock`: none of these, but some robot entered at least 3 different cells in the last
//!   window (robots keep moving and withdrawing, no pick or drop);
//! - `other`: none of these; `failure`: a panic or a broken invariant.
//!
//! **Could a rule resolve it?** For every unfinished run a breadth-first search over the robots'
//! cells (one robot at a time moves to a free neighbouring track it can drive to; turns are free)
//! asks whether any movement from the end state leads to progress: `gridlock` when none does (no
//! rule of motion can resolve that state on that map: a true gridlock), `own-way` when the working
//! robots can reach their own targets once the others move out of the way (a rule of who gives
//! way resolves it), `handover` when only a robot that has no work now could make progress (the
//! work, or the reserved alley, must change hands). With `--confirm N` (default 50,000) every jam
//! is continued until N steps without progress (the command line's default jam window): `resolves`
//! counts the jams that made progress again later.
//!
//! **Output.** Counts per class, per strategy and per robot count; for each class the smallest
//! example (fewest cells, then fewest robots) with its map, its end state (robots drawn as digits
//! `0`-`9`, letters `a`-`j` when carrying) and the reproduction command. `--show N` prints up to N
//! examples per class; `--write DIR` writes each class's smallest map to `DIR/CLASS.txt`.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use shelfrelay_core::config::Params;
use shelfrelay_core::layout::{map, Cell, Layout, Pos};
use shelfrelay_core::trace::Event;
use shelfrelay_core::world::{RunConfig, Task, World};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

// The map generator, shared with the fuzz test (tests/fuzz_layouts.rs).
#[path = "../../tests/random_map/mod.rs"]
mod random_map;
use random_map::random_map;
mod classify;
use classify::{classify, draw, progress_reachable};

/// Steps at the end of a run whose events are read to classify it.
const WINDOW: u64 = 1_000;

const CLASSES: &[&str] = &[
    "give-way-loop",
    "budget",
    "idle-chain",
    "idle-boxed",
    "head-on",
    "ring",
    "dead-end",
    "livelock",
    "other",
    "failure",
];

struct Args {
    layouts: usize,
    seed: u64,
    threads: usize,
    jam_steps: u64,
    max_steps: u64,
    confirm: u64,
    show: usize,
    write: Option<String>,
    /// `--param NAME=VALUE` settings applied over the defaults (checked when read).
    params: Vec<(String, String)>,
}

fn parse_args() -> Args {
    let mut a = Args {
        layouts: 7000,
        seed: 1,
        threads: 1,
        jam_steps: 5_000,
        max_steps: 100_000,
        confirm: 50_000,
        show: 1,
        write: None,
        params: Vec::new(),
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < argv.len() {
        let v = argv.get(i + 1).cloned().unwrap_or_else(|| {
            eprintln!("jams: error: {} needs a value", argv[i]);
            std::process::exit(2)
        });
        let num = |v: &str| -> u64 {
            v.parse().unwrap_or_else(|_| {
                eprintln!("jams: error: {} takes a whole number, not {v:?}", argv[i]);
                std::process::exit(2)
            })
        };
        match argv[i].as_str() {
            "--layouts" => a.layouts = num(&v) as usize,
            "--seed" => a.seed = num(&v),
            "--threads" => a.threads = (num(&v) as usize).max(1),
            "--jam-steps" => a.jam_steps = num(&v),
            "--max-steps" => a.max_steps = num(&v),
            "--confirm" => a.confirm = num(&v),
            "--show" => a.show = num(&v) as usize,
            "--write" => a.write = Some(v),
            "--param" => {
                let (name, value) = v.split_once('=').unwrap_or_else(|| {
                    eprintln!("jams: error: --param takes NAME=VALUE, not {v:?}");
                    std::process::exit(2)
                });
                if let Err(e) = Params::default().set(name, value) {
                    eprintln!("jams: error: {e}");
                    std::process::exit(2)
                }
                a.params.push((name.to_string(), value.to_string()));
            }
            other => {
                eprintln!("jams: error: unknown option {other}; see the opening comment of examples/jams/main.rs");
                std::process::exit(2)
            }
        }
        i += 2;
    }
    a
}

/// The strategies of a fleet of `n` robots under strategy name `s` (`mixed`: alternating).
fn fleet(s: &str, n: usize) -> Vec<String> {
    (0..n)
        .map(|i| match s {
            "mixed" => ["individual", "cooperative"][i % 2].to_string(),
            other => other.to_string(),
        })
        .collect()
}

/// The `--strategy` argument of the command line for this fleet.
fn strategy_arg(s: &str, n: usize) -> String {
    fleet(s, n).join(",")
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// How a run ended.
#[derive(Clone, Copy, PartialEq, Eq)]
enum End {
    Finished,
    Jam,
    Budget,
}

/// Runs to the end (done, jam or budget), checking the invariants after every step.
fn run(cfg: &RunConfig) -> Result<(World, End), String> {
    let mut w = World::new(cfg).map_err(|e| format!("set-up refused a checked layout: {e}"))?;
    while !w.is_done() && !w.is_jammed() && w.state.t < cfg.params.max_steps {
        w.step();
        w.check_invariants()
            .map_err(|e| format!("step {}: {e}", w.state.t))?;
    }
    let end = if w.is_done() {
        End::Finished
    } else if w.is_jammed() {
        End::Jam
    } else {
        End::Budget
    };
    Ok((w, end))
}

/// One unfinished run, classified.
#[derive(Clone)]
struct Case {
    class: &'static str,
    layout_no: usize,
    map: String,
    cells: usize,
    strategy: &'static str,
    robots: usize,
    seed: u64,
    steps: u64,
    delivered: usize,
    cargo: usize,
    /// With `--confirm`: progress came again after the jam window (a slow run, not a jam).
    resolves: bool,
    /// Whether some movement from the end state leads to progress (`None`: not decided).
    movable: Option<bool>,
    /// Whether the working robots can reach their own targets (asked only when `movable`).
    own: Option<bool>,
    detail: String,
}

/// Runs one fleet on one map; `None` when it finished.
fn one(
    layout: &Layout,
    no: usize,
    text: &str,
    s: &'static str,
    n: usize,
    seed: u64,
    a: &Args,
) -> Option<Case> {
    let mut params = Params::default();
    for (name, value) in &a.params {
        params.set(name, value).expect("checked when read");
    }
    params.jam_steps = a.jam_steps;
    params.max_steps = a.max_steps;
    let mut cfg = RunConfig {
        layout: layout.clone(),
        strategies: fleet(s, n),
        seed,
        params,
        trace: false,
        orders: Default::default(),
    };
    let case = |class, detail: String, w: Option<&World>| Case {
        class,
        layout_no: no,
        map: text.to_string(),
        cells: layout.len(),
        strategy: s,
        robots: n,
        seed,
        steps: w.map_or(0, |w| w.state.t),
        delivered: w.map_or(0, |w| w.state.delivered()),
        cargo: w.map_or(0, |w| w.state.cargo_count()),
        resolves: false,
        movable: None,
        own: None,
        detail,
    };
    let first = catch_unwind(AssertUnwindSafe(|| run(&cfg)));
    let (w, end) = match first {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => return Some(case("failure", e, None)),
        Err(_) => return Some(case("failure", "panic".into(), None)),
    };
    if end == End::Finished {
        return None;
    }
    drop(w);
    cfg.trace = true;
    let (w, end2) = run(&cfg).expect("the same run again");
    assert!(end2 == end, "a run is a pure function of its configuration");
    let (class, detail) = classify(&w, end);
    let mut c = case(class, format!("{}{detail}", draw(&w)), Some(&w));
    c.movable = progress_reachable(&w, 2_000_000, false);
    if c.movable == Some(true) {
        c.own = progress_reachable(&w, 2_000_000, true);
    }
    if end == End::Jam && a.confirm > a.jam_steps {
        // Go on to the longer window: does progress come again?
        let mut w = w;
        let since = w.last_progress();
        while w.state.t - w.last_progress() < a.confirm
            && !w.is_done()
            && w.last_progress() == since
        {
            w.step();
        }
        c.resolves = w.last_progress() != since || w.is_done();
    }
    Some(c)
}

fn main() {
    let a = parse_args();
    let t0 = Instant::now();
    // Draw the maps first (one RNG, so the set of maps does not depend on --threads).
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let mut maps: Vec<(String, Layout)> = Vec::new();
    let mut drawn = 0usize;
    while maps.len() < a.layouts {
        drawn += 1;
        let text = random_map(&mut rng);
        if let Ok(l) = map::parse_map("random", "<random>", &text) {
            maps.push((text, l));
        }
    }
    let mut jobs: Vec<(usize, &'static str, usize)> = Vec::new();
    for (no, (_, l)) in maps.iter().enumerate() {
        for n in 1..=l.parking().len().min(4) {
            for s in ["individual", "cooperative", "mixed"] {
                if s == "mixed" && n == 1 {
                    continue;
                }
                jobs.push((no, s, n));
            }
        }
    }
    let seed_of = |no: usize, s: &str, n: usize| {
        let k = ["individual", "cooperative", "mixed"]
            .iter()
            .position(|&x| x == s)
            .unwrap() as u64;
        splitmix(a.seed ^ splitmix(no as u64 * 16 + n as u64 * 4 + k)) >> 1
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..a.threads {
            sc.spawn(|| loop {
                let j = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&(no, s, n)) = jobs.get(j) else {
                    break;
                };
                let (text, l) = &maps[no];
                if let Some(c) = one(l, no, text, s, n, seed_of(no, s, n), &a) {
                    results.lock().unwrap().push((j, c));
                }
            });
        }
    });
    let mut cases = results.into_inner().unwrap();
    cases.sort_by_key(|(j, _)| *j);
    let cases: Vec<Case> = cases.into_iter().map(|(_, c)| c).collect();
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "jams: seed {}, {} maps accepted of {drawn} drawn, {} runs (jam_steps {}, max_steps {}), {} did not finish, {:.1} s",
        a.seed,
        maps.len(),
        jobs.len(),
        a.jam_steps,
        a.max_steps,
        cases.len(),
        secs
    );
    // Runs per strategy and robot count, for the rates.
    let mut runs: BTreeMap<(&str, usize), usize> = BTreeMap::new();
    for &(_, s, n) in &jobs {
        *runs.entry((s, n)).or_default() += 1;
    }
    println!(
        "\nruns per fleet: {}",
        runs.iter()
            .map(|((s, n), k)| format!("{s}x{n} {k}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "\n{:<13} {:>5} {:>8} {:>8} {:>8} {:>8} {:>7}  per fleet (strategy x robots)",
        "class", "runs", "resolves", "own-way", "handover", "gridlock", "unknown"
    );
    for &class in CLASSES {
        let of: Vec<&Case> = cases.iter().filter(|c| c.class == class).collect();
        if of.is_empty() {
            continue;
        }
        let mut per: BTreeMap<(&str, usize), usize> = BTreeMap::new();
        for c in &of {
            *per.entry((c.strategy, c.robots)).or_default() += 1;
        }
        println!(
            "{:<13} {:>5} {:>8} {:>8} {:>8} {:>8} {:>7}  {}",
            class,
            of.len(),
            of.iter().filter(|c| c.resolves).count(),
            of.iter()
                .filter(|c| c.movable == Some(true) && c.own == Some(true))
                .count(),
            of.iter()
                .filter(|c| c.movable == Some(true) && c.own == Some(false))
                .count(),
            of.iter().filter(|c| c.movable == Some(false)).count(),
            of.iter()
                .filter(|c| c.movable.is_none() || (c.movable == Some(true) && c.own.is_none()))
                .count(),
            per.iter()
                .map(|((s, n), k)| format!("{s}x{n} {k}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let maps_with = |class: &str| {
        let mut v: Vec<usize> = cases
            .iter()
            .filter(|c| c.class == class)
            .map(|c| c.layout_no)
            .collect();
        v.dedup();
        v.len()
    };
    println!("\nmaps with an unfinished run: {}", {
        let mut v: Vec<usize> = cases.iter().map(|c| c.layout_no).collect();
        v.sort();
        v.dedup();
        v.len()
    });
    for &class in CLASSES {
        let mut of: Vec<&Case> = cases.iter().filter(|c| c.class == class).collect();
        if of.is_empty() {
            continue;
        }
        of.sort_by_key(|c| (c.resolves, c.cells, c.robots, c.layout_no));
        println!(
            "\n== {class}: {} runs on {} maps",
            of.len(),
            maps_with(class)
        );
        // The smallest examples, then the smallest true gridlock (if it is not among them).
        let mut shown: Vec<&Case> = of.iter().take(a.show).copied().collect();
        if let Some(g) = of.iter().find(|c| c.movable == Some(false)) {
            if !shown.iter().any(|c| std::ptr::eq(*c, *g)) {
                shown.push(g);
            }
        }
        for c in shown {
            println!(
                "-- map {} ({} cells), {} x {}, seed {}: {} at step {}, {} of {} delivered{}; {}",
                c.layout_no,
                c.cells,
                c.strategy,
                c.robots,
                c.seed,
                if c.class == "budget" {
                    "step budget"
                } else {
                    "jam"
                },
                c.steps,
                c.delivered,
                c.cargo,
                if c.resolves {
                    " (progress again later)"
                } else {
                    ""
                },
                match (c.movable, c.own) {
                    (Some(true), Some(true)) =>
                        "own-way: the working robots can reach their own targets if the others move",
                    (Some(true), Some(false)) =>
                        "handover: only a robot without work could make progress",
                    (Some(true), None) => "movable (own targets not decided)",
                    (Some(false), _) => "gridlock: no movement leads to progress",
                    (None, _) => "not decided",
                }
            );
            print!("{}", c.map);
            println!(
                "shelfrelay run --layout {class}.txt --robots {} --strategy {} --seed {} --param jam_steps={} --param max_steps={}",
                c.robots,
                strategy_arg(c.strategy, c.robots),
                c.seed,
                a.jam_steps,
                a.max_steps
            );
            println!("end state:\n{}", c.detail);
        }
        if let Some(dir) = &a.write {
            std::fs::create_dir_all(dir).expect("create --write directory");
            std::fs::write(format!("{dir}/{class}.txt"), &of[0].map).expect("write map");
        }
    }
}
