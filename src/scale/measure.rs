//! The run `scale` plans from: the patch in warn mode (ideal beyond the reference), every
//! amplifier's peak |V| and every integrator's peak rate |dV/dt|.

use crate::compiler::Compiled;
use crate::elements::Kind;
use crate::error::Error;
use crate::setup::Setup;
use crate::simulate;
use crate::solver::Discard;
use crate::trace::{Layout, Record, Row};

/// What one run says about the patch's amplitudes and rates.
#[derive(Clone, Debug)]
pub struct Measured {
    /// Peak |V| of each monitored amplifier (parallel to `Compiled::amplifiers`).
    pub peaks: Vec<f64>,
    /// Peak |dV/dt| (V per machine second) of each integrator: (element index, rate).
    pub rates: Vec<(usize, f64)>,
    /// Every pot's setting in the run (patch order): the patch's own or the request's.
    pub pots: Vec<(String, f64)>,
    /// Machine seconds run.
    pub time: f64,
    /// The time scale the run used.
    pub timescale: f64,
}

/// Runs `setup` (which should ask for the warn policy, so that peaks beyond the reference are
/// the ideal ones) on a copy of the patch whose rows also carry every integrator's output.
pub fn measure(compiled: &Compiled, setup: &Setup) -> Result<Measured, Error> {
    let mut c = compiled.clone();
    let integrators: Vec<usize> = (0..c.graph.elements.len())
        .filter(|&i| c.graph.elements[i].kind == Kind::Integrator)
        .collect();
    let channels = c.graph.channels.len();
    for &i in &integrators {
        c.program.probes.push((c.outputs[i], 1.0));
    }
    let mut rates = Rates {
        first: channels,
        last: Vec::new(),
        at: None,
        peak: vec![0.0; integrators.len()],
    };
    let run = simulate::record(&mut c, setup, &mut rates, &mut Discard)?;
    Ok(Measured {
        peaks: run.report.amps.iter().map(|a| a.peak).collect(),
        rates: integrators.into_iter().zip(rates.peak).collect(),
        pots: run.pots,
        time: run.config.time,
        timescale: run.timescale,
    })
}

/// Finite differences of the integrator probes between successive rows of one segment.
struct Rates {
    first: usize,
    last: Vec<f64>,
    /// Time, segment and repetition of the last row.
    at: Option<(f64, Option<u32>, Option<u32>)>,
    peak: Vec<f64>,
}

impl Record for Rates {
    fn begin(&mut self, _layout: &Layout) {
        self.at = None;
    }

    fn row(&mut self, row: &Row) {
        let now = &row.values[self.first.min(row.values.len())..];
        if let Some((t, seg, rep)) = self.at {
            let dt = row.t - t;
            // A mode change (IC resets the integrators) is no rate of the problem.
            if dt > 0.0 && seg == row.segment && rep == row.rep {
                for ((p, &v), &u) in self.peak.iter_mut().zip(now).zip(&self.last) {
                    *p = p.max(((v - u) / dt).abs());
                }
            }
        }
        self.last.clear();
        self.last.extend_from_slice(now);
        self.at = Some((row.t, row.segment, row.rep));
    }
}
