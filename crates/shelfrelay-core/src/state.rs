//! The global orders list and what every robot may observe: "robots have access to a global orders
//! list, with states cargo units with their location and intended destination". It holds the ids
//! ([`RobotId`] for `R`, [`CargoId`] for `C`), each cargo's destination `TO(C, D)` and [`Place`]
//! (`ON_SHELF(C, S)`, `CARRYING(R, C)`, or delivered), the occupancy of the tracks (`EMPTY(T)`),
//! the reservations of the global orders list (which robot has taken each order, which robot
//! holds each alley: "a global orders list allows for corridor reservation"), and running counters
//! over it (cargo on the left and right shelves of each alley, `Σ ON_SHELF(C*, S(xa-1, *))` and
//! `Σ ON_SHELF(C*, S(xa+1, *))`, free cargo, open alleys) that Algorithm 2 reads in O(1). It also
//! makes the orders a run starts with (the order model). Strategies read this and [`Env`], never
//! the world; only the world changes it, through the few `pub(crate)` methods at the end.

use crate::env::Env;
use crate::graph::planner::GoalCells;
use crate::layout::{Cell, Pos};
use rand::Rng;
use serde::Serialize;

/// A robot `R`, by index (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct RobotId(pub u32);

/// A cargo `C`, by index (0-based, in the reading order of the shelves it starts on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct CargoId(pub u32);

/// Where a cargo is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Place {
    /// `ON_SHELF(C, S)`.
    Shelf(Pos),
    /// `CARRYING(R, C)`.
    Robot(RobotId),
    /// Dropped into the destination of this index.
    Delivered(u32),
}

/// One entry of the global orders list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Cargo {
    pub id: CargoId,
    /// `TO(C, D)`: the index of the destination it must reach.
    pub to: u32,
    pub place: Place,
    /// The robot that has taken this order (reserved it), if any.
    pub taken_by: Option<RobotId>,
}

/// What changes during a run and every robot can see: the global orders list and the occupancy of
/// the tracks (`EMPTY(T)`).
#[derive(Debug, Clone)]
pub struct State {
    /// The current step (0 before the first `step()`).
    pub t: u64,
    /// The orders from id `base` on (every one, unless delivered cargo are retired).
    cargo: Vec<Cargo>,
    /// The id of `cargo[0]`: orders before it were delivered and retired.
    base: u32,
    /// How many orders at the front of `cargo` are delivered.
    front: usize,
    /// Whether delivered orders at the front are dropped (a run with arriving orders, whose
    /// list would otherwise grow with the run).
    retire: bool,
    shelf: Vec<Option<CargoId>>,
    occupant: Vec<Option<RobotId>>,
    holders: Vec<Option<RobotId>>,
    free_on_shelves: usize,
    delivered: usize,
    /// Counters the strategies read instead of rescanning shelves, kept by the few methods that
    /// change cargo places and reservations (`set_shelf`, `set_free`, `set_holder`).
    counts: Counts,
}

/// Running counts over the global orders list (see [`State::alley_counts`]).
#[derive(Debug, Clone, Default)]
struct Counts {
    /// Per alley: cargo on its left shelves, cargo on its right shelves, free cargo on its left.
    left: Vec<u32>,
    right: Vec<u32>,
    free_left: Vec<u32>,
    /// Alleys with a free cargo on the left that no robot holds.
    open: usize,
    /// Per robot: the alley it holds (`u32::MAX`: none).
    held: Vec<u32>,
    /// The free cargo (on a shelf, not taken), in no particular order, and each one's index in it
    /// (by position in `State::cargo`).
    free: Vec<CargoId>,
    free_at: Vec<u32>,
    /// Per column x: cargo on the shelves of that column.
    column: Vec<u32>,
    /// The pick cells (the handling cell on the right) of the cargo on shelves.
    shelf_pick: GoalCells,
}

impl State {
    /// The global orders list: every order, except in a run with arriving orders, which keeps
    /// the orders from the oldest one not delivered on (delivered ones before it are retired, so
    /// that memory does not grow with the run); the first one's id is [`State::first_kept`].
    pub fn cargo_list(&self) -> &[Cargo] {
        &self.cargo
    }

