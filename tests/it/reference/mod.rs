//! Independent physics of the thesis models, for checking the patches.
//!
//! Everything here is written from the PHYSICAL equations of `shared/thesis/RECONSTRUCTION.md`
//! (inches, seconds, g = 386.09 in/s²), never from a patch: no voltages, no pots, no scale
//! factors. A patch is right when its recorder channels, converted to physical units by the
//! channel scales, agree with these numbers.
//!
//! * [`transmissibility_mode2`] / [`transmissibility_mode1`]: the closed-form T(jω) = ẋ/ż of
//!   fig12 (mode II, eqs. 20 and 24) and of mode I (eq. 25, with the lag 1/(τ₁s + 1)).
//! * [`simulate_fig13`] / [`simulate_fig17`]: classical fourth-order Runge–Kutta integration of
//!   the state equations of the step-input models (1-DOF and 2-DOF payload, lead network,
//!   second-order actuator), at a step no longer than [`Options::dt`] (10 µs by default),
//!   landing exactly on every sample time and on the step time of the input. Besides the
//!   recorder channels (`zdd_g`, `xdd_g`, `x1dd_g`, `x2dd_g`, `y_in`) they return internal
//!   signals in physical units (relative coordinates, ẏ, ÿ, the lead's state, δ and the lagged
//!   δ_b in thesis volts), which is what the patches' scaling was worked out from.
//! * [`piston_per_input`]: the closed form of y/ż for fig12 and mode1.
//! * [`characteristic`] and [`hurwitz_stable`]: the characteristic polynomial of T(s) and a
//!   Routh test, for the stability limits; [`fig17_natural_hz`]: the 2-DOF coupled modes.
//! * [`tone`]: complex amplitude of one frequency in a sampled signal (Hann-weighted single-bin
//!   DFT over whole periods), to measure steady-state sine responses.
//!
//! Used by `tests/it/thesis.rs`; benchmarks may include it with `#[path = "../tests/it/reference/mod.rs"]`.

#![allow(dead_code)]

pub use nalgebra::Complex;

/// Standard gravity in in/s² (the thesis's eq. 4 constant 9.78 = g/(2π)²).
pub const G: f64 = 386.09;
/// Payload natural frequency ω_m, rad/s (4.775 Hz).
pub const OMEGA_M: f64 = 30.0;
/// Payload damping C_m/M = 2ζ_mω_m, 1/s (ζ_m = 1/600). Also C/M of each 2-DOF stage.
pub const C_M: f64 = 0.10;
/// Actuator time constant τ_a, s.
pub const TAU_A: f64 = 0.40;
/// Second actuator time constant τ_b of the second-order actuator (fig13, fig17), s.
pub const TAU_B: f64 = 0.01;
/// Lead network time constant τ, s.
pub const TAU: f64 = 1.0;
/// Lag time constant τ₁ (mode I only), s.
pub const TAU_1: f64 = 1.0;
/// Piston displacement transducer C_f, V/in.
pub const C_F: f64 = 60.0;
/// Accelerometer sensitivity C_a, V/(in/s²).
pub const C_A: f64 = 0.2544;

/// Loop gain of fig12, fig13 and fig17 for a setting of pot Q15: k_c = 100 × Q15.
pub fn kc_mode2(q15: f64) -> f64 {
    100.0 * q15
}

/// Loop gain of mode1 for a setting of pot Q15: k_c = 1000 × Q15.
pub fn kc_mode1(q15: f64) -> f64 {
    1000.0 * q15
}

/// T(s) = ẋ/ż of the 1-DOF payload with lead (mode II, `lag = None`) or lead–lag
/// (mode I, `lag = Some(τ₁)`) acceleration feedback and the first-order actuator:
///
/// ```text
/// T = N·P / (s²·P + N·k_c·τ·(C_a/C_f)·s³ + N·P),  N = (C_m/M)s + ω_m²,
/// P = (τ_a s + 1)(τ s + 1)  [· (τ₁ s + 1) in mode I]
/// ```
///
/// (from ẍ = (N/s)(ż + ẏ − ẋ) and ẏ = −k_c·τs/(τs+1)·[1/(τ₁s+1)]·C_a·ẍ·s/(C_f(τ_a s+1))).
pub fn transmissibility(s: Complex<f64>, kc: f64, lag: Option<f64>) -> Complex<f64> {
    let one = Complex::new(1.0, 0.0);
    let n = s * C_M + OMEGA_M * OMEGA_M;
    let mut p = (s * TAU_A + one) * (s * TAU + one);
    if let Some(tau1) = lag {
        p *= s * tau1 + one;
    }
    let s3 = s * s * s;
    n * p / (s * s * p + n * (kc * TAU * C_A / C_F) * s3 + n * p)
}

