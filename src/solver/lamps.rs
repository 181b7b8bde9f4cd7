//! The lamps' statistics of the folded loops, kept per distinct monitor value as columns and
//! updated branch-free (shared by `folded` and `sparse`).

use super::{observe, AmpStats};

/// Whether a state is non-finite or a value beyond `blowup` (NaN counts): the point where a
/// folded loop leaves its selects for the per-amplifier path, which names the first monitor.
#[inline(always)]
pub(super) fn beyond(states: &[f64], values: &[f64], blowup: f64) -> bool {
    // Negated on purpose: NaN must count, and `>` would let it pass. (Or-ed comparisons, not a
    // sum: the loops vectorise.)
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let states = states.iter().fold(false, |b, v| b | !(v.abs() <= f64::MAX));
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let values = values.iter().fold(false, |b, v| b | !(v.abs() <= blowup));
    states | values
}

/// The lamps' statistics per distinct monitor value, as columns (what `AmpStats::observe` does
/// to one amplifier, done to all of them by selects). Monitors sharing a value share its stats.
pub(super) struct Lamps {
    pub(super) peak: Vec<f64>,
    pub(super) peak_time: Vec<f64>,
    /// NaN while never over.
    pub(super) first_over: Vec<f64>,
    pub(super) time_over: Vec<f64>,
}

impl Lamps {
    pub(super) fn new(len: usize) -> Lamps {
        Lamps {
            peak: vec![0.0; len],
            peak_time: vec![0.0; len],
            first_over: vec![f64::NAN; len],
            time_over: vec![0.0; len],
        }
    }

    /// `AmpStats::observe` for every value, branch-free.
    #[inline(always)]
    pub(super) fn observe(&mut self, obs: &[f64], t: f64, h: f64, limit: f64) {
        let len = obs.len();
        let (peak, peak_time) = (&mut self.peak[..len], &mut self.peak_time[..len]);
        let (first, over) = (&mut self.first_over[..len], &mut self.time_over[..len]);
        for i in 0..len {
            let a = obs[i].abs();
            let new_peak = a > peak[i];
            peak_time[i] = if new_peak { t } else { peak_time[i] };
            peak[i] = if new_peak { a } else { peak[i] };
            let lit = a > limit;
            first[i] = if lit && first[i].is_nan() {
                t
            } else {
                first[i]
            };
            over[i] += if lit { h } else { 0.0 };
        }
    }

    /// The per-amplifier path at a point `beyond` found: every monitor through
    /// `AmpStats::observe` (its value `obs[obs_of[m]]`, into the scratch `watched`); the first
    /// monitor that diverged, in monitor order.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn observe_each(
        &mut self,
        obs: &[f64],
        obs_of: &[usize],
        watched: &mut [f64],
        states: &[f64],
        t: f64,
        h: f64,
        limit: f64,
        blowup: f64,
    ) -> Option<usize> {
        let mut amps = self.stats(obs_of);
        for (w, &o) in watched.iter_mut().zip(obs_of) {
            *w = obs[o];
        }
        let diverged = observe(watched, states, &mut amps, t, h, limit, blowup);
        *self = Lamps::from_stats(&amps, obs_of, self.peak.len());
        diverged
    }

    pub(super) fn stats(&self, obs_of: &[usize]) -> Vec<AmpStats> {
        obs_of
            .iter()
            .map(|&o| AmpStats {
                peak: self.peak[o],
                peak_time: self.peak_time[o],
                first_over: (!self.first_over[o].is_nan()).then_some(self.first_over[o]),
                time_over: self.time_over[o],
            })
            .collect()
    }

    /// Back from per-monitor stats (monitors sharing a value have equal stats).
    pub(super) fn from_stats(amps: &[AmpStats], obs_of: &[usize], len: usize) -> Lamps {
        let mut l = Lamps::new(len);
        for (a, &o) in amps.iter().zip(obs_of) {
            l.peak[o] = a.peak;
            l.peak_time[o] = a.peak_time;
            l.first_over[o] = a.first_over.unwrap_or(f64::NAN);
            l.time_over[o] = a.time_over;
        }
        l
    }
}
