//! Big generated patches: lag chains, oscillator banks, long inverter chains, many small
//! algebraic loops and a few huge ones, up to 100 000 elements. These check results against
//! closed forms or an independent computation, never timing (benches/scale.rs measures that);
//! several of them took minutes, or would have needed 80 GB, before the compiler's lookups
//! were made O(1) and algebraic loops were capped.

use crate::common::run;
use analog::code::Code;
use analog::compiler::{compile, Compiled, MAX_LOOP_EQUATIONS};
use analog::diagnostic::{render, Diagnostic};
use analog::error::Error;
use analog::setup::Request;
use analog::simulate::Run;
use analog::solver::{Method, Outcome};
use analog::source::{SourceFile, SourceMap};
use std::fmt::Write;

/// A chain of `stages` first-order lags, 2·stages + 1 elements: pot P0 = 0.5·(+REF) = 50 V
/// feeds stage 1; stage i is `integrator A{i} <- A{i-1}, Q{i}` with `pot Q{i} 0.5 <- A{i}`, so
/// ẋᵢ = −(xᵢ₋₁ + k·xᵢ), k = 0.5. With yᵢ = (−1)ⁱ·xᵢ that is the lag chain ẏᵢ = yᵢ₋₁ − k·yᵢ.
pub fn lag_chain(stages: usize) -> String {
    let mut s = String::with_capacity(stages * 48 + 64);
    s.push_str("title \"lag chain\"\nrun time=0.01 dt=1e-3\npot P0 0.5 <- +REF\n");
    for i in 1..=stages {
        if i == 1 {
            writeln!(s, "integrator A1 <- P0, Q1").unwrap();
        } else {
            writeln!(s, "integrator A{i} <- A{}, Q{i}", i - 1).unwrap();
        }
        writeln!(s, "pot Q{i} 0.5 <- A{i}").unwrap();
    }
    s
}

const K: f64 = 0.5;
const C: f64 = 50.0;

fn compiled(src: &str) -> Compiled {
    match compile(&SourceFile::new("big.patch", src)) {
        Ok(c) => c,
        Err(Error::Patch { diagnostics, .. }) => {
            panic!("{:?}", &diagnostics[..diagnostics.len().min(3)])
        }
        Err(e) => panic!("{e}"),
    }
}

fn errors(src: &str) -> Vec<Diagnostic> {
    match compile(&SourceFile::new("big.patch", src)) {
        Ok(_) => panic!("compiled"),
        Err(Error::Patch { diagnostics, .. }) => diagnostics,
        Err(e) => panic!("{e}"),
    }
}

fn run_for(c: &mut Compiled, time: f64, dt: f64, method: Method) -> Run {
    let s = Request {
        time: Some(time),
        dt: Some(dt),
        method: Some(method),
        ..Request::default()
    };
    let r = run(c, &s).expect("runs");
    assert_eq!(r.report.outcome, Outcome::Completed);
    r
}

