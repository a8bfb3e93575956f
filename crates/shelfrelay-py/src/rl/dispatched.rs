//! The strategy of every robot of a dispatched world: it hands each decision to Python through
//! the episode's coroutine (see the parent module), with the decision's observation, its action
//! mask and, with frames on, a picture of the world.

use super::candidates::{drop_candidates, nearest_free, shelf_of, Candidate};
use super::{Decision, Suspender};
use shelfrelay_core as core;
use std::sync::atomic::Ordering;
use std::sync::Arc;

use core::env::Env;
use core::graph::planner::Planner;
use core::layout::{Axis, Cell, Pos};
use core::state::{CargoId, Place, State};
use core::strategy::{Ctx, DropTarget, PickChoice, Strategy};

/// Values before the neighbourhood and the candidates: decision kind (0 pick, 1 drop), x / width,
/// y / height, the robot's waits / 50 (at most 1), free cargo / all cargo, delivered / all cargo,
/// step / step budget.
const OBS_HEAD: usize = 7;
/// The 8 cells around the robot: 1 another robot is there, 0 a free track, -1 no track.
const OBS_AROUND: usize = 8;
/// Per candidate: allowed (0/1), path cost / scale (at most 1), its cell x / width and y / height,
/// its cargo's destination x / width and y / height, and the other robots in the alley the robot
/// handles it from / 10 (at most 1; see [`robots_in_alley`]).
const OBS_PER_CANDIDATE: usize = 7;

/// The length of the observation with `k` candidates.
pub fn observation_size(k: usize) -> usize {
    OBS_HEAD + OBS_AROUND + OBS_PER_CANDIDATE * k
}

/// The strategy of every robot of a dispatched world.
pub(super) struct Dispatched {
    pub(super) k: usize,
    pub(super) suspend: Suspender,
    pub(super) env: Arc<Env>,
    pub(super) own: Planner,
    /// After the robot was told "no work now" (action `k`): the free cargo it declined, each with
    /// its shelf, sorted. It is not asked again until a free cargo appears that is not in this
    /// list where it lies now (a hand-over, an arriving order, a cargo put back), so a parked
    /// robot costs no decisions.
    pub(super) declined: Option<Vec<(u32, Pos)>>,
    /// Whether each decision carries a [`frame`] (for `render`).
    pub(super) frames: bool,
    /// The number of robots in the world.
    pub(super) robots: usize,
}

impl Dispatched {
    /// Suspends the world with the decision; returns the action it is resumed with.
    fn ask(&self, d: Decision) -> u32 {
        let y = self.suspend.load(Ordering::Relaxed);
        assert!(
            !y.is_null(),
            "a dispatched strategy runs inside its episode's coroutine"
        );
        #[allow(unsafe_code)]
        // SAFETY: `y` is the yielder of the coroutine this call runs in: the coroutine stores it
        // before it steps the world, and the world calls its strategies only from there, so the
        // yielder is alive and this is its coroutine's stack.
        unsafe {
            (*y).suspend(d)
        }
    }

    fn observation(&self, ctx: &Ctx, drop: bool, cands: &[Candidate]) -> Vec<f32> {
        let env = &self.env;
        let l = &env.layout;
        let (w, h) = (l.width() as f32, l.height() as f32);
        let at = env.graph.cell_of(ctx.at);
        let n = ctx.state.cargo_count().max(1) as f32;
        let wts = env.params.weights;
        let scale = (2 * (l.width() + l.height()) * (wts.gt + wts.gf)).max(1) as f32;
        let mut o = Vec::with_capacity(observation_size(self.k));
        o.extend([
            drop as u8 as f32,
            at.x as f32 / w,
            at.y as f32 / h,
            (ctx.waits as f32 / 50.0).min(1.0),
            ctx.state.free_on_shelves() as f32 / n,
            ctx.state.delivered() as f32 / n,
            (ctx.state.t as f32 / env.params.max_steps.max(1) as f32).min(1.0),
        ]);
        for (dx, dy) in [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let (x, y) = (at.x as i64 + dx, at.y as i64 + dy);
            let v = if x < 0 || y < 0 || x >= l.width() as i64 || y >= l.height() as i64 {
                -1.0
            } else {
                let p = Pos::new(x as u32, y as u32);
                if !l.cell(p).is_track() {
                    -1.0
                } else if ctx.state.occupant(env, p).is_some() {
                    1.0
                } else {
                    0.0
                }
            };
            o.push(v);
        }
        for i in 0..self.k {
            match cands.get(i) {
                Some(c) => o.extend([
                    1.0,
                    (c.cost as f32 / scale).min(1.0),
                    c.cell.x as f32 / w,
                    c.cell.y as f32 / h,
                    c.dest.x as f32 / w,
                    c.dest.y as f32 / h,
                    // A pick is handled from the shelf's right (as `individual` picks), a drop
                    // (a destination or a hand-over shelf) from its left.
                    (robots_in_alley(
                        env,
                        ctx,
                        if drop {
                            c.cell.x.wrapping_sub(1)
                        } else {
                            c.cell.x + 1
                        },
                    ) as f32
                        / 10.0)
                        .min(1.0),
                ]),
                None => o.extend([0.0; OBS_PER_CANDIDATE]),
            }
        }
        o
    }
}

