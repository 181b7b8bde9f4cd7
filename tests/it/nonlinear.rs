//! The nonlinear elements against their closed forms, and their located errors.

use crate::common::run;
use crate::common::{at, close, simulate};
use analog::code::Code;
use analog::compiler::compile;
use analog::error::Error;
use analog::setup::{Origin, PotRange, Request, Setup, SetupError, StepLimit};
use analog::simulate::Run;
use analog::source::SourceFile;

/// Constant inputs: +50 V, −30 V, +80 V, +25 V, +10 V, +0.5 V.
const LEVELS: &str = "run time=0.01 dt=1e-3\n\
    pot Q01 0.5000 <- +REF\npot Q02 0.3000 <- -REF\npot Q03 0.8000 <- +REF\n\
    pot Q04 0.2500 <- +REF\npot Q05 0.1000 <- +REF\npot Q06 0.0050 <- +REF\n";

#[test]
fn smooth_elements_at_chosen_inputs() {
    let r = simulate(&format!(
        "{LEVELS}multiplier M01 <- Q01, Q02\ndivider D01 <- Q02, Q03\nsqrt R01 <- Q04\n\
         function F01 f=sin <- Q04\nfunction F02 f=cos <- Q04\nfunction F03 f=square <- Q01\n\
         function F04 f=log <- Q05\nfunction F05 f=log <- Q06\nfunction F06 f=sin <- Q02\n\
         record m <- M01\nrecord d <- D01\nrecord r <- R01\nrecord sin <- F01\nrecord cos <- F02\n\
         record sq <- F03\nrecord log <- F04\nrecord logfloor <- F05\nrecord sinneg <- F06\n"
    ));
    let h = std::f64::consts::FRAC_1_SQRT_2 * 100.0;
    close(at(&r, "m", 0.0), 50.0 * -30.0 / 100.0, 1e-12);
    close(at(&r, "d", 0.0), -100.0 * -30.0 / 80.0, 1e-12);
    close(at(&r, "r", 0.0), 50.0, 1e-12);
    close(at(&r, "sin", 0.0), h, 1e-12);
    close(at(&r, "cos", 0.0), h, 1e-12);
    close(at(&r, "sq", 0.0), 25.0, 1e-12);
    // 10 V is a tenth of the reference: one decade down, half-way to −ref.
    close(at(&r, "log", 0.0), -50.0, 1e-12);
    // 0.5 V is below the floor of ref/100 = 1 V: the output stays at −ref.
    close(at(&r, "logfloor", 0.0), -100.0, 1e-12);
    // −30 V is −54°.
    close(
        at(&r, "sinneg", 0.0),
        -100.0 * (0.3 * std::f64::consts::PI).sin(),
        1e-12,
    );
}

#[test]
fn piecewise_elements_at_chosen_inputs() {
    let r = simulate(&format!(
        "{LEVELS}dfg G01 x=[-100, 0, 50, 100] y=[-50, 0, 80, 90] <- Q04\n\
         dfg G02 x=[-100, 0, 50, 100] y=[-50, 0, 80, 90] <- Q02\n\
         dfg G03 x=[-50, 0, 10] y=[-50, 0, 20] <- Q01\n\
         abs A07 <- Q02, Q01\nabs A08 <- Q02\n\
         limiter A05 lo=-20 hi=10 <- Q02\nlimiter A06 lo=-20 hi=10 <- Q01\n\
         limiter A09 lo=-40 hi=40 <- Q02\n\
         record g1 <- G01\nrecord g2 <- G02\nrecord g3 <- G03\nrecord a1 <- A07\nrecord a2 <- A08\n\
         record l1 <- A05\nrecord l2 <- A06\nrecord l3 <- A09\n"
    ));
    close(at(&r, "g1", 0.0), 80.0 * 25.0 / 50.0, 1e-12);
    close(at(&r, "g2", 0.0), -30.0 * 50.0 / 100.0, 1e-12);
    // Beyond the last breakpoint the end segment (slope 2) goes on: 20 + 2·40.
    close(at(&r, "g3", 0.0), 100.0, 1e-12);
    close(at(&r, "a1", 0.0), 20.0, 1e-12);
    close(at(&r, "a2", 0.0), 30.0, 1e-12);
    // Limiters invert: −(−30) = 30 → 10; −50 → −20; 30 inside.
    close(at(&r, "l1", 0.0), 10.0, 1e-12);
    close(at(&r, "l2", 0.0), -20.0, 1e-12);
    close(at(&r, "l3", 0.0), 30.0, 1e-12);
}

