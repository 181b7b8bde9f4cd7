//! `--method exact`: the exact discretisation of linear time-invariant patches, against closed
//! forms at steps far too long for RK4, and its refusals, located at the element.

use crate::common::run;
use analog::compiler::compile;
use analog::setup::{Origin, PotRange, Request, Setup, SetupError};
use analog::solver::{Method, Overload};
use analog::source::SourceFile;

fn exact_run(src: &str, dt: f64) -> analog::simulate::Run {
    let mut c = compile(&SourceFile::new("t.patch", src)).unwrap();
    let s = Request {
        dt: Some(dt),
        method: Some(Method::Exact),
        ..Default::default()
    };
    run(&mut c, &s).unwrap()
}

/// Worst |trace − f(t)| of `channel` over its samples, relative to `scale`.
fn worst(r: &analog::simulate::Run, channel: &str, scale: f64, f: impl Fn(f64) -> f64) -> f64 {
    r.trace
        .time
        .iter()
        .zip(r.trace.column(channel).unwrap())
        .map(|(&t, &v)| (v - f(t)).abs() / scale)
        .fold(0.0, f64::max)
}

/// x'' = −x from x = 100 at dt = 0.5 (RK4 there is off by 3·10⁻³ per period): 100·cos t.
#[test]
fn a_harmonic_oscillator_at_a_long_step_is_exact() {
    let src = "run time=20 interval=0.5\nintegrator A01 ic=100 <- A02\nintegrator A02 <- A03\n\
               inverter A03 <- A01\nrecord x <- A01\n";
    let r = exact_run(src, 0.5);
    assert_eq!(r.trace.len(), 41);
    let e = worst(&r, "x", 100.0, |t| 100.0 * t.cos());
    assert!(e <= 1e-12, "exact oscillator off by {e:e} of its amplitude");
}

/// A first-order lag y' = −(u + y/2) driven by a 10 V step at t = 0.25, between grid points
/// of dt = 0.1 (the step splits there): y = −20·(1 − e^{−(t − 0.25)/2}).
#[test]
fn a_lags_step_response_is_exact_across_the_switching_instant() {
    let src = "run time=4 interval=0.1\nstep S01 time=0.25 level=10\n\
               integrator A01 <- S01, Q01\npot Q01 0.5000 <- A01\nrecord y <- A01\n";
    let r = exact_run(src, 0.1);
    let e = worst(&r, "y", 20.0, |t| {
        if t < 0.25 {
            0.0
        } else {
            -20.0 * (1.0 - (-(t - 0.25) / 2.0).exp())
        }
    });
    assert!(e <= 1e-12, "exact lag off by {e:e} of its final value");
}

/// The same lag driven by a 1 Hz sine (the generator's own dynamics folded into the step), and
/// an integrator of a ramp starting at t = 0.33: closed forms at dt = 0.05.
#[test]
fn sines_and_ramps_are_exact_inputs() {
    let src = "run time=3 interval=0.05\nsine F01 amplitude=10 freq=1\n\
               integrator A01 <- F01, Q01\npot Q01 0.5000 <- A01\nramp R01 time=0.33 slope=4\n\
               integrator A02 <- R01\nrecord y <- A01\nrecord z <- A02\n";
    let r = exact_run(src, 0.05);
    let (a, c, w) = (10.0, 0.5, 2.0 * std::f64::consts::PI);
    let d = c * c + w * w;
    let y = |t: f64| -a * (c * (w * t).sin() - w * (w * t).cos()) / d - a * w / d * (-c * t).exp();
    let e = worst(&r, "y", a / w, y);
    assert!(e <= 1e-11, "sine-driven lag off by {e:e}");
    let z = |t: f64| {
        if t < 0.33 {
            0.0
        } else {
            -2.0 * (t - 0.33).powi(2)
        }
    };
    let e = worst(&r, "z", 2.0 * 2.67f64.powi(2), z);
    assert!(e <= 1e-12, "integrated ramp off by {e:e}");
}

/// fig13 (five moving states, the 1 g step at 0.1 s): the exact step at dt = 1e-2 and at 1e-4
/// agree to rounding, and RK4 at 1e-2 — whose error that is — does not.
#[test]
fn fig13_exact_does_not_depend_on_the_step() {
    let file = SourceFile::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/patches/fig13.patch"
    )))
    .unwrap();
    let run_at = |method, dt| {
        let mut c = compile(&file).unwrap();
        let s = Request {
            pots: vec![("Q15".into(), 0.231)],
            time: Some(2.0),
            dt: Some(dt),
            interval: Some(0.01),
            method: Some(method),
            ..Default::default()
        };
        run(&mut c, &s).unwrap()
    };
    let fine = run_at(Method::Exact, 1e-4);
    let coarse = run_at(Method::Exact, 1e-2);
    let rk4 = run_at(Method::Rk4, 1e-2);
    assert_eq!(fine.trace.len(), coarse.trace.len());
    for ch in ["xdd_g", "y_in"] {
        let f = fine.trace.column(ch).unwrap();
        let peak = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let off = |other: &analog::simulate::Run| {
            f.iter()
                .zip(other.trace.column(ch).unwrap())
                .map(|(a, b)| (a - b).abs() / peak)
                .fold(0.0, f64::max)
        };
        assert!(
            off(&coarse) <= 1e-10,
            "{ch}: exact at 1e-2 off by {:e}",
            off(&coarse)
        );
        assert!(
            off(&rk4) >= 1e-7,
            "{ch}: RK4 at 1e-2 only {:e} off",
            off(&rk4)
        );
    }
}

fn refusal(src: &str, request: Request) -> (analog::compiler::Compiled, SetupError) {
    let c = compile(&SourceFile::new("t.patch", src)).unwrap();
    let request = Request {
        method: Some(Method::Exact),
        ..request
    };
    let e = Setup::new(&c, &request, PotRange::Machine).unwrap_err();
    (c, e)
}

#[test]
fn exact_refuses_a_nonlinear_element_at_its_line() {
    let src =
        "run time=1\nintegrator A01 ic=10 <- M01\nmultiplier M01 <- A01, A01\nrecord x <- A01\n";
    let (c, e) = refusal(src, Request::default());
    assert_eq!(
        e.to_string(),
        "--method exact: multiplier M01 makes the patch inexact: it is not linear time-invariant"
    );
    assert_eq!(e.origin(), Origin::Patch(c.graph.spans[1]));
    let d = e.diagnostic().unwrap();
    assert_eq!(d.hint.as_deref(), Some(analog::setup::EXACT_HINT));
}

#[test]
fn exact_refuses_noise_and_the_clip_policy() {
    let noise = "run time=1\nnoise N01 amplitude=1 bandwidth=5 seed=1\nintegrator A01 <- N01\nrecord x <- A01\n";
    let (c, e) = refusal(noise, Request::default());
    assert_eq!(
        e.to_string(),
        "--method exact: noise N01 makes the patch inexact: its output is not that of a linear generator"
    );
    assert_eq!(e.origin(), Origin::Patch(c.graph.spans[0]));
    let lag = "run time=1\nstep S01 time=0 level=1\nintegrator A01 <- S01\nrecord x <- A01\n";
    let (_, e) = refusal(
        lag,
        Request {
            overload: Some(Overload::Clip),
            ..Default::default()
        },
    );
    assert!(e
        .to_string()
        .starts_with("--method exact needs the `warn` overload policy"));
    assert_eq!(e.origin(), Origin::Request);
}
