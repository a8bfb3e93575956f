//! One-way flow (issue 13 item 1): the graph has exactly the moves the map's arrows allow, the
//! planners never plan against them and agree with a Dijkstra search of the directed graph, the
//! robots never drive against them (withdrawals and giving way included), and one-way flow
//! removes the head-on deadlocks of two-way tracks.

use rand::{Rng, SeedableRng};
use shelfrelay_core::config::Params;
use shelfrelay_core::graph::planner::Planner;
use shelfrelay_core::graph::{EdgeKind, Graph, Node, Weights};
use shelfrelay_core::layout::{map, params, Layout, Pos};
use shelfrelay_core::simulate;
use shelfrelay_core::world::{RunConfig, World};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

type Rng8 = rand_chacha::ChaCha8Rng;

/// Whether a robot may drive from `p` to its neighbour `q`, read off the map characters alone
/// (the reference the graph is checked against): both cells are tracks of the move's axis (or
/// turntables) and an arrow on either points the way of the move.
fn legal(chars: &[Vec<char>], p: Pos, q: Pos) -> bool {
    let (dx, dy) = (q.x as i64 - p.x as i64, q.y as i64 - p.y as i64);
    let ok = |c: char| match c {
        '+' => true,
        'P' => true, // its kind is checked by `connects` below
        '-' => dy == 0,
        '|' => dx == 0,
        '>' => (dx, dy) == (1, 0),
        '<' => (dx, dy) == (-1, 0),
        'v' => (dx, dy) == (0, 1),
        '^' => (dx, dy) == (0, -1),
        _ => false,
    };
    ok(chars[p.y as usize][p.x as usize]) && ok(chars[q.y as usize][q.x as usize])
}

/// A random family member with `flow = "one-way"`, then a few tracks redrawn with a random
/// direction (kept only when the checker accepts the result), so that the directions are not
/// only the family's pattern.
fn random_one_way(rng: &mut Rng8) -> Layout {
    let tables = rng.random_range(1..=5u32);
    let places = rng.random_range(1..=8u32);
    let every = rng.random_range(0..=3u32);
    let text = format!(
        "tables = {tables}\nplaces = {places}\ncorridor_every = {every}\ndestinations = 1\nparking = {}\nflow = \"one-way\"\n",
        rng.random_range(1..=tables + 1)
    );
    let l = params::parse_toml("random", "<test>", &text).unwrap();
    for _ in 0..20 {
        let mut chars: Vec<Vec<char>> = l.to_map().lines().map(|r| r.chars().collect()).collect();
        for _ in 0..rng.random_range(1..=4) {
            let y = rng.random_range(0..chars.len());
            let x = rng.random_range(0..chars[y].len());
            let c = &mut chars[y][x];
            *c = match *c {
                '|' | '^' | 'v' => ['|', '^', 'v'][rng.random_range(0..3)],
                '-' | '<' | '>' => ['-', '<', '>'][rng.random_range(0..3)],
                other => other,
            };
        }
        let text: String = chars
            .iter()
            .map(|r| r.iter().collect::<String>() + "\n")
            .collect();
        if let Ok(edited) = map::parse_map("random", "<test>", &text) {
            if edited.is_one_way() {
                return edited;
            }
        }
    }
    l
}

fn chars_of(l: &Layout) -> Vec<Vec<char>> {
    l.to_map().lines().map(|r| r.chars().collect()).collect()
}

/// Dijkstra's distance from `start` to the nearest goal over `graph.edges`, entering no
/// `blocked` cell: the reference, written apart from the planner.
fn reference_cost(g: &Graph, start: Node, goals: &[Node], blocked: &[Pos]) -> Option<u32> {
    let mut dist = vec![u32::MAX; g.node_slots()];
    let mut heap = BinaryHeap::new();
    dist[start.0 as usize] = 0;
    heap.push(Reverse((0u32, start.0)));
    while let Some(Reverse((d, n))) = heap.pop() {
        if d > dist[n as usize] {
            continue;
        }
        if goals.contains(&Node(n)) {
            return Some(d);
        }
        for e in g.edges(Node(n)) {
            let there = g.cell_of(e.to);
            if there != g.cell_of(Node(n)) && blocked.contains(&there) {
                continue;
            }
            let nd = d + e.cost;
            if nd < dist[e.to.0 as usize] {
                dist[e.to.0 as usize] = nd;
                heap.push(Reverse((nd, e.to.0)));
            }
        }
    }
    None
}