#[test]
fn dynamic_inputs_follow_the_closed_forms() {
    // x = 50 sin(2πt); a ramp of 100 V/s from −50 V crosses the dfg's breakpoints and the
    // abs's zero during the run.
    let r = simulate(
        "run time=1 dt=1e-3 interval=0.01\nsine S <- amplitude=50 freq=1\n\
         ramp R slope=100\npot Q01 0.5000 <- -REF\nsummer A10 <- R, Q01\ninverter A11 <- A10\n\
         multiplier M01 <- S, S\ndfg G01 x=[-100, 0, 25, 100] y=[-50, 0, 50, 60] <- A11\n\
         abs A07 <- A11\nrecord m <- M01\nrecord g <- G01\nrecord a <- A07\n",
    );
    for &t in &[0.1, 0.37, 0.62, 0.99] {
        let s = 50.0 * (std::f64::consts::TAU * t).sin();
        close(at(&r, "m", t), s * s / 100.0, 1e-9);
        let x = 100.0 * t - 50.0;
        let g = if x < 0.0 {
            0.5 * x
        } else if x < 25.0 {
            2.0 * x
        } else {
            50.0 + (x - 25.0) * 10.0 / 75.0
        };
        close(at(&r, "g", t), g, 1e-9);
        close(at(&r, "a", t), x.abs(), 1e-9);
    }
}

#[test]
fn delay_of_a_sine_is_the_shifted_sine() {
    let r = simulate(
        "run time=1 dt=1e-3 interval=0.01\nsine S <- amplitude=50 freq=1\n\
         delay T01 time=0.25 <- S\nrecord d <- T01\n",
    );
    // Before the delay has filled it gives the input at the start (0 V).
    close(at(&r, "d", 0.1), 0.0, 1e-12);
    for &t in &[0.3, 0.55, 0.8, 1.0] {
        close(
            at(&r, "d", t),
            50.0 * (std::f64::consts::TAU * (t - 0.25)).sin(),
            1e-8,
        );
    }
}

#[test]
fn delay_shorter_than_two_steps_is_a_run_error() {
    let mut c = compile(&SourceFile::new(
        "t.patch",
        "run time=1 dt=1e-2\nsine S <- amplitude=50 freq=1\ndelay T01 time=0.015 <- S\nrecord d <- T01\n",
    ))
    .unwrap();
    let e = Setup::new(&c, &Request::default(), PotRange::Machine).unwrap_err();
    // The step is the patch's own: a located error at its `run` line.
    let SetupError::StepTooLong {
        dt,
        limit: StepLimit::Delay(delay),
        origin: Origin::Patch(span),
    } = e
    else {
        panic!("{e:?}")
    };
    assert_eq!((dt, delay, span.start), (0.01, 0.015, 0));
    let d = e.diagnostic().expect("located");
    assert_eq!(d.code, Code::BadTiming);
    assert_eq!(
        d.message,
        "a delay of 0.015 s needs a step of at most 0.0075 s (half the delay); the patch's dt is 0.01 s"
    );
    // Asked for in the request, it is the request's error, not located.
    let s = Request {
        dt: Some(0.01),
        ..Request::default()
    };
    let e = Setup::new(&c, &s, PotRange::Machine).unwrap_err();
    assert_eq!(e.origin(), Origin::Request);
    assert!(e.diagnostic().is_none());
    assert_eq!(run(&mut c, &s).unwrap_err().exit_code(), 2);
}

fn noise_run(seed: u64, dt: f64, time: f64) -> Run {
    let mut c = compile(&SourceFile::new(
        "t.patch",
        format!("noise N01 amplitude=20 bandwidth=50 seed={seed}\nrecord n <- N01\n"),
    ))
    .unwrap();
    let s = Request {
        time: Some(time),
        dt: Some(dt),
        ..Request::default()
    };
    run(&mut c, &s).unwrap()
}

#[test]
fn noise_depends_on_seed_and_time_only() {
    let a = noise_run(7, 1e-3, 2.0);
    let b = noise_run(7, 1e-3, 2.0);
    let c = noise_run(8, 1e-3, 2.0);
    let half = noise_run(7, 5e-4, 2.0);
    let na = a.trace.column("n").unwrap();
    assert_eq!(na, b.trace.column("n").unwrap());
    let differ = na
        .iter()
        .zip(c.trace.column("n").unwrap())
        .filter(|(x, y)| x != y)
        .count();
    assert!(differ > na.len() * 9 / 10, "{differ} of {}", na.len());
    let nh = half.trace.column("n").unwrap();
    for (i, v) in na.iter().enumerate() {
        assert_eq!(*v, nh[2 * i], "t = {}", a.trace.time[i]);
    }
}