/// The number of robots other than the deciding one on the vertical tracks (an alley's cells, not the
/// turntables where it meets a corridor) of column `x`: what the robot observes of the occupied
/// tracks (`EMPTY(T)`) about the alley a candidate is handled from. 0 for a column outside the
/// layout.
fn robots_in_alley(env: &Env, ctx: &Ctx, x: u32) -> usize {
    let l = &env.layout;
    if x >= l.width() {
        return 0;
    }
    let mut seen: Vec<u32> = (0..l.height())
        .map(|y| Pos::new(x, y))
        .filter(|&p| matches!(l.cell(p), Cell::Track(Axis::Vertical, _)))
        .filter_map(|p| ctx.state.occupant(env, p))
        .filter(|&r| r != ctx.robot)
        .map(|r| r.0)
        .collect();
    // A robot moving between two cells occupies both: count it once.
    seen.sort_unstable();
    seen.dedup();
    seen.len()
}

/// A picture of the world for `render`, as `u32`s: the number of occupied cells, then `x, y,
/// robot` for each (a moving robot occupies the cells it moves between); the number of cargo on
/// shelves, then `x, y` for each; then one value per robot: 1 if it carries a cargo, else 0.
fn frame(env: &Env, state: &State, robots: usize) -> Vec<u32> {
    let l = &env.layout;
    let mut occupied = Vec::new();
    for y in 0..l.height() {
        for x in 0..l.width() {
            let p = Pos::new(x, y);
            if let Some(r) = state.occupant(env, p) {
                occupied.extend([x, y, r.0]);
            }
        }
    }
    let mut out = vec![(occupied.len() / 3) as u32];
    out.extend(occupied);
    let mut carrying = vec![0u32; robots];
    let mut on_shelves = Vec::new();
    for c in state.cargo_list() {
        match c.place {
            Place::Shelf(p) => on_shelves.extend([p.x, p.y]),
            Place::Robot(r) => carrying[r.0 as usize] = 1,
            Place::Delivered(_) => {}
        }
    }
    out.push((on_shelves.len() / 2) as u32);
    out.extend(on_shelves);
    out.push(carrying.len() as u32);
    out.extend(carrying);
    out
}

/// The free cargo on shelves as `(id, y, x)` keys (the order a declined list is sorted in).
fn free_places(state: &State) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
    state
        .free_cargo()
        .iter()
        .filter_map(move |&c| shelf_of(state, c).map(|p| (c.0, p.y, p.x)))
}

impl Strategy for Dispatched {
    fn name(&self) -> &'static str {
        "dispatched"
    }

    fn has_work(&self, ctx: &Ctx) -> bool {
        if ctx.state.free_on_shelves() == 0 {
            return false;
        }
        match &self.declined {
            None => true,
            Some(seen) => free_places(ctx.state).any(|c| {
                seen.binary_search_by_key(&c, |&(id, p)| (id, p.y, p.x))
                    .is_err()
            }),
        }
    }

    fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
        let env = self.env.clone();
        let dests = env.layout.destinations();
        // The built-in's search first (on the world's planner, so the world reuses its path as it
        // would), then the candidates' costs from the robot's own planner.
        let first = core::strategy::individual::Individual
            .choose_pick(ctx)?
            .cargo;
        let chosen = nearest_free(&mut self.own, &env, ctx.state, ctx.at, first, self.k);
        let cands: Vec<Candidate> = chosen
            .iter()
            .map(|&(cost, c)| Candidate {
                cell: shelf_of(ctx.state, c).expect("free cargo is on a shelf"),
                dest: dests[ctx.state.cargo(c).to as usize],
                cost,
            })
            .collect();
        let mut mask = vec![0u8; self.k + 1];
        mask[..cands.len()].iter_mut().for_each(|m| *m = 1);
        mask[self.k] = 1;
        let obs = self.observation(ctx, false, &cands);
        let a = self.ask(Decision {
            robot: ctx.robot.0,
            drop: false,
            t: ctx.state.t,
            delivered: ctx.state.delivered(),
            obs,
            mask,
            frame: if self.frames {
                frame(&self.env, ctx.state, self.robots)
            } else {
                Vec::new()
            },
        }) as usize;
        self.declined = (a >= chosen.len()).then(|| {
            let mut seen: Vec<(u32, Pos)> = ctx
                .state
                .free_cargo()
                .iter()
                .filter_map(|&c| shelf_of(ctx.state, c).map(|p| (c.0, p)))
                .collect();
            seen.sort_unstable_by_key(|&(id, p)| (id, p.y, p.x));
            seen
        });
        (a < chosen.len()).then(|| PickChoice {
            cargo: chosen[a].1,
            hold: None,
        })
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, _held: Option<usize>) -> DropTarget {
        let to = ctx.state.cargo(cargo).to;
        let env = self.env.clone();
        let cands = drop_candidates(
            &mut self.own,
            &env,
            ctx.state,
            ctx.at,
            to,
            ctx.avoid,
            self.k,
        );
        if cands.len() == 1 {
            return DropTarget::Destination(to);
        }
        let mut mask = vec![0u8; self.k + 1];
        mask[..cands.len()].iter_mut().for_each(|m| *m = 1);
        let obs = self.observation(ctx, true, &cands);
        match self.ask(Decision {
            robot: ctx.robot.0,
            drop: true,
            t: ctx.state.t,
            delivered: ctx.state.delivered(),
            obs,
            mask,
            frame: if self.frames {
                frame(&self.env, ctx.state, self.robots)
            } else {
                Vec::new()
            },
        }) {
            a if a >= 1 && (a as usize) < cands.len() => DropTarget::Shelf(cands[a as usize].cell),
            _ => DropTarget::Destination(to),
        }
    }
}