/// The first `n` stages of the lag chain (in y form) stepped by RK4 in plain code: stage i only
/// reads stages before it, so a truncated chain gives exactly the stages it has.
pub fn rk4_reference(n: usize, h: f64, steps: usize) -> Vec<f64> {
    let f = |y: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| {
                let prev = if i == 0 { C } else { y[i - 1] };
                prev - K * y[i]
            })
            .collect()
    };
    let mut y = vec![0.0; n];
    for _ in 0..steps {
        let k1 = f(&y);
        let y2: Vec<f64> = (0..n).map(|i| y[i] + 0.5 * h * k1[i]).collect();
        let k2 = f(&y2);
        let y3: Vec<f64> = (0..n).map(|i| y[i] + 0.5 * h * k2[i]).collect();
        let k3 = f(&y3);
        let y4: Vec<f64> = (0..n).map(|i| y[i] + h * k3[i]).collect();
        let k4 = f(&y4);
        for i in 0..n {
            y[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
    }
    y
}

/// yₙ(t) of the lag chain from rest: C·k⁻ⁿ·e^(−kt)·Σ_{j≥n} (kt)ʲ/j! (an Erlang tail).
pub fn closed_form(n: usize, t: f64) -> f64 {
    let x = K * t;
    let mut term = 1.0;
    for j in 1..=n {
        term *= x / j as f64;
    }
    let mut sum = 0.0;
    for j in n..n + 40 {
        sum += term;
        term *= x / (j + 1) as f64;
    }
    C * K.powi(-(n as i32)) * (-x).exp() * sum
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
}

#[test]
fn lag_chain_of_100_000_elements_matches_rk4_and_the_closed_form() {
    let stages = 50_000;
    let mut c = compiled(&lag_chain(stages));
    assert_eq!(c.graph.elements.len(), 2 * stages + 1);
    assert_eq!(c.program.n_states(), stages);
    assert!(c.loops.is_empty(), "a lag chain has no algebraic loop");
    let steps = 10;
    let r = run_for(&mut c, 0.01, 1e-3, Method::Rk4);
    assert_eq!(r.report.steps, steps);
    let x = &r.report.state;
    // RK4 moves a signal at most four stages per step: 40 stages are live, the rest are 0.
    let live = 4 * steps;
    let reference = rk4_reference(live, 1e-3, steps);
    for (i, want) in reference.iter().enumerate() {
        let y = if i % 2 == 0 { -x[i] } else { x[i] };
        assert!(*want > 0.0);
        assert!(
            close(y, *want, 1e-12),
            "stage {}: {y:e}, RK4 by hand {want:e}",
            i + 1
        );
    }
    for n in 1..=3 {
        let y = if n % 2 == 1 { -x[n - 1] } else { x[n - 1] };
        assert!(
            close(y, closed_form(n, 0.01), 1e-9),
            "stage {n}: {y:e} vs {:e}",
            closed_form(n, 0.01)
        );
    }
    assert!(
        x[live..].iter().all(|&v| v == 0.0),
        "stages beyond {live} moved"
    );
}

#[test]
fn lag_chain_of_10_000_elements_reaches_the_closed_form_over_a_longer_run() {
    // 5 000 stages for 2 s: the first few stages are well along their Erlang curves.
    let mut c = compiled(&lag_chain(5_000));
    let r = run_for(&mut c, 2.0, 1e-2, Method::Rk4);
    let x = &r.report.state;
    for n in 1..=6 {
        let y = if n % 2 == 1 { -x[n - 1] } else { x[n - 1] };
        let want = closed_form(n, 2.0);
        assert!(close(y, want, 1e-7), "stage {n}: {y} vs {want}");
    }
    // Stage 1 is a plain lag towards C/k = 100 V; the trace records nothing (no channels).
    assert!(close(-x[0], 100.0 * (1.0 - (-K * 2.0f64).exp()), 1e-9));
    assert!(r.trace.columns.is_empty());
}

/// `n` independent sine–cosine oscillators (5 elements each, as patches/examples): oscillator
/// j runs at ω = 10·sⱼ rad/s with its own pot setting sⱼ and starts at 80 V.
fn oscillator_bank(n: usize) -> (String, Vec<f64>) {
    let mut s = String::with_capacity(n * 140);
    let mut settings = Vec::with_capacity(n);
    s.push_str("run time=0.05 dt=1e-3\n");
    for j in 0..n {
        let setting = 0.1 + 0.8 * ((j * 7919) % 1000) as f64 / 1000.0;
        settings.push(setting);
        let (a, q) = (3 * j, 2 * j);
        writeln!(s, "integrator A{} ic=80 <- Q{}*10", a + 1, q + 1).unwrap();
        writeln!(s, "integrator A{} <- Q{}*10", a + 2, q + 2).unwrap();
        writeln!(s, "inverter A{} <- A{}", a + 3, a + 1).unwrap();
        writeln!(s, "pot Q{} {setting:.4} <- A{}", q + 1, a + 2).unwrap();
        writeln!(s, "pot Q{} {setting:.4} <- A{}", q + 2, a + 3).unwrap();
    }
    s.push_str("record first <- A1\n");
    (s, settings)
}

#[test]
fn bank_of_20_000_oscillators_100_000_elements_keeps_every_phase() {
    let n = 20_000;
    let (src, settings) = oscillator_bank(n);
    let mut c = compiled(&src);
    assert_eq!(c.graph.elements.len(), 5 * n);
    assert_eq!(c.program.n_states(), 2 * n);
    let t = 0.05;
    let r = run_for(&mut c, t, 1e-3, Method::Rk4);
    for (j, s) in settings.iter().enumerate() {
        let omega = 10.0 * s;
        let (x, v) = (r.report.state[2 * j], r.report.state[2 * j + 1]);
        assert!(
            (x - 80.0 * (omega * t).cos()).abs() < 1e-6,
            "oscillator {j}: x = {x}"
        );
        assert!(
            (v - 80.0 * (omega * t).sin()).abs() < 1e-6,
            "oscillator {j}: v = {v}"
        );
    }
    let first = r.trace.column("first").unwrap();
    assert_eq!(first.len(), 51);
    assert_eq!(first[0], 80.0);
}

#[test]
fn chain_of_100_000_inverters_is_ordered_without_recursion() {
    // Declared last to first, so the order is the compiler's work, not the file's.
    let n = 100_000;
    let mut s = String::from("run time=0.002 dt=1e-3\npot P0 0.25 <- +REF\n");
    for i in (1..=n).rev() {
        let prev = if i == 1 {
            "P0".to_string()
        } else {
            format!("A{}", i - 1)
        };
        writeln!(s, "inverter A{i} <- {prev}").unwrap();
    }
    writeln!(
        s,
        "integrator A0 <- A{n}\nrecord last <- A{n}\nrecord mid <- A{}",
        n / 2 + 1
    )
    .unwrap();
    let mut c = compiled(&s);
    let r = run_for(&mut c, 0.002, 1e-3, Method::Rk4);
    // An even number of inversions of 25 V; A0 integrates −25 V/s for 2 ms.
    assert_eq!(r.trace.column("last").unwrap(), [25.0, 25.0, 25.0]);
    assert_eq!(r.trace.column("mid").unwrap()[0], -25.0);
    assert!(close(r.report.state[0], -0.05, 1e-12));
}

#[test]
fn thirty_thousand_small_algebraic_loops_are_each_solved() {
    // Unit j: summer A(2j+1) <- Q(j), +REF with pot Q(j) s <- A(2j+1): a = −(s·a + 100), so
    // a = −100/(1+s); integrator A(2j+2) <- A(2j+1) ramps at 100/(1+s) V/s.
    let n = 30_000;
    let mut s = String::with_capacity(n * 80);
    let mut settings = Vec::new();
    for j in 0..n {
        let setting = ((j * 31) % 10_000) as f64 / 10_000.0;
        settings.push(setting);
        writeln!(s, "summer A{} <- Q{j}, +REF", 2 * j + 1).unwrap();
        writeln!(s, "pot Q{j} {setting:.4} <- A{}", 2 * j + 1).unwrap();
        writeln!(s, "integrator A{} <- A{}", 2 * j + 2, 2 * j + 1).unwrap();
    }
    let mut c = compiled(&s);
    assert_eq!(c.loops.len(), n);
    assert_eq!(c.loops[0].path, ["A1", "Q0", "A1"]);
    let r = run_for(&mut c, 0.01, 1e-3, Method::Heun);
    for (j, setting) in settings.iter().enumerate() {
        let want = 0.01 * 100.0 / (1.0 + setting);
        assert!(
            close(r.report.state[j], want, 1e-12),
            "unit {j}: {} vs {want}",
            r.report.state[j]
        );
    }
}

/// A ring of `n` summers, each fed by the previous one's pot (setting `s`, input gain `g`), the
/// first also by +REF: aᵢ = −g·s·aᵢ₋₁, a₁ = −(g·s·aₙ + 100). 2n equations, one loop.
fn summer_ring(n: usize, s: f64, g: u32) -> String {
    let mut out = String::with_capacity(n * 50);
    for i in 1..=n {
        let prev = if i == 1 { n } else { i - 1 };
        let gain = if g == 1 {
            String::new()
        } else {
            format!("*{g}")
        };
        let reference = if i == 1 { ", +REF" } else { "" };
        writeln!(out, "summer A{i} <- Q{prev}{gain}{reference}").unwrap();
        writeln!(out, "pot Q{i} {s} <- A{i}").unwrap();
    }
    writeln!(
        out,
        "record first <- A1\nrecord last <- A{n}\nrecord before_last <- A{}",
        n - 1
    )
    .unwrap();
    out
}

fn first_sample(r: &Run, name: &str) -> f64 {
    r.trace.column(name).unwrap()[0]
}

#[test]
fn a_loop_at_the_limit_is_solved_exactly() {
    let n = MAX_LOOP_EQUATIONS / 2;
    let s = 0.998;
    let mut c = compiled(&summer_ring(n, s, 1));
    assert_eq!(c.loops.len(), 1);
    let r = run_for(&mut c, 0.002, 1e-3, Method::Rk4);
    // a₁ = −100 / (1 − (−s)ⁿ), aₙ = (−s)ⁿ⁻¹·a₁.
    let a1 = -100.0 / (1.0 - (-s).powi(n as i32));
    assert!(
        close(first_sample(&r, "first"), a1, 1e-9),
        "{} vs {a1}",
        first_sample(&r, "first")
    );
    let an = (-s).powi(n as i32 - 1) * a1;
    assert!(close(first_sample(&r, "last"), an, 1e-9));
}

#[test]
fn a_loop_over_the_limit_is_an_error_at_its_first_element() {
    let n = MAX_LOOP_EQUATIONS / 2 + 1;
    let src = summer_ring(n, 0.5, 1);
    let d = errors(&src);
    assert_eq!(d.len(), 1, "{d:?}");
    assert_eq!(d[0].code, Code::AlgebraicLoop);
    assert_eq!(&src[d[0].span.range()], "summer A1 <- Q501, +REF");
    let m = &d[0].message;
    assert!(
        m.contains(&format!("{} elements ({} equations)", 2 * n, 2 * n)),
        "{m}"
    );
    assert!(
        m.contains(&format!("the limit is {MAX_LOOP_EQUATIONS} equations")),
        "{m}"
    );
    assert!(m.contains("A1 -> Q1 -> A2 -> Q2 -> A3 -> Q3 -> ..."), "{m}");
    assert!(d[0].hint.as_deref().unwrap().contains("integrator"));
}

#[test]
fn a_ring_of_100_000_summers_and_pots_is_refused_without_building_its_matrix() {
    // Solving it exactly would take a 10⁵ × 10⁵ dense matrix: 80 GB.
    let src = summer_ring(50_000, 0.5, 1);
    let d = errors(&src);
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].code, Code::AlgebraicLoop);
    assert_eq!(d[0].span.start, 0);
    assert!(
        d[0].message.contains("100000 elements (100000 equations)"),
        "{}",
        d[0].message
    );
    let text = render(
        &SourceMap::new(&SourceFile::new("big.patch", src.as_str())),
        &d,
        false,
    );
    assert!(
        text.contains("error[algebraic-loop]") && text.contains("big.patch:1:1"),
        "{text}"
    );
    assert!(
        text.len() < 2_000,
        "the message names a few members, not all"
    );
}