    /// How many orders there have been in all (delivered and retired ones too): the next id.
    pub fn cargo_count(&self) -> usize {
        self.base as usize + self.cargo.len()
    }

    /// The id of the first order [`State::cargo_list`] keeps (0 unless orders were retired).
    pub fn first_kept(&self) -> u32 {
        self.base
    }

    /// Whether order `c` is kept (it exists and was not retired after its delivery).
    pub fn has_cargo(&self, c: CargoId) -> bool {
        c.0 >= self.base && ((c.0 - self.base) as usize) < self.cargo.len()
    }

    /// One order (one that is kept: see [`State::has_cargo`]).
    pub fn cargo(&self, c: CargoId) -> &Cargo {
        &self.cargo[self.at(c)]
    }

    /// The position of order `c` in `cargo` (and `free_at`).
    fn at(&self, c: CargoId) -> usize {
        (c.0 - self.base) as usize
    }

    /// `ON_SHELF(C, S)`: the cargo on the shelf at `p`, if any.
    pub fn on_shelf(&self, env: &Env, p: Pos) -> Option<CargoId> {
        self.shelf[env.layout.index(p)]
    }

    /// The cargo on the shelf at `p` if no robot has taken it.
    pub fn free_cargo_on(&self, env: &Env, p: Pos) -> Option<CargoId> {
        self.on_shelf(env, p)
            .filter(|c| self.cargo(*c).taken_by.is_none())
    }

    /// `EMPTY(T)` negated: the robot on cell `p`, if any.
    pub fn occupant(&self, env: &Env, p: Pos) -> Option<RobotId> {
        self.occupant[env.layout.index(p)]
    }

    /// The robot holding alley `a` in the global orders list.
    pub fn alley_holder(&self, a: usize) -> Option<RobotId> {
        self.holders[a]
    }

    /// How many cargo lie on shelves, not taken by any robot.
    pub fn free_on_shelves(&self) -> usize {
        self.free_on_shelves
    }

    /// How many cargo have reached their destination.
    pub fn delivered(&self) -> usize {
        self.delivered
    }

    /// For alley `a`: the cargo on its left shelves (`Σ ON_SHELF(C*, S(xa-1, *))`), on its right
    /// shelves (`Σ ON_SHELF(C*, S(xa+1, *))`), and the free cargo (not taken) on its left. O(1).
    pub fn alley_counts(&self, a: usize) -> (u32, u32, u32) {
        (
            self.counts.left[a],
            self.counts.right[a],
            self.counts.free_left[a],
        )
    }

    /// How many alleys have a free cargo on their left shelves and no robot holding them. O(1).
    pub fn open_alleys(&self) -> usize {
        self.counts.open
    }

    /// The alley robot `r` holds in the global orders list, if any. O(1).
    pub fn held_by(&self, r: RobotId) -> Option<usize> {
        match self.counts.held[r.0 as usize] {
            u32::MAX => None,
            a => Some(a as usize),
        }
    }

    /// Whether a cargo lies on a shelf at a column before `x - 1`, from where it may be handed on
    /// to the shelves left of column `x`. O(x).
    pub fn cargo_upstream_of(&self, x: u32) -> bool {
        self.counts.column[..(x as usize).saturating_sub(1)]
            .iter()
            .any(|&n| n > 0)
    }

    /// The cells a robot picks the cargo on shelves from (each one's handling cell on the right
    /// of its shelf), taken or not: the nearest-free-cargo search's sources, which change when a
    /// cargo leaves or reaches a shelf, not with every reservation. O(1).
    pub fn shelf_pick_cells(&self) -> &GoalCells {
        &self.counts.shelf_pick
    }

    /// The free cargo (on a shelf, taken by no robot), in no particular order.
    pub fn free_cargo(&self) -> &[CargoId] {
        &self.counts.free
    }

