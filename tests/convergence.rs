//! Order of accuracy: halving dt cuts the error 2ᵖ× on a harmonic oscillator.

use analog::compiler::compile;
use analog::simulate::{run, Settings};
use analog::solver::Method;
use analog::source::SourceFile;

/// Error at t = 10 s of x'' = −x, x(0) = 100 V: the exact answer is 100·cos 10.
fn error(method: Method, dt: f64) -> f64 {
    let src = "run time=10\nintegrator A01 ic=100 <- A02\nintegrator A02 <- A03\ninverter A03 <- A01\nrecord x <- A01\n";
    let mut c = compile(&SourceFile::new("osc", src)).unwrap();
    let s = Settings {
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