#[test]
fn a_loop_the_first_element_of_which_is_declared_late_is_reported_there() {
    // The ring declared backwards: the error points at the line that comes first in the file.
    let mut lines: Vec<&str> = Vec::new();
    let src = summer_ring(MAX_LOOP_EQUATIONS, 0.5, 1);
    lines.extend(src.lines().filter(|l| !l.starts_with("record")));
    lines.reverse();
    let src = lines.join("\n");
    let d = errors(&src);
    assert_eq!(d.len(), 1);
    let first_line = src.lines().next().unwrap();
    assert_eq!(&src[d[0].span.range()], first_line);
    assert!(
        d[0].message
            .contains(&format!(": {} -> ", first_line.split(' ').nth(1).unwrap())),
        "{}",
        d[0].message
    );
}

#[test]
fn a_large_loop_with_gains_of_ten_is_not_taken_for_a_singular_one() {
    // 320 summers at gain 10 through pots at 1.0: det(I − M) = 1 − (−10)³²⁰ overflows f64,
    // which the singularity test once read as "no unique solution". The exact answer:
    // aₙ = −10·/(1 − (−10)⁻ⁿ) ≈ −10 and aₙ₋₁ = aₙ / −10 ≈ 1.
    let n = 320;
    let mut c = compiled(&summer_ring(n, 1.0, 10));
    let r = run_for(&mut c, 0.002, 1e-3, Method::Rk4);
    assert!(
        close(first_sample(&r, "last"), -10.0, 1e-9),
        "{}",
        first_sample(&r, "last")
    );
    assert!(close(first_sample(&r, "before_last"), 1.0, 1e-9));
    assert!(first_sample(&r, "first").abs() < 1e-300);
}

