//! Signal sources: functions of time only, external to the machine. The one list of source
//! kinds; everything that treats sources alike (the kernel's columns, linearisation, sweeps)
//! goes through `Source` and never names a kind.

use super::noise;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// `amplitude · sin(omega · t + phase)`.
    Sine {
        amplitude: f64,
        omega: f64,
        phase: f64,
    },
    /// `level` from `time` on.
    Step { time: f64, level: f64 },
    /// `slope · (t − time)` from `time` on.
    Ramp { time: f64, slope: f64 },
    /// Seeded Gaussian noise, linearly interpolated between samples at `rate` per second: a
    /// function of (seed, t) only.
    Noise {
        amplitude: f64,
        rate: f64,
        seed: u64,
    },
}

impl Source {
    /// The output at time `t` in a step interval starting at `t_left`.
    #[inline(always)]
    pub fn value(&self, t: f64, t_left: f64) -> f64 {
        match *self {
            Source::Sine {
                amplitude,
                omega,
                phase,
            } => amplitude * (omega * t + phase).sin(),
            // The whole interval decides, so the jump never smears.
            Source::Step { time, level } if t_left >= time => level,
            Source::Ramp { time, slope } if t_left >= time => slope * (t - time),
            Source::Noise {
                amplitude,
                rate,
                seed,
            } => amplitude * noise::at(seed, rate * t),
            _ => 0.0,
        }
    }

    /// The time at which the output jumps (or its slope does): steps land on it.
    pub fn breakpoint(&self) -> Option<f64> {
        match *self {
            Source::Step { time, .. } | Source::Ramp { time, .. } => Some(time),
            Source::Sine { .. } | Source::Noise { .. } => None,
        }
    }

    /// Whether the output is constant within a step: its value at the step's start holds at
    /// every stage (a step's level is decided by the whole interval).
    pub fn constant_in_step(&self) -> bool {
        matches!(self, Source::Step { .. })
    }

    /// Whether the output is smooth within a step (no jump at a breakpoint).
    pub fn smooth(&self) -> bool {
        self.breakpoint().is_none()
    }

    /// Switches a deterministic source off; false if it was off already. Noise stays as it is.
    pub fn silence(&mut self) -> bool {
        let level = match self {
            Source::Sine { amplitude, .. } => amplitude,
            Source::Step { level, .. } => level,
            Source::Ramp { slope, .. } => slope,
            Source::Noise { .. } => return false,
        };
        let on = *level != 0.0;
        *level = 0.0;
        on
    }

    /// The element keyword of the source.
    pub fn name(&self) -> &'static str {
        match self {
            Source::Sine { .. } => "sine",
            Source::Step { .. } => "step",
            Source::Ramp { .. } => "ramp",
            Source::Noise { .. } => "noise",
        }
    }
}
