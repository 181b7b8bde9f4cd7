//! `analog freq`: the simulated sine sweep against answers computed another way — closed-form
//! transfer functions of small patches written here, the linear model, and the thesis
//! reconstruction's T(s) — through the library and through the real binary.

use analog::analysis::linear::linearise;
use analog::analysis::sweep::{self, Plan, Point};
use analog::analysis::Arg;
use analog::compiler::{compile, Compiled};
use analog::setup::{PotRange, Pots, Request, Setup};
use analog::source::SourceFile;
use nalgebra::Complex;
use std::f64::consts::PI;
use std::path::Path;

/// First-order lag y/u = −2/(s + 2). The generator is off in the patch (amplitude 0), so the
/// sweep drives it at half the reference.
const LAG: &str = r#"title "first-order lag, a = 2 1/s"
run time=5 dt=1e-3
sine F01 amplitude=0 freq=1
pot Q01 0.2 <- F01
pot Q02 0.2 <- A01
integrator A01 <- Q01*10, Q02*10
record u <- F01
record y <- A01
"#;

/// x/u = ω²/(s² + 2ζω s + ω²), ω = 6.283 1/s, 2ζω = 0.2513 1/s (ζ = 0.02, the transient
/// decays at 0.126 1/s), then z/x = 2/(s + 2), so z/u turns through −270°.
const SECOND: &str = r#"title "second-order, zeta 0.02, 1 Hz"
run time=10 dt=1e-3
sine F01 amplitude=2 freq=1
integrator A01 "x" <- Q01*10
integrator A02 "-v" <- Q02*10, Q03*10, Q04
inverter A03 <- A01
pot Q01 0.6283 <- A02
pot Q02 0.6283 <- F01
pot Q03 0.6283 <- A03
pot Q04 0.2513 <- A02
integrator A04 <- Q05*10, Q06*10
pot Q05 0.2 <- A01
pot Q06 0.2 <- A04
inverter A05 <- A04
record u <- F01
record x <- A01
record z <- A05
"#;

/// The mode II isolator of RECONSTRUCTION.md (fig12) patched another way: unscaled (1 V per
/// in, in/s, in/s²), with the gains of ω_m² = 900 made by a chain of amplifiers.
const MODE2: &str = r#"title "mode II, unscaled"
run time=10 dt=1e-3
sine F01 amplitude=0.1 freq=4.775
summer A22 <- Q05*10, Q06
integrator A01 <- A22
summer A03 <- A01, F01, A17
integrator A04 <- A03
summer A05 <- A04*10
summer A07 <- A05*10
inverter A08 <- A07
pot Q05 0.9 <- A08
pot Q06 0.1 <- A03
pot Q15 "k_c / 100" 0.0231 <- A22
lead A20 tau=1 aux=A21 <- Q15*10
inverter A09 <- A20
pot Q07 0.106 <- A09
integrator A02 <- A17
inverter A10 <- A02
pot Q17 0.25 <- A10
summer A17 <- Q07, Q17*10
record zdot_in_s <- F01 unit=in/s
record xdot_in_s <- A01 scale=-1 unit=in/s
"#;

/// Two sine generators and a step.
const TWO: &str = "sine F01 amplitude=1 freq=1\nsine F02 amplitude=1 freq=2\nstep S01 level=1\n\
                   summer A01 <- F01, F02, S01\nrecord u <- F01\nrecord v <- F02\nrecord y <- A01\n";

const NO_SINE: &str = "step S01 level=1\nintegrator A01 <- S01, A01\nrecord y <- A01\n";

const UNSTABLE: &str = "sine F01 amplitude=1 freq=1\npot Q01 0.5 <- A02\ninverter A02 <- A01\n\
                        integrator A01 <- Q01, F01\nrecord u <- F01\nrecord y <- A01\n";

const W_M: f64 = 30.0;
const F_M: f64 = W_M / (2.0 * PI);

/// The patch's own timing, or the step `dt`, for a sweep of the patch as it is set.
fn setup(c: &Compiled, dt: Option<f64>) -> Setup {
    let request = Request {
        dt,
        ..Request::default()
    };
    Setup::stepping(c, &request, PotRange::Machine).unwrap()
}

fn compiled(text: &str, pots: &[(&str, f64)]) -> Compiled {
    let mut c = compile(&SourceFile::new("test.patch", text)).expect("the test patch compiles");
    let request = Request {
        pots: pots.iter().map(|(id, v)| (id.to_string(), *v)).collect(),
        ..Request::default()
    };
    Pots::new(&c, &request, PotRange::Machine)
        .unwrap()
        .apply(&mut c)
        .unwrap();
    c
}

