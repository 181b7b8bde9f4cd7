//! Smooth nonlinear patches (multipliers, function generators) run on the kernel: the linear
//! part composed into sparse rows, each function's inputs a row over the columns before it.
//! Checked against closed forms and a plain RK4 of the same ODE in volts written here, and
//! the lamps against the same rule applied to that independent integration.
//!
//! `cargo test --test it nl_kernel:: -- --nocapture` prints the measured errors.

use crate::common::run;
use analog::compiler::{compile, Compiled};
use analog::setup::{PotRange, Request, Setup};
use analog::solver::{solve, AmpStats, Discard, Outcome};
use analog::source::SourceFile;
use std::f64::consts::PI;

fn build(text: &str) -> Compiled {
    let c = compile(&SourceFile::new("t.patch", text)).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        c.program.has_kernel(),
        "a smooth nonlinear patch has a kernel"
    );
    assert!(!c.program.folds_its_step(), "and no folded step");
    c
}

fn example(name: &str) -> String {
    let path = format!("{}/patches/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    SourceFile::load(std::path::Path::new(&path)).unwrap().text
}

/// Classic RK4 of `f` from `y0`, `steps` steps of `h`; the state after each step (and `y0`).
fn rk4<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    y0: [f64; N],
    h: f64,
    steps: usize,
) -> Vec<[f64; N]> {
    let add = |y: &[f64; N], k: &[f64; N], c: f64| std::array::from_fn(|i| y[i] + c * k[i]);
    let mut y = y0;
    let mut out = vec![y];
    for _ in 0..steps {
        let k1 = f(&y);
        let k2 = f(&add(&y, &k1, h / 2.0));
        let k3 = f(&add(&y, &k2, h / 2.0));
        let k4 = f(&add(&y, &k3, h));
        y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        out.push(y);
    }
    out
}

/// Runs `c` for `time` at `dt`, recording every `every` steps; the trace and the amps.
fn run_for(c: &mut Compiled, time: f64, dt: f64, every: usize) -> analog::simulate::Run {
    let request = Request {
        time: Some(time),
        dt: Some(dt),
        interval: Some(dt * every as f64),
        ..Request::default()
    };
    let r = run(c, &request).unwrap();
    assert_eq!(r.report.outcome, Outcome::Completed);
    r
}

/// The largest difference between a channel and `want(step)` at each sample (every `every`).
fn worst(r: &analog::simulate::Run, ch: &str, every: usize, want: impl Fn(usize) -> f64) -> f64 {
    let col = r.trace.column(ch).unwrap();
    assert!(col.len() > 10, "{} samples", col.len());
    col.iter()
        .enumerate()
        .map(|(i, v)| (v - want(i * every)).abs())
        .fold(0.0, f64::max)
}

/// ẋ = −x² through a squaring multiplier: X' = −X²/100 from 50 V, X = 50/(1 + t/2).
#[test]
fn multiplier_squared_decay_is_the_closed_form() {
    let mut c = build("integrator A01 ic=50 <- M01\nmultiplier M01 <- A01, A01\nrecord x <- A01\n");
    let (dt, every) = (1e-3, 100);
    let r = run_for(&mut c, 10.0, dt, every);
    let err = worst(&r, "x", every, |k| 50.0 / (1.0 + k as f64 * dt / 2.0));
    eprintln!("x' = -x^2: worst |X - 50/(1 + t/2)| = {err:e} V");
    assert!(err < 1e-10, "{err:e}");
}

/// The pendulum example against a plain RK4 of its volts equations, Ω' = −100 sin(πΘ/100),
/// Θ' = 4Ω: the same method and step, so only the order of the roundings differs.
#[test]
fn pendulum_follows_a_plain_rk4_of_its_equations() {
    let mut c = build(&example("pendulum.patch"));
    let (dt, every, steps) = (1e-3, 50, 20_000);
    let r = run_for(&mut c, 20.0, dt, every);
    let hand = rk4(
        |y: &[f64; 2]| [-100.0 * (PI * y[1] / 100.0).sin(), 4.0 * y[0]],
        [0.0, 50.0],
        dt,
        steps,
    );
    let theta = worst(&r, "theta_deg", every, |k| 1.8 * hand[k][1]);
    let omega = worst(&r, "omega_dps", every, |k| 7.2 * hand[k][0]);
    eprintln!("pendulum: worst |θ − hand| = {theta:e}°, |ω − hand| = {omega:e}°/s");
    // Amplitudes 90° and 400°/s: 1e-12 relative.
    assert!(theta < 90.0 * 1e-12, "θ {theta:e}");
    assert!(omega < 400.0 * 1e-12, "ω {omega:e}");
}

