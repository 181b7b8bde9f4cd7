//! Switching instants located within a step: comparators, switches, limited integrators and
//! track/holds against closed forms, and the error's order as dt halves.

use crate::common;

use crate::common::run;
use crate::common::{at, close};
use analog::compiler::compile;
use analog::setup::Request;
use analog::simulate::Run;
use analog::solver::{self, Discard, Method, RunConfig, State};
use analog::source::SourceFile;
use std::f64::consts::{FRAC_PI_2, TAU};

fn simulate(src: &str, dt: f64, method: Method) -> Run {
    let mut c = compile(&SourceFile::new("t.patch", src)).unwrap_or_else(|e| panic!("{e:?}"));
    let s = Request {
        dt: Some(dt),
        method: Some(method),
        ..Request::default()
    };
    run(&mut c, &s).unwrap()
}

#[test]
fn ramp_through_a_comparator_switches_at_the_known_time() {
    // Σ = 10·t − 30 crosses 0 at t = 3, between grid points of dt = 0.07; from then the switch
    // feeds +REF·0.1 into the integrator: A01 = −10·(t − 3).
    let src = "run time=5 interval=0.07\nramp R slope=10\npot Q01 0.3000 <- -REF\n\
               comparator C01 <- R, Q01\nswitch S01 control=C01 <- +REF\npot Q02 0.1000 <- S01\n\
               integrator A01 <- Q02\nrecord x <- A01\nrecord c <- C01\n";
    let r = simulate(src, 0.07, Method::Rk4);
    let t = 70.0 * 0.07;
    close(at(&r, "x", t), -10.0 * (t - 3.0), 1e-9);
    close(at(&r, "c", 0.0), -100.0, 0.0);
    close(at(&r, "c", t), 100.0, 0.0);
}

#[test]
fn hysteresis_moves_the_switching_points() {
    // Σ = 50 sin(2πt), hysteresis 50: up at +25 V, down at −25 V. Starts low (Σ = 0).
    // Up at t = asin(0.5)/2π = 1/12, down at 1/2 + 1/12 = 7/12.
    let src = "run time=1 interval=0.001\nsine S <- amplitude=50 freq=1\n\
               comparator C01 hysteresis=50 <- S\nswitch S01 control=C01 <- +REF\n\
               pot Q02 0.1000 <- S01\nintegrator A01 <- Q02\nrecord x <- A01\n";
    let r = simulate(src, 1e-3, Method::Rk4);
    close(at(&r, "x", 1.0), -10.0 * (7.0 / 12.0 - 1.0 / 12.0), 1e-9);
}

#[test]
fn limited_integrator_stays_on_its_limit_and_leaves_it() {
    // A01' = 20 V/s from 0: reaches hi = 50 at t = 2.5 and stays; from t = 4 the step makes
    // it −20 V/s, so it leaves at once: 50 − 20·(t − 4).
    let src = "run time=5 interval=0.03\npot Q01 0.2000 <- -REF\nstep ST time=4 level=40\n\
               integrator A01 hi=50 <- Q01, ST\nrecord x <- A01\n";
    let r = simulate(src, 0.03, Method::Rk4);
    close(at(&r, "x", 2.4), 48.0, 1e-9);
    close(at(&r, "x", 2.52), 50.0, 0.0);
    close(at(&r, "x", 3.99), 50.0, 0.0);
    close(at(&r, "x", 4.5), 40.0, 1e-9);
    // The same with the limit below: lo = −30 reached at t = 1.5 when integrating down.
    let src = "run time=2 interval=0.03\npot Q01 0.2000 <- +REF\n\
               integrator A01 lo=-30 <- Q01\nrecord x <- A01\n";
    let r = simulate(src, 0.03, Method::Rk4);
    close(at(&r, "x", 1.47), -29.4, 1e-9);
    close(at(&r, "x", 1.98), -30.0, 0.0);
}

