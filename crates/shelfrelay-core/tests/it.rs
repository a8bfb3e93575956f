//! Integration tests of the core, as one binary: scenarios worked out by hand, invariants over
//! many random runs, determinism, planner properties, bad input.

use shelfrelay_core::config::Params;
use shelfrelay_core::graph::planner::Planner;
use shelfrelay_core::graph::{Graph, Port, Weights};
use shelfrelay_core::layout::{map, named, params, Pos};
use shelfrelay_core::world::{Place, RunConfig, World};
use shelfrelay_core::{simulate, Error};

mod flow;

fn config(layout: &str, strategy: &str, robots: usize, seed: u64) -> RunConfig {
    RunConfig {
        layout: named::get(layout).unwrap(),
        strategies: vec![strategy.to_string(); robots],
        seed,
        params: Params::default(),
        trace: false,
        orders: Default::default(),
    }
}

/// The tiny layout of the hand-worked scenarios:
/// ```text
/// y0  + - + D
/// y1  | S | .
/// y2  P - + .
/// ```
const TINY: &str = "+-+D\n|S|.\nP-+.\n";

/// The readings before the fidelity work: handling only facing along y, `TR` as busy steps.
fn corridor_params() -> Params {
    let mut p = Params::default();
    p.set("turntable_handling", "facing").unwrap();
    p.set("tr_count", "busy").unwrap();
    p
}

/// The defaults with `parking = depot`.
fn depot_params() -> Params {
    let mut p = Params::default();
    p.set("parking", "depot").unwrap();
    p
}

fn one_run(map_text: &str, strategy: &str, params: Params) -> shelfrelay_core::RunResult {
    let cfg = RunConfig {
        layout: map::parse_map("tiny", "<test>", map_text).unwrap(),
        strategies: vec![strategy.into()],
        seed: 7,
        params,
        trace: false,
        orders: Default::default(),
    };
    simulate(&cfg).unwrap()
}

#[test]
fn one_robot_one_cargo_exact_steps() {
    let r = one_run(TINY, "individual", corridor_params());
    // The robot starts on the parking turntable (0,2) facing east. To the pick position (2,1):
    // forward to (1,2) = 1, forward onto turntable (2,2) = 1, turn west->north gt = 22, forward
    // to (2,1) = 1; pick = gp + gm = 9 (25 + 9 = 34). To the destination (3,0), dropped from the
    // turntable (2,0) facing along y: forward = 1, drop = 9 (34 + 10 = 44).
    assert_eq!(r.metrics.t_total, Some(44));
    // Back to parking: forward (2,1) = 1, forward (2,2) = 1, turn north->west = 22, forward
    // (1,2) = 1, forward (0,2) = 1: 26 more steps (the way over the top turns twice: 48).
    assert_eq!(r.metrics.t_parked, Some(70));
    assert_eq!(r.metrics.tr_total, 70);
    // Loaded: the forward move to (2,0) and the drop, 10 steps of 70.
    assert!((r.metrics.eu - 100.0 * 60.0 / 70.0).abs() < 1e-9);
    assert_eq!(r.robot_stats[0].moves, 12);
    assert!(r.finished);
}

#[test]
fn one_robot_from_the_depot_exact_steps() {
    // `parking = depot`: the robot waits in the depot beside (0,2). Out onto (0,2) = 1, then
    // the same plan as on the corridor (25 + pick 9 = 35, forward + drop 10 = 45).
    let r = one_run(TINY, "individual", depot_params());
    assert_eq!(r.metrics.t_total, Some(45));
    // Back: (2,1), (2,2), turn 22, (1,2), (0,2) = 26; it enters the depot on arriving (71).
    assert_eq!(r.metrics.t_parked, Some(71));
    // TR counts MOVEs (out of the depot + 3 to the pick + 1 to the drop + 4 back = 9) and
    // 2 per pick or drop: 13. Without cargo: 4 + 4 MOVEs and the pick's 2 = 10 of 13.
    assert_eq!(r.metrics.tr_total, 13);
    assert!((r.metrics.eu - 100.0 * 10.0 / 13.0).abs() < 1e-9);
    assert_eq!(r.metrics.tr_busy, 71.0);
    assert!(r.finished);
}

#[test]
fn tr_counts_of_one_run() {
    // The run of `one_robot_from_the_depot_exact_steps` under each `tr_count` reading:
    // 71 busy steps; 13 operations (9 MOVEs, 2 turns, a pick, a drop); 9 MOVEs; 9 + 2 x 2.
    for (count, tr) in [
        ("busy", 71),
        ("ops", 13),
        ("move", 9),
        ("move_handling", 13),
    ] {
        let mut p = depot_params();
        p.set("tr_count", count).unwrap();
        let r = one_run(TINY, "individual", p);
        assert_eq!(r.metrics.tr_total, tr, "{count}");
        assert_eq!(
            r.metrics.t_total,
            Some(45),
            "{count} counts, it does not change the run"
        );
    }
}

#[test]
fn corner_drop_with_and_without_a_turn() {
    // The destination (5,0) is dropped into from the corner turntable (4,0), reached along the
    // top corridor. From (0,2): (1,2), (2,2), turn, (2,1) = 25, pick 9 (34); up to (2,0) = 1,
    // turn north -> east 22, (3,0), (4,0) = 2 (59).
    let map = "+-+-+D\n|S|.|.\nP-+-+.\n";
    // `turntable_handling = any` (the default): drop at once from the west side (68).
    let r = one_run(map, "individual", Params::default());
    assert_eq!(r.metrics.t_total, Some(68));
    // `facing`: turn to face along y first (22 more: 90).
    let mut p = Params::default();
    p.set("turntable_handling", "facing").unwrap();
    let r = one_run(map, "individual", p);
    assert_eq!(r.metrics.t_total, Some(90));
}

#[test]
fn cooperative_one_robot_on_tiny_delivers_too() {
    // One alley right of the shelf, beside the destination: the same plan as individual.
    let r = one_run(TINY, "cooperative", Params::default());
    assert_eq!(r.metrics.t_total, Some(44));
    let r = one_run(TINY, "cooperative", depot_params());
    assert_eq!(r.metrics.t_total, Some(45));
}

#[test]
fn turntable_weights_in_the_graph() {
    let l = named::get("paper-1").unwrap();
    let g = Graph::new(&l, Weights::default());
    let mut p = Planner::new(g.node_slots());
    let tt = Pos::new(4, 0);
    let cost = |p: &mut Planner, a: Port, b: Port| {
        let (s, t) = (g.node(&l, tt, a), g.node(&l, tt, b));
        p.shortest_path(&g, s, |n| n == t, |_| false).unwrap().cost
    };
    assert_eq!(cost(&mut p, Port::W, Port::E), 1, "straight through: gs");
    assert_eq!(cost(&mut p, Port::S, Port::N), 1, "straight through: gs");
    assert_eq!(cost(&mut p, Port::W, Port::S), 22, "a 90-degree turn: gt");
    assert_eq!(cost(&mut p, Port::E, Port::S), 22, "a 90-degree turn: gt");
}

#[test]
fn paper_1_shortest_path_worked_by_hand() {
    let l = named::get("paper-1").unwrap();
    let g = Graph::new(&l, Weights::default());
    let mut p = Planner::new(g.node_slots());
    // From parking place 1, the turntable (0,11) facing east, to the pick position of the shelf
    // (5,5): the alley cell (6,5). Along the bottom corridor: forward (1,11), (2,11), across the
    // turntable (gs), (3,11), (4,11), across (gs), (5,11), (6,11): 6 forwards + 2 straights = 8;
    // turn to north on (6,11): 22; up the alley from y=11 to y=5: 6. Total 8 + 22 + 6 = 36.
    let start = g.node(&l, Pos::new(0, 11), Port::E);
    let goal = g.node(&l, Pos::new(6, 5), Port::N);
    let path = p
        .shortest_path(&g, start, |n| n == goal, |_| false)
        .unwrap();
    assert_eq!(path.cost, 36);
    // Blocking (3,11) forces the top corridor: forward to (1,11) and onto (2,11) = 2, turn = 22,
    // up alley 2 to y=0 = 11, turn = 22, east to (6,0): (3,0), (4,0), across, (5,0), (6,0) = 5,
    // turn = 22, down to y=5 = 5. Total 2 + 22 + 11 + 22 + 5 + 22 + 5 = 89.
    let around = p
        .shortest_path(&g, start, |n| n == goal, |c| c == Pos::new(3, 11))
        .unwrap();
    assert_eq!(around.cost, 89);
}

