//! Pocket control (beyond the paper; part of `zone_control`). A *pocket* is a part of the track
//! network cut off from the rest of it by one junction or by two junctions side by side: a
//! dead-end branch, or a side room entered by two parallel corridors (the League of Robot Runners
//! crop's destinations at its left edge: two one-lane corridors from one alley to a column that
//! serves two destinations). Every robot that goes in must come back out the way it came, so once
//! working robots fill it none of them can move. The rule: a robot enters a pocket only while the
//! working robots in it are fewer than the places to work at there (the cells from which a shelf
//! or a destination is served, and the parking places). It reads what every robot may read: the
//! map and the occupied tracks (`EMPTY(T)`). docs/model.md, "Crowds that never gridlock".

use crate::env::Env;
use crate::layout::{Cell, Pos};
use crate::state::{RobotId, State};

/// The pockets of a layout.
#[derive(Debug, Clone, Default)]
pub(crate) struct Pockets {
    /// The cells of each pocket.
    cells: Vec<Vec<Pos>>,
    /// How many working robots each pocket admits.
    capacity: Vec<usize>,
    /// For each cell (by `Layout::index`): the pockets it is in.
    of: Vec<Vec<u32>>,
}

impl Pockets {
    /// Finds the pockets of `env`'s layout. A cut is a junction (a track cell joined to three or
    /// more others) or two junctions joined to each other; each part of the network without the
    /// cut, other than the largest, is a pocket, unless it is a single cell (its occupant holds
    /// it) or admits as many robots as it has cells (the rule could never refuse). A pocket inside
    /// another one is left out: the larger one's count covers it.
    pub(crate) fn new(env: &Env) -> Pockets {
        let l = &env.layout;
        let n = (l.width() * l.height()) as usize;
        let adj: Vec<Vec<u32>> = (0..n)
            .map(|k| {
                let p = l.pos(k);
                if !l.cell(p).is_track() {
                    return Vec::new();
                }
                let mut out: Vec<u32> = super::zones::Zones::joined(env, p)
                    .into_iter()
                    .map(|q| l.index(q) as u32)
                    .collect();
                out.sort_unstable();
                out.dedup();
                out
            })
            .collect();
        let junction = |k: usize| adj[k].len() >= 3;
        let mut found: Vec<Vec<u32>> = Vec::new();
        let mut search = Search::new(n);
        for u in 0..n {
            if !junction(u) {
                continue;
            }
            found.extend(search.parts(&adj, &[u as u32]));
            for &v in &adj[u] {
                if (v as usize) > u && junction(v as usize) {
                    found.extend(search.parts(&adj, &[u as u32, v]));
                }
            }
        }
        // Largest first; a pocket all of whose cells are in pockets kept already is left out.
        for f in &mut found {
            f.sort_unstable();
        }
        found.sort_by(|a, b| b.len().cmp(&a.len()).then_with(|| a.cmp(b)));
        found.dedup();
        let mut p = Pockets {
            of: vec![Vec::new(); n],
            ..Pockets::default()
        };
        for f in found {
            if f.len() < 2 || f.iter().all(|&k| !p.of[k as usize].is_empty()) {
                continue;
            }
            let cells: Vec<Pos> = f.iter().map(|&k| l.pos(k as usize)).collect();
            let capacity = cells
                .iter()
                .filter(|&&c| env.is_parking(c) || serves(env, c))
                .count();
            if capacity >= cells.len() {
                continue;
            }
            let id = p.cells.len() as u32;
            for &k in &f {
                p.of[k as usize].push(id);
            }
            p.cells.push(cells);
            p.capacity.push(capacity);
        }
        p
    }