/// y/ż of the same loop: ẏ = −k_c·τ·(C_a/C_f)·s³·ẋ/P, so y/ż = −k_c·τ·(C_a/C_f)·s²·T/P.
pub fn piston_per_input(s: Complex<f64>, kc: f64, lag: Option<f64>) -> Complex<f64> {
    let one = Complex::new(1.0, 0.0);
    let mut p = (s * TAU_A + one) * (s * TAU + one);
    if let Some(tau1) = lag {
        p *= s * tau1 + one;
    }
    -transmissibility(s, kc, lag) * s * s * (kc * TAU * C_A / C_F) / p
}

/// Coefficients (ascending powers of s) of the characteristic polynomial of T(s), the
/// denominator s²P + N·k_c·τ·(C_a/C_f)·s³ + N·P.
pub fn characteristic(kc: f64, lag: Option<f64>) -> Vec<f64> {
    let mul = |a: &[f64], b: &[f64]| -> Vec<f64> {
        let mut c = vec![0.0; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                c[i + j] += x * y;
            }
        }
        c
    };
    let add = |a: &[f64], b: &[f64]| -> Vec<f64> {
        (0..a.len().max(b.len()))
            .map(|i| a.get(i).unwrap_or(&0.0) + b.get(i).unwrap_or(&0.0))
            .collect()
    };
    let n = [OMEGA_M * OMEGA_M, C_M];
    let mut p = mul(&[1.0, TAU_A], &[1.0, TAU]);
    if let Some(tau1) = lag {
        p = mul(&p, &[1.0, tau1]);
    }
    let s2p = mul(&[0.0, 0.0, 1.0], &p);
    let ns3 = mul(&n, &[0.0, 0.0, 0.0, kc * TAU * C_A / C_F]);
    add(&add(&s2p, &ns3), &mul(&n, &p))
}

/// Whether every root of the polynomial (ascending coefficients) has a negative real part, by
/// the Routh array (no sign change in its first column).
pub fn hurwitz_stable(coef: &[f64]) -> bool {
    let desc: Vec<f64> = coef.iter().rev().copied().collect();
    let n = desc.len();
    let width = n.div_ceil(2);
    let mut rows: Vec<Vec<f64>> = vec![
        (0..width)
            .map(|i| *desc.get(2 * i).unwrap_or(&0.0))
            .collect(),
        (0..width)
            .map(|i| *desc.get(2 * i + 1).unwrap_or(&0.0))
            .collect(),
    ];
    for k in 2..n {
        let (a, b) = (&rows[k - 2], &rows[k - 1]);
        if b[0] == 0.0 {
            return false;
        }
        let row = (0..width)
            .map(|i| {
                let a1 = *a.get(i + 1).unwrap_or(&0.0);
                let b1 = *b.get(i + 1).unwrap_or(&0.0);
                (b[0] * a1 - a[0] * b1) / b[0]
            })
            .collect();
        rows.push(row);
    }
    let sign = desc[0].signum();
    rows.iter().all(|r| r[0] * sign > 0.0)
}

/// Mode II (fig12) transmissibility ẋ/ż at ω rad/s.
pub fn transmissibility_mode2(omega: f64, kc: f64) -> Complex<f64> {
    transmissibility(Complex::new(0.0, omega), kc, None)
}

/// Mode I (mode1) transmissibility ẋ/ż at ω rad/s.
pub fn transmissibility_mode1(omega: f64, kc: f64) -> Complex<f64> {
    transmissibility(Complex::new(0.0, omega), kc, Some(TAU_1))
}

/// The vehicle acceleration z̈(t): a step and a sinusoid, both in g.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// Step height in g, from `step_time` on (0 before).
    pub step_g: f64,
    pub step_time: f64,
    /// Sinusoid A·sin(2πft + φ): amplitude in g, frequency in Hz, phase in degrees.
    pub sine_g: f64,
    pub sine_hz: f64,
    pub sine_phase_deg: f64,
}

