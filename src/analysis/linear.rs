//! The state-space model ẋ = A x + B u, y = C x + D u of a compiled patch.
//!
//! Built by evaluating the flat program around the operating point with central differences,
//! one state or source at a time. For a linear patch the differences are exact up to rounding,
//! whatever the step; with a nonlinear element it is the linearisation about the initial
//! operating point, with every piecewise element on the branch it starts on.

use super::eigen;
use super::{Arg, ArgError};
use crate::compiler::Compiled;
use crate::error::Error;
use nalgebra::{Complex, DMatrix};
use serde::Serialize;

/// A state-space model `ẋ = A x + B u`, `y = C x + D u` of a compiled patch: states are the integrators, inputs the sources, outputs the recorder channels.
pub struct LinearModel {
    /// State matrix (states × states), per second of problem time.
    pub a: DMatrix<f64>,
    /// Input matrix (states × sources).
    pub b: DMatrix<f64>,
    /// Output matrix (channels × states).
    pub c: DMatrix<f64>,
    /// Feedthrough matrix (channels × sources).
    pub d: DMatrix<f64>,
    /// Source element IDs: the columns of B and D.
    pub inputs: Vec<String>,
    /// Recorder channel names: the rows of C and D (physical units).
    pub outputs: Vec<String>,
    /// Whether the model is exact (the patch is linear) or a linearisation.
    pub exact: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
/// One eigenvalue λ of A, with its natural frequency and damping.
pub struct Eigenvalue {
    /// Real part of λ, in 1/s.
    pub re: f64,
    /// Imaginary part of λ, in rad/s.
    pub im: f64,
    /// Natural frequency |λ|/2π.
    pub freq_hz: f64,
    /// Damping ratio −Re λ/|λ| (1 for a real negative root).
    pub damping: f64,
}

impl Eigenvalue {
    /// The eigenvalue `l`, its frequency and damping computed.
    pub fn new(l: Complex<f64>) -> Self {
        let m = l.norm();
        Eigenvalue {
            re: l.re,
            im: l.im,
            freq_hz: m / (2.0 * std::f64::consts::PI),
            damping: if m > 0.0 { -l.re / m + 0.0 } else { 1.0 },
        }
    }

    /// Rounding leaves roots on the imaginary axis a hair off it; this much is "on" it.
    fn slack(&self) -> f64 {
        1e-9 * (self.re.hypot(self.im)).max(1.0)
    }

    /// Whether it grows (real part above rounding's slack).
    pub fn is_unstable(&self) -> bool {
        self.re > self.slack()
    }

    /// Whether it lies on the imaginary axis (within rounding's slack).
    pub fn is_marginal(&self) -> bool {
        self.re.abs() <= self.slack()
    }
}

/// Asymptotically stable, marginally stable (roots on the imaginary axis), or unstable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Stability {
    /// Every eigenvalue has a negative real part.
    Stable,
    /// None grows, but some lie on the imaginary axis.
    Marginal,
    /// Some eigenvalue has a positive real part.
    Unstable,
}

/// Largest real part of the eigenvalues (−∞ for a patch with no states).
pub fn abscissa(ev: &[Eigenvalue]) -> f64 {
    ev.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max)
}

/// The stability the eigenvalues `ev` give.
pub fn stability(ev: &[Eigenvalue]) -> Stability {
    if ev.iter().any(Eigenvalue::is_unstable) {
        Stability::Unstable
    } else if ev.iter().any(Eigenvalue::is_marginal) {
        Stability::Marginal
    } else {
        Stability::Stable
    }
}

/// Perturbation for the central differences, in volts.
const H: f64 = 1e-3;

/// The most states a linear model may have. A is dense (8·n² bytes), its eigenvalues cost
/// O(n³) (≈ 25·n³ flops, more where the QR needs its fallback) and each frequency of a response
/// one complex n × n LU per channel: at this size about a second for the model and a fraction
/// of a second per frequency, where 2000 states take minutes and 100 000 would need 80 GB.
pub const MAX_STATES: usize = 400;

/// The model of `compiled` at its current (prepared) pot settings; refused above
/// [`MAX_STATES`].
pub fn linearise(compiled: &Compiled) -> Result<LinearModel, Error> {
    let p = &compiled.program;
    let n = p.n_states;
    if n > MAX_STATES {
        return Err(Error::Input(format!(
            "the patch has {n} states (integrators and other stateful elements), more than the {MAX_STATES} \
             a linear model can have: its dense A matrix, eigenvalues and frequency response cost O(n³) \
             (n = {n} would need {} of memory); analyse a smaller part of the patch (`analog run` \
             simulates it at any size)",
            bytes(8.0 * (n as f64).powi(2))
        )));
    }
    let source_ops: Vec<usize> = compiled.sources.iter().map(|s| s.1).collect();
    let m = source_ops.len();
    let q = p.probes.len();
    let y0 = p.initial.clone();
    let mut u0 = vec![0.0; p.ops.len()];
    for &op in &source_ops {
        u0[op] = p.source(op).map_or(0.0, |s| s.value(0.0, 0.0));
    }
    let mut slots = p.initial_slots();
    let mut deriv = vec![0.0; n];
    p.settle_modes(0.0, &mut slots, &mut deriv);
    // f and g at a perturbed point: derivatives and channel values.
    let mut at = |y: &[f64], u: &[f64]| -> (Vec<f64>, Vec<f64>) {
        slots[..n].copy_from_slice(y);
        p.eval_frozen(u, &mut slots, &mut deriv);
        let out = p
            .probes
            .iter()
            .map(|&(s, k)| slots[s as usize] * k)
            .collect();
        (deriv.clone(), out)
    };
    let mut a = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(q, n);
    for j in 0..n {
        let mut yp = y0.clone();
        let mut ym = y0.clone();
        yp[j] += H;
        ym[j] -= H;
        let (fp, gp) = at(&yp, &u0);
        let (fm, gm) = at(&ym, &u0);
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * H);
        }
        for i in 0..q {
            c[(i, j)] = (gp[i] - gm[i]) / (2.0 * H);
        }
    }
    let mut b = DMatrix::zeros(n, m);
    let mut d = DMatrix::zeros(q, m);
    for (j, &op) in source_ops.iter().enumerate() {
        let mut up = u0.clone();
        let mut um = u0.clone();
        up[op] += H;
        um[op] -= H;
        let (fp, gp) = at(&y0, &up);
        let (fm, gm) = at(&y0, &um);
        for i in 0..n {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * H);
        }
        for i in 0..q {
            d[(i, j)] = (gp[i] - gm[i]) / (2.0 * H);
        }
    }
    Ok(LinearModel {
        a,
        b,
        c,
        d,
        inputs: compiled.sources.iter().map(|s| s.0.clone()).collect(),
        outputs: compiled
            .graph
            .channels
            .iter()
            .map(|c| c.name.clone())
            .collect(),
        exact: compiled.program.is_linear(),
    })
}

