//! Piecewise patches (comparators, switches, limiters, track/holds, limited integrators,
//! delays) keep a kernel: the event solver's trial stages 2–4 run on its rows, with the modes,
//! held values and delay outputs as columns frozen within a step. Checked against the same
//! program stepped op by op (`Program::without_kernel`) and against closed forms.
//!
//! `cargo test --test it pw_kernel:: -- --nocapture` prints the measured differences.

use analog::compiler::compile;
use analog::solver::{self, Method, Outcome, RunConfig, Sink};
use analog::source::SourceFile;
use analog::Program;

/// Collects the recorded samples.
#[derive(Default)]
struct Samples(Vec<(f64, Vec<f64>)>);

impl Sink for Samples {
    fn sample(&mut self, t: f64, values: &[f64]) {
        self.0.push((t, values.to_vec()));
    }
}

fn program(src: &str) -> Program {
    let p = compile(&SourceFile::new("t.patch", src))
        .unwrap_or_else(|e| panic!("{e}"))
        .program;
    assert!(p.is_piecewise(), "takes the event solver");
    assert!(p.has_kernel(), "a piecewise patch has a kernel");
    assert!(!p.folds_its_step(), "and no folded step");
    p
}

/// Runs `p` on its kernel and op by op; asserts the two agree (same steps, outcome and sample
/// times; values to 1e-12 relative to 1 V) and returns the kernel run's samples (channel order).
fn agree(p: &Program, time: f64, dt: f64) -> Vec<(f64, Vec<f64>)> {
    let cfg = RunConfig {
        time,
        dt,
        every: 1,
        method: Method::Rk4,
    };
    let (mut a, mut b) = (Samples::default(), Samples::default());
    let kernel = solver::solve(p, &cfg, &mut a);
    let ops = solver::solve(&p.without_kernel(), &cfg, &mut b);
    assert_eq!(kernel.outcome, Outcome::Completed);
    assert_eq!(kernel.outcome, ops.outcome);
    assert_eq!(kernel.steps, ops.steps);
    assert_eq!(a.0.len(), b.0.len());
    let mut worst = 0.0f64;
    for ((ta, va), (tb, vb)) in a.0.iter().zip(&b.0) {
        assert_eq!(ta, tb);
        for (x, y) in va.iter().zip(vb) {
            let d = (x - y).abs() / (1.0 + y.abs());
            worst = worst.max(d);
            assert!(d <= 1e-12, "t = {ta}: {x} vs {y}");
        }
    }
    println!("{} samples, worst relative difference {worst:e}", a.0.len());
    a.0
}

/// The sample of channel `ch` at the grid point nearest `t`.
fn at(s: &[(f64, Vec<f64>)], ch: usize, t: f64) -> f64 {
    let i = s
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 .0 - t).abs().total_cmp(&(b.1 .0 - t).abs()))
        .expect("samples")
        .0;
    s[i].1[ch]
}

fn close(got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{got} vs {want} (tol {tol:e})");
}

#[test]
fn a_limiter_on_a_ramp_has_a_kernel_and_its_closed_form() {
    // L = clamp(−10·t, −30, 30): −10·t until t = 3, then −30. A01' = −L: A01 = 5·t², then
    // 45 + 30·(t − 3). dt = 0.07 puts the limiter's corner between grid points.
    let src = "run time=5\nramp R slope=10\nlimiter A05 lo=-30 hi=30 <- R\n\
               integrator A01 <- A05\nrecord x <- A01\nrecord l <- A05\n";
    let s = agree(&program(src), 5.0, 0.07);
    for k in [10, 40, 42, 43, 60, 71] {
        let t = k as f64 * 0.07;
        let (x, l) = match t <= 3.0 {
            true => (5.0 * t * t, -10.0 * t),
            false => (45.0 + 30.0 * (t - 3.0), -30.0),
        };
        close(at(&s, 0, t), x, 1e-9);
        close(at(&s, 1, t), l, 1e-12);
    }
}