    fn is_open(&self, a: usize) -> bool {
        self.counts.free_left[a] > 0 && self.holders[a].is_none()
    }

    /// Puts cargo `c` on the shelf at `p` or (`None`) takes the cargo there off it, keeping the
    /// per-alley counts.
    fn set_shelf(&mut self, env: &Env, p: Pos, c: Option<CargoId>) {
        let pi = env.layout.index(p);
        let delta: i64 = match (self.shelf[pi].is_some(), c.is_some()) {
            (false, true) => 1,
            (true, false) => -1,
            _ => 0,
        };
        self.shelf[pi] = c;
        if let Some(q) = env.layout.handling_cell(p, 1) {
            self.counts
                .shelf_pick
                .set(q.x as usize, q.y as usize, c.is_some());
        }
        let x = p.x as usize;
        self.counts.column[x] = (self.counts.column[x] as i64 + delta) as u32;
        if let Some(l) = env.alley_left_of(pi) {
            self.counts.left[l] = (self.counts.left[l] as i64 + delta) as u32;
        }
        if let Some(r) = env.alley_right_of(pi) {
            self.counts.right[r] = (self.counts.right[r] as i64 + delta) as u32;
        }
    }

    /// Marks the cargo `c`, on the shelf at `p`, free (`true`: on the shelf and taken by no
    /// robot) or not, keeping `free_on_shelves`, the free list and the per-alley counts.
    fn set_free(&mut self, env: &Env, c: CargoId, p: Pos, free: bool) {
        let ci = self.at(c);
        if free {
            self.free_on_shelves += 1;
            self.counts.free_at[ci] = self.counts.free.len() as u32;
            self.counts.free.push(c);
        } else {
            self.free_on_shelves -= 1;
            let at = self.counts.free_at[ci] as usize;
            self.counts.free.swap_remove(at);
            if let Some(&moved) = self.counts.free.get(at) {
                let mi = self.at(moved);
                self.counts.free_at[mi] = at as u32;
            }
            self.counts.free_at[ci] = u32::MAX;
        }
        if let Some(a) = env.alley_left_of(env.layout.index(p)) {
            let was = self.is_open(a);
            if free {
                self.counts.free_left[a] += 1;
            } else {
                self.counts.free_left[a] -= 1;
            }
            self.counts.open = self.counts.open + self.is_open(a) as usize - was as usize;
        }
    }

    /// Sets the robot holding alley `a` in the global orders list.
    pub(crate) fn set_holder(&mut self, a: usize, r: Option<RobotId>) {
        let was = self.is_open(a);
        if let Some(old) = self.holders[a] {
            if self.counts.held[old.0 as usize] == a as u32 {
                self.counts.held[old.0 as usize] = u32::MAX;
            }
        }
        self.holders[a] = r;
        if let Some(new) = r {
            self.counts.held[new.0 as usize] = a as u32;
        }
        self.counts.open = self.counts.open + self.is_open(a) as usize - was as usize;
    }

    /// The state a run starts in: the orders `cargo` on their shelves, free, no robot on a track
    /// yet (the world places them with [`State::set_occupant`]), for `robots` robots.
    pub(crate) fn new(env: &Env, cargo: Vec<Cargo>, robots: usize) -> State {
        let layout = &env.layout;
        let mut shelf = vec![None; layout.len()];
        for c in &cargo {
            if let Place::Shelf(p) = c.place {
                shelf[layout.index(p)] = Some(c.id);
            }
        }
        let n_cargo = cargo.len();
        let n_alleys = env.alleys.len();
        let mut state = State {
            t: 0,
            cargo,
            base: 0,
            front: 0,
            retire: false,
            shelf: vec![None; layout.len()],
            occupant: vec![None; layout.len()],
            holders: vec![None; n_alleys],
            free_on_shelves: 0,
            delivered: 0,
            counts: Counts {
                left: vec![0; n_alleys],
                right: vec![0; n_alleys],
                free_left: vec![0; n_alleys],
                open: 0,
                held: vec![u32::MAX; robots],
                free: Vec::with_capacity(n_cargo),
                free_at: vec![u32::MAX; n_cargo],
                column: vec![0; layout.width() as usize],
                shelf_pick: GoalCells::new(layout.width() as usize, layout.height() as usize),
            },
        };
        for (pi, c) in shelf.into_iter().enumerate() {
            if let Some(c) = c {
                let p = layout.pos(pi);
                state.set_shelf(env, p, Some(c));
                state.set_free(env, c, p, true);
            }
        }
        state
    }

