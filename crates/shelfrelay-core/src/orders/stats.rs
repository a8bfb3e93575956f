//! The order statistics of a lifelong run: the end-of-step accounting after the warm-up (backlog,
//! robots by activity) and the lifelong metrics ([`OrderStats`]) made from the bookkeeping of
//! [`Arrivals`]. Uses `metrics`, `state`, `orders/arrivals.rs` and `orders/spec.rs`.

use super::arrivals::Arrivals;
use super::spec::OrderModel;
use crate::metrics::{OrderStats, Utilization};
use crate::state::{Place, State};

impl Arrivals {
    /// The end of step `t`: counts the backlog and the robots by activity (`counts`, as the time
    /// series' columns) into the metrics after the warm-up.
    pub(crate) fn end_step(&mut self, t: u64, counts: impl FnOnce() -> [u32; 5]) {
        let backlog = self.backlog();
        let warmup = self.spec.warmup_steps();
        if t == warmup {
            self.backlog_at_warmup = backlog;
        }
        if t > warmup {
            self.backlog_max = self.backlog_max.max(backlog);
            self.backlog_sum += backlog as u128;
            for (u, c) in self.utilization.iter_mut().zip(counts()) {
                *u += c as u64;
            }
        }
    }

    /// The lifelong metrics after step `t` (the measured window is the steps after the warm-up).
    /// Orders still waiting at the end count with their age then (a lower bound of their lead
    /// time), so that an order a strategy leaves waiting is not left out of the lead times.
    pub fn stats(&self, t: u64, state: &State) -> OrderStats {
        let warmup = self.spec.warmup_steps();
        let window = t.saturating_sub(warmup);
        let per_k = |n: u64| {
            if window == 0 {
                0.0
            } else {
                1000.0 * n as f64 / window as f64
            }
        };
        let mut ages = Vec::new();
        let waiting = state
            .cargo_list()
            .iter()
            .filter(|c| !matches!(c.place, Place::Delivered(_)))
            .map(|c| self.arrived_at.get(c.id))
            .chain(self.waiting_since());
        let mut oldest = None;
        for arrived in waiting {
            let age = (t - arrived) as u32;
            oldest = oldest.max(Some(age));
            ages.push(age);
        }
        let leads = self.leads.summary(ages);
        let backlog = self.backlog();
        let growth = backlog.saturating_sub(if t >= warmup {
            self.backlog_at_warmup
        } else {
            0
        });
        let robot_steps: u64 = self.utilization.iter().sum();
        let share = |k: usize| {
            if robot_steps == 0 {
                0.0
            } else {
                self.utilization[k] as f64 / robot_steps as f64
            }
        };
        OrderStats {
            model: self.spec.get("orders").unwrap_or_default(),
            order_rate: matches!(self.spec.model, OrderModel::Poisson).then_some(self.spec.rate),
            initial_fill: matches!(self.spec.model, OrderModel::Poisson)
                .then_some(self.spec.initial_fill),
            horizon: self.spec.horizon,
            warmup,
            arrived: self.arrived,
            delivered: self.delivered,
            window_arrived: self.window_arrived,
            window_delivered: self.window_delivered,
            offered: per_k(self.window_arrived),
            throughput: per_k(self.window_delivered),
            lead_mean: leads.mean,
            lead_p50: leads.p50,
            lead_p95: leads.p95,
            lead_max: leads.max,
            backlog,
            oldest_waiting: oldest,
            at_dock: self.at_dock() as u64,
            backlog_max: self.backlog_max,
            backlog_mean: if window == 0 {
                0.0
            } else {
                self.backlog_sum as f64 / window as f64
            },
            saturated: growth > 10 && growth as f64 > 0.1 * self.window_arrived as f64,
            utilization: Utilization {
                moving: share(0),
                handling: share(1),
                waiting: share(2),
                idle: share(3),
                parked: share(4),
            },
        }
    }
}