#[test]
fn track_hold_holds_the_value_at_the_switching_instant() {
    // Σ = 40 − 100·t: tracks until t = 0.4, then holds −50 sin(2π·0.4).
    let src = "run time=1 interval=0.001\nsine S <- amplitude=50 freq=1\nramp R slope=-100\n\
               pot Q01 0.4000 <- +REF\ncomparator C01 <- Q01, R\ntrackhold A08 control=C01 <- S\n\
               record h <- A08\n";
    let r = simulate(src, 1e-3, Method::Rk4);
    close(at(&r, "h", 0.2), -50.0 * (TAU * 0.2).sin(), 1e-12);
    let held = -50.0 * (TAU * 0.4).sin();
    close(at(&r, "h", 0.7), held, 1e-9);
    close(at(&r, "h", 1.0), held, 1e-9);
}

/// x = 50 cos t (A01, A02 an oscillator); C01 high while x > 0, so it drops at t = π/2; the
/// switch feeds 10 V/s into A04 until then: A04(3) = −10·π/2. The error in A04 is 10× the
/// error of the located switching time, which is the error of the computed x near π/2.
const SWITCHED_OSCILLATOR: &str =
    "run time=3\nintegrator A01 ic=50 <- A02\nintegrator A02 <- A03\n\
    inverter A03 <- A01\ncomparator C01 <- A01\nswitch S01 control=C01 <- +REF\n\
    pot Q01 0.1000 <- S01\nintegrator A04 <- Q01\nrecord z <- A04\n";

fn switching_error(dt: f64, method: Method) -> f64 {
    let r = simulate(SWITCHED_OSCILLATOR, dt, method);
    (r.trace.column("z").unwrap().last().unwrap() + 10.0 * FRAC_PI_2).abs()
}

/// What switching at the first grid point after the crossing would give: the switch stays
/// high until ⌈(π/2)/dt⌉·dt.
fn naive_error(dt: f64) -> f64 {
    10.0 * ((FRAC_PI_2 / dt).ceil() * dt - FRAC_PI_2)
}

#[test]
fn located_switching_keeps_the_methods_order() {
    for (method, dts, ratio) in [
        (Method::Rk4, [0.1, 0.05, 0.025], 16.0),
        (Method::Heun, [0.02, 0.01, 0.005], 4.0),
    ] {
        let e: Vec<f64> = dts.iter().map(|&dt| switching_error(dt, method)).collect();
        let naive: Vec<f64> = dts.iter().map(|&dt| naive_error(dt)).collect();
        println!("{method:?}: dt {dts:?}, located error {e:?}, at the next grid point {naive:?}");
        for w in e.windows(2) {
            let r = w[0] / w[1];
            assert!(
                (r / ratio - 1.0).abs() < 0.25,
                "{method:?}: errors {e:?}, ratio {r} (want ≈ {ratio})"
            );
        }
        for (&dt, &err) in dts.iter().zip(&e) {
            assert!(
                err < 0.05 * naive_error(dt),
                "{method:?} dt {dt}: {err} vs naive {}",
                naive_error(dt)
            );
        }
    }
}

#[test]
fn relay_oscillator_period_matches_the_closed_form() {
    // A bang-bang loop: A01' = −S01, S01 = ∓10 V by the comparator on −A01 with hysteresis
    // 40 V, so A01 runs between −20 and +20 V at 10 V/s: a triangle of period 8 s.
    let src =
        "run time=9 interval=0.013\ninverter A02 <- A01\ncomparator C01 hysteresis=40 <- A02\n\
               switch S01 control=C01 <- Q01, Q02\npot Q01 0.1000 <- -REF\npot Q02 0.1000 <- +REF\n\
               integrator A01 <- S01\nrecord x <- A01\n";
    let r = simulate(src, 0.013, Method::Rk4);
    // Start: A01 = 0, Σ = 0 → low → S01 = +10 → A01 falls at 10 V/s to −20 (t = 2), where
    // Σ = +20 switches high → S01 = −10 → rises to +20 (t = 6), falls to −20 (t = 10).
    let tri = |t: f64| {
        if t <= 2.0 {
            -10.0 * t
        } else if t <= 6.0 {
            -20.0 + 10.0 * (t - 2.0)
        } else {
            20.0 - 10.0 * (t - 6.0)
        }
    };
    for k in [50, 200, 400, 600, 692] {
        let t = k as f64 * 0.013;
        close(at(&r, "x", t), tri(t), 1e-9);
    }
}

