//! The thesis patches (`patches/fig12.patch`, `fig13`, `fig17`, `mode1`) against independent
//! physics (`tests/it/reference`): every expected number comes from the physical equations of
//! `shared/thesis/RECONSTRUCTION.md`, never from analog's own output.
//!
//! * fig12 and mode1: steady-state sine response (ẋ/ż, ẍ/ż, y/ż) against the closed-form
//!   transmissibility at 0.5, 1 and 2 × ω_m, within 1 % in amplitude and 0.01 rad in phase.
//! * fig13 and fig17: the 1 g step at Q15 = 0, 0.0231, 0.1155, 0.231, every channel within
//!   0.5 % of its peak of a 10 µs RK4 integration of the state equations; fig13 with the steady
//!   acceleration a_s on; fig17 with the sinusoidal input; fig17's two modes at control off.
//! * every run: no amplifier beyond the ±100 V reference.
//! * `analog run fig13.patch --measure`: the overshoot and steady level of ẍ against the
//!   reference integration's peak and the model's DC gain (final value theorem).
//!
//! Run with `cargo test --test it thesis:: -- --nocapture` to see the measured errors.

use crate::common;
use crate::reference;

use crate::common::run;
use analog::compiler::{compile, Compiled};
use analog::setup::Request;
use analog::simulate::Run;
use analog::solver::Outcome;
use analog::source::SourceFile;
use reference::*;
use std::f64::consts::PI;
use std::path::PathBuf;

/// The loop gains of figure 14: Q15 = 0, 0.0231, 0.1155, 0.231.
const GAINS: [f64; 4] = [0.0, 0.0231, 0.1155, 0.231];

fn patch_text(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("patches")
        .join(name);
    SourceFile::load(&path)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .text
}

fn build(name: &str, text: &str) -> Compiled {
    compile(&SourceFile::new(name, text)).unwrap_or_else(|e| panic!("{name} does not compile: {e}"))
}

/// The patch with some of its parameters set (as `--param` does).
fn build_with(name: &str, params: &[(&str, f64)]) -> Compiled {
    let opts = analog::compiler::Options {
        params: params.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        ..Default::default()
    };
    analog::compiler::compile_with(&SourceFile::new(name, patch_text(name)), &opts)
        .unwrap_or_else(|e| panic!("{name} does not compile: {e}"))
}

/// Runs a compiled patch and checks that it completed with every amplifier within the reference.
fn run_checked(c: &mut Compiled, what: &str, pots: &[(&str, f64)], time: Option<f64>) -> Run {
    let settings = Request {
        pots: pots.iter().map(|&(id, v)| (id.to_string(), v)).collect(),
        time,
        dt: Some(1e-4),
        interval: Some(1e-3),
        method: None,
        ..Request::default()
    };
    let r = run(c, &settings).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(
        r.report.outcome,
        Outcome::Completed,
        "{what}: the run did not complete"
    );
    assert_no_overload(c, &r, what);
    r
}

fn assert_no_overload(c: &Compiled, r: &Run, what: &str) {
    assert_eq!(c.amplifiers.len(), r.report.amps.len());
    let over: Vec<String> = c
        .amplifiers
        .iter()
        .zip(&r.report.amps)
        .filter(|(_, a)| a.overloaded())
        .map(|(id, a)| format!("{id} ({:.1} V)", a.peak))
        .collect();
    assert!(
        over.is_empty(),
        "{what}: overloaded amplifiers: {}",
        over.join(", ")
    );
}

fn column<'a>(r: &'a Run, name: &str) -> &'a [f64] {
    r.trace
        .column(name)
        .unwrap_or_else(|| panic!("the patch records no channel `{name}`"))
}

// ---------------------------------------------------------------------------------------------
// fig12 and mode1: sine response against the closed form

struct SineCase {
    file: &'static str,
    q15: f64,
    kc: f64,
    lag: Option<f64>,
    ratio: f64,
}

