//! The sparse folded step (`solver::sparse`) of large linear patches against independent
//! computations: plain-code RK4, Heun and Euler of the lag chain, its closed form, and the same
//! program stepped op by op without its kernel (the plain loop, every amplifier every step).

use crate::scale::{closed_form, lag_chain, rk4_reference};
use analog::compiler::compile;
use analog::solver::{self, Discard, Method, Outcome, RunConfig, Sink};
use analog::source::SourceFile;
use analog::Program;
use std::fmt::Write;

const K: f64 = 0.5;
const C: f64 = 50.0;

fn program(src: &str) -> Program {
    compile(&SourceFile::new("big.patch", src))
        .expect("compiles")
        .program
}

fn config(time: f64, dt: f64, method: Method) -> RunConfig {
    RunConfig {
        time,
        dt,
        every: usize::MAX,
        method,
    }
}

/// Stage i of the chain in y form (yᵢ = (−1)ⁱ·xᵢ, i from 1).
fn y_of(x: &[f64], i: usize) -> f64 {
    if i % 2 == 1 {
        -x[i - 1]
    } else {
        x[i - 1]
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
}

/// The lag chain's first `n` stages (y form) stepped by Euler or Heun in plain code.
fn low_order_reference(method: Method, n: usize, h: f64, steps: usize) -> Vec<f64> {
    let f = |y: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| if i == 0 { C } else { y[i - 1] } - K * y[i])
            .collect()
    };
    let mut y = vec![0.0; n];
    for _ in 0..steps {
        let k1 = f(&y);
        match method {
            Method::Euler => (0..n).for_each(|i| y[i] += h * k1[i]),
            Method::Heun => {
                let y2: Vec<f64> = (0..n).map(|i| y[i] + h * k1[i]).collect();
                let k2 = f(&y2);
                (0..n).for_each(|i| y[i] += 0.5 * h * (k1[i] + k2[i]));
            }
            _ => unreachable!("Euler or Heun"),
        }
    }
    y
}

#[test]
fn rk4_chain_of_10_000_elements_is_plain_rk4() {
    let p = program(&lag_chain(5_000));
    let (dt, steps) = (1e-2, 200);
    let r = solver::solve(
        &p,
        &config(steps as f64 * dt, dt, Method::Rk4),
        &mut Discard,
    );
    assert_eq!(r.outcome, Outcome::Completed);
    assert_eq!(r.steps, steps);
    let reference = rk4_reference(100, dt, steps);
    for (i, want) in reference.iter().enumerate() {
        let y = y_of(&r.state, i + 1);
        assert!(close(y, *want, 1e-12), "stage {}: {y:e} vs {want:e}", i + 1);
    }
    for n in 1..=6 {
        let want = closed_form(n, 2.0);
        assert!(close(y_of(&r.state, n), want, 1e-7), "stage {n}");
    }
    // RK4 moves a signal four stages per step.
    assert!(r.state[4 * steps..].iter().all(|&v| v == 0.0));
    // The plain loop over the ops: every state to rounding.
    let plain = solver::solve(
        &p.without_kernel(),
        &config(2.0, dt, Method::Rk4),
        &mut Discard,
    );
    for (i, (a, b)) in r.state.iter().zip(&plain.state).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs() + 1e-300,
            "state {i}: {a:e} vs {b:e}"
        );
    }
}

#[test]
fn heun_and_euler_chains_are_plain_heun_and_euler() {
    let p = program(&lag_chain(5_000));
    let (dt, steps) = (1e-2, 100);
    for method in [Method::Heun, Method::Euler] {
        let r = solver::solve(&p, &config(steps as f64 * dt, dt, method), &mut Discard);
        assert_eq!(r.steps, steps);
        let reference = low_order_reference(method, 60, dt, steps);
        for (i, want) in reference.iter().enumerate() {
            let y = y_of(&r.state, i + 1);
            assert!(
                close(y, *want, 1e-12),
                "{method} stage {}: {y:e} vs {want:e}",
                i + 1
            );
        }
        let hops = if method == Method::Heun { 2 } else { 1 };
        assert!(
            r.state[hops * steps..].iter().all(|&v| v == 0.0),
            "{method}"
        );
    }
}

/// A lag chain whose stages take their predecessor with gain 10: ẏᵢ = 10·yᵢ₋₁ − k·yᵢ, y₀ = C.
/// The early stages run far beyond 100 V at different times.
fn gain_chain(stages: usize) -> String {
    let mut s = String::from("pot P0 0.5 <- +REF\n");
    for i in 1..=stages {
        let prev = if i == 1 {
            "P0".to_string()
        } else {
            format!("A{}", i - 1)
        };
        writeln!(s, "integrator A{i} <- {prev}*10, Q{i}").unwrap();
        writeln!(s, "pot Q{i} 0.5 <- A{i}").unwrap();
    }
    s
}