    /// A new order arrives (a run with arriving orders): a cargo for destination `to` on the empty
    /// shelf at `p`, free, with the next id.
    pub(crate) fn add_cargo(&mut self, env: &Env, p: Pos, to: u32) -> CargoId {
        let c = CargoId(self.cargo_count() as u32);
        self.cargo.push(Cargo {
            id: c,
            to,
            place: Place::Shelf(p),
            taken_by: None,
        });
        self.counts.free_at.push(u32::MAX);
        self.set_shelf(env, p, Some(c));
        self.set_free(env, c, p, true);
        c
    }

    /// Sets the robot on track cell `p` (`None`: `EMPTY(T)`).
    pub(crate) fn set_occupant(&mut self, env: &Env, p: Pos, r: Option<RobotId>) {
        self.occupant[env.layout.index(p)] = r;
    }

    /// Robot `r` takes the order `c`, a free cargo on a shelf (`GOTO_PICK`): no other robot
    /// chooses it.
    pub(crate) fn take(&mut self, env: &Env, c: CargoId, r: RobotId) {
        let ci = self.at(c);
        let Place::Shelf(p) = self.cargo[ci].place else {
            unreachable!("strategies choose cargo on shelves")
        };
        self.cargo[ci].taken_by = Some(r);
        self.set_free(env, c, p, false);
    }

    /// Robot `r` gives back the order `c` if it had taken it and the cargo is still on its shelf.
    pub(crate) fn give_back(&mut self, env: &Env, c: CargoId, r: RobotId) {
        let ci = self.at(c);
        let cargo = &mut self.cargo[ci];
        if let (Some(by), Place::Shelf(p)) = (cargo.taken_by, cargo.place) {
            if by == r {
                cargo.taken_by = None;
                self.set_free(env, c, p, true);
            }
        }
    }

    /// `PICK_CARGO(R, C)` takes effect: the cargo leaves its shelf, `CARRYING(R, C)`.
    pub(crate) fn pick(&mut self, env: &Env, c: CargoId, r: RobotId) {
        if let Place::Shelf(p) = self.cargo(c).place {
            self.set_shelf(env, p, None);
        }
        let ci = self.at(c);
        self.cargo[ci].place = Place::Robot(r);
    }

    /// The drop of `DROP_RIGHT` takes effect: the cargo lies on the shelf at `p`, free again.
    pub(crate) fn drop_on_shelf(&mut self, env: &Env, c: CargoId, p: Pos) {
        let ci = self.at(c);
        let cargo = &mut self.cargo[ci];
        cargo.taken_by = None;
        cargo.place = Place::Shelf(p);
        self.set_shelf(env, p, Some(c));
        self.set_free(env, c, p, true);
    }

    /// `DROP_CARGO(R, D)` takes effect: the cargo is delivered to destination `d`.
    pub(crate) fn deliver(&mut self, c: CargoId, d: u32) {
        let ci = self.at(c);
        let cargo = &mut self.cargo[ci];
        cargo.taken_by = None;
        cargo.place = Place::Delivered(d);
        self.delivered += 1;
        while matches!(self.cargo.get(self.front), Some(k) if matches!(k.place, Place::Delivered(_)))
        {
            self.front += 1;
        }
        // Drop the delivered front once it is half the list (amortized O(1) per order).
        if self.retire && self.front >= RETIRE_MIN && 2 * self.front >= self.cargo.len() {
            self.cargo.drain(..self.front);
            self.counts.free_at.drain(..self.front);
            self.base += self.front as u32;
            self.front = 0;
        }
    }