#[test]
fn the_graph_has_exactly_the_moves_the_arrows_allow() {
    let mut rng = Rng8::seed_from_u64(13);
    for _ in 0..60 {
        let l = random_one_way(&mut rng);
        let chars = chars_of(&l);
        let g = Graph::new(&l, Weights::default());
        let mut moves = std::collections::HashSet::new();
        for n in super::real_nodes(&g) {
            for e in g.edges(n) {
                let (p, q) = (g.cell_of(n), g.cell_of(e.to));
                if e.kind == EdgeKind::Forward {
                    assert!(legal(&chars, p, q), "{} {p} -> {q}", l.to_map());
                    moves.insert((p, q));
                } else {
                    assert_eq!(p, q, "turns and crossings stay on their turntable");
                }
                // The edges in are the edges out, turned around.
                let back = g
                    .edges_in(e.to)
                    .iter()
                    .filter(|b| b.to == n && b.cost == e.cost);
                assert_eq!(back.count(), 1, "{} edge {n:?} -> {:?}", l.to_map(), e.to);
            }
        }
        let total_in: usize = super::real_nodes(&g)
            .iter()
            .map(|&n| g.edges_in(n).len())
            .sum();
        let total_out: usize = super::real_nodes(&g)
            .iter()
            .map(|&n| g.edges(n).len())
            .sum();
        assert_eq!(total_in, total_out);
        // And every legal move between tracks has its edge.
        for i in 0..l.len() {
            let p = l.pos(i);
            for (dx, dy) in [(0, -1), (1, 0), (0, 1), (-1, 0)] {
                if let Some(q) = l.neighbour(p, dx, dy) {
                    if l.connects(p, q) && legal(&chars, p, q) {
                        assert!(moves.contains(&(p, q)), "{} missing {p} -> {q}", l.to_map());
                    }
                }
            }
        }
    }
}

#[test]
fn planners_never_plan_against_a_track_and_cost_what_dijkstra_finds() {
    // Property, on random one-way layouts with random weights, starts, goals and blocked
    // cells: A* returns the planner's Dijkstra path node for node, its cost is the reference
    // Dijkstra's on the directed graph, and no step of it goes against an arrow. The cut-off
    // fill, which follows edges backwards, never contradicts a search.
    let mut rng = Rng8::seed_from_u64(2026);
    let (mut compared, mut unreachable, mut proofs) = (0, 0, 0);
    for _ in 0..80 {
        let l = random_one_way(&mut rng);
        let chars = chars_of(&l);
        let g = Graph::new(&l, super::random_weights(&mut rng));
        let nodes = super::real_nodes(&g);
        let mut p = Planner::new(g.node_slots());
        for _ in 0..25 {
            let (start, goals, blocked) =
                super::random_query(&mut rng, &g, &nodes, &[1, 1, 2, 4, 30]);
            let is_blocked = |c: Pos| blocked.contains(&c);
            let reference = p.shortest_path(&g, start, |n| goals.contains(&n), is_blocked);
            let fast = p.astar(&g, start, &goals, is_blocked);
            assert_eq!(
                fast,
                reference,
                "{} from {start:?} to {goals:?}",
                l.to_map()
            );
            assert_eq!(
                fast.as_ref().map(|f| f.cost),
                reference_cost(&g, start, &goals, &blocked),
                "{}",
                l.to_map()
            );
            assert_eq!(
                p.nearest(&g, start, &goals, is_blocked),
                fast.as_ref().map(|f| (*f.nodes.last().unwrap(), f.cost))
            );
            match &fast {
                Some(path) => {
                    for pair in path.nodes.windows(2) {
                        let (a, b) = (g.cell_of(pair[0]), g.cell_of(pair[1]));
                        assert!(a == b || legal(&chars, a, b), "{} {a} -> {b}", l.to_map());
                    }
                }
                None => unreachable += 1,
            }
            compared += 1;
            // The fill from one goal towards the start agrees with the search.
            let goal = goals[0];
            let others: Vec<Pos> = blocked
                .iter()
                .copied()
                .filter(|&c| c != g.cell_of(start) && c != g.cell_of(goal))
                .collect();
            let walled = |c: Pos| others.contains(&c);
            let reached = p.astar(&g, start, &[goal], walled).is_some();
            match p.cut_off(&g, &[goal], g.cell_of(start), walled, 64) {
                Some(true) => {
                    assert!(!reached, "{} cut off but reached", l.to_map());
                    proofs += 1;
                }
                Some(false) => assert!(reached, "{} fill met the start, no path", l.to_map()),
                None => {}
            }
        }
    }
    assert_eq!(compared, 80 * 25);
    assert!(unreachable > 0 && proofs > 0, "some goals were walled in");
}