#[test]
fn noise_rms_is_the_amplitude() {
    let r = noise_run(3, 1e-3, 200.0);
    let n = r.trace.column("n").unwrap();
    let rms = (n.iter().map(|v| v * v).sum::<f64>() / n.len() as f64).sqrt();
    let mean = n.iter().sum::<f64>() / n.len() as f64;
    assert!((rms - 20.0).abs() < 0.03 * 20.0, "rms {rms}");
    assert!(mean.abs() < 0.05 * 20.0, "mean {mean}");
}

#[test]
fn nonlinear_patch_reports_an_approximate_linearisation() {
    let c = compile(&SourceFile::new(
        "t.patch",
        "integrator A01 ic=10 <- M01\nmultiplier M01 <- A01, A01\nrecord x <- A01\n",
    ))
    .unwrap();
    assert!(!analog::analysis::linear::linearise(&c).unwrap().exact);
    // Smooth nonlinear programs take a sparse kernel, and no folded step.
    assert!(c.program.has_kernel() && !c.program.folds_its_step());
    let c = compile(&SourceFile::new(
        "t.patch",
        "integrator A01 ic=10 <- A01\nrecord x <- A01\n",
    ))
    .unwrap();
    assert!(analog::analysis::linear::linearise(&c).unwrap().exact);
    assert!(c.program.has_kernel());
}

