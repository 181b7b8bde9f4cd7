//! Transient measures of a recorded response: peak, overshoot (thesis eq. 42), time to damp
//! to one-half amplitude (eq. 41's t̄), and 2 % settling time.
//!
//! A measure of a recorded trace can only say what the trace shows. The response's steady
//! level is its final value, and only once the trace has shown that it stays there: the run
//! has *settled* when the whole last quarter of the measured interval lies within the 2 % band
//! about the final value. A run that ends still moving (a slow creep, a ringing that has not
//! died down) is reported as not settled rather than with a guess.

use serde::Serialize;

/// The band a settled response stays in: this fraction of its largest deviation.
pub const BAND: f64 = 0.02;

/// The part of the measured interval, at its end, that must lie within the band.
pub const TAIL: f64 = 0.25;

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
/// Step-response measures of one channel.
pub struct Measures {
    /// Largest |x| after the start, and when.
    pub peak: f64,
    /// When the peak was reached.
    pub peak_time: f64,
    /// The level the response settled to (its final value); `None` when it has not settled.
    pub steady: Option<f64>,
    /// (peak − |reference|) / |reference|, with the steady level as reference unless given
    /// (eq. 42 uses the input's magnitude). `None` when the reference is zero (or within the
    /// band of zero), or when no reference is given and the run has not settled.
    pub overshoot: Option<f64>,
    /// Time from the first peak until the oscillation about the steady level has halved.
    pub half_time: Option<f64>,
    /// Whether `half_time` comes from the decay rate fitted to the swings (the run ended
    /// before the amplitude halved).
    pub half_extrapolated: bool,
    /// Time from the start after which |x − level| stays within 2 % of the peak deviation,
    /// the level being the given reference or else the steady level; `None` when it never
    /// does (or, with no reference, when the run has not settled).
    pub settling_time: Option<f64>,
}

/// Local extrema of `d`, refined by a parabola through each three-sample peak:
/// (time, value, whether it is a maximum).
fn extrema(t: &[f64], d: &[f64]) -> Vec<(f64, f64, bool)> {
    let mut out = Vec::new();
    for i in 1..d.len().saturating_sub(1) {
        let (a, b, c) = (d[i - 1], d[i], d[i + 1]);
        let is_max = b > a && b >= c;
        let is_min = b < a && b <= c;
        if !(is_max || is_min) {
            continue;
        }
        let denom = a - 2.0 * b + c;
        let h = t[i + 1] - t[i];
        if denom != 0.0 && (t[i] - t[i - 1] - h).abs() <= 1e-9 * h.max(1e-300) {
            let off = 0.5 * (a - c) / denom;
            out.push((t[i] + off * h, b - 0.25 * (a - c) * off, is_max));
        } else {
            out.push((t[i], b, is_max));
        }
    }
    out
}

/// Measures `x(t)` from `start` on (the time of the input step). `reference` is the level the
/// overshoot is relative to; `None` uses the response's own steady level.
pub fn measure(t: &[f64], x: &[f64], start: f64, reference: Option<f64>) -> Option<Measures> {
    let k = t.partition_point(|&v| v < start);
    let (t, x) = (&t[k..], &x[k..]);
    if t.len() < 3 {
        return None;
    }
    let (peak_i, peak) = x
        .iter()
        .map(|v| v.abs())
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let peak_time = t[peak_i];
    let last = *x.last()?;
    // Settled: the last quarter of the interval within the band about the final value.
    let tail_from = t[t.len() - 1] - TAIL * (t[t.len() - 1] - t[0]);
    let settled = entered_band(t, x, last).is_some_and(|i| t[i] <= tail_from);
    let steady = settled.then_some(last);
    // Where the swings centre: the given reference, the steady level, or — for a run that
    // has not settled — Aitken's Δ² through the last swings (exact for one decaying mode),
    // which serves only the half-amplitude time and is never reported as a level.
    let centre = reference
        .or(steady)
        .or_else(|| steady_level(&extrema(t, x)))
        .unwrap_or(last);
    let overshoot = match reference {
        Some(r) => relative(peak, r.abs(), 0.0),
        // A level within the band of zero is no base for a relative overshoot.
        None => steady.and_then(|l| relative(peak, l.abs(), BAND * max_dev(x, l))),
    };
    let d: Vec<f64> = x.iter().map(|v| v - centre).collect();
    let peak_dev = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let swings: Vec<(f64, f64)> = extrema(t, &d)
        .into_iter()
        .map(|(tt, v, _)| (tt, v.abs()))
        .filter(|&(_, v)| v > 1e-6 * peak_dev)
        .collect();
    let (half_time, half_extrapolated) = half_amplitude(&swings, t, &d);
    let settling_time = match reference.or(steady) {
        Some(level) => entered_band(t, x, level).map(|i| t[i] - start),
        None => None,
    };
    Some(Measures {
        peak,
        peak_time,
        steady,
        overshoot,
        half_time,
        half_extrapolated,
        settling_time,
    })
}