#[test]
fn a_singular_large_loop_is_named_briefly() {
    // 100 inverters in a ring: loop gain (−1)¹⁰⁰ = 1, no solution. The message shows the start
    // and the end of the cycle and counts it.
    let n = 100;
    let mut s = String::from("integrator A0 <- A1\n");
    for i in 1..=n {
        writeln!(s, "inverter A{i} <- A{}", if i == 1 { n } else { i - 1 }).unwrap();
    }
    let d = errors(&s);
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].code, Code::AlgebraicLoop);
    assert!(
        d[0].message
            .ends_with(&format!("-> ... -> A1 ({n} elements)")),
        "{}",
        d[0].message
    );
}

#[test]
fn a_hundred_thousand_recorder_channels() {
    let n = 100_000;
    let mut s = String::from("integrator A1 ic=1 <- +REF\n");
    for i in 0..n {
        writeln!(s, "record r{i} <- A1").unwrap();
    }
    let mut c = compiled(&s);
    let r = run_for(&mut c, 0.002, 1e-3, Method::Euler);
    assert_eq!(r.trace.columns.len(), n);
    assert_eq!(r.trace.column("r99999").unwrap(), [1.0, 0.9, 0.8]);
    // A duplicate at the end is found, and points back at the first.
    writeln!(s, "record r5 <- A1").unwrap();
    let d = errors(&s);
    assert_eq!(d.len(), 1);
    assert_eq!((d[0].code, d[0].labels.len()), (Code::Duplicate, 1));
    assert_eq!(&s[d[0].labels[0].0.range()], "record r5 <- A1");
}

