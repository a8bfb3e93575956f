//! A fuzz harness for the layout parsers and checker, and for the simulation of whatever they
//! accept: mutations of the committed corpus (`tests/corpus/`) and arbitrary bytes. No input may
//! panic, hang or allocate without bound; every accepted layout must simulate with the world's
//! invariants holding at every step and end (finished, step budget or jam).
//!
//! Deterministic: a fixed seed and iteration count (`SHELFRELAY_FUZZ_ITERS`, default 2000), so CI
//! runs it in bounded time; set a larger count to fuzz longer, `SHELFRELAY_FUZZ_SEED` to explore
//! other inputs. A failing input is written to `target/fuzz-failures/`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shelfrelay_core::config::Params;
use shelfrelay_core::layout::{map, params, Layout};
use shelfrelay_core::world::{RunConfig, World};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

mod random_map;

const LEGEND: &[u8] = b"-|+SsDP. \n#";

fn corpus() -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().to_string(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

fn mutate(rng: &mut ChaCha8Rng, input: &[u8]) -> Vec<u8> {
    let mut v = input.to_vec();
    for _ in 0..rng.random_range(1..=6) {
        let len = v.len().max(1);
        match rng.random_range(0..8) {
            // Replace a byte by a legend character (a near-valid map).
            0 | 1 => {
                let i = rng.random_range(0..len).min(v.len().saturating_sub(1));
                if !v.is_empty() {
                    v[i] = LEGEND[rng.random_range(0..LEGEND.len())];
                }
            }
            // Insert a legend character.
            2 => {
                let i = rng.random_range(0..=v.len());
                v.insert(i, LEGEND[rng.random_range(0..LEGEND.len())]);
            }
            // Delete a span.
            3 => {
                if !v.is_empty() {
                    let i = rng.random_range(0..v.len());
                    let n = rng.random_range(1..=8).min(v.len() - i);
                    v.drain(i..i + n);
                }
            }
            // Duplicate a line.
            4 => {
                let lines: Vec<&[u8]> = v.split(|&b| b == b'\n').collect();
                let k = rng.random_range(0..lines.len());
                let mut out = Vec::new();
                for (j, l) in lines.iter().enumerate() {
                    out.extend_from_slice(l);
                    out.push(b'\n');
                    if j == k {
                        out.extend_from_slice(l);
                        out.push(b'\n');
                    }
                }
                v = out;
            }
            // An arbitrary byte.
            5 => {
                let i = rng.random_range(0..=v.len());
                v.insert(i, rng.random());
            }
            // Truncate.
            6 => {
                let n = rng.random_range(0..=v.len());
                v.truncate(n);
            }
            // Change a number (TOML files): digits grow or vanish.
            _ => {
                if let Some(i) = v.iter().position(|b| b.is_ascii_digit()) {
                    let digits: &[u8] =
                        [&b"0"[..], b"1", b"99999", b"-3", b"4000", b"x"][rng.random_range(0..6)];
                    v.splice(i..i + 1, digits.iter().copied());
                }
            }
        }
    }
    v
}

fn parse_both(name: &str, bytes: &[u8]) -> Vec<Layout> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = Vec::new();
    if let Ok(l) = map::parse_map(name, name, &text) {
        out.push(l);
    }
    if let Ok(l) = params::parse_toml(name, name, &text) {
        out.push(l);
    }
    out
}

fn simulate_checked(layout: &Layout, seed: u64) -> Result<(), String> {
    let robots = layout.parking().len().min(1 + (seed % 3) as usize);
    let strategies = (0..robots)
        .map(|i| {
            if (seed as usize + i) % 2 == 0 {
                "individual"
            } else {
                "cooperative"
            }
            .to_string()
        })
        .collect();
    let mut params = Params::default();
    params.max_steps = 30_000;
    params.jam_steps = 3_000;
    let cfg = RunConfig {
        layout: layout.clone(),
        strategies,
        seed,
        params,
        trace: false,
        orders: Default::default(),
    };
    run_checked(&cfg).map(|_| ())
}

/// Runs `cfg` to its end (done, jam or budget), checking the world's invariants after every step.
fn run_checked(cfg: &RunConfig) -> Result<World, String> {
    let mut w = World::new(cfg).map_err(|e| format!("set-up refused a checked layout: {e}"))?;
    while !w.is_done() && !w.is_jammed() && w.state.t < cfg.params.max_steps {
        w.step();
        w.check_invariants()
            .map_err(|e| format!("step {}: {e}", w.state.t))?;
    }
    Ok(w)
}