#[test]
fn dijkstra_distances_agree_with_paths_everywhere() {
    // Property: the cost of every shortest path equals the distance table's entry, on both
    // paper layouts, from several starts (the path search and the full table are two planners).
    for name in ["paper-1", "paper-2"] {
        let l = named::get(name).unwrap();
        let g = Graph::new(
            &l,
            Weights {
                gt: 7,
                gs: 2,
                gf: 1,
                gp: 5,
                gm: 4,
            },
        );
        let mut p = Planner::new(g.node_slots());
        for start_cell in [
            Pos::new(0, 0),
            Pos::new(2, 3),
            Pos::new(l.width() - 2, l.height() - 1),
        ] {
            let start = g.node(&l, start_cell, Port::N);
            let table = p.distances(&g, start);
            for slot in (0..g.node_slots()).step_by(3) {
                let n = shelfrelay_core::graph::Node(slot as u32);
                if !g.is_node(n) {
                    continue;
                }
                let path = p.shortest_path(&g, start, |m| m == n, |_| false);
                assert_eq!(
                    path.map(|p| p.cost).unwrap_or(u32::MAX),
                    table[slot],
                    "{name} {start_cell:?} -> {slot}"
                );
            }
        }
    }
}

#[test]
fn invariants_hold_at_every_step_of_many_runs() {
    let mut runs = 0;
    for layout in ["paper-1", "paper-2", "figure-4"] {
        for strategy in ["individual", "cooperative", "mixed"] {
            for robots in 1..=5 {
                for seed in 0..6u64 {
                    let mut cfg = config(layout, "individual", robots, seed * 7919 + robots as u64);
                    cfg.strategies = (0..robots)
                        .map(|i| match strategy {
                            "mixed" => ["cooperative", "individual", "adaptive"][i % 3].to_string(),
                            s => s.to_string(),
                        })
                        .collect();
                    let mut w = World::new(&cfg).unwrap();
                    while !w.is_done() && w.state.t < 200_000 {
                        w.step();
                        if let Err(e) = w.check_invariants() {
                            panic!(
                                "{layout} {strategy} {robots} seed {seed} step {}: {e}",
                                w.state.t
                            );
                        }
                    }
                    assert!(
                        w.is_done(),
                        "{layout} {strategy} {robots} seed {seed} did not finish"
                    );
                    for c in w.state.cargo_list() {
                        assert_eq!(
                            c.place,
                            Place::Delivered(c.to),
                            "cargo {} at its own destination",
                            c.id.0
                        );
                    }
                    for r in &w.robots {
                        assert!(r.is_parked(&w.env), "robot {} parked", r.id.0);
                    }
                    runs += 1;
                }
            }
        }
    }
    assert_eq!(runs, 3 * 3 * 5 * 6);
}

#[test]
fn same_seed_same_result_and_different_seeds_different_cargo() {
    let a = simulate(&config("paper-1", "cooperative", 4, 11)).unwrap();
    let b = simulate(&config("paper-1", "cooperative", 4, 11)).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    let dests = |seed| {
        let w = World::new(&config("paper-1", "individual", 1, seed)).unwrap();
        w.state
            .cargo_list()
            .iter()
            .map(|c| c.to)
            .collect::<Vec<_>>()
    };
    assert_eq!(dests(11), dests(11));
    assert_ne!(dests(11), dests(12));
    let c = simulate(&config("paper-1", "cooperative", 4, 12)).unwrap();
    assert_ne!(a.metrics, c.metrics);
}