#[test]
fn robots_never_drive_against_a_track() {
    // Every cell change of every robot, step by step, goes with the arrows: planned moves,
    // withdrawals and giving way alike, for each strategy on crowded one-way layouts.
    let mut rng = Rng8::seed_from_u64(7);
    let (mut runs, mut withdrawals, mut moves) = (0, 0u64, 0u64);
    for i in 0..12 {
        let l = random_one_way(&mut rng);
        let chars = chars_of(&l);
        let robots = l.parking().len().min(2 + i % 4);
        let strategy = ["individual", "cooperative", "adaptive"][i % 3];
        let cfg = RunConfig {
            layout: l.clone(),
            strategies: vec![strategy.into(); robots],
            seed: i as u64,
            params: Params::default(),
            trace: false,
            orders: Default::default(),
        };
        let mut w = World::new(&cfg).unwrap();
        let mut at: Vec<Pos> = w
            .robots
            .iter()
            .map(|r| w.env.graph.cell_of(r.node))
            .collect();
        while !w.is_over() && w.state.t < 100_000 {
            w.step();
            for (k, r) in w.robots.iter().enumerate() {
                let now = w.env.graph.cell_of(r.node);
                if now != at[k] {
                    assert!(
                        legal(&chars, at[k], now),
                        "{}{strategy} robot {k} at step {}: {} -> {now}",
                        l.to_map(),
                        w.state.t,
                        at[k]
                    );
                    at[k] = now;
                    moves += 1;
                }
            }
        }
        withdrawals += w.metrics().withdrawals;
        runs += 1;
    }
    assert_eq!(runs, 12);
    assert!(
        moves > 1000 && withdrawals > 0,
        "{moves} moves, {withdrawals} withdrawals"
    );
}

#[test]
fn one_way_flow_removes_the_head_on_deadlocks_of_two_way_tracks() {
    // One table of 4 places with a cross-corridor after 2, two individual robots: on two-way
    // tracks they meet head-on in an alley (a wait cycle of two, counted as a deadlock) in
    // some of five seeds; with one-way flow (up the left alley, down the right one) never,
    // and every run still delivers everything.
    let base = "tables = 1\nplaces = 4\ncorridor_every = 2\ndestinations = 2\n";
    let deadlocks = |flow: &str| {
        let layout =
            params::parse_toml("m", "<test>", &format!("{base}flow = \"{flow}\"\n")).unwrap();
        (0..5)
            .map(|seed| {
                let r = simulate(&RunConfig {
                    layout: layout.clone(),
                    strategies: vec!["individual".into(); 2],
                    seed,
                    params: Params::default(),
                    trace: false,
                    orders: Default::default(),
                })
                .unwrap();
                assert!(r.finished, "{flow} seed {seed}: {}", r.reason);
                r.metrics.deadlocks
            })
            .sum::<u64>()
    };
    assert!(deadlocks("two-way") > 0);
    assert_eq!(deadlocks("one-way"), 0);
}