impl Disturbance {
    /// The thesis's default: 1 g from t = 0.1 s on.
    pub const STEP_1G: Disturbance = Disturbance::step(1.0, 0.1);

    pub const fn step(g: f64, time: f64) -> Self {
        Disturbance {
            step_g: g,
            step_time: time,
            sine_g: 0.0,
            sine_hz: 0.0,
            sine_phase_deg: 0.0,
        }
    }

    pub const fn sine(g: f64, hz: f64) -> Self {
        Disturbance {
            step_g: 0.0,
            step_time: 0.0,
            sine_g: g,
            sine_hz: hz,
            sine_phase_deg: 0.0,
        }
    }

    /// z̈ in g at time `t`, with the step decided by `t_left`, the left end of the integration
    /// interval (the interval never straddles the step time, so the step is exact).
    fn g_at(&self, t: f64, t_left: f64) -> f64 {
        let step = if self.step_g != 0.0 && t_left >= self.step_time {
            self.step_g
        } else {
            0.0
        };
        let sine = if self.sine_g != 0.0 {
            self.sine_g
                * (2.0 * std::f64::consts::PI * self.sine_hz * t + self.sine_phase_deg.to_radians())
                    .sin()
        } else {
            0.0
        };
        step + sine
    }

    fn breakpoints(&self) -> Vec<f64> {
        if self.step_g != 0.0 && self.step_time > 0.0 {
            vec![self.step_time]
        } else {
            Vec::new()
        }
    }
}

/// Integration options of the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Largest RK4 step, s.
    pub dt: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { dt: 1e-5 }
    }
}

/// Sampled channels, in the channels' physical units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    pub time: Vec<f64>,
    pub names: Vec<&'static str>,
    pub columns: Vec<Vec<f64>>,
}

impl Series {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| *n == name)?;
        Some(&self.columns[i])
    }

    /// Largest |value| of a channel.
    pub fn peak(&self, name: &str) -> f64 {
        self.column(name)
            .map_or(f64::NAN, |c| c.iter().fold(0.0, |m: f64, v| m.max(v.abs())))
    }
}

/// A state-space model: derivative of the state and the sampled outputs, given z̈ in g.
trait Model<const N: usize> {
    const CHANNELS: &'static [&'static str];
    fn deriv(&self, t: f64, x: &[f64; N], zdd_g: f64) -> [f64; N];
    fn outputs(&self, t: f64, x: &[f64; N], zdd_g: f64) -> Vec<f64>;
}

