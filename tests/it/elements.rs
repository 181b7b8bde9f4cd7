//! Each computing element against its closed form, through the compiler and the solver.

use crate::common::run;
use crate::common::{at, close, simulate};
use analog::compiler::compile;
use analog::setup::Request;
use analog::solver::Outcome;
use analog::source::SourceFile;

#[test]
fn integrator_ramps_at_minus_the_weighted_input() {
    let r = simulate(
        "run time=2 dt=1e-3 interval=0.5\npot Q01 0.2500 <- +REF\nintegrator A01 ic=-40 <- Q01*10, -REF\nrecord x <- A01\n",
    );
    // ẋ = −(10·25 + 1·(−100)) = −150 V/s.
    for t in [0.0, 0.5] {
        close(at(&r, "x", t), -40.0 - 150.0 * t, 1e-9);
    }
}

#[test]
fn summer_and_inverter_invert_the_weighted_sum() {
    let r = simulate(
        "run time=0.01 dt=1e-3\npot Q01 0.1234 <- +REF\npot Q02 0.0500 <- -REF\nsummer A01 <- Q01, Q02*10, Q02\ninverter A02 <- A01\nrecord s <- A01\nrecord i <- A02\nrecord p <- Q01\n",
    );
    let s = -(12.34 + 10.0 * -5.0 + -5.0);
    close(at(&r, "s", 0.0), s, 1e-12);
    close(at(&r, "i", 0.0), -s, 1e-12);
    close(at(&r, "p", 0.0), 12.34, 1e-12);
}

#[test]
fn lead_network_answers_a_step_with_a_decaying_exponential() {
    let r = simulate(
        "run time=2 dt=1e-3 interval=0.25\nstep S01 time=0.5 level=40\nlead A10 tau=0.5 aux=A11 <- S01\nrecord y <- A10\n",
    );
    close(at(&r, "y", 0.25), 0.0, 1e-12);
    for t in [0.5, 0.75, 1.0, 2.0] {
        close(at(&r, "y", t), -40.0 * (-(t - 0.5) / 0.5f64).exp(), 1e-9);
    }
}

#[test]
fn sine_generator_is_exact_at_the_samples() {
    let r = simulate("run time=1 dt=1e-3 interval=0.125\nsine F01 amplitude=30 freq=2 phase=45\nrecord s <- F01\n");
    for t in [0.0, 0.125, 0.375, 1.0] {
        close(
            at(&r, "s", t),
            30.0 * (2.0 * std::f64::consts::PI * 2.0 * t + std::f64::consts::FRAC_PI_4).sin(),
            1e-12,
        );
    }
}

#[test]
fn a_step_between_grid_points_does_not_smear() {
    // The step lands inside a step interval; its integral must still be exact.
    for method in ["rk4", "heun", "euler"] {
        let r = simulate(&format!(
            "run time=1 dt=1e-3 method={method}\nstep S01 time=0.1234567 level=-50\nintegrator A01 <- S01\nrecord x <- A01\n"
        ));
        close(at(&r, "x", 1.0), 50.0 * (1.0 - 0.1234567), 1e-9);
        close(at(&r, "x", 0.123), 0.0, 1e-12);
    }
}

#[test]
fn ramp_is_integrated_exactly() {
    let r = simulate(
        "run time=2 dt=1e-2\nramp R01 time=0.5 slope=10\ninverter A02 <- R01\nintegrator A01 <- A02\nrecord r <- R01\nrecord x <- A01\n",
    );
    close(at(&r, "r", 1.5), 10.0, 1e-9);
    close(at(&r, "x", 2.0), 5.0 * 1.5 * 1.5, 1e-9);
}

#[test]
fn overload_lamps_record_first_time_peak_and_time_over() {
    let src = "run time=2 dt=1e-3\nintegrator A01 <- +REF\ninverter A02 <- A01\nrecord x <- A01\n";
    let mut c = compile(&SourceFile::new("t", src)).unwrap();
    let r = run(&mut c, &Request::default()).unwrap();
    assert_eq!(r.report.outcome, Outcome::Completed);
    for (name, a) in c.amplifiers.iter().zip(&r.report.amps) {
        assert!(a.overloaded(), "{name}");
        close(a.first_over.unwrap(), 1.0, 1.5e-3);
        close(a.time_over, 1.0, 2e-3);
        close(a.peak, 200.0, 1e-9);
        close(a.peak_time, 2.0, 1e-12);
    }
    // The run continued past the overload.
    close(at(&r, "x", 2.0), -200.0, 1e-9);
}

#[test]
fn a_diverging_patch_stops_naming_the_amplifier_and_keeps_the_trace() {
    // ẋ = 10x from x = 1 V passes 1e8 V (10⁶ × reference) at t = ln(1e8)/10 ≈ 1.842 s.
    let src =
        "run time=5 dt=1e-3\nintegrator A01 ic=1 <- A02*10\ninverter A02 <- A01\nrecord x <- A01\n";
    let mut c = compile(&SourceFile::new("t", src)).unwrap();
    let r = run(&mut c, &Request::default()).unwrap();
    let Outcome::Diverged { monitor, t } = r.report.outcome else {
        panic!("{:?}", r.report.outcome)
    };
    assert_eq!(c.amplifiers[monitor], "A01");
    close(t, (1e8f64).ln() / 10.0, 2e-3);
    close(*r.trace.time.last().unwrap(), t - 1e-3, 1.5e-3);
}

#[test]
fn runs_are_deterministic() {
    let src = "run time=3 dt=1e-3\nsine F01 amplitude=10 freq=3\nintegrator A01 ic=5 <- A02, F01\nintegrator A02 <- A03\ninverter A03 <- A01\nrecord x <- A01\n";
    assert_eq!(simulate(src).trace, simulate(src).trace);
}