#[test]
fn a_later_run_continues_with_the_same_modes() {
    let c = compile(&SourceFile::new(
        "t.patch",
        "run time=1\npot Q01 0.2000 <- -REF\nintegrator A01 hi=50 <- Q01\nrecord x <- A01\n",
    ))
    .unwrap();
    let p = &c.program;
    let cfg = RunConfig {
        time: 3.0,
        dt: 0.01,
        every: 1,
        method: Method::Rk4,
    };
    let mut state = State::initial(p);
    solver::solve_from(p, &cfg, &mut state, &mut Discard);
    assert_eq!(state.y[0], 50.0);
    assert_eq!(state.discrete, vec![1.0]);
    solver::solve_from(p, &cfg, &mut state, &mut Discard);
    assert_eq!(state.y[0], 50.0);
    assert!((state.t - 6.0).abs() < 1e-12);
}

#[test]
fn delay_differential_equation_by_the_method_of_steps() {
    // x' = −x(t − 1), x = 50 before the run (the delay gives its input at the start until it
    // has filled): x = 50(1 − t) on [0, 1], 50(1 − t + (t − 1)²/2) on [1, 2].
    let src = "run time=2 interval=0.01\nintegrator A01 ic=50 <- T01\ndelay T01 time=1 <- A01\n\
               record x <- A01\n";
    let r = simulate(src, 1e-3, Method::Rk4);
    for &t in &[0.5_f64, 1.0, 1.37, 2.0] {
        let want = if t <= 1.0 {
            50.0 * (1.0 - t)
        } else {
            50.0 * (1.0 - t + (t - 1.0).powi(2) / 2.0)
        };
        close(at(&r, "x", t), want, 1e-8);
    }
}

#[test]
fn chattering_relay_is_capped_and_stays_on_the_switching_line() {
    // A01' = −S01, S01 = +10 V while A01 > 0 and −10 V below: no dead band, so once A01
    // reaches 0 (t = 2) the relay chatters. The run must finish, with A01 held near 0.
    let src = "run time=3 interval=0.01\nintegrator A01 ic=20 <- S01\ncomparator C01 <- A01\n\
               switch S01 control=C01 <- Q01, Q02\npot Q01 0.1000 <- +REF\npot Q02 0.1000 <- -REF\n\
               record x <- A01\n";
    let r = simulate(src, 1e-2, Method::Rk4);
    close(at(&r, "x", 1.5), 5.0, 1e-9);
    let x = r.trace.column("x").unwrap();
    let worst = r
        .trace
        .time
        .iter()
        .zip(x)
        .filter(|(t, _)| **t > 2.05)
        .map(|(_, v)| v.abs())
        .fold(0.0, f64::max);
    // Within one step of the switching line: at most 10 V/s × dt.
    assert!(worst <= 10.0 * 1e-2, "{worst}");
}

#[test]
fn bouncing_ball_follows_free_fall_and_the_spring_in_turn() {
    let mut c = compile(&SourceFile::new(
        "ball.patch",
        std::fs::read_to_string("tests/patches/springy-floor.patch").unwrap(),
    ))
    .unwrap();
    let r = run(&mut c, &Request::default()).unwrap();
    // Closed form: fall from h0, then y = y_e + A cos(ω(t − t_fall) + φ) on the spring, then
    // a throw upwards at the touchdown speed (the floor is elastic).
    let (g, h0, w) = (981.0_f64, 80.0_f64, 90.0_f64.sqrt());
    let t_fall = (2.0 * h0 / g).sqrt();
    let v = (2.0 * g * h0).sqrt();
    let ye = -g / (w * w);
    let a = (ye * ye + (v / w).powi(2)).sqrt();
    let phi = (v / w).atan2(-ye);
    let t_up = t_fall + (std::f64::consts::TAU - 2.0 * phi) / w;
    let y = |t: f64| {
        if t <= t_fall {
            h0 - g * t * t / 2.0
        } else if t <= t_up {
            ye + a * (w * (t - t_fall) + phi).cos()
        } else {
            let s = t - t_up;
            v * s - g * s * s / 2.0
        }
    };
    assert!(t_up + 2.0 * t_fall > 1.2);
    for &t in &[0.2, 0.4, 0.45, 0.6, 0.7, 0.9, 1.2] {
        close(at(&r, "y", t), y(t), 1e-6);
    }
}

