//! Linear models, root loci and transient measures against closed forms.

use crate::common::run;
use analog::analysis::linear::{linearise, Stability};
use analog::analysis::measure::measure;
use analog::analysis::roots::{locus, stability_limit};
use analog::compiler::{compile, Compiled};
use analog::setup::{PotRange, PotSlot, Pots, Request, SetupError};
use analog::source::SourceFile;
use std::f64::consts::PI;

fn compiled(src: &str) -> Compiled {
    compile(&SourceFile::new("t.patch", src)).unwrap_or_else(|e| panic!("{e:?}"))
}

/// The pots as the patch sets them, under `range`, and the slot of `id`.
fn pots(c: &Compiled, id: &str, range: PotRange) -> (Pots, PotSlot) {
    let pots = Pots::new(c, &Request::default(), range).unwrap();
    (pots, PotSlot::find(c, id).unwrap())
}

/// `from`, `from + step`, … `to`.
fn grid(from: f64, to: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| from + (to - from) * i as f64 / (n - 1) as f64)
        .collect()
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
    let r = run(&mut c, &Request::default()).unwrap();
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
    let s = Request {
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
    let model = linearise(&c).unwrap();
    let ev = model.eigenvalues().unwrap();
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
    assert_eq!(model.stability().unwrap(), Stability::Stable);
}

#[test]
fn stability_limit_of_a_ring_of_lags() {
    let c = compiled(RING);
    let (pots, q01) = pots(&c, "Q01", PotRange::Machine);
    let values = grid(0.0, 1.0, 21);
    let points = locus(&c, &pots, q01, &values).unwrap();
    let limit = stability_limit(&c, &pots, q01, &points, 1e-7)
        .unwrap()
        .unwrap();
    assert!((limit - 0.8).abs() < 1e-6, "{limit}");
    assert!(stability_limit(&c, &pots, q01, &points[..10], 1e-7)
        .unwrap()
        .is_none());
}

#[test]
fn a_limit_beyond_the_pots_range_is_found_only_unbounded() {
    // Gain 1: (s + 1)³ + Q = 0 has roots −1 + Q^⅓·e^(±iπ/3), unstable beyond Q = 8.
    let c = compiled(&RING.replace("Q01*10", "Q01"));
    let values = grid(0.0, 10.0, 21);
    let (machine, q01) = pots(&c, "Q01", PotRange::Machine);
    let refused = locus(&c, &machine, q01, &values).unwrap_err();
    assert!(
        matches!(
            refused,
            analog::error::Error::Setup(SetupError::PotOutOfRange { value, .. }) if value == 1.5
        ),
        "{refused:?}"
    );
    let (unbounded, q01) = pots(&c, "Q01", PotRange::Unbounded);
    let points = locus(&c, &unbounded, q01, &values).unwrap();
    let limit = stability_limit(&c, &unbounded, q01, &points, 1e-7)
        .unwrap()
        .unwrap();
    assert!((limit - 8.0).abs() < 1e-6, "{limit}");
    // The right-most pair at Q = 10: real part −1 + 10^⅓/2.
    let at10 = points[20]
        .eigenvalues
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((at10 - (-1.0 + 10f64.cbrt() / 2.0)).abs() < 1e-6, "{at10}");
}