fn rk4<const N: usize, M: Model<N>>(
    m: &M,
    t: f64,
    h: f64,
    x: &mut [f64; N],
    zdd: impl Fn(f64) -> f64,
) {
    let add = |x: &[f64; N], k: &[f64; N], a: f64| -> [f64; N] {
        std::array::from_fn(|i| x[i] + a * k[i])
    };
    let k1 = m.deriv(t, x, zdd(t));
    let k2 = m.deriv(t + 0.5 * h, &add(x, &k1, 0.5 * h), zdd(t + 0.5 * h));
    let k3 = m.deriv(t + 0.5 * h, &add(x, &k2, 0.5 * h), zdd(t + 0.5 * h));
    let k4 = m.deriv(t + h, &add(x, &k3, h), zdd(t + h));
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

/// Integrates `m` from the zero state at t = 0 and samples it at `times` (non-decreasing).
fn simulate<const N: usize, M: Model<N>>(
    m: &M,
    input: &Disturbance,
    times: &[f64],
    opt: Options,
) -> Series {
    assert!(opt.dt > 0.0, "the reference step must be positive");
    assert!(
        times.windows(2).all(|w| w[0] <= w[1]),
        "sample times must be sorted"
    );
    let bps = input.breakpoints();
    let mut x = [0.0; N];
    let mut t = 0.0;
    let mut columns = vec![Vec::with_capacity(times.len()); M::CHANNELS.len()];
    for &target in times {
        while t < target {
            // The next boundary: the sample time or a step time, whichever comes first.
            let end = bps
                .iter()
                .copied()
                .filter(|&b| b > t && b < target)
                .fold(target, f64::min);
            let n = ((end - t) / opt.dt).ceil().max(1.0) as usize;
            let h = (end - t) / n as f64;
            for i in 0..n {
                let t0 = t + i as f64 * h;
                rk4(m, t0, h, &mut x, |s| input.g_at(s, t0));
            }
            t = end;
        }
        // At a sample the step counts as switched on from its time on (a hair early, so that
        // a sample time computed as 1000 × 1e-4 still sees it).
        let z = input.g_at(target, target + 1e-9);
        for (c, v) in columns.iter_mut().zip(m.outputs(target, &x, z)) {
            c.push(v);
        }
    }
    Series {
        time: times.to_vec(),
        names: M::CHANNELS.to_vec(),
        columns,
    }
}

/// First-order lead τs/(τs + 1) and second-order actuator, shared by fig13 and fig17.
/// `acc` is the accelerometer input δ_a/C_a in in/s²; `l` the lead's low-passed input
/// (τ l̇ = δ_a − l); returns (l̇, ÿ) for the piston state (y, ẏ).
fn controller(kc: f64, acc: f64, l: f64, y: f64, yd: f64) -> (f64, f64) {
    let delta_a = C_A * acc;
    // δ = −k_c · τs/(τs + 1) · δ_a  =  −k_c (δ_a − l)
    let delta = -kc * (delta_a - l);
    let ld = (delta_a - l) / TAU;
    // τ_a τ_b ÿ + (τ_a + τ_b) ẏ + y = δ / C_f
    let ydd = (delta / C_F - y - (TAU_A + TAU_B) * yd) / (TAU_A * TAU_B);
    (ld, ydd)
}

/// The fig13 model: 1-DOF payload, mode II lead, second-order actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fig13 {
    pub kc: f64,
    /// Rate ȧ_s of the slowly varying steady acceleration a_s(t) = ȧ_s·t, in g/s.
    pub as_rate_g: f64,
    pub input: Disturbance,
}

impl Fig13 {
    /// The default run: 1 g step at 0.1 s, no steady acceleration.
    pub fn step(kc: f64) -> Self {
        Fig13 {
            kc,
            as_rate_g: 0.0,
            input: Disturbance::STEP_1G,
        }
    }
}

// State: w, ẇ (payload relative to the piston, in, in/s), y, ẏ (piston), l (lead state, V).
impl Model<5> for Fig13 {
    /// `xdd_g` is the payload's absolute acceleration ẍ; `acc_g` what the accelerometer
    /// senses, ẍ + a_s (equal to ẍ when a_s is off); `as_g` the steady acceleration a_s.
    const CHANNELS: &'static [&'static str] = &[
        "zdd_g",
        "xdd_g",
        "y_in",
        "acc_g",
        "as_g",
        "w_in",
        "wdot_in_s",
        "ydot_in_s",
        "ydd_in_s2",
        "lead_v",
        "delta_v",
        "deltab_v",
    ];

    fn deriv(&self, t: f64, s: &[f64; 5], zdd_g: f64) -> [f64; 5] {
        let [w, wd, y, yd, l] = *s;
        let xdd = -OMEGA_M * OMEGA_M * w - C_M * wd;
        let a_s = self.as_rate_g * G * t;
        let (ld, ydd) = controller(self.kc, xdd + a_s, l, y, yd);
        let wdd = xdd - zdd_g * G - ydd;
        [wd, wdd, yd, ydd, ld]
    }

    fn outputs(&self, t: f64, s: &[f64; 5], zdd_g: f64) -> Vec<f64> {
        let [w, wd, y, yd, l] = *s;
        let xdd = -OMEGA_M * OMEGA_M * w - C_M * wd;
        let a_s = self.as_rate_g * t;
        let (_, ydd) = controller(self.kc, xdd + a_s * G, l, y, yd);
        let delta = -self.kc * (C_A * (xdd + a_s * G) - l);
        let delta_b = C_F * (TAU_A * yd + y);
        vec![
            zdd_g,
            xdd / G,
            y,
            xdd / G + a_s,
            a_s,
            w,
            wd,
            yd,
            ydd,
            l,
            delta,
            delta_b,
        ]
    }
}

