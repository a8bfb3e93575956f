//! The jam sweep's classes (see `main.rs`): the end state drawn, the dead ends of a map, the
//! search for a movement that leads to progress, and the class of an unfinished run.

use super::*;

/// The end state drawn on the map: robots as digits, letters when carrying.
pub(crate) fn draw(w: &World) -> String {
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
pub(crate) fn track_neighbours(l: &Layout, p: Pos) -> Vec<Pos> {
    [(0i64, -1i64), (1, 0), (0, 1), (-1, 0)]
        .iter()
        .filter_map(|&(dx, dy)| l.neighbour(p, dx, dy))
        .filter(|&q| l.connects(p, q))
        .collect()
}

/// The dead end `p` lies in, if any: starting at `p`, the cells reached without passing a cell
/// with three or more track neighbours (a junction), when that region has at most one exit (a
/// junction cell adjacent to it). Returns the region's cells.
pub(crate) fn dead_end(l: &Layout, p: Pos) -> Option<Vec<Pos>> {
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
pub(crate) fn progress_reachable(w: &World, budget: usize, own: bool) -> Option<bool> {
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
pub(crate) fn classify(w: &World, end: End) -> (&'static str, String) {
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