#[test]
fn trace_is_deterministic_and_versioned() {
    let cfg = config("figure-4", "cooperative", 2, 3);
    let (r1, t1) = shelfrelay_core::simulate_traced(&cfg).unwrap();
    let (_, t2) = shelfrelay_core::simulate_traced(&cfg).unwrap();
    assert_eq!(t1, t2);
    let v: serde_json::Value = serde_json::from_str(&t1).unwrap();
    assert_eq!(v["format"], "shelfrelay-trace");
    assert_eq!(v["version"], 1);
    let drops = v["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["e"] == "drop" && e["into"] == "destination")
        .count();
    assert_eq!(drops, r1.delivered);
}

#[test]
fn step_budget_ends_a_run_honestly() {
    let mut cfg = config("paper-1", "individual", 3, 1);
    cfg.params.max_steps = 100;
    let r = simulate(&cfg).unwrap();
    assert!(!r.finished);
    assert_eq!(r.steps, 100);
    assert_eq!(r.metrics.t_total, None);
    assert!(r.reason.contains("did not finish"), "{}", r.reason);
}

#[test]
fn unknown_names_list_the_valid_ones() {
    let e = named::get("paper-3").unwrap_err().to_string();
    assert_eq!(e, "unknown layout \"paper-3\"; valid layouts are: paper-1, paper-2, figure-4, large-20x20, large-50x50, large-100x50");
    let mut cfg = config("paper-1", "individual", 1, 1);
    cfg.strategies = vec!["greedy".into()];
    let e = World::new(&cfg).err().unwrap().to_string();
    assert!(
        e.contains("valid strategies are: individual, cooperative"),
        "{e}"
    );
    let e = Params::default().set("gz", "1").unwrap_err();
    assert!(matches!(e, Error::UnknownName { .. }));
}

#[test]
fn bad_robot_counts_and_weights() {
    let mut cfg = config("paper-1", "individual", 1, 1);
    cfg.strategies.clear();
    assert!(World::new(&cfg)
        .err()
        .unwrap()
        .to_string()
        .contains("at least 1"));
    let cfg = config("paper-1", "individual", 7, 1);
    let e = World::new(&cfg).err().unwrap().to_string();
    assert!(
        e.contains("7 robots but layout \"paper-1\" has only 6 parking places"),
        "{e}"
    );
    let mut p = Params::default();
    assert!(p
        .set("gt", "0")
        .unwrap_err()
        .to_string()
        .contains("gt: 0 is out of range"));
    assert!(p
        .set("gt", "-3")
        .unwrap_err()
        .to_string()
        .contains("out of range"));
    assert!(p
        .set("gs", "fast")
        .unwrap_err()
        .to_string()
        .contains("not a whole number"));
    p.wait_empty_min = 9;
    assert!(p
        .check()
        .unwrap_err()
        .to_string()
        .contains("wait_empty_min"));
}

#[test]
fn malformed_and_unworkable_maps() {
    let e = map::parse_map("m", "m.txt", "+-+D\n|S|.\nP-+?\n")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("m.txt:3:4: unknown map character '?'"), "{e}");
    // A destination with no track on its left.
    let e = map::parse_map("m", "m.txt", "+-+.D\n|S|..\nP-+..\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("(x=4, y=0)") && e.contains("destination"), "{e}");
    // A track island: the right part is not joined to the parking places.
    let e = map::parse_map("m", "m.txt", "+-+.+-+D\n|S|.|S|.\nP-+.+-+.\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("track island"), "{e}");
    // No parking place.
    let e = map::parse_map("m", "m.txt", "+-+D\n|S|.\n+-+.\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no parking place"), "{e}");
    // A turntable with a single track beside it.
    let e = map::parse_map("m", "m.txt", "+-+D\n|S|.\nP-+.\n.+..\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("turntable needs tracks on at least two sides"),
        "{e}"
    );
    let e = params::parse_toml(
        "x",
        "x.toml",
        "tables = 5\nplaces = 10\ndestinations = 99\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("destinations: 99 is out of range"), "{e}");
}

#[test]
fn shipped_layouts_match_the_paper() {
    let l = named::get("paper-1").unwrap();
    assert_eq!((l.width() - 1, l.height()), (11, 12), "W = (11, 12)");
    assert_eq!(l.destinations().len(), 12);
    assert_eq!(l.shelves().len(), 5 * 10);
    let l = named::get("paper-2").unwrap();
    assert_eq!((l.width() - 1, l.height()), (21, 7), "W = (21, 7)");
    assert_eq!(l.destinations().len(), 6);
    assert_eq!(l.shelves().len(), 10 * 5);
    let l = named::get("figure-4").unwrap();
    assert_eq!((l.width() - 1, l.height()), (11, 7), "11 x 7");
    assert_eq!(l.shelves().len(), 25);
}

#[test]
fn a_layout_built_to_jam_ends_as_jammed() {
    // One lane, a dead end at the top: the shelves at x=0 are picked and the destinations at
    // x=2 served from x=1; the depot is at the bottom (1,5). With seed 5, R0 has delivered and
    // must pass R1 to reach the depot, while R1 carries the last cargo up to (1,0): no cell lets
    // one robot pass the other, so withdrawals and waits go on without progress.
    // y0  S | D
    // y1  S | D
    // y2  S | D
    // y3  . P .
    // y4  . P .
    // y5  . P .
    let layout = map::parse_map("jam", "<test>", "S|D\nS|D\nS|D\n.P.\n.P.\n.P.\n").unwrap();
    let mut params = depot_params();
    params.jam_steps = 2_000;
    let cfg = RunConfig {
        layout,
        strategies: vec!["individual".into(); 2],
        seed: 5,
        params,
        trace: false,
        orders: Default::default(),
    };
    let r = simulate(&cfg).unwrap();
    assert!(!r.finished);
    assert_eq!(r.outcome, shelfrelay_core::world::Outcome::Jam);
    assert!(r.reason.contains("jam detected"), "{}", r.reason);
    assert!(
        r.steps < 2_100,
        "ended by the jam check, not the budget: {}",
        r.steps
    );
    assert!(r.metrics.withdrawals > 0);
}

#[test]
fn deadlocks_are_seen_and_resolved_in_crowded_runs() {
    let mut seen = 0;
    for seed in 1..=10 {
        let r = simulate(&config("paper-2", "individual", 5, seed)).unwrap();
        assert!(r.finished);
        seen += r.metrics.deadlocks;
    }
    assert!(
        seen > 0,
        "five robots on paper-2 meet head-on at least once in ten runs"
    );
}

/// A random member of the parametric family, sometimes with parking over the whole bottom row.
fn random_family(rng: &mut rand_chacha::ChaCha8Rng) -> shelfrelay_core::layout::Layout {
    use rand::Rng;
    let tables = rng.random_range(1..=6u32);
    let places = rng.random_range(1..=9u32);
    let every = rng.random_range(0..=4u32);
    let p = params::Params {
        tables,
        places,
        destinations: 1,
        parking: 1,
        corridor_every: every,
        one_way: false,
        bottom_docks: false,
    };
    let dest = rng.random_range(1..=p.yw());
    let parking = rng.random_range(1..=2 * tables + 1);
    let text = format!("tables = {tables}\nplaces = {places}\ncorridor_every = {every}\ndestinations = {dest}\nparking = {parking}\n");
    params::parse_toml("random", "<test>", &text).unwrap()
}

/// Random weights for the planner properties: small ones (many ties) and the paper's `gt`.
fn random_weights(rng: &mut rand_chacha::ChaCha8Rng) -> Weights {
    use rand::Rng;
    let mut pick = || [1u32, 1, 2, 3, 22][rng.random_range(0..5)];
    Weights {
        gt: pick(),
        gs: pick(),
        gf: pick(),
        gp: 5,
        gm: 4,
    }
}

/// The real nodes of a graph, in id order.
fn real_nodes(g: &Graph) -> Vec<shelfrelay_core::graph::Node> {
    (0..g.node_slots() as u32)
        .map(shelfrelay_core::graph::Node)
        .filter(|&n| g.is_node(n))
        .collect()
}

/// A random planner query among `nodes`: a start, goals (as many as one of `goal_counts`) and
/// up to 3 blocked cells.
fn random_query(
    rng: &mut rand_chacha::ChaCha8Rng,
    g: &Graph,
    nodes: &[shelfrelay_core::graph::Node],
    goal_counts: &[usize],
) -> (
    shelfrelay_core::graph::Node,
    Vec<shelfrelay_core::graph::Node>,
    Vec<Pos>,
) {
    use rand::Rng;
    let start = nodes[rng.random_range(0..nodes.len())];
    let k = goal_counts[rng.random_range(0..goal_counts.len())];
    let goals = (0..k)
        .map(|_| nodes[rng.random_range(0..nodes.len())])
        .collect();
    let blocked = (0..rng.random_range(0..4))
        .map(|_| g.cell_of(nodes[rng.random_range(0..nodes.len())]))
        .collect();
    (start, goals, blocked)
}

#[test]
fn astar_and_nearest_agree_with_dijkstra_node_for_node() {
    // Property (as petgraph's astar_compare_with_dijkstra, but stricter): A* returns the very path
    // Dijkstra returns, not just one of the same cost, and `nearest` the very goal, on random
    // family layouts, random weights (small ones make many ties), random starts, goals and
    // blocked cells.
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2025);
    let mut compared = 0;
    for _ in 0..150 {
        let l = random_family(&mut rng);
        let w = random_weights(&mut rng);
        let g = Graph::new(&l, w);
        let nodes = real_nodes(&g);
        let mut p = Planner::new(g.node_slots());
        for _ in 0..30 {
            let (start, goals, blocked) = random_query(&mut rng, &g, &nodes, &[1, 1, 2, 4, 30, 80]);
            let is_blocked = |c: Pos| blocked.contains(&c);
            let reference = p.shortest_path(&g, start, |n| goals.contains(&n), is_blocked);
            let fast = p.astar(&g, start, &goals, is_blocked);
            assert_eq!(
                fast,
                reference,
                "{} {w:?} from {start:?} to {goals:?} blocked {blocked:?}",
                l.to_map()
            );
            let first = p.first_goal(&g, start, |n| goals.contains(&n), is_blocked);
            assert_eq!(
                first,
                reference
                    .as_ref()
                    .map(|r| (*r.nodes.last().unwrap(), r.cost))
            );
            assert_eq!(p.nearest(&g, start, &goals, is_blocked), first);
            compared += 1;
        }
    }
    assert_eq!(compared, 150 * 30);
}

#[test]
fn large_family_layouts_work_for_every_fleet() {
    // A 30 x 20 warehouse (600 cargo, a cross-corridor after 10 places) with 20 robots: every
    // cargo is delivered by each strategy and by a mixed fleet. (Bigger ones: the benchmark,
    // `cargo run --release --example bench`.)
    let text = "tables = 30\nplaces = 20\ncorridor_every = 10\ndestinations = 15\nparking = 61\n";
    let layout = params::parse_toml("large-30x20", "<test>", text).unwrap();
    assert_eq!(layout.shelves().len(), 600);
    assert_eq!(
        layout.height(),
        20 + 2 + 1,
        "one cross-corridor between the two blocks of 10"
    );
    for fleet in ["individual", "cooperative", "mixed"] {
        let strategies = (0..20)
            .map(|i| match fleet {
                "mixed" => if i % 2 == 0 {
                    "cooperative"
                } else {
                    "individual"
                }
                .to_string(),
                s => s.to_string(),
            })
            .collect();
        // A crowd of 20 individual robots livelocks under `replan_avoid = occupied` (the default,
        // chosen on the paper's grid: docs/model.md); `blocked` is the reading for crowds.
        let mut params = Params::default();
        params.set("replan_avoid", "blocked").unwrap();
        let cfg = RunConfig {
            layout: layout.clone(),
            strategies,
            seed: 1,
            params,
            trace: false,
            orders: Default::default(),
        };
        let mut w = World::new(&cfg).unwrap();
        w.run();
        w.check_invariants().unwrap();
        let r = shelfrelay_core::result_of(&w, &cfg);
        assert!(r.finished, "{fleet}: {}", r.reason);
        assert_eq!(r.delivered, 600, "{fleet}");
    }
}

#[test]
fn large_presets_are_listed_after_the_paper_and_sized_as_named() {
    let names = named::names();
    assert_eq!(&names[..3], ["paper-1", "paper-2", "figure-4"]);
    for (name, tables, places) in [
        ("large-20x20", 20, 20),
        ("large-50x50", 50, 50),
        ("large-100x50", 100, 50),
    ] {
        let l = named::get(name).unwrap();
        assert_eq!(l.shelves().len(), tables * places, "{name}");
        assert_eq!(
            l.width() as usize,
            2 * tables + 2,
            "{name}: alleys, tables and the destination column"
        );
        assert_eq!(
            l.height() as usize,
            places + 2 + (places - 1) / 10,
            "{name}: a cross-corridor every 10 places"
        );
        assert_eq!(
            l.parking().len(),
            2 * tables + 1,
            "{name}: the whole bottom corridor"
        );
        assert_eq!(
            l.destinations().len(),
            places.min(l.height() as usize),
            "{name}"
        );
    }
}

#[test]
fn nearest_in_columns_agrees_with_dijkstra_on_pick_positions() {
    // Property: the column-heuristic A* finds the same nearest goal as Dijkstra when the goals
    // are pick positions of random shelves (handling nodes, facing along y), as the individual
    // strategy's search for the closest free cargo uses it.
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for _ in 0..120 {
        let l = random_family(&mut rng);
        let pick = |rng: &mut rand_chacha::ChaCha8Rng| [1u32, 1, 2, 3, 22][rng.random_range(0..5)];
        let w = Weights {
            gt: pick(&mut rng),
            gs: pick(&mut rng),
            gf: pick(&mut rng),
            gp: 5,
            gm: 4,
        };
        let g = Graph::new(&l, w);
        let nodes: Vec<_> = (0..g.node_slots() as u32)
            .map(shelfrelay_core::graph::Node)
            .filter(|&n| g.is_node(n))
            .collect();
        let mut p = Planner::new(g.node_slots());
        for _ in 0..25 {
            let share = rng.random_range(1..=10);
            let shelves: Vec<Pos> = l
                .shelves()
                .iter()
                .copied()
                .filter(|_| rng.random_range(0..10) < share)
                .collect();
            let goals: Vec<_> = shelves
                .iter()
                .flat_map(|&s| g.handling_nodes(&l, s, 1, false))
                .collect();
            let mut columns = vec![false; l.width() as usize];
            for &n in &goals {
                columns[g.cell_of(n).x as usize] = true;
            }
            let start = nodes[rng.random_range(0..nodes.len())];
            let blocked = [g.cell_of(nodes[rng.random_range(0..nodes.len())])];
            let is_blocked = |c: Pos| blocked.contains(&c);
            let reference = p.first_goal(&g, start, |n| goals.contains(&n), is_blocked);
            let fast =
                p.nearest_in_columns(&g, start, &columns, |n| goals.contains(&n), is_blocked);
            assert_eq!(fast, reference, "{} {w:?} from {start:?}", l.to_map());
        }
    }
}

#[test]
fn cut_off_never_contradicts_a_search() {
    // Property: when the bounded flood fill from a goal says it is cut off from the start's
    // cell, no search from the start reaches it; when it says reached, a search does.
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    let mut proofs = 0;
    for _ in 0..150 {
        let l = random_family(&mut rng);
        let g = Graph::new(&l, Weights::default());
        let nodes: Vec<_> = (0..g.node_slots() as u32)
            .map(shelfrelay_core::graph::Node)
            .filter(|&n| g.is_node(n))
            .collect();
        let mut p = Planner::new(g.node_slots());
        for _ in 0..20 {
            let start = nodes[rng.random_range(0..nodes.len())];
            let goal = nodes[rng.random_range(0..nodes.len())];
            let blocked: Vec<Pos> = (0..rng.random_range(0..8))
                .map(|_| g.cell_of(nodes[rng.random_range(0..nodes.len())]))
                .filter(|&c| c != g.cell_of(start) && c != g.cell_of(goal))
                .collect();
            let is_blocked = |c: Pos| blocked.contains(&c);
            let reached = p.astar(&g, start, &[goal], is_blocked).is_some();
            match p.cut_off(&g, &[goal], g.cell_of(start), is_blocked, 64) {
                Some(true) => {
                    assert!(!reached, "{} cut off but reached", l.to_map());
                    proofs += 1;
                }
                Some(false) => assert!(reached, "{} fill met the start but no path", l.to_map()),
                None => {}
            }
        }
    }
    assert!(proofs > 0, "some goals were walled in");
}

#[test]
fn relay_robots_hand_cargo_over_towards_the_destinations() {
    // One robot alone relays to itself: it drops on the nearest shelf on the way and picks the
    // cargo up again (it is the nearest), so it hands over and still delivers everything.
    for (layout, robots) in [("paper-1", 1), ("paper-1", 4), ("paper-2", 3)] {
        let r = simulate(&config(layout, "relay", robots, 2)).unwrap();
        assert!(r.finished, "{layout} {robots}: {}", r.reason);
        assert_eq!(r.delivered, r.cargo);
        assert!(
            r.metrics.handovers > 0,
            "{layout} {robots}: {:?}",
            r.metrics
        );
    }
    // Four robots on paper-1: the short legs beat carrying every cargo the whole way (the
    // margin is wide: docs/model.md, "relay", measures about 0.6 of individual's T_total).
    let relay = simulate(&config("paper-1", "relay", 4, 1)).unwrap();
    let ind = simulate(&config("paper-1", "individual", 4, 1)).unwrap();
    assert!(relay.metrics.t_total.unwrap() < ind.metrics.t_total.unwrap());
}

#[test]
fn adaptive_robots_switch_on_what_they_see() {
    // One robot sees no other at work: it hands over only where its path costs say it saves
    // travel, and delivers everything.
    let r = simulate(&config("paper-2", "adaptive", 1, 3)).unwrap();
    assert!(r.finished);
    assert_eq!(r.metrics.waits, 0);
    // Four robots on paper-1 see others at work: they hand cargo over.
    let r = simulate(&config("paper-1", "adaptive", 4, 3)).unwrap();
    assert!(r.finished);
    assert!(r.metrics.handovers > 0, "{:?}", r.metrics);
    // Five robots on paper-1 (five alleys with shelves on their left) see a fully staffed
    // brigade from the start: every one is cooperative, the run is the cooperative one.
    let coop = simulate(&config("paper-1", "cooperative", 5, 3)).unwrap();
    let r = simulate(&config("paper-1", "adaptive", 5, 3)).unwrap();
    assert_eq!(r.metrics.t_total, coop.metrics.t_total);
    assert!(r.metrics.t_total.is_some());
}

#[test]
fn holding_the_alley_leaves_the_sixth_robot_inactive() {
    // `coop_hold = alley`: five alleys with shelves on their left in Configuration 1, so with six
    // cooperative robots one never picks ("a permanent inactivity of the 'sixth' robot"). A robot
    // that waits for cargo on its parking place can be boxed in by parked robots: such a run ends
    // as a jam (2 of 20 seeds), which the check allows for but counts.
    let (mut finished, mut idle) = (0, 0);
    for seed in 1..=20 {
        let mut cfg = config("paper-1", "cooperative", 6, seed);
        cfg.params.set("coop_hold", "alley").unwrap();
        let r = simulate(&cfg).unwrap();
        if r.finished {
            finished += 1;
            idle += r.robot_stats.iter().any(|s| s.picks == 0) as u32;
        } else {
            assert!(r.reason.contains("jam detected"), "{}", r.reason);
        }
    }
    assert!(finished >= 16, "{finished} of 20 finished");
    assert_eq!(
        idle, finished,
        "the sixth robot stays inactive in every finished run"
    );
}

#[test]
fn the_run_parameters_round_trip_through_their_text() {
    let mut p = Params::default();
    for (name, _) in shelfrelay_core::config::PARAMS {
        let v = p.get(name).unwrap();
        p.set(name, &v).unwrap();
    }
    assert_eq!(p, Params::default());
    assert!(p
        .set("coop_hold", "forever")
        .unwrap_err()
        .to_string()
        .contains("allowed: alley, task"));
    // Retired (they had no effect): a clear error, not a silent no-op.
    let e = p.set("adapt_up", "5").unwrap_err().to_string();
    assert!(e.contains("adapt_up") && e.contains("retired"), "{e}");
}

#[test]
fn an_idle_robot_on_the_only_drop_cell_gives_way() {
    // Issue 10, W2: parked on the corridor, R1 ends on (6,3), the only cell from which the
    // destination (7,3) is served, while R2 still carries cargo there. Before, R2 retried for
    // 50,000 steps and the run ended as a jam; now R1 drives off and comes back.
    let layout =
        map::parse_map("lane", "<test>", "+-+-+-+.\n|S|S|S|D\n|S|S|S|.\nPPPPPPPD\n").unwrap();
    let mut params = Params::default();
    params.set("parking", "corridor").unwrap();
    let cfg = RunConfig {
        layout,
        strategies: vec!["individual".into(); 2],
        seed: 1656493789210771186,
        params,
        trace: false,
        orders: Default::default(),
    };
    let r = simulate(&cfg).unwrap();
    assert!(r.finished, "{}", r.reason);
    assert_eq!(r.delivered, 6);
}

#[test]
fn long_operations_are_not_taken_for_a_jam() {
    // Issue 10, W3: with gt = 25,000 one robot spends more than jam_steps (50,000) between two
    // handlings, turning. The jam window is 20 of the longest operation (500,000 steps) then.
    let mut cfg = config("figure-4", "individual", 1, 1);
    cfg.params.set("gt", "25000").unwrap();
    cfg.params.set("max_steps", "100000000").unwrap();
    assert_eq!(cfg.params.jam_window(), 500_000);
    let r = simulate(&cfg).unwrap();
    assert!(r.finished, "{}", r.reason);
    assert_eq!(Params::default().jam_window(), 50_000);
}

// ---- Parsing and size limits (docs/robustness.md, "Parsing and size limits") ----

/// A file in this test binary's scratch folder.
fn scratch(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("layout-files");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn layout_files_are_read_up_to_the_byte_cap() {
    use shelfrelay_core::layout::{Layout, MAX_FILE_BYTES};
    let cap = format!("larger than {MAX_FILE_BYTES} bytes (16 MiB), the limit for a layout file");
    // Just over the cap: refused (at most the cap plus one byte is read), naming the file.
    let mut big = format!("{TINY}# a long comment ").into_bytes();
    big.resize(MAX_FILE_BYTES as usize + 1, b'x');
    let path = scratch("big.txt", &big);
    let e = Layout::from_file(&path).unwrap_err();
    assert_eq!(e.kind(), "layout");
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: ", path.display())) && msg.contains(&cap),
        "{msg}"
    );
    // At the cap it is read and parsed.
    big.pop();
    let l = Layout::from_file(&scratch("at-cap.txt", &big)).unwrap();
    assert_eq!((l.name.as_str(), l.width(), l.height()), ("at-cap", 4, 3));
    // An endless file stops at the cap too.
    if std::path::Path::new("/dev/zero").exists() {
        let msg = Layout::from_file(std::path::Path::new("/dev/zero"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with("/dev/zero: ") && msg.contains(&cap),
            "{msg}"
        );
    }
}

#[test]
fn layout_file_errors_name_the_file_and_extensions_ignore_case() {
    use shelfrelay_core::layout::Layout;
    let dead = scratch("dead.txt", b"+-+-+D\n|S|S|D\n|S|s..\n|S|S|D\nPP+-+.\n");
    let msg = Layout::from_file(&dead).unwrap_err().to_string();
    let want = format!("{}: invalid layout at cell (x=3, y=2): ", dead.display());
    assert!(msg.starts_with(&want), "{msg}");
    let bad = scratch("bad.toml", b"tables = 0\nplaces = 3\ndestinations = 1\n");
    let msg = Layout::from_file(&bad).unwrap_err().to_string();
    let want = format!(
        "{}: invalid parameter tables: 0 is out of range",
        bad.display()
    );
    assert!(msg.starts_with(&want), "{msg}");
    // Parse errors named the file already; they are not named twice.
    let msg = Layout::from_file(&scratch("x.txt", b"+-+D\n|X|.\n"))
        .unwrap_err()
        .to_string();
    assert!(msg.ends_with("x.txt:2:2: unknown map character 'X'; allowed: '-' horizontal track, '|' vertical track, '^' 'v' '<' '>' one-way track (up, down, left, right), '+' turntable, 'S' shelf with cargo, 's' empty shelf, 'D' destination, 'P' parking place, '.' or ' ' nothing"), "{msg}");
    assert_eq!(msg.matches("x.txt").count(), 1, "{msg}");
    let msg = Layout::from_file(&scratch("latin1.txt", b"+-+D\n|S|\xe9\nP-+.\n"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("latin1.txt: invalid layout: the file is not UTF-8 text (byte 8"),
        "{msg}"
    );
    // `.TOML` is TOML whatever its case; a byte order mark and CR line ends are fine in both forms.
    let fam = scratch(
        "fam.TOML",
        b"\xef\xbb\xbftables = 3\r\nplaces = 4\r\ndestinations = 2\r\n",
    );
    let l = Layout::from_file(&fam).unwrap();
    assert_eq!((l.name.as_str(), l.width(), l.height()), ("fam", 8, 6));
    let l = Layout::from_file(&scratch("cr.map", b"\xef\xbb\xbf+-+D\r|S|.\rP-+.\r")).unwrap();
    assert_eq!(l.to_map(), TINY);
}

#[test]
fn a_trace_over_the_event_cap_stops_and_says_where() {
    use shelfrelay_core::{simulate_traced, trace};
    let cfg = config("figure-4", "cooperative", 2, 3);
    let (full_result, full) = simulate_traced(&cfg).unwrap();
    let full: serde_json::Value = serde_json::from_str(&full).unwrap();
    assert!(
        full.get("truncated_at").is_none(),
        "a trace under the cap is whole"
    );
    let all = full["events"].as_array().unwrap();
    let cap = all.len() / 2;
    let (result, cut) = trace::with_max_events(cap, || simulate_traced(&cfg)).unwrap();
    let cut: serde_json::Value = serde_json::from_str(&cut).unwrap();
    let kept = cut["events"].as_array().unwrap();
    assert_eq!(
        kept[..],
        all[..cap],
        "the first `cap` events, as recorded without a cap"
    );
    assert_eq!(
        cut["truncated_at"], all[cap]["t"],
        "the step of the first event left out"
    );
    // The run itself is not cut short: the same result, in the trace too.
    assert_eq!(
        serde_json::to_string(&result).unwrap(),
        serde_json::to_string(&full_result).unwrap()
    );
    assert_eq!(cut["result"], full["result"]);
}

#[test]
fn a_world_is_send_and_stepping_it_matches_run() {
    fn send<T: Send>() {}
    send::<shelfrelay_core::world::World>();
    let cfg = config("paper-1", "cooperative", 3, 4);
    let whole = shelfrelay_core::simulate(&cfg).unwrap();
    let mut w = shelfrelay_core::world::World::new(&cfg).unwrap();
    let mut steps = 0;
    while !w.is_over() {
        w.step();
        steps += 1;
        w.check_invariants().unwrap();
    }
    assert_eq!(steps, whole.steps);
    let stepped = shelfrelay_core::result_of(&w, &cfg);
    assert_eq!(
        serde_json::to_string(&stepped).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
}

#[test]
fn the_time_series_counts_every_robot_and_ends_with_the_run() {
    let cfg = config("paper-1", "individual", 4, 2);
    let whole = shelfrelay_core::simulate(&cfg).unwrap();
    let mut w = shelfrelay_core::world::World::new(&cfg).unwrap();
    w.record_series(7);
    w.run();
    let s = w.series().unwrap();
    assert_eq!(s.t[0], 0);
    assert_eq!(
        (s.parked[0], s.delivered[0]),
        (4, 0),
        "all parked at the start"
    );
    assert!(s.t.windows(2).all(|p| p[1] > p[0]));
    assert!(s.t[..s.t.len() - 1].iter().all(|t| t % 7 == 0));
    assert_eq!(*s.t.last().unwrap(), whole.steps, "a last row at the end");
    for k in 0..s.t.len() {
        let n = s.moving[k] + s.handling[k] + s.waiting[k] + s.idle[k] + s.parked[k];
        assert_eq!(n, 4, "every robot in one state at row {k}");
    }
    assert_eq!(*s.delivered.last().unwrap() as usize, whole.delivered);
    assert_eq!(*s.waits.last().unwrap(), whole.metrics.waits);
    assert!(s.delivered.windows(2).all(|p| p[1] >= p[0]));
    assert!(s.moving.iter().any(|&m| m > 0) && s.handling.iter().any(|&h| h > 0));
    // Recording changes nothing in the run.
    let mut r = shelfrelay_core::result_of(&w, &cfg);
    r.series = None;
    assert_eq!(
        serde_json::to_string(&r).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
}

// ---- Orders over time (issue 14) ----

mod orders {
    use super::*;
    use shelfrelay_core::orders::{parse_order_file, OrderModel, OrderSpec};
    use shelfrelay_core::world::Outcome;
    use std::sync::Arc;

    fn spec(pairs: &[(&str, &str)]) -> OrderSpec {
        let mut o = OrderSpec::default();
        for (k, v) in pairs {
            o.set(k, v).unwrap();
        }
        o
    }

    fn file_spec(text: &str, horizon: u64) -> OrderSpec {
        let mut o = spec(&[("horizon", &horizon.to_string()), ("warmup", "0")]);
        o.model = OrderModel::File(Arc::new(parse_order_file("test.csv", text).unwrap()));
        o
    }

    fn lifelong(
        layout: &str,
        strategy: &str,
        robots: usize,
        seed: u64,
        orders: OrderSpec,
    ) -> RunConfig {
        RunConfig {
            orders,
            ..config(layout, strategy, robots, seed)
        }
    }

    #[test]
    fn poisson_arrivals_match_the_rate_within_the_poisson_bound() {
        // Rate 20 per 1000 steps over 100,000 steps: N ~ Poisson(2000), sd = sqrt(2000) = 45.
        // Four standard deviations either side (a fair draw falls outside once in 16,000).
        let (rate, horizon) = (20.0, 100_000u64);
        let o = spec(&[
            ("orders", "poisson"),
            ("order_rate", "20"),
            ("horizon", "100000"),
        ]);
        for seed in [1, 2] {
            let r = simulate(&lifelong("paper-1", "individual", 4, seed, o.clone())).unwrap();
            let s = r.orders.unwrap();
            let expected = rate * horizon as f64 / 1000.0;
            let n = s.arrived as f64; // initial_fill = 0: every order arrived during the run
            assert!(
                (n - expected).abs() <= 4.0 * expected.sqrt(),
                "seed {seed}: {n} arrivals, expected {expected} +- {}",
                4.0 * expected.sqrt()
            );
            assert_eq!(r.outcome, Outcome::Horizon);
            assert_eq!(r.steps, horizon);
            assert!(r.finished);
            // Four robots keep up with 20 orders per 1000 steps on paper-1.
            assert!(!s.saturated, "{s:?}");
            assert!((s.throughput - s.offered).abs() < 0.05 * s.offered, "{s:?}");
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_arrivals_and_results_for_every_model() {
        let file = "0,any,1\n10,any,2\n10,any,3\n500,any,1\n";
        for o in [
            spec(&[
                ("orders", "poisson"),
                ("order_rate", "30"),
                ("initial_fill", "0.3"),
                ("horizon", "20000"),
            ]),
            file_spec(file, 3000),
        ] {
            for strategy in ["individual", "cooperative", "adaptive"] {
                let cfg = lifelong("paper-1", strategy, 3, 9, o.clone());
                let a = shelfrelay_core::simulate_traced(&cfg).unwrap().1;
                let b = shelfrelay_core::simulate_traced(&cfg).unwrap().1;
                assert_eq!(a, b, "{strategy}");
            }
        }
        // Another seed, other arrivals.
        let o = spec(&[
            ("orders", "poisson"),
            ("order_rate", "30"),
            ("horizon", "20000"),
        ]);
        let a = simulate(&lifelong("paper-1", "individual", 3, 1, o.clone())).unwrap();
        let b = simulate(&lifelong("paper-1", "individual", 3, 2, o)).unwrap();
        assert_ne!(a.orders.unwrap().arrived, b.orders.unwrap().arrived);
    }

    #[test]
    fn the_robots_waits_do_not_depend_on_the_arrival_stream_of_a_batch_run() {
        // The batch model draws nothing from the arrival stream: a poisson run with rate 0 and
        // every shelf stocked has the batch run's cargo places (destinations come from their own
        // stream, so they differ), and a batch run is unchanged by the order settings' other values.
        let mut o = OrderSpec::default();
        o.set("order_rate", "55").unwrap();
        o.set("horizon", "5").unwrap();
        let a = simulate(&config("paper-1", "cooperative", 4, 3)).unwrap();
        let b = simulate(&lifelong("paper-1", "cooperative", 4, 3, o)).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
        assert!(a.orders.is_none());
    }

    #[test]
    fn an_order_file_replays_exactly() {
        let layout = named::get("paper-1").unwrap();
        let s = layout.shelves();
        let (p, q) = (s[3], s[17]);
        let text = format!(
            "step,shelf,destination\n0,{}:{},D1\n7,{}:{},D12\n250,{}:{},3\n",
            p.x, p.y, q.x, q.y, p.x, p.y
        );
        let cfg = lifelong("paper-1", "individual", 2, 1, file_spec(&text, 2000));
        let (r, trace) = shelfrelay_core::simulate_traced(&cfg).unwrap();
        let trace: serde_json::Value = serde_json::from_str(&trace).unwrap();
        let head = &trace["cargo"];
        assert_eq!(head.as_array().unwrap().len(), 1);
        assert_eq!(
            (
                head[0]["x"].as_u64(),
                head[0]["y"].as_u64(),
                head[0]["to"].as_u64()
            ),
            (Some(p.x as u64), Some(p.y as u64), Some(0))
        );
        let arrivals: Vec<(u64, u64, u64, u64)> = trace["events"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["e"] == "arrive")
            .map(|e| {
                (
                    e["t"].as_u64().unwrap(),
                    e["x"].as_u64().unwrap(),
                    e["y"].as_u64().unwrap(),
                    e["to"].as_u64().unwrap(),
                )
            })
            .collect();
        assert_eq!(
            arrivals,
            vec![
                (7, q.x as u64, q.y as u64, 11),
                (250, p.x as u64, p.y as u64, 2)
            ]
        );
        let o = r.orders.unwrap();
        assert_eq!((o.arrived, o.delivered, o.backlog), (3, 3, 0));
    }

    #[test]
    fn lead_times_by_hand_on_the_tiny_layout() {
        // TINY has one shelf (1,1) and one destination. One robot takes 44 steps from its parking
        // place to the delivery (see `one_robot_one_cargo_exact_steps`) and is parked again 26
        // steps later. Orders at steps 0 and 100 find it parked: each is delivered 44 steps after
        // it arrived (at 44 and 144). The third, at 110, finds the shelf taken until the second
        // is picked at the end of step 134 (100 + 34), waits at the dock and lands on the shelf
        // then; the robot, after its drop at 144, goes from the destination to the shelf and
        // back: its delivery step is what the run measures, checked against the trace below.
        let mut o = file_spec("0,1:1,D1\n100,any,1\n110,1:1,1\n", 400);
        o.set("warmup", "0").unwrap();
        let cfg = RunConfig {
            layout: map::parse_map("tiny", "<test>", TINY).unwrap(),
            strategies: vec!["individual".into()],
            seed: 7,
            params: corridor_params(),
            trace: false,
            orders: o,
        };
        let (r, trace) = shelfrelay_core::simulate_traced(&cfg).unwrap();
        let trace: serde_json::Value = serde_json::from_str(&trace).unwrap();
        let events = trace["events"].as_array().unwrap();
        let arrive: Vec<u64> = events
            .iter()
            .filter(|e| e["e"] == "arrive")
            .map(|e| e["t"].as_u64().unwrap())
            .collect();
        assert_eq!(
            arrive,
            vec![100, 134],
            "the third order lands when the shelf is free"
        );
        // A drop into a destination of d steps starting at t ends at step t + d - 1.
        let delivered: Vec<u64> = events
            .iter()
            .filter(|e| e["e"] == "drop" && e["into"] == "destination")
            .map(|e| e["t"].as_u64().unwrap() + e["d"].as_u64().unwrap() - 1)
            .collect();
        assert_eq!(delivered[..2], [44, 144]);
        let third = delivered[2] - 110;
        let o = r.orders.unwrap();
        assert_eq!(o.lead_max, Some(third as u32));
        assert!(third > 44);
        assert_eq!(o.lead_p50, Some(44));
        assert!((o.lead_mean.unwrap() - (44.0 + 44.0 + third as f64) / 3.0).abs() < 1e-9);
        assert_eq!((o.arrived, o.delivered, o.backlog, o.at_dock), (3, 3, 0, 0));
        assert_eq!(o.throughput, 1000.0 * 3.0 / 400.0);
        assert!(r.finished);
        assert_eq!(r.steps, 400);
    }

    #[test]
    fn every_strategy_and_a_mixed_fleet_keep_working_as_orders_arrive() {
        let o = spec(&[
            ("orders", "poisson"),
            ("order_rate", "15"),
            ("initial_fill", "0.2"),
            ("horizon", "30000"),
        ]);
        for fleet in [
            vec!["individual"; 4],
            vec!["cooperative"; 4],
            vec!["adaptive"; 4],
            vec!["cooperative", "individual", "cooperative", "individual"],
        ] {
            let mut cfg = lifelong("paper-1", "individual", 4, 5, o.clone());
            cfg.strategies = fleet.iter().map(|s| s.to_string()).collect();
            let mut w = World::new(&cfg).unwrap();
            // Per robot: its picks when it was last seen parked; a pick after that is a parked
            // robot that resumed.
            let mut parked_at: Vec<Option<u64>> = vec![None; 4];
            let mut resumed = 0;
            while !w.is_over() {
                w.step();
                for (i, r) in w.robots.iter().enumerate() {
                    if r.is_parked(&w.env) {
                        parked_at[i] = Some(r.stats.picks);
                    } else if parked_at[i].is_some_and(|p| r.stats.picks > p) {
                        resumed += 1;
                        parked_at[i] = None;
                    }
                }
                if w.state.t.is_multiple_of(97) {
                    w.check_invariants().unwrap();
                }
            }
            let s = w.order_stats().unwrap();
            assert_eq!(w.outcome(), Outcome::Horizon, "{fleet:?}");
            assert!(
                resumed >= 4,
                "{fleet:?}: parked robots resume when orders come ({resumed})"
            );
            assert!(s.window_delivered > 300, "{fleet:?}: {s:?}");
            assert!(!s.saturated, "{fleet:?}: {s:?}");
            let u = &s.utilization;
            assert!((u.moving + u.handling + u.waiting + u.idle + u.parked - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn a_lifelong_run_retires_delivered_orders_and_keeps_its_list_short() {
        // About 3,000 orders over the run: the delivered ones before the oldest still in the
        // warehouse are dropped from the list (in steps of at least 1,024), the ids of those kept
        // follow their positions, and the counters still add up.
        let o = spec(&[
            ("orders", "poisson"),
            ("order_rate", "15"),
            ("horizon", "200000"),
        ]);
        let mut w = World::new(&lifelong("paper-1", "individual", 4, 3, o)).unwrap();
        while !w.is_over() {
            w.step();
            if w.state.t.is_multiple_of(101) {
                w.check_invariants().unwrap();
            }
        }
        let (kept, all) = (w.state.cargo_list().len(), w.state.cargo_count());
        assert!(w.state.first_kept() >= 1024, "{kept} of {all} kept");
        assert_eq!(kept + w.state.first_kept() as usize, all);
        assert!(all > 2500 && kept < all - 1024, "{kept} of {all} kept");
        let first = w.state.cargo_list()[0].id;
        assert!(
            w.state.has_cargo(first)
                && !w
                    .state
                    .has_cargo(shelfrelay_core::world::CargoId(first.0 - 1))
        );
        assert!(w.order_stats().unwrap().window_delivered > 2000);
    }

    #[test]
    fn a_rate_beyond_the_fleet_is_saturated_and_says_so() {
        let o = spec(&[
            ("orders", "poisson"),
            ("order_rate", "400"),
            ("horizon", "20000"),
        ]);
        let r = simulate(&lifelong("paper-1", "individual", 1, 1, o)).unwrap();
        let s = r.orders.unwrap();
        assert!(s.saturated, "{s:?}");
        assert!(s.at_dock > 0, "shelves full, orders wait at the dock");
        assert!(r.reason.contains("saturated"), "{}", r.reason);
        assert!(s.throughput < 0.5 * s.offered);
        // Waiting orders count in the lead times with their age at the end: the oldest one is the
        // longest lead time, and it is older than the run after the warm-up's first orders.
        let oldest = s.oldest_waiting.unwrap();
        assert_eq!(s.lead_max, Some(oldest));
        assert!(oldest as u64 > 20_000 - 2 * 2_000, "{oldest}");
    }

    #[test]
    fn bad_order_files_and_parameters_get_clear_errors() {
        let err = |o: OrderSpec| {
            World::new(&lifelong("paper-1", "individual", 2, 1, o))
                .err()
                .unwrap()
                .to_string()
        };
        // (0, 0) of paper-1 is a track, not a shelf.
        let e = err(file_spec("5,1:1,D1\n6,0:0,D1\n", 100));
        assert_eq!(
            e,
            "test.csv:2: cell 0:0 is not a shelf of layout \"paper-1\""
        );
        let e = err(file_spec("5,1:1,D1\n6,1:1,D13\n", 100));
        assert_eq!(e, "test.csv:2: destination 13 does not exist; layout \"paper-1\" has destinations 1 to 12");
        let e = err(spec(&[
            ("orders", "poisson"),
            ("horizon", "100"),
            ("warmup", "100"),
        ]));
        assert!(e.contains("warmup: 100 is not below horizon = 100"), "{e}");
        let e = err(spec(&[("orders", "poisson"), ("inbound", "0:0")]));
        assert!(
            e.contains("inbound: cell 0:0 of layout \"paper-1\" is not a shelf"),
            "{e}"
        );
        let mut o = OrderSpec::default();
        assert!(o
            .set("order_rate", "-0.5")
            .unwrap_err()
            .to_string()
            .contains("out of range"));
        assert!(o
            .set("horizon", "0")
            .unwrap_err()
            .to_string()
            .contains("horizon: 0 is out of range"));
    }
}

/// The lines of a version-2 trace file: gunzipped, each parsed as JSON.
fn stream_lines(path: &std::path::Path) -> Vec<serde_json::Value> {
    use std::io::BufRead;
    let file = std::fs::File::open(path).unwrap();
    let lines = std::io::BufReader::new(flate2::read::GzDecoder::new(file)).lines();
    lines
        .map(|l| serde_json::from_str(&l.unwrap()).unwrap())
        .collect()
}

#[test]
fn a_streamed_trace_holds_what_the_in_memory_trace_holds() {
    use shelfrelay_core::{simulate_to_file, simulate_traced, trace};
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("traces");
    std::fs::create_dir_all(&dir).unwrap();
    // A lifelong run too: its arrivals are events without a robot (`r` null in version 2).
    let mut arriving = config("paper-1", "cooperative", 3, 2);
    for (k, v) in [
        ("orders", "poisson"),
        ("order_rate", "20"),
        ("horizon", "4000"),
    ] {
        arriving.orders.set(k, v).unwrap();
    }
    for (layout, cfg) in [
        ("figure-4", config("figure-4", "cooperative", 2, 3)),
        ("paper-1", config("paper-1", "individual", 4, 1)),
        ("paper-1-arriving", arriving),
    ] {
        let (result, v1) = simulate_traced(&cfg).unwrap();
        let v1: serde_json::Value = serde_json::from_str(&v1).unwrap();
        let path = dir.join(format!("{layout}.trace.gz"));
        let streamed = simulate_to_file(&cfg, &path, None).unwrap();
        assert_eq!(
            serde_json::to_string(&streamed).unwrap(),
            serde_json::to_string(&result).unwrap(),
            "writing the trace changes nothing in the run"
        );
        let lines = stream_lines(&path);
        let (head, rest) = lines.split_first().unwrap();
        let (last, events) = rest.split_last().unwrap();
        assert_eq!(
            (head["format"].as_str(), head["version"].as_u64()),
            (Some(trace::FORMAT), Some(2))
        );
        for key in ["layout", "seed", "params", "robots", "cargo", "orders"] {
            assert_eq!(head[key], v1[key], "{layout}: header field {key}");
        }
        let kinds = head["kinds"].as_array().unwrap();
        let mut t = 0;
        let decoded: Vec<serde_json::Value> = events
            .iter()
            .map(|line| {
                let a = line.as_array().unwrap();
                let kind = kinds[a[0].as_u64().unwrap() as usize].as_array().unwrap();
                t += a[1].as_u64().unwrap();
                let mut e = serde_json::json!({"e": kind[0], "t": t});
                if !a[2].is_null() {
                    e["r"] = a[2].clone();
                }
                for (f, v) in kind[1..].iter().zip(&a[3..]) {
                    e[f.as_str().unwrap()] = v.clone();
                }
                e
            })
            .collect();
        assert!(decoded.len() > 100, "{layout}: a real run's events");
        assert_eq!(
            &decoded,
            v1["events"].as_array().unwrap(),
            "{layout}: every event, in order"
        );
        assert_eq!(last["result"], v1["result"]);
        assert_eq!(last["events"].as_u64(), Some(decoded.len() as u64));
        if layout.ends_with("arriving") {
            assert!(
                decoded.iter().any(|e| e["e"] == "arrive"),
                "arrivals recorded"
            );
        }
    }
}

#[test]
fn a_trace_file_that_cannot_be_written_is_an_error_naming_it() {
    let cfg = config("figure-4", "cooperative", 2, 3);
    let path = std::path::Path::new("/nonexistent-dir/run.trace.gz");
    let e = shelfrelay_core::simulate_to_file(&cfg, path, None).unwrap_err();
    assert_eq!(e.kind(), "io");
    let msg = e.to_string();
    assert!(
        msg.starts_with("cannot write /nonexistent-dir/run.trace.gz: "),
        "{msg}"
    );
}

/// The path cache changes nothing a run shows: the same result (metrics, per-robot counters,
/// `plans` and `plan_nodes`) and the same trace events with it on and off, on runs where it
/// answers many questions (large-20x20 with `replan_avoid = blocked`, where every plan may use
/// it) and where replans keep out of occupied tracks (the default, where only fresh plans may).
#[test]
fn path_cache_on_and_off_give_identical_runs() {
    let mut cases = Vec::new();
    for s in ["individual", "cooperative", "mixed"] {
        let strategies: Vec<String> = (0..20)
            .map(|i| match s {
                "mixed" if i % 2 == 0 => "cooperative".to_string(),
                "mixed" => "individual".to_string(),
                s => s.to_string(),
            })
            .collect();
        let mut params = Params::default();
        params.set("replan_avoid", "blocked").unwrap();
        cases.push(("large-20x20", strategies, 1, params));
    }
    for (layout, s) in [("paper-1", "individual"), ("paper-2", "cooperative")] {
        for seed in 1..=3 {
            cases.push((layout, vec![s.to_string(); 4], seed, Params::default()));
        }
    }
    let mut replan = Params::default();
    replan.set("after_wait", "replan").unwrap();
    cases.push(("paper-1", vec!["individual".to_string(); 5], 2, replan));
    // One-way tracks (a directed graph): large-20x20's family with flow = "one-way".
    let mut blocked = Params::default();
    blocked.set("replan_avoid", "blocked").unwrap();
    cases.push((
        "large-20x20-one-way",
        vec!["individual".to_string(); 20],
        1,
        blocked,
    ));
    for (layout, strategies, seed, params) in cases {
        let lay = match layout.strip_suffix("-one-way") {
            Some(name) => {
                let text = std::fs::read_to_string(format!(
                    "{}/../../layouts/{name}.toml",
                    env!("CARGO_MANIFEST_DIR")
                ))
                .unwrap()
                .replace(
                    "name = \"large-20x20\"",
                    "name = \"one-way\"\nflow = \"one-way\"",
                );
                shelfrelay_core::layout::params::parse_toml("one-way", "<test>", &text).unwrap()
            }
            None => named::get(layout).unwrap(),
        };
        let cfg = RunConfig {
            layout: lay,
            strategies: strategies.clone(),
            seed,
            params,
            trace: true,
            orders: Default::default(),
        };
        let run = |cache: bool| {
            let mut w = World::new(&cfg).unwrap();
            w.set_path_cache(cache);
            w.run();
            let r = shelfrelay_core::result_of(&w, &cfg);
            (
                serde_json::to_string(&r).unwrap(),
                w.events().to_vec(),
                w.path_cache_hits(),
            )
        };
        let (on, on_events, hits) = run(true);
        let (off, off_events, no_hits) = run(false);
        let what = format!("{layout} {:?} seed {seed}", strategies[0]);
        assert_eq!(on, off, "{what}");
        assert!(on_events.len() > 100, "{what}: a traced run");
        assert!(on_events == off_events, "{what}: trace events differ");
        assert_eq!(no_hits, 0, "{what}");
        assert!(hits > 0, "{what}: the cache answered no question");
        if layout == "large-20x20" {
            let plans: u64 = serde_json::from_str::<serde_json::Value>(&on).unwrap()["plans"]
                .as_u64()
                .unwrap();
            assert!(
                hits * 5 > plans,
                "{what}: {hits} of {plans} plans from the cache"
            );
        }
    }
}
