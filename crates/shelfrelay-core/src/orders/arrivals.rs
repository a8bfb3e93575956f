//! The arrivals of a lifelong run ([`Arrivals`]): the `poisson` stream (its own random stream,
//! stream 1 of the run seed's ChaCha8) or an order file's lines replayed at their steps, the
//! inbound dock where orders wait for a free shelf, and the per-order bookkeeping (arrival steps,
//! lead times, counters) the order statistics (`orders/stats.rs`) are made of. Uses `env`,
//! `layout`, `state` and the order settings (`orders/spec.rs`).

use super::leads::{ArrivalSteps, Leads};
use super::spec::{OrderModel, OrderSpec};
use crate::env::Env;
use crate::layout::Pos;
use crate::state::{Cargo, CargoId, Place, State};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

/// An order that has arrived but found no shelf free for it yet: it waits at the inbound dock.
#[derive(Debug, Clone, Copy)]
struct Pending {
    arrived: u64,
    shelf: Option<Pos>,
    to: u32,
}

/// The arrival process of a lifelong run and the counters of its metrics.
#[derive(Debug, Clone)]
pub struct Arrivals {
    pub(super) spec: OrderSpec,
    rng: ChaCha8Rng,
    /// `poisson`: the time of the next arrival (continuous; it arrives on the step at or after it).
    next: f64,
    /// `file`: the next line to replay.
    cursor: usize,
    /// The waiting orders for any shelf, in arrival order, each with its arrival number.
    pending: VecDeque<(u64, Pending)>,
    /// The waiting orders for a given shelf, by shelf, in arrival order: only the first of a
    /// shelf can land in a step, so a step looks at one order per such shelf, not at them all.
    by_shelf: HashMap<Pos, VecDeque<(u64, Pending)>>,
    /// Orders in `by_shelf`.
    specific: usize,
    /// Arrival numbers given so far (the order in which waiting orders are served).
    seq: u64,
    /// Per cargo not delivered yet: the step its order arrived.
    pub(super) arrived_at: ArrivalSteps,
    /// Lead times (arrival to delivery) of the orders delivered after the warm-up, as an exact
    /// histogram (`orders/leads.rs`: memory does not grow with the run).
    pub(super) leads: Leads,
    pub(super) arrived: u64,
    pub(super) delivered: u64,
    pub(super) window_arrived: u64,
    pub(super) window_delivered: u64,
    pub(super) backlog_at_warmup: u64,
    pub(super) backlog_max: u64,
    pub(super) backlog_sum: u128,
    pub(super) utilization: [u64; 5],
}