#[test]
fn overloaded_chain_lights_the_lamps_of_the_plain_loop() {
    let p = program(&gain_chain(300));
    let cfg = config(1.0, 1e-3, Method::Rk4);
    let folded = solver::solve(&p, &cfg, &mut Discard);
    let plain = solver::solve(&p.without_kernel(), &cfg, &mut Discard);
    assert_eq!(folded.outcome, Outcome::Completed);
    assert_eq!(folded.steps, plain.steps);
    assert_eq!(folded.amps.len(), 300);
    let lit = plain.amps.iter().filter(|a| a.overloaded()).count();
    assert!(lit >= 10, "{lit} lamps lit");
    for (m, (a, b)) in folded.amps.iter().zip(&plain.amps).enumerate() {
        assert!(
            (a.peak - b.peak).abs() <= 1e-11 * b.peak.max(1.0),
            "amp {m}: peak {} vs {}",
            a.peak,
            b.peak
        );
        assert_eq!(a.peak_time, b.peak_time, "amp {m}");
        assert_eq!(a.first_over, b.first_over, "amp {m}");
        assert_eq!(a.time_over, b.time_over, "amp {m}");
    }
    // Stage 1 is a lag towards 10·C/k = 1000 V: over 100 V after t = −ln(0.9)/k, so its lamp
    // lights at the first grid point past that, and stays lit to the end.
    let cross = -(0.9f64).ln() / K;
    let first = folded.amps[0].first_over.expect("stage 1 overloads");
    assert!(
        first > cross && first <= cross + 1e-3 + 1e-12,
        "{first} vs {cross}"
    );
    let points_over = ((1.0 - first) / 1e-3).round() as usize;
    assert!((folded.amps[0].time_over - points_over as f64 * 1e-3).abs() < 1e-9);
}

#[test]
fn divergence_is_reported_as_the_plain_loop_does() {
    let p = program(&gain_chain(300));
    let cfg = config(6.0, 1e-3, Method::Rk4);
    let folded = solver::solve(&p, &cfg, &mut Discard);
    let plain = solver::solve(&p.without_kernel(), &cfg, &mut Discard);
    let Outcome::Diverged { monitor, t } = plain.outcome else {
        panic!("the gain chain diverges: {:?}", plain.outcome)
    };
    assert_eq!(folded.outcome, plain.outcome);
    assert_eq!(folded.steps, plain.steps);
    // Beyond 1e6 × 100 V there, and not yet at the point before.
    assert!(t > 0.0 && monitor < 300);
    for (a, b) in folded.amps.iter().zip(&plain.amps) {
        assert_eq!(a.first_over, b.first_over);
        assert_eq!(a.peak_time, b.peak_time);
    }
}

/// Collects the recorded samples.
#[derive(Default)]
struct Samples(Vec<(f64, Vec<f64>)>);

impl Sink for Samples {
    fn sample(&mut self, t: f64, values: &[f64]) {
        self.0.push((t, values.to_vec()));
    }
}

#[test]
fn a_step_between_grid_points_and_a_sine_in_a_large_patch() {
    // 400 stages; stage 1 fed by a 10 V step at t = 0.2505 (between the points of dt = 1e-3),
    // stage 2 also by a sine. ẋ₁ = −(u + x₁/2): x₁ = −20·(1 − e^{−(t − 0.2505)/2}) after the step.
    let mut s = String::from("step S01 time=0.2505 level=10\nsine F01 amplitude=5 freq=2\n");
    for i in 1..=400 {
        let prev = if i == 1 {
            "S01".to_string()
        } else {
            format!("A{}", i - 1)
        };
        let sine = if i == 2 { ", F01" } else { "" };
        writeln!(s, "integrator A{i} <- {prev}, Q{i}{sine}").unwrap();
        writeln!(s, "pot Q{i} 0.5 <- A{i}").unwrap();
    }
    s.push_str("record x1 <- A1\nrecord x3 <- A3\n");
    let p = program(&s);
    let cfg = RunConfig {
        every: 10,
        ..config(1.0, 1e-3, Method::Rk4)
    };
    let (mut a, mut b) = (Samples::default(), Samples::default());
    let folded = solver::solve(&p, &cfg, &mut a);
    let plain = solver::solve(&p.without_kernel(), &cfg, &mut b);
    // The step splits one grid interval in two.
    assert_eq!(folded.steps, 1001);
    assert_eq!(folded.steps, plain.steps);
    for (i, (x, y)) in folded.state.iter().zip(&plain.state).enumerate() {
        assert!(
            (x - y).abs() <= 1e-12 * y.abs() + 1e-300,
            "state {i}: {x:e} vs {y:e}"
        );
    }
    assert_eq!(a.0.len(), 101);
    assert_eq!(a.0.len(), b.0.len());
    for ((ta, va), (tb, vb)) in a.0.iter().zip(&b.0) {
        assert_eq!(ta, tb);
        for (x, y) in va.iter().zip(vb) {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs() + 1e-300,
                "t = {ta}: {x} vs {y}"
            );
        }
    }
    let want = -20.0 * (1.0 - (-(1.0 - 0.2505) / 2.0f64).exp());
    assert!(
        close(folded.state[0], want, 1e-10),
        "{} vs {want}",
        folded.state[0]
    );
    // Before the step stage 1 is at rest.
    let before =
        a.0.iter()
            .find(|(t, _)| *t > 0.24)
            .expect("a sample at 0.25");
    assert_eq!(before.1[0], 0.0);
}