/// The memory pair as an accumulator: A02 tracks −(ramp + A01) while C01 is high, its memory
/// A01 tracks −A02 while C02 is high, and C02 reads the exact negative of C01's input (the
/// sine through the inverter A07), so one of the two always holds.
const MEMORY_PAIR: &str =
    "run time=2.2 interval=0.001\nsine S01 amplitude=50 freq=1\nramp R01 slope=10\n\
    inverter A07 <- S01\ncomparator C01 <- S01\ncomparator C02 <- A07\n\
    trackhold A02 control=C01 <- R01, A01\ntrackhold A01 control=C02 <- A02\n\
    record a02 <- A02\nrecord a01 <- A01\n";

#[test]
fn a_memory_pair_of_track_holds_is_no_algebraic_loop() {
    // C01 high on (0, 0.5), (1, 1.5), (2, 2.5): A02 = −(10·t + A01), A01 holding what it
    // tracked before (0, then 5, then 20); in between A02 holds and A01 = −A02.
    let r = common::simulate(MEMORY_PAIR);
    close(at(&r, "a02", 0.25), -2.5, 1e-9);
    close(at(&r, "a02", 0.75), -5.0, 1e-9);
    close(at(&r, "a01", 0.75), 5.0, 1e-9);
    close(at(&r, "a02", 1.25), -17.5, 1e-9);
    close(at(&r, "a01", 1.25), 5.0, 1e-9);
    close(at(&r, "a02", 1.75), -20.0, 1e-9);
    close(at(&r, "a01", 1.75), 20.0, 1e-9);
    close(at(&r, "a02", 2.1), -41.0, 1e-9);
    // Through the binary: compiles, runs, exit 0.
    let dir = tempfile::tempdir().unwrap();
    let p = common::write(dir.path(), "pair.patch", MEMORY_PAIR);
    let out = common::analog(&["run", p.to_str().unwrap(), "-q"]);
    assert_eq!(common::code(&out), 0, "{}", common::stderr(&out));
}

#[test]
fn track_holds_that_can_track_together_are_an_algebraic_loop() {
    let dir = tempfile::tempdir().unwrap();
    // The same comparator (both track at once), and a second comparator driven by the first
    // one's output (switched one instant later: both high for an evaluation): refused, with
    // the cycle; a loop through a multiplier stays a nonlinear loop.
    let same = MEMORY_PAIR.replace("trackhold A01 control=C02", "trackhold A01 control=C01");
    let cascade = MEMORY_PAIR.replace(
        "comparator C02 <- A07",
        "inverter A08 <- C01\ncomparator C02 <- A08",
    );
    for (name, text) in [("same", &same), ("cascade", &cascade)] {
        let p = common::write(dir.path(), &format!("{name}.patch"), text);
        let out = common::analog(&["run", p.to_str().unwrap()]);
        let err = common::stderr(&out);
        assert_eq!(common::code(&out), 2, "{name}: {err}");
        assert!(
            err.contains("algebraic loop through track/holds or switches that can pass their inputs at the same time"),
            "{name}: {err}"
        );
        assert!(err.contains("A02") && err.contains("A01"), "{name}: {err}");
        assert!(err.contains("never high together"), "{name}: {err}");
    }
    let mul = "integrator A09 ic=10 <- A09\nmultiplier M01 <- A09, A02\n\
               trackhold A02 control=C01 <- M01\ncomparator C01 <- A09\nrecord x <- A02\n";
    let p = common::write(dir.path(), "mul.patch", mul);
    let out = common::analog(&["run", p.to_str().unwrap()]);
    let err = common::stderr(&out);
    assert_eq!(common::code(&out), 2, "{err}");
    assert!(
        err.contains("algebraic loop through a nonlinear element"),
        "{err}"
    );
}

/// x = 50 sin(2πt) sampled on the rising edges of T = 50 sin(6πt − π/2), i.e. at
/// t_k = (k + 1/4)/3; 7 V until the first.
const SAMPLE_HOLD: &str = "run time=2 dt=1e-3 interval=1e-3\nsine S <- amplitude=50 freq=1\n\
    sine T <- amplitude=50 freq=3 phase=-90\ncomparator C01 <- T\n\
    samplehold A08 control=C01 ic=7 <- S\nrecord h <- A08\n";

