//! Linear models, root loci and transient measures against closed forms.

use analog::analysis::linear::{linearise, Stability};
use analog::analysis::measure::measure;
use analog::analysis::roots::{locus, settings, stability_limit};
use analog::compiler::{compile, Compiled};
use analog::simulate::{run, Settings};
use analog::source::SourceFile;
use std::f64::consts::PI;

fn compiled(src: &str) -> Compiled {
    let mut c = compile(&SourceFile::new("t.patch", src)).unwrap_or_else(|e| panic!("{e:?}"));
    c.prepare().unwrap();
    c
}

/// x'' + 2ζω x' + ω² x = ω² u, ζ = 0.1, ω = 2 rad/s, a unit step of u at 0.5 s (50 V per unit).
const SECOND_ORDER: &str = "
run time=40 dt=1e-3 interval=1e-2
step S01 time=0.5 level=50
pot Q01 0.4000 <- S01          # ω² = 4 = 0.4 × gain 10
pot Q02 0.4000 <- A03          # ω²
pot Q03 0.4000 <- A01          # 2ζω = 0.4
integrator A01 \"-xdot\" <- Q01*10, Q02*10, Q03
integrator A02 \"x\" <- A01
inverter A03 <- A02
record x <- A02 scale=0.02 unit=m
";

