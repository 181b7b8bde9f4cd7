//! Order of accuracy: halving dt cuts the error 2ᵖ× on a harmonic oscillator.

use crate::common::run;
use analog::compiler::compile;
use analog::setup::Request;
use analog::solver::Method;
use analog::source::SourceFile;

/// Error at t = 10 s of x'' = −x, x(0) = 100 V: the exact answer is 100·cos 10.
fn error(method: Method, dt: f64) -> f64 {
    let src = "run time=10\nintegrator A01 ic=100 <- A02\nintegrator A02 <- A03\ninverter A03 <- A01\nrecord x <- A01\n";
    let mut c = compile(&SourceFile::new("osc", src)).unwrap();
    let s = Request {
        dt: Some(dt),
        method: Some(method),
        ..Default::default()
    };
    let r = run(&mut c, &s).unwrap();
    (r.trace.column("x").unwrap().last().unwrap() - 100.0 * 10f64.cos()).abs()
}

#[test]
fn halving_dt_divides_the_error_by_two_to_the_order() {
    for (method, dt) in [
        (Method::Rk4, 0.05),
        (Method::Heun, 0.005),
        (Method::Euler, 0.0005),
    ] {
        let ratio = error(method, dt) / error(method, dt / 2.0);
        let want = 2f64.powi(method.order() as i32);
        assert!(
            (ratio / want - 1.0).abs() < 0.1,
            "{method}: error ratio {ratio:.3}, expected about {want}"
        );
    }
}

/// The folded step (a linear patch under `warn`: the whole step composed into one matrix) is the
/// same method as the stage-by-stage step the event solver takes (`clip`, which never clips
/// here): fig13's traces and lamps agree to rounding, for every method, across the input step.
#[test]
fn the_folded_step_is_the_stage_by_stage_step() {
    let file = SourceFile::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/patches/fig13.patch"
    )))
    .unwrap();
    for method in [Method::Rk4, Method::Heun, Method::Euler] {
        let run_with = |overload| {
            let mut c = compile(&file).unwrap();
            let s = Request {
                pots: vec![("Q15".into(), 0.231)],
                time: Some(2.0),
                dt: Some(1e-4),
                method: Some(method),
                overload: Some(overload),
                ..Default::default()
            };
            run(&mut c, &s).unwrap()
        };
        let folded = run_with(analog::solver::Overload::Warn);
        let staged = run_with(analog::solver::Overload::Clip);
        assert_eq!(folded.trace.len(), staged.trace.len());
        for ch in ["xdd_g", "y_in"] {
            let (a, b) = (
                folded.trace.column(ch).unwrap(),
                staged.trace.column(ch).unwrap(),
            );
            let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                peak > 0.1,
                "{method} {ch}: the step response moved ({peak})"
            );
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-11 * peak,
                    "{method} {ch} row {i}: folded {x} vs staged {y}"
                );
            }
        }
        for (m, (a, b)) in folded
            .report
            .amps
            .iter()
            .zip(&staged.report.amps)
            .enumerate()
        {
            assert!(
                (a.peak - b.peak).abs() <= 1e-11 * b.peak.max(1.0),
                "{method} amp {m}"
            );
            assert_eq!(a.peak_time, b.peak_time, "{method} amp {m}");
            assert_eq!(a.first_over, b.first_over, "{method} amp {m}");
        }
    }
}