/// The sample-and-hold's closed form at `t`: −x at the last rising edge, the IC before it.
fn sampled(t: f64) -> f64 {
    let k = (3.0 * t - 0.25).floor();
    if k < 0.0 {
        7.0
    } else {
        -50.0 * (TAU * (k + 0.25) / 3.0).sin()
    }
}

/// Every row of `(t, h)` equals the closed form, except within `skip` of an edge (a sample
/// point on an edge may show either side).
fn check_sampled(rows: impl Iterator<Item = (f64, f64)>, tol: f64) -> usize {
    let mut n = 0;
    for (t, h) in rows {
        let phase = 3.0 * t - 0.25;
        if (phase - phase.round()).abs() < 1e-6 {
            continue;
        }
        close(h, sampled(t), tol);
        n += 1;
    }
    n
}

#[test]
fn sample_hold_holds_the_input_at_each_located_rising_edge() {
    for method in [Method::Rk4, Method::Euler] {
        let r = simulate(SAMPLE_HOLD, 1e-3, method);
        let h = r.trace.column("h").unwrap();
        let n = check_sampled(r.trace.time.iter().copied().zip(h.iter().copied()), 1e-9);
        assert!(n >= 1990, "{n} rows checked");
        // The falling edges in between change nothing; six rising edges in 2 s.
        let mut levels: Vec<f64> = h.to_vec();
        levels.dedup();
        assert_eq!(levels.len(), 1 + 6, "{levels:?}");
    }
}

#[test]
fn sample_hold_through_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let p = common::write(dir.path(), "sh.patch", SAMPLE_HOLD);
    let csv = dir.path().join("sh.csv");
    let out = common::analog(&[
        "run",
        p.to_str().unwrap(),
        "-q",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(common::code(&out), 0, "{}", common::stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,h"));
    let rows = lines.map(|l| {
        let (t, h) = l.split_once(',').unwrap();
        (t.parse().unwrap(), h.parse().unwrap())
    });
    // The CSV's shortest round-trip numbers are the run's own values.
    assert!(check_sampled(rows, 1e-9) >= 1990);
}

#[test]
fn a_sample_hold_in_its_own_feedback_loop_counts_edges() {
    // x = −(A09 + Q01) = A08 − 10 (A09 = −A08): each rising edge of C01 (sin 2πt, at
    // t = 1, 2, …; it starts low at t = 0) takes the held value 10 V lower. The loop runs
    // through the sample-and-hold, which never passes its input at once: no algebraic loop.
    let src = "run time=3.5 dt=1e-3 interval=1e-3\nsine T <- amplitude=50 freq=1 phase=180\n\
               comparator C01 <- T\npot Q01 0.1000 <- +REF\ninverter A09 <- A08\n\
               samplehold A08 control=C01 <- A09, Q01\nrecord h <- A08\n";
    let r = simulate(src, 1e-3, Method::Rk4);
    // sin(2πt + π) rises through 0 at t = 0.5, 1.5, 2.5.
    for (t, want) in [
        (0.4, 0.0),
        (0.6, -10.0),
        (1.4, -10.0),
        (1.6, -20.0),
        (3.4, -30.0),
    ] {
        close(at(&r, "h", t), want, 1e-12);
    }
}

/// Rows of a run, as (t, first channel).
struct Rows(Vec<(f64, f64)>);

impl solver::Sink for Rows {
    fn sample(&mut self, t: f64, values: &[f64]) {
        self.0.push((t, values[0]));
    }
}

#[test]
fn a_later_run_keeps_the_sampled_value_and_samples_on() {
    // The sample-and-hold's run split into pieces of 0.3 s: the held value is part of the
    // state carried from one to the next (the IC is not applied again), and every row still
    // equals the closed form.
    let mut c = compile(&SourceFile::new("t.patch", SAMPLE_HOLD)).unwrap();
    c.program.prepare().unwrap();
    let p = &c.program;
    let cfg = RunConfig {
        time: 0.3,
        dt: 1e-3,
        every: 1,
        method: Method::Rk4,
    };
    let mut state = State::initial(p);
    let mut rows = Rows(Vec::new());
    for _ in 0..6 {
        solver::solve_from(p, &cfg, &mut state, &mut rows);
    }
    assert!((state.t - 1.8).abs() < 1e-12);
    assert!(check_sampled(rows.0.into_iter(), 1e-9) >= 1790);
}