impl Arrivals {
    /// The arrival process of `spec` for a run with this seed, and the cargo on the shelves at
    /// step 0 (`poisson`: `initial_fill` of the shelves; `file`: the orders of step 0).
    pub(crate) fn new(spec: &OrderSpec, env: &Env, seed: u64) -> (Arrivals, Vec<Cargo>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(1);
        let mut a = Arrivals {
            spec: spec.clone(),
            rng,
            next: 0.0,
            cursor: 0,
            pending: VecDeque::new(),
            by_shelf: HashMap::new(),
            specific: 0,
            seq: 0,
            arrived_at: ArrivalSteps::default(),
            leads: Leads::default(),
            arrived: 0,
            delivered: 0,
            window_arrived: 0,
            window_delivered: 0,
            backlog_at_warmup: 0,
            backlog_max: 0,
            backlog_sum: 0,
            utilization: [0; 5],
        };
        let mut cargo = Vec::new();
        let n_dest = env.layout.destinations().len() as u32;
        let mut taken = vec![false; env.layout.len()];
        fn put(
            a: &mut Arrivals,
            taken: &mut [bool],
            env: &Env,
            p: Pos,
            to: u32,
            cargo: &mut Vec<Cargo>,
        ) {
            taken[env.layout.index(p)] = true;
            a.arrived_at.push(0);
            a.arrived += 1;
            cargo.push(Cargo {
                id: CargoId(cargo.len() as u32),
                to,
                place: Place::Shelf(p),
                taken_by: None,
            });
        }
        match &spec.model {
            OrderModel::Batch => {}
            OrderModel::Poisson => {
                let mut shelves = a.candidates(env);
                let n = (spec.initial_fill * shelves.len() as f64).round() as usize;
                // A partial Fisher-Yates shuffle: n distinct shelves, then sorted so cargo ids follow
                // the layout's shelf order as in the batch model.
                for k in 0..n {
                    let j = a.rng.random_range(k..shelves.len());
                    shelves.swap(k, j);
                }
                let mut chosen = shelves[..n].to_vec();
                chosen.sort_by_key(|&p| env.layout.index(p));
                for p in chosen {
                    let to = a.rng.random_range(0..n_dest);
                    put(&mut a, &mut taken, env, p, to, &mut cargo);
                }
                a.next = a.gap();
            }
            OrderModel::File(f) => {
                while let Some(o) = f.orders.get(a.cursor).filter(|o| o.step == 0).copied() {
                    a.cursor += 1;
                    let p = match o.shelf {
                        Some(p) if !taken[env.layout.index(p)] => Some(p),
                        Some(_) => None,
                        None => {
                            let free: Vec<Pos> = a
                                .candidates(env)
                                .into_iter()
                                .filter(|&p| !taken[env.layout.index(p)])
                                .collect();
                            (!free.is_empty()).then(|| free[a.rng.random_range(0..free.len())])
                        }
                    };
                    match p {
                        Some(p) => put(&mut a, &mut taken, env, p, o.to, &mut cargo),
                        None => {
                            a.arrived += 1;
                            a.wait(Pending {
                                arrived: 0,
                                shelf: o.shelf,
                                to: o.to,
                            });
                        }
                    }
                }
            }
        }
        (a, cargo)
    }

    /// Puts an order in the dock's queue (its shelf's, if it names one).
    fn wait(&mut self, o: Pending) {
        self.seq += 1;
        match o.shelf {
            Some(p) => {
                self.by_shelf.entry(p).or_default().push_back((self.seq, o));
                self.specific += 1;
            }
            None => self.pending.push_back((self.seq, o)),
        }
    }