#[test]
fn overshoot_and_half_amplitude_time_of_a_second_order_step() {
    let mut c = compiled(SECOND_ORDER);
    let r = run(&mut c, &Settings::default()).unwrap();
    let m = measure(&r.trace.time, r.trace.column("x").unwrap(), 0.5, None).unwrap();
    let (zeta, w) = (0.1f64, 2.0f64);
    let overshoot = (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    let half = std::f64::consts::LN_2 / (zeta * w);
    let peak_time = 0.5 + PI / (w * (1.0 - zeta * zeta).sqrt());
    let steady = m.steady.expect("settled after 40 s");
    assert!((steady - 1.0).abs() < 1e-3, "steady {steady}");
    assert!(
        (m.overshoot.unwrap() / overshoot - 1.0).abs() < 5e-3,
        "overshoot {:?} vs {overshoot}",
        m.overshoot
    );
    assert!(
        (m.half_time.unwrap() / half - 1.0).abs() < 1e-2,
        "t_half {:?} vs {half}",
        m.half_time
    );
    assert!(!m.half_extrapolated);
    assert!(
        (m.peak_time - peak_time).abs() < 0.011,
        "{} vs {peak_time}",
        m.peak_time
    );
    // 2 % of the peak deviation (0.729): the envelope e^(−ζωt)·0.729/√(1−ζ²)… crosses 0.02·0.729
    // after about ln(50)/(ζω) = 19.6 s; the oscillation's phase moves it by up to half a period.
    let settle = m.settling_time.unwrap();
    assert!(
        (settle - (50f64).ln() / (zeta * w)).abs() < 1.7,
        "settling {settle}"
    );
}

#[test]
fn half_amplitude_time_is_extrapolated_when_the_run_is_too_short() {
    let mut c = compiled(SECOND_ORDER);
    let s = Settings {
        time: Some(6.0),
        ..Default::default()
    };
    let r = run(&mut c, &s).unwrap();
    let m = measure(&r.trace.time, r.trace.column("x").unwrap(), 0.5, Some(1.0)).unwrap();
    // Three swings, the third still above half the first: the fitted decay rate gives t̄,
    // marked as extrapolated.
    let half = std::f64::consts::LN_2 / 0.2;
    assert!(m.half_extrapolated);
    assert!(
        (m.half_time.unwrap() / half - 1.0).abs() < 0.01,
        "{:?} vs {half}",
        m.half_time
    );
    // 5.5 s after the step the swings are still e^(−1.1) ≈ 1/3 of the first, 0.24 against a
    // 2 % band of 0.015: not settled, so no steady level, no settling time, and without the
    // reference no overshoot either.
    assert_eq!(m.steady, None);
    assert_eq!(m.settling_time, None);
    let own = measure(&r.trace.time, r.trace.column("x").unwrap(), 0.5, None).unwrap();
    assert_eq!(
        (own.steady, own.overshoot, own.settling_time),
        (None, None, None)
    );
}

/// Three inverting lags in a ring with gain 10·Q: (s + 1)³ + 10Q = 0, unstable beyond 10Q = 8.
const RING: &str = "
integrator A01 ic=1 <- A01, Q01*10
integrator A02 <- A02, A01
integrator A03 <- A03, A02
pot Q01 0.1000 <- A03
record y <- A03
";

#[test]
fn eigenvalues_of_a_ring_of_lags() {
    let c = compiled(RING);
    let model = linearise(&c);
    let ev = model.eigenvalues();
    // s = −1 + ∛(10Q)·e^{iπ(2k+1)/3} with 10Q = 1: −2 and −1/2 ± i√3/2.
    let want = [
        (-2.0, 0.0),
        (-0.5, 0.75f64.sqrt()),
        (-0.5, -(0.75f64.sqrt())),
    ];
    assert_eq!(ev.len(), 3);
    for (re, im) in want {
        assert!(
            ev.iter()
                .any(|e| (e.re - re).abs() < 1e-9 && (e.im - im).abs() < 1e-9),
            "{ev:?} lacks {re}{im:+}i"
        );
    }
    let osc = ev.iter().find(|e| e.im > 0.0).unwrap();
    assert!((osc.freq_hz - 1.0 / (2.0 * PI)).abs() < 1e-9);
    assert!((osc.damping - 0.5).abs() < 1e-9);
    assert_eq!(model.stability(), Stability::Stable);
}

#[test]
fn stability_limit_of_a_ring_of_lags() {
    let mut c = compiled(RING);
    let values = settings(0.0, 1.0, 0.05).unwrap();
    assert_eq!(values.len(), 21);
    let points = locus(&mut c, "Q01", &values, false).unwrap();
    let limit = stability_limit(&mut c, "Q01", &points, false, 1e-7)
        .unwrap()
        .unwrap();
    assert!((limit - 0.8).abs() < 1e-6, "{limit}");
    assert!(stability_limit(&mut c, "Q01", &points[..10], false, 1e-7)
        .unwrap()
        .is_none());
}

#[test]
fn frequency_response_of_a_lag() {
    // A01 = −u/(s + 1) with u a sine; the ratio A01/u is −1/(jω + 1).
    let c = compiled("sine F01 amplitude=10 freq=1\nintegrator A01 <- A01, F01\nrecord u <- F01\nrecord y <- A01\n");
    let m = linearise(&c);
    for f in [0.01, 0.159, 1.0, 10.0] {
        let h = m.transfer(1, 0, 0, f);
        let w = 2.0 * PI * f;
        let exact = -nalgebra::Complex::new(1.0, 0.0) / nalgebra::Complex::new(1.0, w);
        assert!(
            (h - exact).norm() < 1e-9 * exact.norm(),
            "{f}: {h} vs {exact}"
        );
    }
}

#[test]
fn settings_ranges_are_validated() {
    assert!(settings(0.0, 1.0, 0.0).is_err());
    assert!(settings(1.0, 0.0, 0.1).is_err());
    assert!(settings(0.0, f64::NAN, 0.1).is_err());
    assert_eq!(settings(0.5, 0.5, 0.1).unwrap(), vec![0.5]);
}

#[test]
fn half_amplitude_time_of_a_response_that_creeps_back_without_swinging() {
    // x = 1 + t·e^(−t): one peak (t = 1, deviation 1/e), then a monotone return. It has halved
    // when t·e^(−t) = 1/(2e), at t = 2.67835 (Newton's method below), 1.67835 s after the peak.
    let t: Vec<f64> = (0..=20_000).map(|i| i as f64 * 1e-3).collect();
    let x: Vec<f64> = t.iter().map(|&t| 1.0 + t * (-t).exp()).collect();
    let m = measure(&t, &x, 0.0, Some(1.0)).unwrap();
    let mut s = 2.5f64;
    for _ in 0..50 {
        let f = s * (-s).exp() - 0.5 / std::f64::consts::E;
        s -= f / ((1.0 - s) * (-s).exp());
    }
    assert!(!m.half_extrapolated);
    assert!(
        (m.half_time.unwrap() - (s - 1.0)).abs() < 1e-5,
        "{:?} vs {}",
        m.half_time,
        s - 1.0
    );
    assert!((m.overshoot.unwrap() - 1.0 / std::f64::consts::E).abs() < 1e-6);
}