#[test]
fn twenty_thousand_unknown_names_are_all_reported() {
    // Each unknown name's "did you mean" once compared it with every name: 20 000² comparisons
    // took over three minutes. The hints now have a budget; past it they are the generic one.
    let n = 20_000;
    let mut s = String::new();
    for i in 0..n {
        // Unknown amplifiers, so the hints (of the same kind) have names to offer.
        writeln!(s, "inverter A{i} <- A{}", n + i).unwrap();
    }
    let d = errors(&s);
    assert_eq!(d.len(), n);
    assert!(d.iter().all(|d| d.code == Code::UnknownName));
    assert!(
        d[0].hint.as_deref().unwrap().starts_with("did you mean"),
        "{:?}",
        d[0].hint
    );
    assert!(d[n - 1]
        .hint
        .as_deref()
        .unwrap()
        .starts_with("sources are element IDs"));
    let text = render(
        &SourceMap::new(&SourceFile::new("big.patch", s.as_str())),
        &d[..1000],
        false,
    );
    // Rendering shows the first 50 and counts the rest.
    assert_eq!(text.matches("error[unknown-name]").count(), 50);
    assert!(text.contains("950 more"), "{}", &text[text.len() - 200..]);
}

#[test]
fn a_hundred_thousand_bad_lines_are_each_reported_once() {
    let n = 100_000;
    let s = "summer A1 <- A2 $\n".repeat(n);
    let d = errors(&s);
    // One per line, and no "empty patch" on top of them.
    assert_eq!(d.len(), n);
    assert!(d[..n]
        .iter()
        .enumerate()
        .all(|(i, d)| d.code == Code::UnexpectedChar && d.span.start == 18 * i + 16));
}

#[test]
fn one_line_of_a_million_inputs() {
    // 4 MB on one line: one error for the extra inputs, found in linear time.
    let n = 1_000_000;
    let mut s = String::from("integrator A2 <- A1\nsummer A1 <- ");
    s.push_str(&"A2, ".repeat(n));
    let d = errors(&s);
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].code, Code::TooManyInputs);
}