fn run(text: &str, pots: &[(&str, f64)], input: &str, output: &str, freqs: &[f64]) -> Vec<Point> {
    let c = compiled(text, pots);
    let plan = Plan::new(&c, &setup(&c, None), input, output, None).unwrap();
    plan.check(freqs).unwrap();
    sweep::sweep(&plan, freqs, &|| {}).unwrap()
}

fn jw(f: f64) -> Complex<f64> {
    Complex::new(0.0, 2.0 * PI * f)
}

/// Relative gain error and phase error (degrees, wrapped) of a measured point.
fn deviation(p: &Point, want: Complex<f64>) -> (f64, f64) {
    let dg = (p.gain - want.norm()) / want.norm();
    let mut dp = p.phase_deg - want.arg().to_degrees();
    dp -= 360.0 * (dp / 360.0).round();
    (dg, dp)
}

fn assert_close(
    points: &[Point],
    want: impl Fn(f64) -> Complex<f64>,
    gain_tol: f64,
    phase_tol: f64,
    what: &str,
) {
    for p in points {
        let w = want(p.freq_hz);
        let (dg, dp) = deviation(p, w);
        assert!(
            dg.abs() <= gain_tol && dp.abs() <= phase_tol,
            "{what} at {} Hz: measured gain {} phase {}°, expected {} {}° (gain off by {dg:.2e}, phase by {dp:.2e}°)",
            p.freq_hz,
            p.gain,
            p.phase_deg,
            w.norm(),
            w.arg().to_degrees()
        );
        assert!(
            p.settled,
            "{what} at {} Hz did not settle: {p:?}",
            p.freq_hz
        );
    }
}

fn lag(f: f64) -> Complex<f64> {
    -2.0 / (jw(f) + 2.0)
}

fn second(f: f64) -> Complex<f64> {
    let s = jw(f);
    // ω = pot 0.6283 into a gain of 10 (realised exactly, 0.003 % below 2π).
    let w = 10.0 * 0.6283;
    let w2 = w * w;
    w2 / (s * s + 0.2513 * s + w2)
}

/// RECONSTRUCTION.md: T(s) = N·P / (s²·P + N·k_c·τ·(C_a/C_f)·s³ + N·P).
fn transmissibility(f: f64, k_c: f64) -> Complex<f64> {
    let s = jw(f);
    let n = 0.1 * s + W_M * W_M;
    let p = (0.4 * s + 1.0) * (s + 1.0);
    n * p / (s * s * p + n * k_c * 1.0 * (0.2544 / 60.0) * s * s * s + n * p)
}

#[test]
fn a_first_order_lag_matches_its_transfer_function() {
    let freqs = sweep::frequencies(0.05, 5.0, 6, true).unwrap();
    let points = run(LAG, &[], "u", "y", &freqs);
    assert_close(&points, lag, 5e-3, 0.5, "lag");
    // Far tighter than the test's bounds: the settling rule aims at 1e-5 of the ratio.
    for p in &points {
        assert!(
            (p.ratio - lag(p.freq_hz)).norm() / lag(p.freq_hz).norm() < 1e-4,
            "{p:?}"
        );
    }
}

#[test]
fn a_lightly_damped_second_order_system_matches_its_transfer_function() {
    let freqs = [0.3, 0.8, 0.97, 1.0, 1.03, 1.2, 2.5];
    let points = run(SECOND, &[], "u", "x", &freqs);
    assert_close(&points, second, 5e-3, 0.5, "second order");
    let peak = points.iter().find(|p| p.freq_hz == 1.0).unwrap();
    assert!(peak.gain > 20.0, "the resonance is there: {peak:?}");
    // The transient dies at 0.126 1/s: the resonant point must wait for it (e^{−0.126 t}
    // reaches 1e-5 at 91 s) but not run to the cap.
    let c = compiled(SECOND, &[]);
    let plan = Plan::new(&c, &setup(&c, None), "u", "x", None).unwrap();
    assert!(
        (plan.slowest_decay - 0.12565).abs() < 1e-3,
        "{}",
        plan.slowest_decay
    );
    assert!(
        peak.time > 60.0 && peak.time < plan.cap,
        "{peak:?}, cap {}",
        plan.cap
    );
    let far = points.iter().find(|p| p.freq_hz == 2.5).unwrap();
    assert!(
        far.time < peak.time,
        "an off-resonance point settles sooner: {far:?}"
    );
}