    /// From now on, delivered orders before the oldest one not delivered are dropped from the
    /// list (a run with arriving orders; see [`State::cargo_list`]).
    pub(crate) fn retire_delivered(&mut self) {
        self.retire = true;
    }

    /// Checks the orders list and its counters, for tests (see
    /// [`World::check_invariants`](crate::world::World::check_invariants)): `on_track` robots
    /// stand on the tracks and robot `r` carries `carrying[r]`.
    pub(crate) fn check_invariants(
        &self,
        env: &Env,
        on_track: usize,
        carrying: &[Option<CargoId>],
    ) -> std::result::Result<(), String> {
        let layout = &env.layout;
        if self.occupant.iter().filter(|o| o.is_some()).count() != on_track {
            return Err("occupancy counts a robot that is not there".into());
        }
        let mut delivered = 0;
        for c in &self.cargo {
            match c.place {
                Place::Shelf(p) => {
                    if self.shelf[layout.index(p)] != Some(c.id) {
                        return Err(format!("cargo {} should be on shelf {p}", c.id.0));
                    }
                }
                Place::Robot(r) => {
                    if carrying[r.0 as usize] != Some(c.id) {
                        return Err(format!("cargo {} should be on robot {}", c.id.0, r.0));
                    }
                }
                Place::Delivered(_) => delivered += 1,
            }
        }
        let on_shelves = self.shelf.iter().filter(|s| s.is_some()).count();
        let carried = carrying.iter().filter(|c| c.is_some()).count();
        // Retired orders were all delivered.
        let delivered = delivered + self.base as usize;
        if on_shelves + carried + delivered != self.cargo_count() || delivered != self.delivered {
            return Err(format!(
                "cargo not conserved: {on_shelves} on shelves + {carried} carried + {delivered} delivered != {}",
                self.cargo_count()
            ));
        }
        if self
            .cargo
            .iter()
            .enumerate()
            .any(|(i, c)| c.id.0 != self.base + i as u32)
        {
            return Err("the kept orders' ids do not follow their positions".into());
        }
        let free = self
            .cargo
            .iter()
            .filter(|c| matches!(c.place, Place::Shelf(_)) && c.taken_by.is_none())
            .count();
        if free != self.free_on_shelves || free != self.counts.free.len() {
            return Err(format!(
                "free cargo count {} != {free}",
                self.free_on_shelves
            ));
        }
        let counts = &self.counts;
        for (a, alley) in env.alleys.iter().enumerate() {
            let on = |ps: &[Pos]| {
                ps.iter()
                    .filter(|&&p| self.on_shelf(env, p).is_some())
                    .count() as u32
            };
            let free_left = alley
                .left
                .iter()
                .filter(|&&p| self.free_cargo_on(env, p).is_some())
                .count() as u32;
            if (counts.left[a], counts.right[a], counts.free_left[a])
                != (on(&alley.left), on(&alley.right), free_left)
            {
                return Err(format!(
                    "alley {} counters do not match its shelves",
                    alley.x
                ));
            }
        }
        let open = (0..env.alleys.len()).filter(|&a| self.is_open(a)).count();
        if open != counts.open {
            return Err(format!("open alley count {} != {open}", counts.open));
        }
        Ok(())
    }
}

/// Delivered orders are retired only once this many are at the front of the list.
const RETIRE_MIN: usize = 1024;

/// The orders a run starts with: a cargo on every stocked shelf, in the layout's shelf order, each
/// with a destination `TO(C, D)` drawn uniformly from `rng`.
pub(crate) fn initial_orders(env: &Env, rng: &mut impl Rng) -> Vec<Cargo> {
    let layout = &env.layout;
    let n_dest = layout.destinations().len() as u32;
    let mut cargo = Vec::new();
    for &p in layout.shelves() {
        if layout.cell(p) == (Cell::Shelf { stocked: true }) {
            cargo.push(Cargo {
                id: CargoId(cargo.len() as u32),
                to: rng.random_range(0..n_dest),
                place: Place::Shelf(p),
                taken_by: None,
            });
        }
    }
    cargo
}