#[test]
fn layouts_never_panic_and_accepted_ones_simulate() {
    let iters: usize = std::env::var("SHELFRELAY_FUZZ_ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let seed: u64 = std::env::var("SHELFRELAY_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261212);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let corpus = corpus();
    assert!(corpus.len() >= 8, "the committed corpus is there");
    let (mut accepted, mut simulated) = (0usize, 0usize);
    for i in 0..iters {
        let input = if i % 10 == 9 {
            // Arbitrary bytes now and then.
            (0..rng.random_range(0..200))
                .map(|_| rng.random::<u8>())
                .collect()
        } else {
            let (_, base) = &corpus[rng.random_range(0..corpus.len())];
            mutate(&mut rng, base)
        };
        let run_seed: u64 = rng.random();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let layouts = parse_both("fuzz", &input);
            let mut sims = 0;
            for l in &layouts {
                if l.len() <= 4_000 {
                    simulate_checked(l, run_seed)?;
                    sims += 1;
                }
            }
            Ok::<_, String>((layouts.len(), sims))
        }));
        let failure = match outcome {
            Ok(Ok((a, s))) => {
                accepted += a;
                simulated += s;
                None
            }
            Ok(Err(e)) => Some(e),
            Err(_) => Some("panic".to_string()),
        };
        if let Some(why) = failure {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fuzz-failures");
            std::fs::create_dir_all(&dir).unwrap();
            let file = dir.join(format!("input-{seed}-{i}.txt"));
            std::fs::write(&file, &input).unwrap();
            panic!("fuzz input {i} failed ({why}); saved to {}", file.display());
        }
    }
    eprintln!("fuzz: {iters} inputs, {accepted} layouts accepted, {simulated} simulated");
    assert!(
        accepted > iters / 20,
        "mutations stay near-valid often enough to reach the simulator: {accepted}"
    );
}

