//! The time series hook of the world ([`World::record_series`], [`World::series`]): a row of
//! counts (cargo delivered, robots by activity, waits; a lifelong run's arrivals and backlog)
//! every few steps, into [`Series`]. Reads the world; changes nothing in the run.

use super::World;
use crate::metrics::Series;

impl World {
    /// Starts recording the time series ([`Series`]), one row every `every` steps (at least 1)
    /// from now on, beginning with a row for the current step. Changes nothing in the run.
    pub fn record_series(&mut self, every: u64) {
        self.series = Some(Series::new(every));
        self.push_series_row();
    }

    /// The time series recorded so far, with a last row for the current step when that step is
    /// not one of the samples; `None` unless [`World::record_series`] was called.
    pub fn series(&self) -> Option<Series> {
        let mut s = self.series.clone()?;
        if s.last_t() != Some(self.state.t) {
            let (counts, waits) = self.series_counts();
            s.push(self.state.t, self.state.delivered(), counts, waits);
            if let Some(a) = &self.arrivals {
                s.push_orders(a.arrived(), a.backlog());
            }
        }
        Some(s)
    }

    /// Robots by activity now (the series' five columns) and the waits started so far.
    pub(super) fn series_counts(&self) -> ([u32; 5], u64) {
        let mut counts = [0u32; 5];
        let mut waits = 0;
        for r in &self.robots {
            counts[r.activity(&self.env) as usize] += 1;
            waits += r.stats.waits;
        }
        (counts, waits)
    }

    /// Pushes the row of the current step onto the series being recorded, if any.
    pub(super) fn push_series_row(&mut self) {
        let (counts, waits) = self.series_counts();
        let (t, delivered) = (self.state.t, self.state.delivered());
        if let Some(s) = self.series.as_mut() {
            s.push(t, delivered, counts, waits);
            if let Some(a) = &self.arrivals {
                s.push_orders(a.arrived(), a.backlog());
            }
        }
    }
}