#[test]
fn frequency_response_of_a_lag() {
    // A01 = −u/(s + 1) with u a sine; the ratio A01/u is −1/(jω + 1).
    let c = compiled("sine F01 amplitude=10 freq=1\nintegrator A01 <- A01, F01\nrecord u <- F01\nrecord y <- A01\n");
    let m = linearise(&c).unwrap();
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

/// A ring (`closed`) or a chain of integrators, stage k fed through pot `Qk` at `weights[k]`,
/// with an inverter after stage k where `inverters[k]`. Stage k computes x_k' = −w_k·u_k, so
/// the A matrix is one cycle (ring) or one subdiagonal (chain) of −w_k·(−1 per inverter).
fn ring_patch(weights: &[f64], inverters: &[bool], closed: bool) -> String {
    let n = weights.len();
    let out = |k: usize| {
        if inverters[k] {
            format!("A{:04}", 2000 + k)
        } else {
            format!("A{:04}", k + 1)
        }
    };
    let mut s =
        String::from("machine \"tests/patches/wide.toml\"\nrun time=0.05 dt=1e-3 interval=1e-2\n");
    for k in 0..n {
        let input = match (k, closed) {
            (0, true) => out(n - 1),
            (0, false) => "S01".to_string(),
            _ => out(k - 1),
        };
        s += &format!("pot Q{:04} {:.4} <- {input}\n", k + 1, weights[k]);
        let ic = if k == 0 { " ic=1" } else { "" };
        s += &format!("integrator A{:04}{ic} <- Q{:04}\n", k + 1, k + 1);
        if inverters[k] {
            s += &format!("inverter A{:04} <- A{:04}\n", 2000 + k, k + 1);
        }
    }
    if !closed {
        s += "step S01 time=0.01 level=1\n";
    }
    s += &format!("record y <- {}\n", out(n - 1));
    s
}

/// The roots of a ring: s^n = P with P the product of the cycle's coefficients, so
/// λ_k = |P|^(1/n)·e^{i(arg P + 2πk)/n}.
fn ring_roots(weights: &[f64], inverters: &[bool]) -> Vec<(f64, f64)> {
    let n = weights.len();
    // Rounded as the patch prints them.
    let g: f64 = weights.iter().map(|w| (w * 1e4).round() / 1e4).product();
    // Every inverter of a ring is inside its loop.
    let inv = inverters.iter().filter(|&&i| i).count();
    let negative = (n + inv) % 2 == 1;
    let arg = if negative { PI } else { 0.0 };
    let r = g.powf(1.0 / n as f64);
    (0..n)
        .map(|k| {
            let t = (arg + 2.0 * PI * k as f64) / n as f64;
            (r * t.cos(), r * t.sin())
        })
        .collect()
}

fn assert_roots(ev: &[analog::analysis::linear::Eigenvalue], want: &[(f64, f64)], tol: f64) {
    assert_eq!(ev.len(), want.len());
    let mut left: Vec<(f64, f64)> = ev.iter().map(|e| (e.re, e.im)).collect();
    for &(re, im) in want {
        let (i, d) = left
            .iter()
            .enumerate()
            .map(|(i, &(a, b))| (i, (a - re).hypot(b - im)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        assert!(
            d < tol,
            "no eigenvalue near {re}{im:+}i (nearest {d} off) in {ev:?}"
        );
        left.swap_remove(i);
    }
}

#[test]
fn a_ring_of_four_integrators_has_the_roots_of_s4_plus_gain() {
    // y'''' + y = 0 (the ring the Schur iteration of nalgebra never finishes): λ = e^{±iπ/4},
    // e^{±3iπ/4}; with pot weights the loop gain G scales them by G^(1/4).
    let one = ring_patch(&[1.0; 4], &[false, false, false, true], true);
    let ev = linearise(&compiled(&one)).unwrap().eigenvalues().unwrap();
    let h = 0.5f64.sqrt();
    assert_roots(&ev, &[(h, h), (h, -h), (-h, h), (-h, -h)], 1e-12);
    assert_eq!(
        analog::analysis::linear::stability(&ev),
        Stability::Unstable
    );
    let w = [0.5, 0.2, 0.8, 0.25];
    let ev = linearise(&compiled(&ring_patch(
        &w,
        &[false, false, false, true],
        true,
    )))
    .unwrap()
    .eigenvalues()
    .unwrap();
    let r = (0.5f64 * 0.2 * 0.8 * 0.25).powf(0.25) * h;
    assert_roots(&ev, &[(r, r), (r, -r), (-r, r), (-r, -r)], 1e-12);
    // … and a short run of it finishes.
    let r = run(&mut compiled(&one), &Request::default()).unwrap();
    assert_eq!(r.report.steps, 50);
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config {
        cases: 48,
        failure_persistence: None,
        ..Default::default()
    })]

    /// Rings and chains of 1–40 integrators with random pot weights and inverters: the
    /// eigenvalues are found (rings: the closed form; chains: their sum is the trace, 0) and a
    /// short run finishes.
    #[test]
    fn rings_and_chains_have_their_eigenvalues_and_run(
        stages in proptest::collection::vec((0.1f64..1.0, proptest::bool::ANY), 1..=40),
        closed in proptest::bool::ANY,
    ) {
        let (weights, inverters): (Vec<f64>, Vec<bool>) = stages.into_iter().unzip();
        let src = ring_patch(&weights, &inverters, closed);
        let mut c = compiled(&src);
        let ev = linearise(&c).unwrap().eigenvalues().unwrap();
        let n = weights.len();
        if closed {
            let want = ring_roots(&weights, &inverters);
            let modulus = want[0].0.hypot(want[0].1);
            assert_roots(&ev, &want, 1e-7 * modulus);
        } else {
            proptest::prop_assert_eq!(ev.len(), n);
            let sum: f64 = ev.iter().map(|e| e.re).sum();
            let im: f64 = ev.iter().map(|e| e.im).sum();
            proptest::prop_assert!(sum.abs() < 1e-6 && im.abs() < 1e-6, "Σλ = {sum}{im:+}i\n{src}");
        }
        let r = run(&mut c, &Request::default()).unwrap();
        proptest::prop_assert_eq!(r.report.steps, 50);
    }
}