#[test]
fn huge_maps_are_refused_before_allocating() {
    let e = params::parse_toml(
        "big",
        "big.toml",
        "tables = 2000\nplaces = 2000\ndestinations = 1\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("more than the limit"), "{e}");
    let line = "-".repeat(5_000);
    let text = format!("{line}\n").repeat(1_000);
    let e = map::parse_map("big", "big.txt", &text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("more than the limit of 4000000 cells"), "{e}");
}

#[test]
fn random_family_layouts_deliver_everything_or_end_honestly() {
    // Property over random members of the parametric family and random fleets (both strategies,
    // mixed): every run delivers every cargo, or ends by the step budget or the jam check; the
    // invariants hold at every step.
    let count: usize = std::env::var("SHELFRELAY_FAMILY_LAYOUTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let (mut finished, mut unfinished) = (0, 0);
    for i in 0..count {
        let tables = rng.random_range(1..=6u32);
        let places = rng.random_range(1..=8u32);
        let every = if rng.random_bool(0.3) {
            rng.random_range(1..=3u32)
        } else {
            0
        };
        let file = params::LayoutFile {
            tables: Some(tables as i64),
            places: Some(places as i64),
            destinations: Some(1),
            corridor_every: Some(every as i64),
            ..Default::default()
        };
        let fam = params::family(&file).unwrap();
        let text = format!(
            "tables = {tables}\nplaces = {places}\ndestinations = {}\nparking = {}\ncorridor_every = {every}\n",
            rng.random_range(1..=fam.yw()),
            rng.random_range(1..=fam.xw()),
        );
        let layout = params::parse_toml("family", "<random>", &text)
            .unwrap_or_else(|e| panic!("{text}: {e}"));
        let robots = rng.random_range(1..=layout.parking().len().min(6));
        let strategies = (0..robots)
            .map(|_| {
                if rng.random_bool(0.5) {
                    "individual"
                } else {
                    "cooperative"
                }
                .to_string()
            })
            .collect();
        let mut params = Params::default();
        params.max_steps = 200_000;
        params.jam_steps = 20_000;
        let cfg = RunConfig {
            layout,
            strategies,
            seed: rng.random(),
            params,
            trace: false,
            orders: Default::default(),
        };
        let w = run_checked(&cfg).unwrap_or_else(|e| panic!("layout {i} ({text}), {e}"));
        if w.is_done() {
            assert_eq!(w.state.delivered(), w.state.cargo_list().len());
            finished += 1;
        } else {
            unfinished += 1;
        }
    }
    eprintln!(
        "family: {count} random layouts, {finished} finished, {unfinished} ended by budget or jam"
    );
    assert!(
        finished * 10 >= count * 9,
        "nearly every random family run finishes: {finished} of {count}"
    );
}

#[test]
fn random_warehouse_maps_simulate_with_invariants_and_one_robot_always_finishes() {
    // The jam sweep's generator (examples/jams/main.rs), 200 maps with a fixed seed: every
    // accepted map simulates without a panic and with the invariants holding at every step, with
    // a random fleet of 2-4 robots of both strategies; and a lone robot, which meets no other,
    // finishes every one of them (the sweep's 7,000 maps: no run of one robot failed).
    let count: usize = std::env::var("SHELFRELAY_RANDOM_MAPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let (mut accepted, mut drawn, mut unfinished) = (0, 0, 0);
    while accepted < count {
        drawn += 1;
        let text = random_map::random_map(&mut rng);
        let Ok(layout) = map::parse_map("random", "<random>", &text) else {
            continue;
        };
        accepted += 1;
        let mut params = Params::default();
        params.max_steps = 20_000;
        params.jam_steps = 2_000;
        let fleet = rng.random_range(2..=4usize).min(layout.parking().len());
        for robots in [1, fleet] {
            let strategies = (0..robots)
                .map(|_| ["individual", "cooperative"][rng.random_range(0..2)].to_string())
                .collect();
            let cfg = RunConfig {
                layout: layout.clone(),
                strategies,
                seed: rng.random(),
                params,
                trace: false,
                orders: Default::default(),
            };
            let w = catch_unwind(AssertUnwindSafe(|| run_checked(&cfg)))
                .unwrap_or_else(|_| Err("panic".into()))
                .unwrap_or_else(|e| panic!("{text}with {robots} robots: {e}"));
            if robots == 1 {
                assert!(w.is_done(), "one robot did not finish on\n{text}");
                assert_eq!(w.state.delivered(), w.state.cargo_list().len());
            } else if !w.is_done() {
                unfinished += 1;
            }
        }
    }
    eprintln!(
        "random maps: {accepted} accepted of {drawn} drawn, {unfinished} fleets did not finish"
    );
    assert!(
        accepted * 4 >= drawn,
        "the generator draws maps the checker accepts: {accepted} of {drawn}"
    );
}

#[test]
fn random_one_way_maps_simulate_with_invariants_and_finish_where_the_two_way_map_does() {
    // Issue 19's WR-1: one-way maps the checker accepts jammed where the same two-way map
    // finished (239 of 45,782 fuzzed runs), because giving way drove a robot into a one-way dead
    // end. The jam sweep's maps with some tracks made one-way: every run keeps the invariants,
    // one robot always finishes, and a fleet of 2 that finishes on the two-way map finishes on
    // the one-way one.
    let count: usize = std::env::var("SHELFRELAY_RANDOM_MAPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(150);
    let mut rng = ChaCha8Rng::seed_from_u64(20261217);
    let (mut accepted, mut drawn, mut worse) = (0, 0, Vec::new());
    let (mut one_jams, mut two_jams) = (0, 0);
    while accepted < count {
        drawn += 1;
        let two_text = random_map::random_map(&mut rng);
        let text = random_map::one_way(&mut rng, &two_text, 0.5);
        let (Ok(two), Ok(layout)) = (
            map::parse_map("random", "<random>", &two_text),
            map::parse_map("random", "<random>", &text),
        ) else {
            continue;
        };
        if !layout.is_one_way() {
            continue;
        }
        accepted += 1;
        let mut params = Params::default();
        params.max_steps = 20_000;
        params.jam_steps = 2_000;
        let seed: u64 = rng.random();
        let strategy = ["individual", "cooperative"][rng.random_range(0..2)];
        for robots in [1, 2.min(layout.parking().len())] {
            let run = |l: &Layout| {
                let cfg = RunConfig {
                    layout: l.clone(),
                    strategies: vec![strategy.to_string(); robots],
                    seed,
                    params,
                    trace: false,
                    orders: Default::default(),
                };
                catch_unwind(AssertUnwindSafe(|| run_checked(&cfg)))
                    .unwrap_or_else(|_| Err("panic".into()))
                    .unwrap_or_else(|e| panic!("{}with {robots} robots: {e}", l.to_map()))
            };
            let w = run(&layout);
            if robots == 1 {
                assert!(w.is_done(), "one robot did not finish on\n{text}");
                continue;
            }
            let two_done = run(&two).is_done();
            one_jams += !w.is_done() as usize;
            two_jams += !two_done as usize;
            if !w.is_done() && two_done {
                worse.push(format!("{strategy}, seed {seed}:\n{text}"));
            }
        }
    }
    eprintln!(
        "one-way maps: {accepted} accepted of {drawn} drawn; fleets of 2 unfinished: {one_jams} one-way, {two_jams} on the same maps two-way, {} one-way where the two-way map finished",
        worse.len()
    );
    assert!(worse.is_empty(), "{}", worse.join("\n"));
}