/// Runs the fig13 model and samples it at `times`.
pub fn simulate_fig13(model: &Fig13, times: &[f64], opt: Options) -> Series {
    simulate(model, &model.input, times, opt)
}

/// The fig17 model: 2-DOF payload (accelerometer on the lower mass M₂), lead, second-order
/// actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fig17 {
    pub kc: f64,
    pub input: Disturbance,
}

impl Fig17 {
    pub fn step(kc: f64) -> Self {
        Fig17 {
            kc,
            input: Disturbance::STEP_1G,
        }
    }
}

/// Stage stiffness K/M of the 2-DOF payload, 1/s² (eq. 45).
pub const OMEGA2_2DOF: f64 = 900.0;

fn fig17_accels(s: &[f64; 7]) -> (f64, f64) {
    let [u1, u1d, u2, u2d, ..] = *s;
    let (w2, c) = (OMEGA2_2DOF, C_M);
    let x2dd = -w2 * u2 - c * u2d - w2 * (u2 - u1) - c * (u2d - u1d);
    let x1dd = -w2 * (u1 - u2) - c * (u1d - u2d);
    (x1dd, x2dd)
}

// State: u₁, u̇₁, u₂, u̇₂ (masses relative to the piston), y, ẏ (piston), l (lead state).
impl Model<7> for Fig17 {
    const CHANNELS: &'static [&'static str] = &[
        "zdd_g",
        "x1dd_g",
        "x2dd_g",
        "y_in",
        "u1_in",
        "u1dot_in_s",
        "u2_in",
        "u2dot_in_s",
        "ydot_in_s",
        "ydd_in_s2",
        "lead_v",
    ];

    fn deriv(&self, _t: f64, s: &[f64; 7], zdd_g: f64) -> [f64; 7] {
        let (x1dd, x2dd) = fig17_accels(s);
        let [_, u1d, _, u2d, y, yd, l] = *s;
        let (ld, ydd) = controller(self.kc, x2dd, l, y, yd);
        let zdd = zdd_g * G;
        [u1d, x1dd - zdd - ydd, u2d, x2dd - zdd - ydd, yd, ydd, ld]
    }

    fn outputs(&self, _t: f64, s: &[f64; 7], zdd_g: f64) -> Vec<f64> {
        let (x1dd, x2dd) = fig17_accels(s);
        let [u1, u1d, u2, u2d, y, yd, l] = *s;
        let (_, ydd) = controller(self.kc, x2dd, l, y, yd);
        vec![zdd_g, x1dd / G, x2dd / G, y, u1, u1d, u2, u2d, yd, ydd, l]
    }
}

/// Runs the fig17 model and samples it at `times`.
pub fn simulate_fig17(model: &Fig17, times: &[f64], opt: Options) -> Series {
    simulate(model, &model.input, times, opt)
}

/// Undamped coupled natural frequencies of the 2-DOF payload, Hz (eqs. 43–45 with c = 0 and
/// the support held): ω² · eig([[2, −1], [−1, 1]]) = ω²(3 ∓ √5)/2.
pub fn fig17_natural_hz() -> (f64, f64) {
    let f = |lambda: f64| (OMEGA2_2DOF * lambda).sqrt() / (2.0 * std::f64::consts::PI);
    let r5 = 5f64.sqrt();
    (f((3.0 - r5) / 2.0), f((3.0 + r5) / 2.0))
}

/// Amplitude and phase of the component at `omega` rad/s of `x` sampled at `t`, over the
/// window [t0, t1] (which should span whole periods), by a Hann-weighted single-bin DFT:
/// returns the complex amplitude X with x ≈ Re(X·e^{jωt}) (|X| is the peak amplitude).
/// The Hann weight makes the estimate insensitive to decaying transients and to a window
/// that does not end exactly on a sample.
pub fn tone(t: &[f64], x: &[f64], omega: f64, t0: f64, t1: f64) -> Complex<f64> {
    let mut acc = Complex::new(0.0, 0.0);
    let mut wsum = 0.0;
    for (&ti, &xi) in t.iter().zip(x) {
        if ti < t0 || ti > t1 {
            continue;
        }
        let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * (ti - t0) / (t1 - t0)).cos();
        acc += Complex::new(0.0, -omega * ti).exp() * (w * xi);
        wsum += w;
    }
    acc * (2.0 / wsum)
}