    /// Whether a robot on `here` may enter `to`: for every pocket `to` is in and `here` is not,
    /// the working robots in it (`working`) are fewer than the pocket admits.
    pub(crate) fn may_enter(
        &self,
        env: &Env,
        state: &State,
        here: Pos,
        to: Pos,
        working: impl Fn(RobotId) -> bool,
    ) -> bool {
        if self.of.is_empty() {
            return true;
        }
        let l = &env.layout;
        let inside = &self.of[l.index(here)];
        self.of[l.index(to)]
            .iter()
            .filter(|z| !inside.contains(z))
            .all(|&z| {
                let z = z as usize;
                let busy = self.cells[z]
                    .iter()
                    .filter(|&&c| state.occupant(env, c).is_some_and(&working))
                    .count();
                busy < self.capacity[z]
            })
    }

    /// The size and the capacity of the pocket `c` is in (for tests).
    #[cfg(test)]
    fn around(&self, env: &Env, c: Pos) -> Vec<(usize, usize)> {
        self.of[env.layout.index(c)]
            .iter()
            .map(|&z| (self.cells[z as usize].len(), self.capacity[z as usize]))
            .collect()
    }
}

/// Whether a robot on track cell `c` handles a shelf or a destination from it: a shelf on its
/// left (picked from), or a shelf or destination on its right (dropped onto), facing along y.
fn serves(env: &Env, c: Pos) -> bool {
    let l = &env.layout;
    if !l.cell(c).can_face_vertical() {
        return false;
    }
    let left = c.x > 0 && matches!(l.cell(Pos::new(c.x - 1, c.y)), Cell::Shelf { .. });
    let right = c.x + 1 < l.width()
        && matches!(
            l.cell(Pos::new(c.x + 1, c.y)),
            Cell::Shelf { .. } | Cell::Destination(_)
        );
    left || right
}

/// The parts of the network without a cut, found by growing one search from each cell beside the
/// cut, in turn, one cell at a time; searches that meet join. A search that runs out of cells
/// while another still grows is a part no larger than that one; the last one left growing is the
/// largest part and is never walked to its end (so a cut costs the size of its small parts).
struct Search {
    /// The search that reached each cell (`u32::MAX`: none), valid where `stamp` is current.
    mark: Vec<u32>,
    stamp: Vec<u32>,
    now: u32,
}

impl Search {
    fn new(n: usize) -> Search {
        Search {
            mark: vec![u32::MAX; n],
            stamp: vec![0; n],
            now: 0,
        }
    }