#[test]
fn the_sweep_agrees_with_the_linear_model() {
    let c = compiled(SECOND, &[]);
    let plan = Plan::new(&c, &setup(&c, None), "u", "z", None).unwrap();
    let freqs = [0.5, 1.1, 3.0];
    let points = sweep::sweep(&plan, &freqs, &|| {}).unwrap();
    for p in &points {
        let exact = plan.exact(p.freq_hz);
        assert!(
            (p.ratio - exact).norm() / exact.norm() < 1e-4,
            "{p:?} vs {exact}"
        );
        let closed = second(p.freq_hz) * 2.0 / (jw(p.freq_hz) + 2.0);
        assert!(
            (exact - closed).norm() / closed.norm() < 1e-6,
            "linear model {exact} vs closed form {closed}"
        );
    }
}

#[test]
fn parallel_and_one_after_another_give_the_same_points() {
    let c = compiled(LAG, &[]);
    let plan = Plan::new(&c, &setup(&c, None), "u", "y", None).unwrap();
    let freqs = sweep::frequencies(0.1, 3.0, 4, false).unwrap();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let parallel = sweep::sweep(&plan, &freqs, &|| {
        done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(
        done.into_inner(),
        freqs.len(),
        "progress is reported once per point"
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let sequential = pool
        .install(|| sweep::sweep(&plan, &freqs, &|| {}))
        .unwrap();
    assert_eq!(parallel, sequential);
    let got: Vec<f64> = parallel.iter().map(|p| p.freq_hz).collect();
    assert_eq!(got, freqs, "points come back in frequency order");
}

#[test]
fn each_period_is_a_whole_number_of_steps() {
    let c = compiled(LAG, &[]);
    // 0.7 Hz: P/dt = 1428.57 is not whole; the step is shortened to fit.
    let plan = Plan::new(&c, &setup(&c, Some(1e-3)), "u", "y", None).unwrap();
    let p = plan.point(0.7).unwrap();
    let steps_per_period = 1.0 / (0.7 * p.dt);
    assert!(
        (steps_per_period - steps_per_period.round()).abs() < 1e-9,
        "{steps_per_period}"
    );
    assert!(p.dt <= 1e-3 && p.dt > 0.99e-3, "{}", p.dt);
    // A long step still gives enough steps per cycle.
    let plan = Plan::new(&c, &setup(&c, Some(0.5)), "u", "y", None).unwrap();
    let p = plan.point(1.0).unwrap();
    assert!(p.dt <= 1.0 / 32.0 + 1e-12, "{}", p.dt);
    assert!(
        (p.ratio - lag(1.0)).norm() / lag(1.0).norm() < 1e-4,
        "{p:?}"
    );
}

#[test]
fn an_off_generator_is_driven_at_half_the_reference_and_other_sources_are_switched_off() {
    let c = compiled(LAG, &[]);
    let plan = Plan::new(&c, &setup(&c, None), "u", "y", None).unwrap();
    assert_eq!(plan.amplitude, 50.0);
    assert!(
        plan.notes
            .iter()
            .any(|n| n.contains("driving it at 50 V, half the reference")),
        "{:?}",
        plan.notes
    );
    // TWO: y = −(F01 + F02 + S01); sweeping F01 switches F02 and the step off.
    let c = compiled(TWO, &[]);
    let plan = Plan::new(&c, &setup(&c, None), "u", "y", Some("F01")).unwrap();
    assert!(
        plan.notes
            .iter()
            .any(|n| n.contains("other sources") && n.contains("F02, S01")),
        "{:?}",
        plan.notes
    );
    let p = plan.point(1.5).unwrap();
    assert!((p.ratio - Complex::new(-1.0, 0.0)).norm() < 1e-9, "{p:?}");
}

fn mode2_sweep(q15: f64) -> Vec<Point> {
    let freqs = [0.2, 2.0, 4.5, F_M, 5.2, 10.0, 4.0 * F_M];
    run(MODE2, &[("Q15", q15)], "zdot_in_s", "xdot_in_s", &freqs)
}

#[test]
fn a_mode_two_isolator_patched_here_matches_the_reconstruction() {
    for q15 in [0.0, 0.0231, 0.231] {
        let points = mode2_sweep(q15);
        assert_close(
            &points,
            |f| transmissibility(f, 100.0 * q15),
            0.01,
            0.5,
            &format!("mode II, Q15 = {q15}"),
        );
        for p in &points {
            let want = transmissibility(p.freq_hz, 100.0 * q15);
            assert!(
                (p.ratio - want).norm() / want.norm() < 1e-4,
                "Q15 = {q15}: {p:?} vs {want}"
            );
        }
    }
}

/// patches/fig12.patch, when it exists, against the linear model and RECONSTRUCTION.md.
#[test]
fn fig12_matches_the_linear_model_and_the_reconstruction() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("patches/fig12.patch");
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!("skipped: {} does not exist yet", path.display());
        return;
    };
    let freqs = [0.2, 2.0, F_M, 7.0, 4.0 * F_M];
    for q15 in [0.0, 0.0231, 0.231] {
        let c = compiled(&text, &[("Q15", q15)]);
        let plan = Plan::new(&c, &setup(&c, None), "zdot_in_s", "xdot_in_s", None).unwrap();
        plan.check(&freqs).unwrap();
        let points = sweep::sweep(&plan, &freqs, &|| {}).unwrap();
        let what = format!("fig12, Q15 = {q15}");
        let model = linearise(&c).unwrap();
        let (o, i) = (
            model.output_index("xdot_in_s", Arg::Output).unwrap(),
            model.output_index("zdot_in_s", Arg::Input).unwrap(),
        );
        let src = model.input_index(Some("F01")).unwrap();
        assert_close(
            &points,
            |f| model.transfer(o, i, src, f),
            0.01,
            0.5,
            &format!("{what} vs the linear model"),
        );
        assert_close(
            &points,
            |f| transmissibility(f, 100.0 * q15),
            0.01,
            0.5,
            &format!("{what} vs T(s)"),
        );
    }
}

// ── the binary ──

use crate::common::*;

#[test]
fn the_binary_prints_the_table_and_writes_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let patch = write(dir.path(), "lag.patch", LAG);
    let csv = dir.path().join("lag.csv");
    let o = analog(&[
        "freq",
        patch.to_str().unwrap(),
        "--input",
        "u",
        "--output",
        "y",
        "--from",
        "0.1",
        "--to",
        "10",
        "--points",
        "5",
        "--log",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains(
        "note: the sine generator F01 is off in the patch (amplitude 0); driving it at 50 V"
    ));
    let out = stdout(&o);
    assert!(out.starts_with("first-order lag, a = 2 1/s\n"), "{out}");
    assert!(
        out.contains("     freq_hz          gain   phase_deg      time_s\n"),
        "{out}"
    );
    let table = out.lines().filter(|l| {
        let v: Vec<&str> = l.split_whitespace().collect();
        v.len() == 4 && v.iter().all(|x| x.parse::<f64>().is_ok())
    });
    assert_eq!(table.count(), 5, "{out}");
    assert!(out.contains("5 points,"), "{out}");

    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("freq_hz,gain,phase_deg"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 5);
    let freqs = sweep::frequencies(0.1, 10.0, 5, true).unwrap();
    for (r, f) in rows.iter().zip(freqs) {
        let want = lag(f);
        assert!((r[0] - f).abs() < 1e-12 * f);
        assert!(
            (r[1] - want.norm()).abs() < 5e-3 * want.norm(),
            "{r:?} vs {want}"
        );
        assert!(
            (r[2] - want.arg().to_degrees()).abs() < 0.5,
            "{r:?} vs {want}"
        );
    }
}

#[test]
fn the_csv_phase_is_unwrapped_across_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let patch = write(dir.path(), "second.patch", SECOND);
    let csv = dir.path().join("z.csv");
    let o = analog(&[
        "freq",
        patch.to_str().unwrap(),
        "--input",
        "u",
        "--output",
        "z",
        "--from",
        "0.5",
        "--to",
        "4",
        "--points",
        "15",
        "--csv",
        csv.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).is_empty(),
        "--quiet prints nothing: {}",
        stdout(&o)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let phases: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    // z/u = ω²/(s² + 2ζωs + ω²) · 2/(s + 2): from −59° at 0.5 Hz to −263° at 4 Hz.
    for (p, f) in phases
        .iter()
        .zip(sweep::frequencies(0.5, 4.0, 15, false).unwrap())
    {
        let mut want = (second(f) * 2.0 / (jw(f) + 2.0)).arg().to_degrees();
        if want > 0.0 {
            want -= 360.0;
        }
        assert!(
            (p - want).abs() < 0.5,
            "{p} vs {want} at {f} Hz: {phases:?}"
        );
    }
    assert!(phases.last().unwrap() < &-180.0, "{phases:?}");
}

fn expect_error(args: &[String], want: &str) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = analog(&args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(
        stderr(&o).contains(want),
        "{args:?}: expected {want:?} in\n{}",
        stderr(&o)
    );
    assert!(stdout(&o).is_empty(), "{args:?}: {}", stdout(&o));
}

/// `analog freq PATCH --input IN --output OUT --from 0.1 --to 1 --points 3 EXTRA...`, with
/// `(index, value)` replacements.
fn freq_args(
    patch: &Path,
    input: &str,
    output: &str,
    set: &[(usize, &str)],
    extra: &[&str],
) -> Vec<String> {
    let patch = patch.to_str().unwrap();
    let mut v: Vec<String> = [
        "freq", patch, "--input", input, "--output", output, "--from", "0.1", "--to", "1",
        "--points", "3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for &(i, value) in set {
        v[i] = value.to_string();
    }
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let lag = write(dir.path(), "lag.patch", LAG);
    let two = write(dir.path(), "two.patch", TWO);
    let none = write(dir.path(), "none.patch", NO_SINE);
    let unstable = write(dir.path(), "unstable.patch", UNSTABLE);
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            freq_args(&lag, "nope", "y", &[], &[]),
            "error: --input nope: the patch has no recorder channel `nope`; its channels are: u, y\n",
        ),
        (
            freq_args(&lag, "u", "yy", &[], &[]),
            "error: --output yy: the patch has no recorder channel `yy`; its channels are: u, y\n",
        ),
        (
            freq_args(&two, "u", "y", &[], &[]),
            "error: the patch has several sine generators (F01, F02); choose one with --source\n",
        ),
        (
            freq_args(&two, "u", "y", &[], &["--source", "F9"]),
            "error: --source F9: the patch has no source `F9`; its sources are: F01, F02, S01\n",
        ),
        (
            freq_args(&two, "u", "y", &[], &["--source", "S01"]),
            "error: --source S01: `S01` is a step, not a sine generator; the patch's sine generators are: F01, F02\n",
        ),
        (
            freq_args(&two, "u", "y", &[], &["--source", "F02"]),
            "error: --input u: the channel carries no signal from the generator F02",
        ),
        (freq_args(&none, "y", "y", &[], &[]), "error: the patch has no sine generator to sweep (its sources: S01)"),
        (freq_args(&unstable, "u", "y", &[], &[]), "error: the patch is unstable at these pot settings"),
        (freq_args(&lag, "u", "y", &[(11, "0")], &[]), "error: --points 0: a sweep needs at least one frequency\n"),
        (freq_args(&lag, "u", "y", &[(7, "2")], &[]), "error: --from 2 is above --to 1; give the range low to high\n"),
        (
            freq_args(&lag, "u", "y", &[(7, "0")], &[]),
            "error: --from 0: the lowest frequency must be a positive number of Hz\n",
        ),
        (
            freq_args(&lag, "u", "y", &[(9, "-1")], &[]),
            "error: --to -1: the highest frequency must be a positive number of Hz\n",
        ),
        (freq_args(&lag, "u", "y", &[], &["--dt", "0"]), "error: --dt must be a positive number of seconds, not 0\n"),
        (freq_args(&lag, "u", "y", &[], &["--dt", "-1e-3"]), "error: --dt must be a positive number of seconds, not -0.001\n"),
        (freq_args(&lag, "u", "y", &[], &["--dt", "1e-9"]), "the limit is 1e9: use a higher --from (a low frequency needs many slow cycles) or a longer --dt\n"),
        (freq_args(&lag, "u", "y", &[], &["--pot", "Q99=0.5"]), "error: --pot: this patch has no pot `Q99`"),
        (
            freq_args(&lag, "u", "y", &[], &["--plot", "out.pdf"]),
            "error: --plot out.pdf: the plot format comes from the extension: .png or .svg\n",
        ),
        (
            freq_args(&lag, "u", "y", &[], &["--csv", lag.to_str().unwrap()]),
            "refusing to overwrite the input patch with an output",
        ),
    ];
    for (args, want) in &cases {
        expect_error(args, want);
    }
    assert_eq!(
        std::fs::read_to_string(&lag).unwrap(),
        LAG,
        "the patch is untouched"
    );
}

#[test]
fn no_csv_is_written_when_the_sweep_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let patch = write(dir.path(), "lag.patch", LAG);
    let csv = dir.path().join("out.csv");
    let o = analog(&[
        "freq",
        patch.to_str().unwrap(),
        "--input",
        "u",
        "--output",
        "nope",
        "--from",
        "1",
        "--to",
        "2",
        "--points",
        "2",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!csv.exists());
}