/// Van der Pol (μ = 1, the example) against a plain RK4 of its volts equations:
/// A01' = A01 − 6.25·10⁻⁴·A02²·A01 + 0.8·A02 (A01 = −V), A02' = −1.25·A01 (A02 = X).
#[test]
fn van_der_pol_follows_a_plain_rk4_of_its_equations() {
    let mut c = build(&example("vanderpol.patch"));
    let (dt, every, steps) = (1e-3, 100, 40_000);
    let r = run_for(&mut c, 40.0, dt, every);
    let hand = rk4(
        |y: &[f64; 2]| {
            let (a1, a2) = (y[0], y[1]);
            [a1 - 6.25e-4 * a2 * a2 * a1 + 0.8 * a2, -1.25 * a1]
        },
        [0.0, 80.0],
        dt,
        steps,
    );
    let x = worst(&r, "x", every, |k| 0.025 * hand[k][1]);
    let v = worst(&r, "v", every, |k| -0.03125 * hand[k][0]);
    eprintln!("van der Pol: worst |x − hand| = {x:e}, |v − hand| = {v:e}");
    // Amplitudes 2.0 and 2.7.
    assert!(x < 2.0 * 1e-11 && v < 2.7 * 1e-11, "x {x:e}, v {v:e}");
}

/// The kernel and the op list (`without_kernel`) take the same RK4: their states agree to
/// rounding over a long run of each example.
#[test]
fn the_kernel_and_the_op_list_agree() {
    for (name, time) in [("pendulum.patch", 20.0), ("vanderpol.patch", 40.0)] {
        let mut c = build(&example(name));
        let request = Request {
            time: Some(time),
            ..Request::default()
        };
        let setup = Setup::new(&c, &request, PotRange::Machine).unwrap();
        setup.apply(&mut c).unwrap();
        assert!(c.program.has_kernel());
        let kernel = solve(&c.program, setup.config(), &mut Discard);
        let ops = solve(&c.program.without_kernel(), setup.config(), &mut Discard);
        assert_eq!(kernel.steps, ops.steps);
        for (a, b) in kernel.state.iter().zip(&ops.state) {
            assert!(
                (a - b).abs() < 1e-11 * b.abs().max(1.0),
                "{name}: {a} vs {b}"
            );
        }
    }
}

/// An oscillator A01 = 90 sin t, A02 = 90 cos t squared by a multiplier into a summer that
/// doubles it: A04 = −162 sin² t overloads wherever sin² t > 100/162. Its lamp (first time,
/// peak, time over) is the lamp rule applied to a plain RK4 of the oscillator at every grid
/// point, and agrees with the closed form to a step; the op list lights the same lamps.
#[test]
fn an_overloading_multiplier_patch_lights_the_same_lamps() {
    let mut c = build(
        "integrator A01 ic=0 <- A03\ninverter A03 <- A02\nintegrator A02 ic=90 <- A01\n\
         multiplier M01 <- A01, A01\nsummer A04 <- M01, M01\nrecord s <- A04\n",
    );
    let (dt, steps) = (1e-3, 10_000);
    let r = run_for(&mut c, 10.0, dt, 500);
    let a04 = c.amplifiers.iter().position(|a| a == "A04").unwrap();
    let got = r.report.amps[a04];

    let hand = rk4(|y: &[f64; 2]| [y[1], -y[0]], [0.0, 90.0], dt, steps);
    let mut want = AmpStats::default();
    let mut over_steps = 0;
    for (i, y) in hand.iter().enumerate() {
        let (t, v) = (i as f64 * dt, -2.0 * y[0] * y[0] / 100.0);
        if v.abs() > want.peak {
            (want.peak, want.peak_time) = (v.abs(), t);
        }
        if v.abs() > 100.0 {
            want.first_over.get_or_insert(t);
            // The last point ends the run: it takes no step.
            over_steps += usize::from(i < steps);
        }
    }
    want.time_over = over_steps as f64 * dt;
    eprintln!("lamp: {got:?}\n want {want:?}");
    assert!((got.peak - want.peak).abs() < 1e-9, "peak");
    assert!((got.peak_time - want.peak_time).abs() < 1e-9, "peak time");
    let (g, w) = (got.first_over.unwrap(), want.first_over.unwrap());
    assert!((g - w).abs() < 1e-9, "first over {g} vs {w}");
    assert!((got.time_over - want.time_over).abs() < 1e-9, "time over");

    // Closed form: 162 sin² t > 100 from t₁ = asin(√(100/162)), for π − 2t₁ of every π.
    let t1 = (100.0f64 / 162.0).sqrt().asin();
    assert!((g - t1).abs() <= dt, "first over {g} vs {t1}");
    assert!((got.peak - 162.0).abs() < 1e-3, "peak {}", got.peak);
    let over = |t: f64| {
        let whole = (t / PI).floor();
        let rest = (t - whole * PI).clamp(t1, PI - t1) - t1;
        whole * (PI - 2.0 * t1) + rest
    };
    let closed = over(10.0);
    assert!(
        (got.time_over - closed).abs() < 8.0 * dt,
        "{} vs {closed}",
        got.time_over
    );

    let setup = Setup::new(&c, &Request::default(), PotRange::Machine).unwrap();
    let cfg = analog::solver::RunConfig {
        time: 10.0,
        dt,
        every: 500,
        ..*setup.config()
    };
    let ops = solve(&c.program.without_kernel(), &cfg, &mut Discard);
    let lit = |a: &[AmpStats]| {
        a.iter()
            .map(|s| (s.first_over, s.time_over))
            .collect::<Vec<_>>()
    };
    assert_eq!(lit(&r.report.amps), lit(&ops.amps), "the op list's lamps");
}