    /// The arrival steps of every waiting order (in no particular order).
    pub(super) fn waiting_since(&self) -> impl Iterator<Item = u64> + '_ {
        self.pending
            .iter()
            .chain(self.by_shelf.values().flatten())
            .map(|(_, o)| o.arrived)
    }

    /// The shelves arriving cargo may land on.
    fn candidates(&self, env: &Env) -> Vec<Pos> {
        if self.spec.inbound.is_empty() {
            env.layout.shelves().to_vec()
        } else {
            self.spec.inbound.clone()
        }
    }

    /// An exponential gap between two Poisson arrivals, in steps.
    fn gap(&mut self) -> f64 {
        let per_step = self.spec.rate / 1000.0;
        if per_step <= 0.0 {
            return f64::INFINITY;
        }
        let u: f64 = self.rng.random::<f64>();
        -(1.0 - u).ln() / per_step
    }

    /// The horizon of the run.
    pub fn horizon(&self) -> u64 {
        self.spec.horizon
    }

    /// The orders that arrive at step `t` (appended to the dock's queue), then every waiting
    /// order that finds a shelf free put there as a new cargo of `state`, in arrival order.
    /// A shelf is free when no cargo lies on it and `reserved` does not hold it. Returns the new
    /// cargo and their shelves.
    pub(crate) fn arrive(
        &mut self,
        t: u64,
        env: &Env,
        state: &mut State,
        reserved: &dyn Fn(Pos) -> bool,
    ) -> Vec<(CargoId, Pos)> {
        let n_dest = env.layout.destinations().len() as u32;
        let measured = t > self.spec.warmup_steps();
        match &self.spec.model {
            OrderModel::Batch => return Vec::new(),
            OrderModel::Poisson => {
                while self.next <= t as f64 {
                    self.next += self.gap();
                    let to = self.rng.random_range(0..n_dest);
                    self.wait(Pending {
                        arrived: t,
                        shelf: None,
                        to,
                    });
                    self.arrived += 1;
                    self.window_arrived += measured as u64;
                }
            }
            OrderModel::File(f) => {
                let f = Arc::clone(f);
                while let Some(o) = f.orders.get(self.cursor).filter(|o| o.step <= t).copied() {
                    self.cursor += 1;
                    self.wait(Pending {
                        arrived: t,
                        shelf: o.shelf,
                        to: o.to,
                    });
                    self.arrived += 1;
                    self.window_arrived += measured as u64;
                }
            }
        }
        let mut placed = Vec::new();
        if self.pending.is_empty() && self.specific == 0 {
            return placed;
        }
        let inbound = std::mem::take(&mut self.spec.inbound);
        let candidates = if inbound.is_empty() {
            env.layout.shelves()
        } else {
            &inbound[..]
        };
        let free = |state: &State, p: Pos| state.on_shelf(env, p).is_none() && !reserved(p);
        // Every waiting order in arrival order, as if in one queue: an `any` order draws a free
        // shelf; an order for a given shelf lands if that shelf is free when its turn comes.
        // Shelves only fill during this loop, so of the orders for one shelf only the first can
        // land, and only if the shelf is free now: those heads are all that is looked at. Once no
        // shelf is free for an `any` order, none is for the later ones either. A step costs the
        // shelves with waiting orders and what lands, not the queue's length.
        let mut heads: Vec<(u64, Pos)> = self
            .by_shelf
            .iter()
            .filter(|(&p, q)| !q.is_empty() && free(state, p))
            .map(|(&p, q)| (q[0].0, p))
            .collect();
        heads.sort_unstable();
        let (mut h, mut none_free) = (0, false);
        loop {
            let any = (!none_free)
                .then(|| self.pending.front().map(|&(seq, _)| seq))
                .flatten();
            let head = heads.get(h).map(|&(seq, _)| seq);
            match (any, head) {
                (Some(a), b) if b.is_none_or(|b| a < b) => {
                    let o = self.pending[0].1;
                    match self.draw_free(candidates, &|p| free(state, p)) {
                        Some(p) => {
                            self.pending.pop_front();
                            self.arrived_at.push(o.arrived);
                            placed.push((state.add_cargo(env, p, o.to), p));
                        }
                        None => none_free = true,
                    }
                }
                (_, Some(_)) => {
                    let p = heads[h].1;
                    h += 1;
                    if free(state, p) {
                        let q = self
                            .by_shelf
                            .get_mut(&p)
                            .expect("a head's shelf has a queue");
                        let (_, o) = q.pop_front().expect("a head is in its queue");
                        if q.is_empty() {
                            self.by_shelf.remove(&p);
                        }
                        self.specific -= 1;
                        self.arrived_at.push(o.arrived);
                        placed.push((state.add_cargo(env, p, o.to), p));
                    }
                }
                _ => break,
            }
        }
        self.spec.inbound = inbound;
        placed
    }

    /// A shelf drawn uniformly among the free ones of `candidates` (a few random tries, then a
    /// scan), or `None` when none is free.
    fn draw_free(&mut self, candidates: &[Pos], free: &impl Fn(Pos) -> bool) -> Option<Pos> {
        for _ in 0..8 {
            let p = candidates[self.rng.random_range(0..candidates.len())];
            if free(p) {
                return Some(p);
            }
        }
        let open: Vec<Pos> = candidates.iter().copied().filter(|&p| free(p)).collect();
        (!open.is_empty()).then(|| open[self.rng.random_range(0..open.len())])
    }

    /// Cargo `c` was delivered at step `t`.
    pub(crate) fn delivered(&mut self, c: CargoId, t: u64) {
        self.delivered += 1;
        let arrived = self.arrived_at.deliver(c);
        if t > self.spec.warmup_steps() {
            self.window_delivered += 1;
            self.leads.push((t - arrived) as u32);
        }
    }

    /// Orders arrived and not delivered yet (waiting at the dock, on shelves or on robots).
    pub fn backlog(&self) -> u64 {
        self.arrived - self.delivered
    }

    /// Orders arrived so far.
    pub fn arrived(&self) -> u64 {
        self.arrived
    }

    /// Orders waiting for a free shelf.
    pub fn at_dock(&self) -> usize {
        self.pending.len() + self.specific
    }
}