#[test]
fn a_full_one_way_fleet_does_not_wall_itself_in_at_the_destinations_alley() {
    // The destinations' alley of a one-way family runs down and its last block ends on the
    // parking corridor's far end: every delivery leaves through that corner. Ten individual
    // robots on five tables, seeds 1-10: before the rules of docs/model.md ("Fleets that fill
    // an alley") seed 5 jammed at 39 of 40 cargo: robots resting on the corner's parking
    // places walled in stranded robots in the alley's last block, and a boxed-in robot giving
    // way waited for the asker's cell, so the idle robot below it was never asked. Now every
    // seed delivers everything and parks.
    let text = "tables = 5\nplaces = 8\ncorridor_every = 4\ndestinations = 8\nparking = 11\nflow = \"one-way\"\n";
    let layout = params::parse_toml("m", "<test>", text).unwrap();
    for seed in 1..=10 {
        let mut p = Params::default();
        p.set("replan_avoid", "blocked").unwrap();
        p.set("jam_steps", "5000").unwrap();
        let r = simulate(&RunConfig {
            layout: layout.clone(),
            strategies: vec!["individual".into(); 10],
            seed,
            params: p,
            trace: false,
            orders: Default::default(),
        })
        .unwrap();
        assert!(r.finished, "seed {seed}: {}", r.reason);
        assert_eq!(r.delivered, 40);
    }
}

#[test]
fn the_destinations_alleys_last_block_has_a_way_out_besides_the_parking_corner() {
    // With an even number of cross-corridors the one-way family's last cross-corridor ran right,
    // into the destinations' alley, so that alley's two-way last block had one way out: the
    // parking corner, itself a parking place. large-50x50 (four cross-corridors) jammed there
    // with 100 individual robots at 2,447 of 2,500 cargo. Now the last cross-corridor runs left
    // whatever their number. Here ten tables with two cross-corridors, 20 robots on 21 parking
    // places: drawn the old way, seed 10 jams with cargo left; the family delivers every seed.
    let text = "tables = 10\nplaces = 12\ncorridor_every = 4\ndestinations = 12\nparking = 21\nflow = \"one-way\"\n";
    let layout = params::parse_toml("m", "<test>", text).unwrap();
    let rows: Vec<String> = layout.to_map().lines().map(str::to_string).collect();
    let crosses: Vec<&String> = rows[1..rows.len() - 1]
        .iter()
        .filter(|r| r.starts_with('+'))
        .collect();
    assert_eq!(crosses.len(), 2);
    assert!(crosses[1].starts_with("+<+<"), "{}", crosses[1]);
    // The old drawing: the cross-corridors alternated from the top (right, left, ...).
    let old: String = rows
        .iter()
        .enumerate()
        .map(|(y, r)| {
            let cross = y > 0 && y < rows.len() - 1 && r.starts_with('+');
            let swap = |c| match c {
                '<' if cross => '>',
                '>' if cross => '<',
                c => c,
            };
            r.chars().map(swap).collect::<String>() + "\n"
        })
        .collect();
    let old = map::parse_map("old", "<test>", &old).unwrap();
    let run = |layout: &Layout, seed, return_to: &str| {
        let mut p = Params::default();
        p.set("replan_avoid", "blocked").unwrap();
        p.set("jam_steps", "5000").unwrap();
        p.set("return_to", return_to).unwrap();
        // The drawing alone, without the crowd rules that came later (they finish it too).
        p.set("zone_control", "off").unwrap();
        p.set("boxed_replan", "wait").unwrap();
        simulate(&RunConfig {
            layout: layout.clone(),
            strategies: vec!["individual".into(); 20],
            seed,
            params: p,
            trace: false,
            orders: Default::default(),
        })
        .unwrap()
    };
    // The jam was found with robots returning to the first free parking place (`return_to =
    // first`, the default); with each robot returning to its own place seed 10 happens to
    // finish on the old drawing too.
    // It jammed before WR-1's rule that a robot which gave way does not stay off on a dead end
    // (the parking corner is one); with that rule the old drawing finishes too.
    let r = run(&old, 10, "first");
    assert!(r.finished, "{}", r.reason);
    for (seed, return_to) in (1..=10).flat_map(|s| [(s, "own"), (s, "first")]) {
        let r = run(&layout, seed, return_to);
        assert!(
            r.finished,
            "seed {seed} return_to={return_to}: {}",
            r.reason
        );
        assert_eq!(r.delivered, 120);
    }
}