/// Largest |x − level|.
fn max_dev(x: &[f64], level: f64) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max((v - level).abs()))
}

/// (peak − base)/base, unless the base is not above `floor` (or negligible against the peak).
fn relative(peak: f64, base: f64, floor: f64) -> Option<f64> {
    (base > floor && base > 1e-9 * peak.max(1e-300)).then(|| (peak - base) / base)
}

/// The first sample from which |x − level| stays within the band (2 % of the largest
/// deviation from `level`); `None` when the last sample is outside it.
fn entered_band(t: &[f64], x: &[f64], level: f64) -> Option<usize> {
    let band = BAND * max_dev(x, level);
    match x.iter().rposition(|v| (v - level).abs() > band) {
        None => Some(0),
        Some(i) if i + 1 < t.len() => Some(i + 1),
        Some(_) => None,
    }
}

/// The level a decaying oscillation centres on, from its last three extrema: for swings
/// that shrink geometrically, (x₁ − L)(x₃ − L) = (x₂ − L)², which is Aitken's Δ².
fn steady_level(ext: &[(f64, f64, bool)]) -> Option<f64> {
    match ext {
        [.., a, b, c] => {
            let den = a.1 + c.1 - 2.0 * b.1;
            let l = (a.1 * c.1 - b.1 * b.1) / den;
            let (lo, hi) = (a.1.min(b.1).min(c.1), a.1.max(b.1).max(c.1));
            // Outside the last swings means they are not a decaying oscillation: no estimate.
            (den != 0.0 && l.is_finite() && l >= lo && l <= hi).then_some(l)
        }
        [.., a, b] => Some(0.5 * (a.1 + b.1)),
        _ => None,
    }
}

/// The time for the swing amplitudes to fall from the largest to half of it, interpolated
/// exponentially between the swings that bracket one half; failing that, ln 2 over the decay
/// rate fitted to all swings.
fn half_amplitude(swings: &[(f64, f64)], t: &[f64], d: &[f64]) -> (Option<f64>, bool) {
    // The amplitude that halves is the largest swing (the first peak of a step response);
    // ripples before it do not count.
    let Some(first) = (0..swings.len()).max_by(|&a, &b| swings[a].1.total_cmp(&swings[b].1)) else {
        return (None, false);
    };
    let swings = &swings[first..];
    let (t1, a1) = swings[0];
    let half = 0.5 * a1;
    // When |d| last falls through half of the largest swing: the envelope's crossing as far
    // as the samples show it.
    // An oscillation must show a swing after that point, or the run merely ended in a trough.
    let through = d.iter().rposition(|v| v.abs() > half).and_then(|i| {
        let confirmed = swings.len() == 1 || swings.last().is_some_and(|s| s.0 > t[i]);
        (i + 1 < d.len() && t[i] >= t1 && confirmed).then(|| {
            let (a, b) = (d[i].abs(), d[i + 1].abs());
            let f = if a > b { (a - half) / (a - b) } else { 0.0 };
            t[i] + f * (t[i + 1] - t[i])
        })
    });
    // Between the swings that bracket one half, a decaying oscillation's envelope is
    // exponential: interpolate there. The envelope cannot cross before the signal has.
    for w in swings.windows(2) {
        let ((ta, a), (tb, b)) = (w[0], w[1]);
        if a > half && b <= half {
            let t = ta + (tb - ta) * (a / half).ln() / (a / b).ln();
            return (Some(t.max(through.unwrap_or(t)) - t1), false);
        }
    }
    if let Some(t) = through {
        return (Some(t - t1), false);
    }
    if swings.len() < 3 {
        return (None, false);
    }
    // Least squares of ln a against t: the slope is −σ.
    let n = swings.len() as f64;
    let (st, sl) = swings
        .iter()
        .fold((0.0, 0.0), |(st, sl), &(t, a)| (st + t, sl + a.ln()));
    let (mt, ml) = (st / n, sl / n);
    let (num, den) = swings.iter().fold((0.0, 0.0), |(num, den), &(t, a)| {
        (num + (t - mt) * (a.ln() - ml), den + (t - mt) * (t - mt))
    });
    let sigma = -num / den;
    if sigma > 0.0 && sigma.is_finite() {
        (Some(std::f64::consts::LN_2 / sigma), true)
    } else {
        (None, false)
    }
}