    fn parts(&mut self, adj: &[Vec<u32>], cut: &[u32]) -> Vec<Vec<u32>> {
        self.now += 1;
        const CUT: u32 = u32::MAX - 1;
        for &c in cut {
            self.stamp[c as usize] = self.now;
            self.mark[c as usize] = CUT;
        }
        // Searches: a union-find over their ids, each root with its cells and frontier.
        let mut parent: Vec<usize> = Vec::new();
        let mut cells: Vec<Vec<u32>> = Vec::new();
        let mut next: Vec<usize> = Vec::new(); // how far into `cells` the frontier is
        for &c in cut {
            for &s in &adj[c as usize] {
                let si = s as usize;
                if self.stamp[si] == self.now {
                    continue;
                }
                self.stamp[si] = self.now;
                self.mark[si] = parent.len() as u32;
                parent.push(parent.len());
                cells.push(vec![s]);
                next.push(0);
            }
        }
        fn root(parent: &mut [usize], mut a: usize) -> usize {
            while parent[a] != a {
                parent[a] = parent[parent[a]];
                a = parent[a];
            }
            a
        }
        let mut done: Vec<usize> = Vec::new();
        loop {
            let growing: Vec<usize> = (0..parent.len())
                .filter(|&a| parent[a] == a && next[a] < cells[a].len())
                .collect();
            if growing.len() <= 1 {
                break;
            }
            for a in growing {
                if parent[a] != a || next[a] >= cells[a].len() {
                    continue;
                }
                let c = cells[a][next[a]] as usize;
                next[a] += 1;
                for &q in &adj[c] {
                    let qi = q as usize;
                    if self.stamp[qi] != self.now {
                        self.stamp[qi] = self.now;
                        self.mark[qi] = a as u32;
                        cells[a].push(q);
                        continue;
                    }
                    if self.mark[qi] == CUT {
                        continue;
                    }
                    let b = root(&mut parent, self.mark[qi] as usize);
                    if b != a {
                        // The searches met: one part. Keep `a`, take `b`'s cells and frontier.
                        parent[b] = a;
                        let (taken, from) = (std::mem::take(&mut cells[b]), next[b]);
                        let (seen, rest) = taken.split_at(from);
                        // Cells already walked go before `a`'s frontier, the rest after it.
                        let mut merged: Vec<u32> = cells[a][..next[a]].to_vec();
                        merged.extend_from_slice(seen);
                        let n_done = merged.len();
                        merged.extend_from_slice(&cells[a][next[a]..]);
                        merged.extend_from_slice(rest);
                        cells[a] = merged;
                        next[a] = n_done;
                        for &m in &cells[a] {
                            self.mark[m as usize] = a as u32;
                        }
                    }
                }
            }
            for a in 0..parent.len() {
                if parent[a] == a && next[a] >= cells[a].len() && !done.contains(&a) {
                    done.push(a);
                }
            }
        }
        // The parts that ran out while another still grew (all but the largest).
        let still = (0..parent.len()).any(|a| parent[a] == a && next[a] < cells[a].len());
        let mut out: Vec<Vec<u32>> = done
            .into_iter()
            .filter(|&a| parent[a] == a)
            .map(|a| std::mem::take(&mut cells[a]))
            .collect();
        if !still {
            // Every part was walked to its end: the largest is the rest of the network.
            if let Some(k) = (0..out.len()).max_by_key(|&k| (out[k].len(), std::cmp::Reverse(k))) {
                out.swap_remove(k);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Params;
    use crate::layout::{named, Layout};

    fn pockets(layout: Layout) -> (Env, Pockets) {
        let env = Env::new(layout, Params::default());
        let p = Pockets::new(&env);
        (env, p)
    }

    #[test]
    fn the_papers_layouts_and_the_presets_have_no_pocket() {
        // So the rule never acts there: Table 3's runs are those of before.
        for name in [
            "paper-1",
            "paper-2",
            "large-20x20",
            "large-50x50",
            "large-100x50",
        ] {
            for flow in ["two-way", "one-way"] {
                let (_, p) = pockets(named::get_with_flow(name, Some(flow)).unwrap());
                assert_eq!(p.cells.len(), 0, "{name} {flow}");
            }
        }
    }

    #[test]
    fn a_dead_end_branch_admits_one_robot_per_place_served_from_it() {
        // A two-cell stub up from the turntable (3,2) serves the destination at (4,0); the
        // network below is a ring. The stub is a pocket of two cells admitting one robot.
        let text = "...|D\n...|.\n+-++-+\n|S|..|\nPP+--+\n";
        let (env, p) = pockets(crate::layout::map::parse_map("stub", "stub.txt", text).unwrap());
        assert_eq!(p.around(&env, Pos::new(3, 0)), vec![(2, 1)]);
        assert_eq!(p.around(&env, Pos::new(3, 1)), vec![(2, 1)]);
        assert!(p.around(&env, Pos::new(3, 2)).is_empty());
        assert!(p.around(&env, Pos::new(1, 3)).is_empty());
    }

    #[test]
    fn the_lorr_crops_destination_rooms_are_pockets_admitting_two() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/lorr-warehouse-crop.map");
        let (env, p) = pockets(Layout::from_file(&path).unwrap());
        // The column x = 1 serving the destinations (2,19) and (2,22), and the two corridors
        // joining it to the alley x = 5: ten cells, two of them serving a destination.
        for c in [(1, 19), (1, 20), (3, 21), (1, 22)] {
            assert_eq!(p.around(&env, Pos::new(c.0, c.1)), vec![(10, 2)], "{c:?}");
        }
        assert!(p.around(&env, Pos::new(5, 20)).is_empty());
    }
}