/// Runs the patch with F01 at `ratio` × ω_m from rest and measures ẋ/ż, ẍ/ż and y/ż by a
/// Hann-weighted single-bin DFT over the last whole periods of the run, then compares them with
/// T(jω), jωT(jω) and the piston's closed form. Returns the worst relative amplitude error.
fn check_sine(case: &SineCase) -> f64 {
    let omega = case.ratio * OMEGA_M;
    let hz = omega / (2.0 * PI);
    let what = format!("{} Q15={} at {} ω_m", case.file, case.q15, case.ratio);
    let mut c = build_with(case.file, &[("F_HZ", hz)]);
    // Control off rings at ω_m for tens of seconds: give it longer, the Hann window does the rest.
    let time = if case.q15 == 0.0 { 40.0 } else { 20.0 };
    let r = run_checked(&mut c, &what, &[("Q15", case.q15)], Some(time));
    let t = &r.trace.time;
    let end = *t.last().expect("samples");
    let periods = (12.0 * hz).ceil();
    let start = end - periods / hz;
    let z = tone(t, column(&r, "zdot_in_s"), omega, start, end);
    assert!(
        (z.norm() - 1.0).abs() < 1e-3,
        "{what}: ż amplitude {} in/s, expected 1",
        z.norm()
    );
    let s = Complex::new(0.0, omega);
    let tr = transmissibility(s, case.kc, case.lag);
    let expected = [
        ("xdot_in_s", tr),
        ("xdd_g", s * tr / G),
        ("y_in", piston_per_input(s, case.kc, case.lag)),
    ];
    let mut worst: f64 = 0.0;
    for (name, want) in expected {
        let got = tone(t, column(&r, name), omega, start, end) / z;
        if want.norm() == 0.0 {
            assert!(
                got.norm() < 1e-9,
                "{what}: {name} should be 0 with control off, is {}",
                got.norm()
            );
            continue;
        }
        let amp_err = got.norm() / want.norm() - 1.0;
        let phase_err = (got / want).arg();
        println!(
            "{what:<28} {name:<10} |ratio| {:>11.5e} vs {:>11.5e}: {:+.2e} in amplitude, {:+.2e} rad",
            got.norm(),
            want.norm(),
            amp_err,
            phase_err
        );
        assert!(
            amp_err.abs() < 0.01,
            "{what}: {name} amplitude ratio off by {amp_err:+.3e}"
        );
        assert!(
            phase_err.abs() < 0.01,
            "{what}: {name} phase off by {phase_err:+.3e} rad"
        );
        worst = worst.max(amp_err.abs());
    }
    worst
}

#[test]
fn fig12_sine_response_matches_transmissibility() {
    let mut worst: f64 = 0.0;
    for (q15, ratios) in [
        (0.0, &[0.5, 2.0][..]),
        (0.0231, &[0.5, 1.0, 2.0]),
        (0.231, &[0.5, 1.0, 2.0]),
    ] {
        for &ratio in ratios {
            worst = worst.max(check_sine(&SineCase {
                file: "fig12.patch",
                q15,
                kc: kc_mode2(q15),
                lag: None,
                ratio,
            }));
        }
    }
    println!("fig12: worst amplitude error {worst:.2e}");
}

#[test]
fn mode1_sine_response_matches_transmissibility() {
    let mut worst: f64 = 0.0;
    for q15 in [0.0231, 0.1155, 0.231] {
        for ratio in [0.5, 1.0, 2.0] {
            worst = worst.max(check_sine(&SineCase {
                file: "mode1.patch",
                q15,
                kc: kc_mode1(q15),
                lag: Some(TAU_1),
                ratio,
            }));
        }
    }
    println!("mode1: worst amplitude error {worst:.2e}");
}

