//! The random-layout jam sweep (issue 10, W2): random small warehouse maps, every one the layout
//! checker accepts run with 1-4 robots and each strategy (individual, cooperative, and a mixed
//! fleet `individual,cooperative,...` from 2 robots), the default parameters but a small jam
//! window; every run that ends as a jam or on the step budget is classified from its end state.
//!
//! ```text
//! cargo run --release --example jams -- --layouts 7000 --seed 1 [--threads 2] [--jam-steps 5000]
//!     [--max-steps 100000] [--confirm 50000] [--show N] [--write DIR]
//! ```
//!
//! **Maps.** A member of the paper's family drawn as text (1-5 tables of 1-7 places, alleys with a
//! turntable at each corridor, a destination column on the right, parking on the bottom corridor;
//! sometimes a middle cross-corridor), then 0-4 random edits: a track cell walled off, the top
//! corridor removed (dead-end alleys), a turntable made a plain track, a cell made a shelf, an
//! empty shelf, a destination or a wall, a track made a parking place. At most 12 x 9 cells. Maps the
//! checker refuses are drawn again; every accepted map counts.
//!
//! **Runs.** `Params::default()` with `jam_steps` (default 5,000) and `max_steps` (default
//! 100,000); seeds derived from `--seed`, the map's number, the robot count and the strategy, and
//! printed, so every run is reproduced by `shelfrelay run --layout MAP.txt --robots N --strategy S
//! --seed X --param jam_steps=5000 --param max_steps=100000` (or with the defaults: the jam window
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
#[path = "../tests/random_map/mod.rs"]
mod random_map;
use random_map::random_map;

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
            other => {
                eprintln!("jams: error: unknown option {other}; see the opening comment of examples/jams.rs");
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

/// The end state drawn on the map: robots as digits, letters when carrying.
fn draw(w: &World) -> String {
    let l = &w.env.layout;
    let mut chars: Vec<Vec<char>> = l
        .to_map()
        .lines()
        .map(|line| line.chars().collect())
        .collect();
    for r in &w.robots {
        if r.in_depot {
            continue;
        }
        let c = w.env.graph.cell_of(r.node);
        let k = (r.id.0 % 10) as u8;
        chars[c.y as usize][c.x as usize] = if r.carrying.is_some() {
            (b'a' + k) as char
        } else {
            (b'0' + k) as char
        };
    }
    chars
        .into_iter()
        .map(|r| r.into_iter().collect::<String>() + "\n")
        .collect()
}

/// Track cells next to `p` that robots can drive to from `p`.
fn track_neighbours(l: &Layout, p: Pos) -> Vec<Pos> {
    [(0i64, -1i64), (1, 0), (0, 1), (-1, 0)]
        .iter()
        .filter_map(|&(dx, dy)| l.neighbour(p, dx, dy))
        .filter(|&q| l.connects(p, q))
        .collect()
}

/// The dead end `p` lies in, if any: starting at `p`, the cells reached without passing a cell
/// with three or more track neighbours (a junction), when that region has at most one exit (a
/// junction cell adjacent to it). Returns the region's cells.
fn dead_end(l: &Layout, p: Pos) -> Option<Vec<Pos>> {
    let degree = |q: Pos| track_neighbours(l, q).len();
    if degree(p) >= 3 {
        return None;
    }
    let mut seen = vec![p];
    let mut stack = vec![p];
    let mut exits = Vec::new();
    while let Some(q) = stack.pop() {
        for n in track_neighbours(l, q) {
            if seen.contains(&n) || exits.contains(&n) {
                continue;
            }
            if degree(n) >= 3 {
                exits.push(n);
            } else {
                seen.push(n);
                stack.push(n);
            }
        }
    }
    (exits.len() <= 1).then_some(seen)
}

/// Whether any movement of the robots from the end state leads to progress: a robot that carries
/// reaching the cell its destination is served from, or a robot without cargo reaching the cell a
/// stocked shelf is picked from. Breadth-first over the robots' cells (one robot moves to a free
/// neighbouring track it can drive to; turns are free), up to `budget` states: `None` when the
/// budget ran out first. `Some(false)` proves the end state a true gridlock: no rule of motion can
/// resolve it on this map.
///
/// With `own`, only the robots that are working count, each toward its own target (a robot going
/// to pick: that cargo's shelf; one carrying: its cargo's destination): `Some(false)` then with
/// `Some(true)` without `own` says only a robot that has no work now could make progress (the
/// work must change hands).
fn progress_reachable(w: &World, budget: usize, own: bool) -> Option<bool> {
    use std::collections::{HashSet, VecDeque};
    let l = &w.env.layout;
    let tracks: Vec<Pos> = (0..l.len())
        .map(|i| l.pos(i))
        .filter(|&p| l.cell(p).is_track())
        .collect();
    let index = |p: Pos| {
        tracks
            .binary_search_by_key(&(p.y, p.x), |q| (q.y, q.x))
            .unwrap()
    };
    let adj: Vec<Vec<usize>> = tracks
        .iter()
        .map(|&p| track_neighbours(l, p).into_iter().map(index).collect())
        .collect();
    let mut goal_empty = vec![false; tracks.len()];
    for &s in l.shelves() {
        if w.state.on_shelf(&w.env, s).is_some() {
            if let Some(q) = l.handling_cell(s, 1) {
                goal_empty[index(q)] = true;
            }
        }
    }
    // Per robot: the cells where it makes progress.
    let goals: Vec<Vec<bool>> = w
        .robots
        .iter()
        .map(|r| match r.carrying {
            None if own => {
                let mut g = vec![false; tracks.len()];
                if let Task::GotoPick(c) = r.task {
                    if let shelfrelay_core::world::Place::Shelf(s) = w.state.cargo(c).place {
                        if let Some(q) = l.handling_cell(s, 1) {
                            g[index(q)] = true;
                        }
                    }
                }
                g
            }
            None => goal_empty.clone(),
            Some(c) => {
                let mut g = vec![false; tracks.len()];
                let d = l.destinations()[w.state.cargo(c).to as usize];
                if let Some(q) = l.handling_cell(d, -1) {
                    g[index(q)] = true;
                }
                g
            }
        })
        .collect();
    let start: Vec<u8> = w
        .robots
        .iter()
        .map(|r| index(w.env.graph.cell_of(r.node)) as u8)
        .collect();
    let mut seen: HashSet<Vec<u8>> = HashSet::from([start.clone()]);
    let mut queue = VecDeque::from([start]);
    while let Some(s) = queue.pop_front() {
        if s.iter().enumerate().any(|(i, &c)| goals[i][c as usize]) {
            return Some(true);
        }
        for i in 0..s.len() {
            for &n in &adj[s[i] as usize] {
                if s.contains(&(n as u8)) {
                    continue;
                }
                let mut t = s.clone();
                t[i] = n as u8;
                if seen.insert(t.clone()) {
                    if seen.len() > budget {
                        return None;
                    }
                    queue.push_back(t);
                }
            }
        }
    }
    Some(false)
}

/// Classifies the end state of an unfinished run (see the opening comment).
fn classify(w: &World, end: End) -> (&'static str, String) {
    let l = &w.env.layout;
    let g = &w.env.graph;
    let t = w.state.t;
    let n = w.robots.len();
    let mut last_wait: Vec<Option<(u64, Pos)>> = vec![None; n];
    let mut cells_in_window: Vec<Vec<Pos>> = vec![Vec::new(); n];
    let mut withdrawals = vec![0u32; n];
    // Give-ways: a withdrawal started by a robot whose last task was PARKED or RETURN_TO_ORIGIN.
    let mut give_ways = vec![0u32; n];
    let mut last_task: Vec<&str> = vec!["PARKED"; n];
    let mut handlings = 0u32;
    for e in w.events() {
        let recent = |et: u64| et + WINDOW > t;
        match *e {
            Event::Wait { t: et, r, x, y, .. } => {
                last_wait[r as usize] = Some((et, Pos::new(x, y)))
            }
            Event::Move { t: et, r, x, y, .. } if recent(et) => {
                let c = &mut cells_in_window[r as usize];
                if !c.contains(&Pos::new(x, y)) {
                    c.push(Pos::new(x, y));
                }
            }
            Event::Pick { t: et, .. } | Event::Drop { t: et, .. } if recent(et) => handlings += 1,
            Event::Task { t: et, r, task, .. } => {
                let r = r as usize;
                if recent(et) && task == "WITHDRAWAL_MOVE" {
                    withdrawals[r] += 1;
                    if matches!(last_task[r], "PARKED" | "RETURN_TO_ORIGIN") {
                        give_ways[r] += 1;
                    }
                }
                if task != "WITHDRAWAL_MOVE" {
                    last_task[r] = task;
                }
            }
            _ => {}
        }
    }
    // Who waits for whom now: a wait in the last 20 steps, for a cell a robot is on.
    let waits_for: Vec<Option<usize>> = (0..n)
        .map(|i| {
            let (et, c) = last_wait[i]?;
            if et + 100 <= t {
                return None;
            }
            w.state
                .occupant(&w.env, c)
                .map(|o| o.0 as usize)
                .filter(|&o| o != i)
        })
        .collect();
    let idle = |i: usize| {
        let r = &w.robots[i];
        r.carrying.is_none() && matches!(r.task, Task::Idle | Task::Stranded | Task::ReturnToOrigin)
    };
    let mut detail = String::new();
    for (i, r) in w.robots.iter().enumerate() {
        let c = g.cell_of(r.node);
        detail += &format!(
            "  robot {i} at {c} {:?}{}{} {}; waits for {}; {} cells, {} withdrawals ({} giving way) in the last {WINDOW} steps\n",
            r.task,
            if r.carrying.is_some() { " carrying" } else { "" },
            match r.drop_target {
                Some(d) => format!(" to {d:?}"),
                None => String::new(),
            },
            if r.is_parked(&w.env) { "parked" } else if r.is_stranded() { "stranded" } else { "" },
            match (waits_for[i], last_wait[i]) {
                (Some(o), Some((_, c))) => format!("robot {o} on {c}"),
                (None, Some((et, c))) => format!("nobody (last wait at step {et} for {c})"),
                _ => "nobody".to_string(),
            },
            cells_in_window[i].len(),
            withdrawals[i],
            give_ways[i],
        );
    }
    detail += &format!(
        "  last {WINDOW} steps: {handlings} picks and drops; last progress at step {}\n",
        w.last_progress()
    );
    if end == End::Budget {
        if handlings == 0 {
            // Only parkings count as progress: a robot gives way and parks again, over and over.
            return ("give-way-loop", detail);
        }
        return ("budget", detail);
    }
    let working = |i: usize| !idle(i);
    // A working robot waits for one with no work that did not give way.
    for i in 0..n {
        if let Some(o) = waits_for[i] {
            if working(i) && idle(o) {
                let oc = g.cell_of(w.robots[o].node);
                let behind_idle = track_neighbours(l, oc).into_iter().any(|q| {
                    w.state
                        .occupant(&w.env, q)
                        .is_some_and(|k| k.0 as usize != i && idle(k.0 as usize))
                });
                return (
                    if behind_idle {
                        "idle-chain"
                    } else {
                        "idle-boxed"
                    },
                    detail,
                );
            }
        }
    }
    // Cycles of waits.
    for i in 0..n {
        let mut seen = vec![i];
        let mut cur = i;
        while let Some(o) = waits_for[cur] {
            if o == i {
                return if seen.len() == 2 {
                    ("head-on", detail)
                } else {
                    ("ring", detail)
                };
            }
            if seen.contains(&o) {
                break;
            }
            seen.push(o);
            cur = o;
        }
    }
    // dead-end: a robot waits for a cell of a dead end that robots fill.
    for i in 0..n {
        if let (Some(_), Some((_, c))) = (waits_for[i], last_wait[i]) {
            if let Some(region) = dead_end(l, c) {
                let free = region
                    .iter()
                    .any(|&q| w.state.occupant(&w.env, q).is_none() && l.cell(q) != Cell::Wall);
                if !free {
                    return ("dead-end", detail);
                }
            }
        }
    }
    if cells_in_window.iter().any(|c| c.len() >= 3) {
        return ("livelock", detail);
    }
    ("other", detail)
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
        cargo: w.map_or(0, |w| w.state.cargo_list().len()),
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
