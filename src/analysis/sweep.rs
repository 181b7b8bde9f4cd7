//! Sine sweeps (`analog freq`): drive the patch's sine generator at each frequency, run
//! until the response is periodic, and measure gain and phase over whole cycles.

use crate::error::Error;

/// The frequencies of a sweep, validated: `points` from `from` to `to` Hz inclusive.
pub fn frequencies(from: f64, to: f64, points: usize, log: bool) -> Result<Vec<f64>, Error> {
    if !(from.is_finite() && from > 0.0) {
        return Err(Error::Input(format!("--from {from}: the lowest frequency must be a positive number of Hz")));
    }
    if !(to.is_finite() && to > 0.0) {
        return Err(Error::Input(format!("--to {to}: the highest frequency must be a positive number of Hz")));
    }
    if from > to {
        return Err(Error::Input(format!("--from {from} is above --to {to}; give the range low to high")));
    }
    if points == 0 {
        return Err(Error::Input("--points 0: a sweep needs at least one frequency".into()));
    }
    if points > 100_000 {
        return Err(Error::Input(format!("--points {points}: at most 100000 frequencies")));
    }
    if points == 1 || from == to {
        return Ok(vec![from; points.min(1)]);
    }
    let k = (points - 1) as f64;
    Ok((0..points)
        .map(|i| {
            let x = i as f64 / k;
            if log {
                from * (to / from).powf(x)
            } else {
                from + (to - from) * x
            }
        })
        .collect())
}