#[test]
fn a_comparator_and_a_switch_have_a_kernel_and_their_closed_form() {
    // Σ = 10·t − 30 crosses 0 at t = 3, between grid points of dt = 0.07; from then the switch
    // feeds +REF·0.1 into the integrator: A01 = −10·(t − 3).
    let src = "run time=5\nramp R slope=10\npot Q01 0.3000 <- -REF\n\
               comparator C01 <- R, Q01\nswitch S01 control=C01 <- +REF\npot Q02 0.1000 <- S01\n\
               integrator A01 <- Q02\nrecord x <- A01\n";
    let s = agree(&program(src), 5.0, 0.07);
    for k in [20, 42, 43, 70] {
        let t = k as f64 * 0.07;
        close(at(&s, 0, t), -10.0 * (t - 3.0).max(0.0), 1e-9);
    }
}

#[test]
fn a_relay_oscillator_has_a_kernel_and_its_triangle() {
    // A01' = −S01, S01 = ∓10 V by the comparator on −A01 with hysteresis 40 V: a triangle
    // between −20 and +20 V at 10 V/s (down to −20 at t = 2, up to +20 at t = 6, ...).
    let src = "run time=9\ninverter A02 <- A01\ncomparator C01 hysteresis=40 <- A02\n\
               switch S01 control=C01 <- Q01, Q02\npot Q01 0.1000 <- -REF\n\
               pot Q02 0.1000 <- +REF\nintegrator A01 <- S01\nrecord x <- A01\n";
    let s = agree(&program(src), 9.0, 0.013);
    let tri = |t: f64| match t {
        t if t <= 2.0 => -10.0 * t,
        t if t <= 6.0 => -20.0 + 10.0 * (t - 2.0),
        t => 20.0 - 10.0 * (t - 6.0),
    };
    for k in [50, 200, 400, 600, 692] {
        let t = k as f64 * 0.013;
        close(at(&s, 0, t), tri(t), 1e-9);
    }
}

#[test]
fn a_limited_integrator_and_a_delay_have_a_kernel_and_their_closed_forms() {
    // A01' = 20 V/s, held at hi = 50 from t = 2.5.
    let src = "run time=4\npot Q01 0.2000 <- -REF\nintegrator A01 hi=50 <- Q01\nrecord x <- A01\n";
    let s = agree(&program(src), 4.0, 0.03);
    close(at(&s, 0, 2.4), 48.0, 1e-9);
    close(at(&s, 0, 3.9), 50.0, 0.0);
    // x' = −x(t − 1), x = 50 before: 50(1 − t) on [0, 1], 50(1 − t + (t − 1)²/2) on [1, 2].
    let src = "run time=2\nintegrator A01 ic=50 <- T01\ndelay T01 time=1 <- A01\nrecord x <- A01\n";
    let s = agree(&program(src), 2.0, 1e-3);
    for t in [0.5, 1.0, 1.37, 2.0] {
        let want = match t <= 1.0 {
            true => 50.0 * (1.0 - t),
            false => 50.0 * (1.0 - t + (t - 1.0f64).powi(2) / 2.0),
        };
        close(at(&s, 0, t), want, 1e-8);
    }
}

#[test]
fn a_track_hold_holds_its_value_through_the_kernel() {
    // Σ = 40 − 100·t: tracks 50·sin(2πt) (inverted) until t = 0.4, then holds; an integrator
    // of the held value reads the frozen column: A01' = −h.
    let src = "run time=1\nsine S <- amplitude=50 freq=1\nramp R slope=-100\n\
               pot Q01 0.4000 <- +REF\ncomparator C01 <- Q01, R\ntrackhold A08 control=C01 <- S\n\
               pot Q02 0.1000 <- A08\nintegrator A01 <- Q02\nrecord h <- A08\nrecord x <- A01\n";
    let s = agree(&program(src), 1.0, 1e-3);
    let held = -50.0 * (std::f64::consts::TAU * 0.4).sin();
    close(at(&s, 0, 0.7), held, 1e-9);
    // From t = 0.4 A01 rises by −0.1·held per second.
    let rise = at(&s, 1, 1.0) - at(&s, 1, 0.5);
    close(rise, -0.1 * held * 0.5, 1e-9);
}

#[test]
fn the_bouncing_ball_example_agrees_with_its_op_list() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/patches/examples/bouncing_ball.patch"
    );
    let text = SourceFile::load(std::path::Path::new(path)).unwrap().text;
    agree(&program(&text), 3.0, 1e-4);
}