/// The first error's code and the text its span covers.
fn error(src: &str) -> (&'static str, String) {
    match compile(&SourceFile::new("t.patch", src)) {
        Err(Error::Patch { diagnostics, .. }) => {
            let d = diagnostics.iter().find(|d| d.is_error()).expect("an error");
            (d.code.as_str(), src[d.span.start..d.span.end].to_string())
        }
        Ok(_) => panic!("compiled"),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn bad_tables_point_at_the_offending_item() {
    let base = "ramp R slope=1\nrecord g <- G01\n";
    assert_eq!(
        error(&format!(
            "{base}dfg G01 x=[-100, 0, -5, 100] y=[0, 1, 2, 3] <- R\n"
        )),
        ("bad-table", "-5".into())
    );
    assert_eq!(
        error(&format!(
            "{base}dfg G01 x=[-100, 0, 100] y=[0, 1, 2, 7] <- R\n"
        )),
        ("bad-table", "7".into())
    );
    assert_eq!(
        error(&format!(
            "{base}dfg G01 x=[-100, 0, 120] y=[0, 1, 2] <- R\n"
        )),
        ("bad-table", "120".into())
    );
    assert_eq!(
        error(&format!("{base}dfg G01 x=[5] y=[0] <- R\n")),
        ("bad-table", "[5]".into())
    );
    let twelve = (0..12)
        .map(|i| (i * 10 - 100).to_string())
        .collect::<Vec<_>>();
    let ys = ["0"; 12].join(", ");
    // 11 segments on a 10-segment machine: the 12th breakpoint ends the first one too many.
    assert_eq!(
        error(&format!(
            "{base}dfg G01 x=[{}] y=[{ys}] <- R\n",
            twelve.join(", ")
        )),
        ("bad-table", "10".into())
    );
    // 10 segments are allowed.
    let ys11 = ["5"; 11].join(", ");
    compile(&SourceFile::new(
        "t.patch",
        format!(
            "{base}dfg G01 x=[{}] y=[{ys11}] <- R\n",
            twelve[..11].join(", ")
        ),
    ))
    .unwrap();
    assert_eq!(
        error(&format!(
            "machine the-analog-thing\n{base}dfg G01 x=[-10, 10] y=[0, 1] <- R\n"
        )),
        ("bad-table", "10".into())
    );
    assert_eq!(
        error(&format!("{base}dfg G01 x=3 y=[0, 1] <- R\n")),
        ("bad-value", "3".into())
    );
}

#[test]
fn bad_control_limits_and_function() {
    assert_eq!(
        error(
            "ramp R slope=1\nintegrator A01 <- R\nswitch S01 control=A01 <- R\nrecord s <- S01\n"
        ),
        ("bad-control", "A01".into())
    );
    assert_eq!(
        error(
            "ramp R slope=1\ncomparator C01 <- R\nswitch S01 control=C02 <- R\nrecord s <- S01\n"
        ),
        ("bad-control", "C02".into())
    );
    assert_eq!(
        error("ramp R slope=1\nlimiter A05 lo=10 hi=-10 <- R\nrecord s <- A05\n"),
        ("bad-limits", "-10".into())
    );
    assert_eq!(
        error("ramp R slope=1\nintegrator A01 lo=5 hi=5 <- R\nrecord s <- A01\n"),
        ("bad-limits", "5".into())
    );
    assert_eq!(
        error("ramp R slope=1\nfunction F01 f=tan <- R\nrecord s <- F01\n"),
        ("bad-value", "tan".into())
    );
    assert_eq!(
        error("ramp R slope=1\nmultiplier M01 <- R*10, R\nrecord s <- M01\n"),
        ("bad-gain", "10".into())
    );
    assert_eq!(
        error("ramp R slope=1\ntrackhold A08 <- R\nrecord s <- A08\n"),
        ("missing-setting", "A08".into())
    );
    assert_eq!(
        error("noise N01 amplitude=1 bandwidth=5 seed=1.5\nrecord s <- N01\n"),
        ("bad-value", "1.5".into())
    );
}

#[test]
fn divider_latches_while_the_denominator_is_not_positive() {
    // X = 30 V; Y = 50 − 100·t until the step at t = 0.8 adds 100 V: Y ≤ 0 on [0.5, 0.8).
    let r = simulate(
        "run time=1 dt=1e-3 interval=0.01\npot Q01 0.3000 <- +REF\npot Q02 0.5000 <- -REF\n\
         ramp R slope=100\nstep ST time=0.8 level=-100\nsummer A10 <- R, Q02, ST\n\
         divider D01 <- Q01, A10\nrecord d <- D01\n",
    );
    for &t in &[0.0, 0.2, 0.45] {
        close(at(&r, "d", t), -100.0 * 30.0 / (50.0 - 100.0 * t), 1e-9);
    }
    // Latched at the overload level with the sign of −X.
    close(at(&r, "d", 0.6), -100.0, 0.0);
    close(at(&r, "d", 0.79), -100.0, 0.0);
    // Released once Y is positive again.
    for &t in &[0.85, 0.95] {
        close(at(&r, "d", t), -100.0 * 30.0 / (150.0 - 100.0 * t), 1e-9);
    }
}

#[test]
fn square_root_latches_at_zero_for_negative_input() {
    let r = simulate(
        "run time=1.2 dt=1e-3 interval=0.01\nsine S <- amplitude=50 freq=1\nsqrt R01 <- S\n\
         record r <- R01\n",
    );
    for &t in &[0.1, 0.25, 0.45, 1.1] {
        close(
            at(&r, "r", t),
            (100.0 * 50.0 * (std::f64::consts::TAU * t).sin()).sqrt(),
            1e-9,
        );
    }
    for &t in &[0.55, 0.75, 0.95] {
        close(at(&r, "r", t), 0.0, 0.0);
    }
}

#[test]
fn algebraic_loop_through_a_nonlinear_element_is_an_error() {
    let (code, _) = error("summer A01 <- M01\nmultiplier M01 <- A01, +REF\nrecord x <- A01\n");
    assert_eq!(code, "algebraic-loop");
    let (code, _) =
        error("limiter A01 lo=-10 hi=10 <- A02\nsummer A02 <- A01, +REF\nrecord x <- A01\n");
    assert_eq!(code, "algebraic-loop");
}

/// The noise's bandwidth: independent Gaussian samples every 1/(2·bandwidth) s, linearly
/// interpolated and scaled to a constant rms, have a known autocorrelation — computed here
/// from that definition by the weights each sample carries — and none beyond two samples.
#[test]
fn noise_autocorrelation_is_that_of_its_bandwidth() {
    let r = noise_run(3, 1e-3, 200.0);
    let n = r.trace.column("n").unwrap();
    let period = 1.0 / (2.0 * 50.0);
    // v(t) = Σ w_k(t)·x_k with the x_k independent and of unit variance.
    let weights = |t: f64| {
        let u = t / period;
        let k = u.floor();
        let f = u - k;
        let norm = ((1.0 - f).powi(2) + f * f).sqrt();
        [(k as i64, (1.0 - f) / norm), (k as i64 + 1, f / norm)]
    };
    let model = |lag: f64| {
        let phases = 1000;
        (0..phases)
            .map(|j| {
                let t = 1000.0 * period + j as f64 * period / phases as f64;
                let (a, b) = (weights(t), weights(t + lag));
                a.iter()
                    .flat_map(|&(i, x)| {
                        b.iter()
                            .map(move |&(k, y)| if i == k { x * y } else { 0.0 })
                    })
                    .sum::<f64>()
            })
            .sum::<f64>()
            / phases as f64
    };
    let measured = |lag: usize| {
        let m = n.len() - lag;
        let c: f64 = (0..m).map(|i| n[i] * n[i + lag]).sum::<f64>() / m as f64;
        c / (n.iter().map(|v| v * v).sum::<f64>() / n.len() as f64)
    };
    for (lag, samples) in [(period / 2.0, 5), (period, 10), (2.0 * period, 20)] {
        let (want, got) = (model(lag), measured(samples));
        println!("noise autocorrelation at {lag} s: {got:.4} (model {want:.4})");
        assert!((got - want).abs() < 0.03, "lag {lag}: {got} vs {want}");
    }
    assert!(model(2.0 * period).abs() < 1e-12);
    assert!(model(period) > 0.2);
}