/// The defaults themselves (4.775 Hz, Q15 = 0.0231) run clean and carry Z = 1 in/s.
#[test]
fn sine_patches_default_runs() {
    for file in ["fig12.patch", "mode1.patch"] {
        let mut c = build(file, &patch_text(file));
        let q15 = c.pot("Q15").expect("pot Q15").setting;
        assert_eq!(q15, 0.0231, "{file}: default Q15");
        let r = run_checked(&mut c, file, &[], None);
        let peak = column(&r, "zdot_in_s")
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            (peak - 1.0).abs() < 1e-3,
            "{file}: ż peaks at {peak} in/s, expected 1"
        );
        for name in ["zdot_in_s", "xdot_in_s", "xdd_g", "y_in"] {
            let unit = &r
                .trace
                .channels
                .iter()
                .find(|c| c.name == name)
                .expect("channel")
                .unit;
            let want = match name {
                "xdd_g" => "g",
                "y_in" => "in",
                _ => "in/s",
            };
            assert_eq!(unit, want, "{file}: unit of {name}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// fig13 and fig17: step responses against the reference integration

/// Max |patch − reference| of every channel as a fraction of the reference's peak.
fn compare(what: &str, r: &Run, reference: &Series, channels: &[(&str, &str)], tol: f64) {
    for &(patch_name, ref_name) in channels {
        let got = column(r, patch_name);
        let want = reference.column(ref_name).expect("reference channel");
        assert_eq!(got.len(), want.len());
        let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = got
            .iter()
            .zip(want)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if peak == 0.0 {
            println!("{what:<30} {patch_name:<8} reference 0, patch max |value| {err:.2e}");
            assert!(
                err < 1e-9,
                "{what}: {patch_name} should stay 0, reaches {err:e}"
            );
            continue;
        }
        println!(
            "{what:<30} {patch_name:<8} peak {peak:>9.5}  max error {err:.3e} = {:.2e} of peak",
            err / peak
        );
        assert!(
            err <= tol * peak,
            "{what}: {patch_name} off by {err:e}, {:.3e} of its peak {peak}",
            err / peak
        );
    }
}

#[test]
fn fig13_step_matches_reference() {
    let mut c = build("fig13.patch", &patch_text("fig13.patch"));
    for q15 in GAINS {
        let what = format!("fig13 Q15={q15}");
        let r = run_checked(&mut c, &what, &[("Q15", q15)], None);
        assert!(
            (r.trace.time.last().unwrap() - 6.0).abs() < 1e-9,
            "default run is 6 s"
        );
        let reference = simulate_fig13(
            &Fig13::step(kc_mode2(q15)),
            &r.trace.time,
            Options::default(),
        );
        compare(
            &what,
            &r,
            &reference,
            &[("zdd_g", "zdd_g"), ("xdd_g", "xdd_g"), ("y_in", "y_in")],
            0.005,
        );
    }
}

/// The slowly varying steady acceleration: A22 (channel xdd_g) carries what the accelerometer
/// reads, ẍ + a_s; the lead network takes out its DC and the payload dynamics never see it.
#[test]
fn fig13_steady_acceleration_matches_reference() {
    let mut c = build("fig13.patch", &patch_text("fig13.patch"));
    let q08 = 0.0772; // ȧ_s = 500 in/s³ × Q08 ≈ 0.1 g/s
    for q15 in [0.0231, 0.231] {
        let what = format!("fig13 Q15={q15} a_s on");
        let r = run_checked(&mut c, &what, &[("Q15", q15), ("Q08", q08)], None);
        let model = Fig13 {
            kc: kc_mode2(q15),
            as_rate_g: 500.0 * q08 / G,
            input: Disturbance::STEP_1G,
        };
        let reference = simulate_fig13(&model, &r.trace.time, Options::default());
        compare(
            &what,
            &r,
            &reference,
            &[("zdd_g", "zdd_g"), ("xdd_g", "acc_g"), ("y_in", "y_in")],
            0.005,
        );
    }
}

#[test]
fn fig17_step_matches_reference() {
    let mut c = build("fig17.patch", &patch_text("fig17.patch"));
    for q15 in GAINS {
        let what = format!("fig17 Q15={q15}");
        let r = run_checked(&mut c, &what, &[("Q15", q15)], None);
        let reference = simulate_fig17(
            &Fig17::step(kc_mode2(q15)),
            &r.trace.time,
            Options::default(),
        );
        compare(
            &what,
            &r,
            &reference,
            &[
                ("zdd_g", "zdd_g"),
                ("x1dd_g", "x1dd_g"),
                ("x2dd_g", "x2dd_g"),
                ("y_in", "y_in"),
            ],
            0.005,
        );
    }
}

/// The sinusoidal case of figure 18: the step off, F01 on at 1 g (77.218 V), from rest.
#[test]
fn fig17_sine_input_matches_reference() {
    // The step off (Z_G = 0), F01 at 1 g (A_G = 1: 77.218 V) and 2 Hz.
    let mut c = build_with("fig17.patch", &[("Z_G", 0.0), ("A_G", 1.0), ("F_HZ", 2.0)]);
    let f01 = c.graph.elements.iter().find(|e| e.id == "F01").unwrap();
    assert!(f01.params.contains(&77.218) && f01.params.contains(&2.0));
    for q15 in [0.0231, 0.231] {
        let what = format!("fig17 Q15={q15} 1 g at 2 Hz");
        let r = run_checked(&mut c, &what, &[("Q15", q15)], None);
        let model = Fig17 {
            kc: kc_mode2(q15),
            input: Disturbance::sine(1.0, 2.0),
        };
        let reference = simulate_fig17(&model, &r.trace.time, Options::default());
        compare(
            &what,
            &r,
            &reference,
            &[
                ("zdd_g", "zdd_g"),
                ("x1dd_g", "x1dd_g"),
                ("x2dd_g", "x2dd_g"),
                ("y_in", "y_in"),
            ],
            0.005,
        );
    }
}

/// Control off, the 2-DOF payload rings at its coupled modes, 2.95 and 7.73 Hz.
#[test]
fn fig17_control_off_rings_at_coupled_modes() {
    let (f1, f2) = fig17_natural_hz();
    assert_eq!(((f1 * 100.0).round(), (f2 * 100.0).round()), (295.0, 773.0));
    let mut c = build("fig17.patch", &patch_text("fig17.patch"));
    let r = run_checked(&mut c, "fig17 Q15=0, 20 s", &[("Q15", 0.0)], Some(20.0));
    let t = &r.trace.time;
    let x = column(&r, "x1dd_g");
    let power = |f: f64| tone(t, x, 2.0 * PI * f, 0.2, 20.0).norm();
    // Coarse then fine search for the spectral peak in a band.
    let peak_in = |lo: f64, hi: f64| {
        let best = |lo: f64, hi: f64, step: f64| {
            let n = ((hi - lo) / step).round() as usize;
            (0..=n)
                .map(|i| lo + i as f64 * step)
                .fold(
                    (lo, 0.0),
                    |b, f| if power(f) > b.1 { (f, power(f)) } else { b },
                )
                .0
        };
        let f = best(lo, hi, 0.01);
        best(f - 0.01, f + 0.01, 0.0005)
    };
    let (m1, m2) = (peak_in(2.5, 3.5), peak_in(7.0, 8.5));
    println!("fig17 control off: modes at {m1:.4} and {m2:.4} Hz (undamped {f1:.4}, {f2:.4})");
    assert!(
        (m1 - f1).abs() < 0.005,
        "first mode at {m1} Hz, expected {f1}"
    );
    assert!(
        (m2 - f2).abs() < 0.005,
        "second mode at {m2} Hz, expected {f2}"
    );
}

// ---------------------------------------------------------------------------------------------
// The reference itself

/// Halving the reference's step changes nothing that matters: it is converged.
#[test]
fn reference_integration_is_converged() {
    let times: Vec<f64> = (0..=6000).map(|i| i as f64 * 1e-3).collect();
    for q15 in [0.0, 0.231] {
        let m = Fig13::step(kc_mode2(q15));
        let a = simulate_fig13(&m, &times, Options { dt: 1e-5 });
        let b = simulate_fig13(&m, &times, Options { dt: 5e-6 });
        for name in ["xdd_g", "y_in"] {
            let (x, y) = (a.column(name).unwrap(), b.column(name).unwrap());
            let err = x
                .iter()
                .zip(y)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(err <= 1e-9 * a.peak(name).max(1.0), "fig13 {name}: {err:e}");
        }
    }
}

/// The closed forms put the stability limits where RECONSTRUCTION.md says: k_c = 924.0 in
/// mode I (the thesis's "slightly larger than 924") and 131.7 in mode II.
#[test]
fn reference_stability_limits() {
    let limit = |lag: Option<f64>| {
        let (mut lo, mut hi) = (1.0, 5000.0);
        assert!(
            hurwitz_stable(&characteristic(lo, lag)) && !hurwitz_stable(&characteristic(hi, lag))
        );
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if hurwitz_stable(&characteristic(mid, lag)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let (k1, k2) = (limit(Some(TAU_1)), limit(None));
    println!("stability limits: mode I k_c = {k1:.2}, mode II k_c = {k2:.2}");
    assert!((k1 - 924.0).abs() < 0.5, "mode I limit {k1}");
    assert!((k2 - 131.7).abs() < 0.05, "mode II limit {k2}");
    // And T(0) = 1 (the payload follows slow motion), |T| = 300 at ω_m without control.
    assert!((transmissibility_mode2(1e-6, 23.1).norm() - 1.0).abs() < 1e-6);
    assert!((transmissibility_mode2(OMEGA_M, 0.0).norm() - 300.0).abs() < 0.01);
}

// ---------------------------------------------------------------------------------------------
// fig13 transient measures through the binary

/// The measures CSV of `analog run patches/fig13.patch --measure ARGS`, as rows of cells by
/// column name.
fn fig13_measures(args: &[&str]) -> Vec<std::collections::HashMap<String, String>> {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let csv_arg = csv.to_str().unwrap();
    let mut all = vec![
        "run",
        "patches/fig13.patch",
        "--measure",
        "--measure-csv",
        csv_arg,
    ];
    all.extend_from_slice(args);
    let out = common::analog(&all);
    assert_eq!(common::code(&out), 0, "{}", common::stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn cell(row: &std::collections::HashMap<String, String>, name: &str) -> Option<f64> {
    let v = &row[name];
    (!v.is_empty()).then(|| v.parse().unwrap())
}

#[test]
fn fig13_measures_match_the_model() {
    // The model's steady level: ẍ/z̈ at s → 0, the final value theorem for a unit step. The
    // actuator enters T(s) only through the k_c·s³ term, so fig13's second-order one changes
    // nothing at s = 0: the payload follows the vehicle, T(0) = 1.
    let dc = transmissibility(Complex::new(1e-9, 0.0), kc_mode2(0.0231), None);
    assert!((dc - 1.0).norm() < 1e-6, "DC gain {dc}");
    // The peak from the reference integration, sampled ten times finer than the recorder.
    let times: Vec<f64> = (0..=60_000).map(|i| i as f64 * 1e-4).collect();
    let r = simulate_fig13(&Fig13::step(kc_mode2(0.0231)), &times, Options::default());
    let overshoot = r.peak("xdd_g") / dc.re - 1.0;
    println!("fig13 Q15=0.0231: model overshoot {overshoot:.5}");
    assert!(
        (overshoot - 0.3442).abs() < 5e-5,
        "the model's overshoot is {overshoot}"
    );

    // The default run (Q15 = 0.0231, 6 s) has settled: the level is the model's, not an
    // extrapolation from its last swings; a single run has no control-off Δ.
    let rows = fig13_measures(&[]);
    let x = rows.iter().find(|r| r["channel"] == "xdd_g").unwrap();
    let steady = cell(x, "steady").expect("xdd_g settles within 6 s");
    assert!((steady - dc.re).abs() < 1e-3, "steady {steady}");
    let got = cell(x, "overshoot").unwrap();
    assert!(
        (got - overshoot).abs() < 1e-3,
        "overshoot {got} vs {overshoot}"
    );
    assert!(cell(x, "settling_time_s").is_some());
    assert_eq!(cell(x, "normalised_damping_time"), None);

    // Control off, the payload rings with ζω_m = 0.05 s⁻¹: after 5.9 s its swings are still
    // e^(−0.295) = 0.74 of the first, far outside a 2 % band. Not settled, no settling time;
    // Δ is normalised by this run.
    let rows = fig13_measures(&["--pot", "Q15=0,0.0231", "--measure-channel", "xdd_g"]);
    let off = &rows[0];
    assert_eq!(cell(off, "Q15"), Some(0.0));
    assert_eq!(cell(off, "steady"), None);
    assert_eq!(cell(off, "overshoot"), None);
    assert_eq!(cell(off, "settling_time_s"), None);
    assert_eq!(cell(off, "normalised_damping_time"), Some(1.0));
    let on = &rows[1];
    let delta = cell(on, "normalised_damping_time").unwrap();
    let ratio = cell(on, "half_time_s").unwrap() / cell(off, "half_time_s").unwrap();
    assert!((delta - ratio).abs() < 1e-12);
}