/// A byte count for a message: "80 GB".
fn bytes(b: f64) -> String {
    let units = ["bytes", "kB", "MB", "GB", "TB"];
    let k = ((b.log10() / 3.0).floor() as usize).min(units.len() - 1);
    format!("{:.0} {}", b / 1e3f64.powi(k as i32), units[k])
}

impl LinearModel {
    /// Eigenvalues of A, sorted by real part (least stable last), conjugates together; an
    /// error (exit 3) when the bounded eigen solver finds none ([`eigen::eigenvalues`]).
    pub fn eigenvalues(&self) -> Result<Vec<Eigenvalue>, Error> {
        let mut ev: Vec<Eigenvalue> = eigen::eigenvalues(&self.a)
            .map_err(|e| Error::Diverged(e.to_string()))?
            .into_iter()
            .map(Eigenvalue::new)
            .collect();
        ev.sort_by(|x, y| x.re.total_cmp(&y.re).then(y.im.total_cmp(&x.im)));
        Ok(ev)
    }

    /// The stability of A.
    pub fn stability(&self) -> Result<Stability, Error> {
        Ok(stability(&self.eigenvalues()?))
    }

    /// The column of B and D of source `source`; with `None`, the only source (an error if there are several).
    pub fn input_index(&self, source: Option<&str>) -> Result<usize, Error> {
        match source {
            Some(id) => self.inputs.iter().position(|s| s == id).ok_or_else(|| {
                ArgError::bad(
                    Arg::Source,
                    id,
                    format!(
                        "the patch has no source `{id}`; its sources are: {}",
                        list(&self.inputs)
                    ),
                )
                .into()
            }),
            None if self.inputs.len() == 1 => Ok(0),
            None if self.inputs.is_empty() => {
                Err(Error::Input("the patch has no source to drive".into()))
            }
            None => Err(ArgError::Choose {
                arg: Arg::Source,
                reason: format!("the patch has several sources ({})", list(&self.inputs)),
            }
            .into()),
        }
    }

    /// The index of recorder channel `channel`, given as argument `arg`.
    pub fn output_index(&self, channel: &str, arg: Arg) -> Result<usize, Error> {
        self.outputs
            .iter()
            .position(|c| c == channel)
            .ok_or_else(|| {
                ArgError::bad(
                    arg,
                    channel,
                    format!(
                        "the patch has no recorder channel `{channel}`; its channels are: {}",
                        list(&self.outputs)
                    ),
                )
                .into()
            })
    }

    /// The response of channel `output` to source `input` at `freq_hz`: C (jωI − A)⁻¹ B + D.
    pub fn response(&self, output: usize, input: usize, freq_hz: f64) -> Complex<f64> {
        self.channel(&self.states(input, freq_hz), output, input)
    }

    /// The ratio of two channels' responses to one source: what a sine sweep measures. One
    /// solve serves both channels (it is the O(n³) part).
    pub fn transfer(
        &self,
        output: usize,
        reference: usize,
        input: usize,
        freq_hz: f64,
    ) -> Complex<f64> {
        let x = self.states(input, freq_hz);
        self.channel(&x, output, input) / self.channel(&x, reference, input)
    }

    /// The states' response (jωI − A)⁻¹ B to source `input` (NaN where jωI − A is singular).
    fn states(&self, input: usize, freq_hz: f64) -> DMatrix<Complex<f64>> {
        let n = self.a.nrows();
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        let m = DMatrix::from_fn(n, n, |i, j| {
            let diag = if i == j {
                Complex::new(0.0, w)
            } else {
                Complex::new(0.0, 0.0)
            };
            diag - Complex::new(self.a[(i, j)], 0.0)
        });
        let b = DMatrix::from_fn(n, 1, |i, _| Complex::new(self.b[(i, input)], 0.0));
        m.lu()
            .solve(&b)
            .unwrap_or_else(|| DMatrix::from_element(n, 1, Complex::new(f64::NAN, f64::NAN)))
    }

    /// C x + D u of channel `output` for the states' response `x`.
    fn channel(&self, x: &DMatrix<Complex<f64>>, output: usize, input: usize) -> Complex<f64> {
        let cx: Complex<f64> = (0..x.nrows())
            .map(|i| x[(i, 0)] * self.c[(output, i)])
            .sum();
        cx + Complex::new(self.d[(output, input)], 0.0)
    }
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "(none)".into()
    } else {
        v.join(", ")
    }
}
