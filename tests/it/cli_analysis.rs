//! `analog linear`, `analog roots` and the run-time warnings through the real binary.

use crate::common::*;

/// Three inverting lags in a ring with gain 10·Q01: (s + 1)³ + 10·Q01 = 0, unstable past Q01 = 0.8.
const RING: &str = "integrator A01 ic=1 <- A01, Q01*10\nintegrator A02 <- A02, A01\nintegrator A03 <- A03, A02\npot Q01 0.1000 <- A03\nrecord y <- A03\n";

#[test]
fn linear_json_has_the_eigenvalues_and_stability() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ring.patch", RING);
    let o = analog(&["linear", p.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(v["stable"], serde_json::Value::Bool(true));
    let ev = v["eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 3);
    // −2, and −1/2 ± i√3/2 (|λ| = 1, ζ = 1/2).
    let re: Vec<f64> = ev.iter().map(|e| e["re"].as_f64().unwrap()).collect();
    assert!((re[0] + 2.0).abs() < 1e-9, "{re:?}");
    let osc = ev.iter().find(|e| e["im"].as_f64().unwrap() > 0.0).unwrap();
    assert!((osc["damping"].as_f64().unwrap() - 0.5).abs() < 1e-9);
    assert!((osc["freq_hz"].as_f64().unwrap() - 1.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
    let o = analog(&["linear", p.to_str().unwrap(), "--json", "--pot", "Q01=0.9"]);
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(v["stable"], serde_json::Value::Bool(false));
}

#[test]
fn roots_finds_the_stability_limits_of_the_thesis() {
    let o = analog(&["roots", "patches/mode1.patch", "--pot", "Q15=0:1:0.05"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).ends_with("stability limit: Q15 = 0.9240\n"),
        "{}",
        stdout(&o)
    );
    let o = analog(&[
        "roots",
        "patches/fig12.patch",
        "--pot",
        "Q15=0:2:0.25",
        "--unbounded",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).ends_with("stability limit: Q15 = 1.3171\n"),
        "{}",
        stdout(&o)
    );
    assert!(
        stderr(&o).contains("warning: --unbounded"),
        "{}",
        stderr(&o)
    );
    let o = analog(&["roots", "patches/fig12.patch", "--pot", "Q15=0:1:0.25"]);
    assert!(
        stdout(&o).ends_with("stable over the whole range\n"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn roots_writes_the_locus_csv() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ring.patch", RING);
    let csv = dir.path().join("l.csv");
    let o = analog(&[
        "roots",
        p.to_str().unwrap(),
        "--pot",
        "Q01=0:1:0.5",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "Q01,re,im");
    assert_eq!(lines.len(), 1 + 3 * 3);
    // At Q01 = 0 the three lags are one triple root at −1.
    assert!(
        lines[1..4].iter().all(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            f[0] == 0.0 && (f[1] + 1.0).abs() < 1e-4 && f[2].abs() < 1e-4
        }),
        "{text}"
    );
}

#[test]
fn bad_analysis_arguments_exit_2() {
    for (args, want) in [
        (&["roots", "patches/fig12.patch", "--pot", "Q15=0:1:0"][..], "error: --pot range: the step must be positive, not 0 (write FROM:TO:STEP with FROM ≤ TO)\n"),
        (&["roots", "patches/fig12.patch", "--pot", "Q15=1:0:0.1"][..], "error: --pot range: FROM 1 is above TO 0\n"),
        (&["roots", "patches/fig12.patch", "--pot", "Q15=0:2:0.5"][..], "error: --pot Q15=0:2:0.5: 1.5 is outside a pot's 0..1; add --unbounded to analyse beyond the pot's range\n"),
        (&["roots", "patches/fig12.patch", "--pot", "Q15=0:1"][..], "error: --pot Q15=0:1: write the range as ID=FROM:TO:STEP, e.g. --pot Q15=0:1:0.01\n"),
        (&["roots", "patches/fig12.patch", "--pot", "Q15=0:x:0.1"][..], "error: --pot Q15=0:x:0.1: `x` is not a number\n"),
        (&["linear", "patches/fig12.patch", "--input", "zdot_in_s", "--output", "nope", "--from", "1", "--to", "2", "--points", "3"][..],
            "error: --output nope: the patch has no recorder channel `nope`; its channels are: zdot_in_s, xdot_in_s, xdd_g, y_in\n"),
        (&["linear", "patches/fig12.patch", "--input", "zdot_in_s", "--output", "xdot_in_s", "--from", "2", "--to", "1", "--points", "3"][..],
            "error: --from 2 is above --to 1; give the range low to high\n"),
        (&["linear", "patches/fig12.patch", "--input", "zdot_in_s", "--output", "xdot_in_s", "--from", "1", "--to", "2", "--points", "0"][..],
            "error: --points 0: a sweep needs at least one frequency\n"),
        (&["linear", "patches/fig12.patch", "--pot", "Q15=0.1,0.2", "--pot", "Q17=0.1,0.2"][..],
            "error: --pot Q17=0.1,0.2: only one pot can take a list of values (already sweeping Q15)\n"),
        // A pot given twice kept the last silently: refused, naming both.
        (&["linear", "patches/fig12.patch", "--pot", "Q15=0.1", "--pot", "Q15=0.2"][..],
            "error: --pot Q15=0.2: pot Q15 is already set by --pot Q15=0.1; give each pot once\n"),
        (&["run", "patches/fig12.patch", "--pot", "Q15=0.1,0.3", "--pot", "Q15=0.2"][..],
            "error: --pot Q15=0.2: pot Q15 is already set by --pot Q15=0.1,0.3; give each pot once\n"),
        (&["check", "patches/fig12.patch", "--pot", "Q15=0.1", "--pot", "Q15=0.2"][..],
            "error: --pot Q15=0.2: pot Q15 is already set by --pot Q15=0.1; give each pot once\n"),
        (&["freq", "patches/fig12.patch", "--input", "zdot_in_s", "--output", "xdot_in_s", "--from", "1", "--to", "2", "--points", "2", "--pot", "Q15=0.1", "--pot", "Q15=0.2"][..],
            "error: --pot Q15=0.2: pot Q15 is already set by --pot Q15=0.1; give each pot once\n"),
        (&["roots", "patches/fig12.patch", "--pot", "Q15=0:1:0.5", "--set", "Q14=0.2", "--set", "Q14=0.3"][..],
            "error: --set Q14=0.3: pot Q14 is already set by --set Q14=0.2; give each pot once\n"),
        (&["roots", "patches/fig12.patch", "--pot", "Q15=0:1:0.5", "--set", "Q15=0.2"][..],
            "error: --set Q15=0.2: pot Q15 is the one --pot Q15=0:1:0.5 varies; give it once\n"),
        // Numbers in messages are rounded, %g-style: no 300-digit decimals.
        (&["run", "patches/fig12.patch", "--time", "1e300"][..],
            "error: --time 1e300 at --dt 0.0001 would take 1.000e304 steps; the limit is 1e9\n"),
        (&["run", "patches/fig12.patch", "--dt", "1e-300"][..],
            "error: --time 10 at --dt 1e-300 would take 1.000e301 steps; the limit is 1e9\n"),
        (&["linear", "patches/fig12.patch", "--input", "zdot_in_s", "--output", "xdot_in_s", "--from", "1e300", "--to", "1e-300", "--points", "3"][..],
            "error: --from 1e300 is above --to 1e-300; give the range low to high\n"),
        // The step limit of a sweep names the end of the range at fault (fig12: dt = 1e-4 s;
        // at 1e-4 Hz the fewest 12 blocks of 2 cycles take 240 000 s; at 1e8 Hz a cycle of 32
        // steps needs a step of 1/(32·1e8) s).
        (&["freq", "patches/fig12.patch", "--input", "zdot_in_s", "--output", "xdot_in_s", "--from", "1e-4", "--to", "2", "--points", "2"][..],
            "error: the point at 0.0001 Hz could take 2.400e9 steps (240000 s of problem time at a step of 0.0001 s); the limit is 1e9: use a higher --from (a low frequency needs many slow cycles) or a longer --dt\n"),
    ] {
        let o = analog(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert_eq!(stderr(&o), want, "{args:?}");
        assert!(stdout(&o).is_empty(), "{args:?}: {}", stdout(&o));
    }
}

#[test]
fn an_unstable_step_is_warned_about_before_the_run() {
    // ẋ = −x/1.5: RK4 is stable for h·(2/3) below 2.7853, i.e. dt < 4.178 s.
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "lag.patch",
        "integrator A01 ic=90 <- A03\nsummer A02 <- A01, Q01\npot Q01 0.5 <- A02\ninverter A03 <- A02\nrecord x <- A01\n",
    );
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--dt",
        "5",
        "--time",
        "20",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let err = stderr(&o);
    assert!(
        err.starts_with("warning: dt = 5 s is unstable for this patch with rk4"),
        "{err}"
    );
    let h: f64 = err
        .split("largest stable step is ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((h - 2.785_293_563_405_282 * 1.5).abs() < 1e-6, "{h}");
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--dt",
        "4",
        "--time",
        "20",
        "-q",
    ]);
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    // Euler's limit on the real axis is h·|λ| = 2: dt 3.1 is unstable, 2.9 is not.
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--dt",
        "3.1",
        "--time",
        "31",
        "--method",
        "euler",
        "-q",
    ]);
    assert!(
        stderr(&o).contains("largest stable step is 3 s"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn overlaid_runs_write_one_long_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("o.csv");
    let o = analog(&[
        "run",
        "patches/examples/oscillator.patch",
        "--time",
        "1",
        "--interval",
        "0.5",
        "--pot",
        "Q01=0.6283,0.3142",
        "--pot",
        "Q02=0.6283",
        "-q",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "Q01,t,x,v");
    assert_eq!(lines.len(), 1 + 2 * 3);
    assert!(lines[1].starts_with("0.6283,0,1,"), "{text}");
    assert!(lines[4].starts_with("0.3142,0,1,"), "{text}");
}

/// y'''' + y = 0 as four integrators and an inverter in a loop: λ = e^{±iπ/4}, e^{±3iπ/4}. The
/// Schur iteration of nalgebra cycles on it forever; `run`, `linear` and `freq` must finish.
const RING4: &str = "run time=2 dt=1e-3 interval=1e-2\nsine F01 amplitude=1 freq=0.1\nintegrator A01 ic=1 <- A05, F01\nintegrator A02 <- A01\nintegrator A03 <- A02\nintegrator A04 <- A03\ninverter A05 <- A04\nrecord u <- F01\nrecord y <- A04\n";

/// The same ring with every integrator also feeding itself back (x' = −x − …): (s + 1)⁴ + 1 = 0,
/// stable, and y/u = 1/((s + 1)⁴ + 1) from the sine F01 into A01.
const RING4_DAMPED: &str = "run time=2 dt=1e-3 interval=1e-2\nsine F01 amplitude=10 freq=0.1\nintegrator A01 ic=0 <- A05, A01, F01\nintegrator A02 <- A01, A02\nintegrator A03 <- A02, A03\nintegrator A04 <- A03, A04\ninverter A05 <- A04\nrecord u <- F01\nrecord y <- A04\n";

#[test]
fn a_ring_of_four_integrators_runs_and_has_its_closed_form_roots() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ring4.patch", RING4);
    let p = p.to_str().unwrap();
    let o = analog(&["linear", p, "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(v["stable"], serde_json::Value::Bool(false));
    let ev = v["eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 4);
    let h = 0.5f64.sqrt();
    for (re, im) in [(-h, h), (-h, -h), (h, h), (h, -h)] {
        assert!(
            ev.iter()
                .any(|e| (e["re"].as_f64().unwrap() - re).abs() < 1e-9
                    && (e["im"].as_f64().unwrap() - im).abs() < 1e-9),
            "{ev:?} lacks {re}{im:+}i"
        );
    }
    // A run (which checks the step's stability first) finishes, on the closed form: with the
    // sine at 0, A01 = cos(at)·cosh(at), a = 1/√2 (y⁗ = −y, A01(0) = 1, the rest 0), and
    // y = A04 is its derivative.
    let free = RING4.replace("amplitude=1", "amplitude=0");
    let q = write(dir.path(), "free.patch", &free);
    let o = analog(&["run", q.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("y "))
        .unwrap();
    let last: f64 = line.split_whitespace().last().unwrap().parse().unwrap();
    let (a, t) = (0.5f64.sqrt(), 2.0);
    let want = a * ((a * t).cos() * (a * t).sinh() - (a * t).sin() * (a * t).cosh());
    assert!(
        (last - want).abs() < 1e-4,
        "y(2) = {last}, closed form {want}\n{out}"
    );
    let o = analog(&["run", p, "-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // `freq` finishes with the clear refusal of an unstable patch.
    let o = analog(&[
        "freq", p, "--input", "u", "--output", "y", "--from", "0.1", "--to", "1", "--points", "2",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the patch is unstable at these pot settings"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_damped_ring_of_four_sweeps_to_its_closed_form_response() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ring4d.patch", RING4_DAMPED);
    let p = p.to_str().unwrap();
    let exact = |f: f64| {
        let s = nalgebra::Complex::new(1.0, 2.0 * std::f64::consts::PI * f);
        let h = nalgebra::Complex::new(1.0, 0.0) / (s.powi(4) + 1.0);
        (h.norm(), h.arg().to_degrees())
    };
    let args = [
        "--input", "u", "--output", "y", "--from", "0.05", "--to", "0.2", "--points", "2",
    ];
    for cmd in ["linear", "freq"] {
        let csv = dir.path().join(format!("{cmd}.csv"));
        let mut a = vec![cmd, p];
        a.extend(args);
        a.extend(["--csv", csv.to_str().unwrap()]);
        let o = analog(&a);
        assert_eq!(code(&o), 0, "{cmd}: {}", stderr(&o));
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 2, "{text}");
        // The sweep measures over whole cycles after settling; the model is exact.
        let tol = if cmd == "freq" { 2e-3 } else { 1e-9 };
        for r in rows {
            let (g, ph) = exact(r[0]);
            assert!(
                (r[1] - g).abs() < tol * g.max(0.01),
                "{cmd} at {} Hz: gain {} vs {g}",
                r[0],
                r[1]
            );
            // The CSV unwraps the phase; the closed form gives it in (−180°, 180°].
            let d = (r[2] - ph).rem_euclid(360.0);
            assert!(
                d.min(360.0 - d) < 360.0 * tol,
                "{cmd} at {} Hz: phase {} vs {ph}",
                r[0],
                r[2]
            );
        }
    }
}

#[test]
fn linear_refuses_a_patch_above_its_size_limit() {
    // 401 integrators in a chain, on a profile with room for them.
    let dir = tempfile::tempdir().unwrap();
    let mut src = String::from("integrator A0001 ic=1 <- A0001\n");
    for k in 2..=401 {
        src += &format!("integrator A{k:04} <- A{:04}\n", k - 1);
    }
    src += "record y <- A0401\n";
    let p = write(dir.path(), "chain401.patch", &src);
    let p = p.to_str().unwrap();
    let o = analog(&["linear", p, "--machine", "tests/patches/wide.toml"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        "error: the patch has 401 states (integrators and other stateful elements), more than the 400 a \
         linear model can have: its dense A matrix, eigenvalues and frequency response cost O(n³) \
         (n = 401 would need 1 MB of memory); analyse a smaller part of the patch (`analog run` \
         simulates it at any size)\n"
    );
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    // One state fewer is analysed: 400 integrators, the first a lag at −1, the rest pure
    // integrators: one eigenvalue −1 (the trace) and the others at 0.
    let fewer = src
        .replace("integrator A0401 <- A0400\n", "")
        .replace("A0401", "A0400");
    let p = write(dir.path(), "chain400.patch", &fewer);
    let o = analog(&[
        "linear",
        p.to_str().unwrap(),
        "--machine",
        "tests/patches/wide.toml",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    let ev = v["eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 400);
    let sum: f64 = ev.iter().map(|e| e["re"].as_f64().unwrap()).sum();
    assert!((sum + 1.0).abs() < 1e-6, "Σ re λ = {sum}, the trace is −1");
}

#[test]
fn quiet_analyses_print_nothing_but_still_write_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ring.patch", RING);
    let p = p.to_str().unwrap();
    let csv = dir.path().join("r.csv");
    let csv_s = csv.to_str().unwrap();
    for (args, file) in [
        (vec!["linear", p, "-q"], None),
        (
            vec![
                "linear",
                "patches/fig12.patch",
                "--quiet",
                "--input",
                "zdot_in_s",
                "--output",
                "xdot_in_s",
                "--from",
                "1",
                "--to",
                "2",
                "--points",
                "3",
                "--csv",
                csv_s,
            ],
            Some(&csv),
        ),
        (
            vec!["roots", p, "--pot", "Q01=0:1:0.5", "-q", "--csv", csv_s],
            Some(&csv),
        ),
        (vec!["check", p, "-q"], None),
    ] {
        let _ = std::fs::remove_file(&csv);
        let o = analog(&args);
        assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{args:?}: {}", stdout(&o));
        if let Some(f) = file {
            assert!(f.exists(), "{args:?} did not write {}", f.display());
        }
    }
    // Without -q the same roots run prints its table and its limit: (s+1)³ + 10·Q01 = 0 is
    // unstable past Q01 = 0.8.
    let o = analog(&["roots", p, "--pot", "Q01=0:1:0.5"]);
    assert!(
        stdout(&o).contains("stability limit: Q01 = 0.8000"),
        "{}",
        stdout(&o)
    );
    // check -q: no report, the findings on stderr, the exit code of the check.
    let bad = write(
        dir.path(),
        "bad.patch",
        "integrator A01 ic=1 <- A01*4\nrecord y <- A01\n",
    );
    let o = analog(&["check", bad.to_str().unwrap(), "-q"]);
    assert_eq!(code(&o), 1);
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("error[bad-gain]: pace231r has no input gain 4"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn linear_help_describes_every_option_and_the_table_labels_its_columns() {
    let o = analog(&["linear", "--help"]);
    let help = stdout(&o);
    for line in help.lines().filter(|l| l.trim_start().starts_with('-')) {
        // An option line with no description is the option and its value name only.
        let words = line
            .split_whitespace()
            .filter(|w| !w.starts_with('-') && !w.starts_with('<'))
            .count();
        assert!(words > 0, "no description: {line:?}\n{help}");
    }
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ring.patch", RING);
    let o = analog(&["linear", p.to_str().unwrap()]);
    let out = stdout(&o);
    let header = out
        .lines()
        .skip_while(|l| !l.starts_with("eigenvalues"))
        .nth(1)
        .unwrap();
    assert_eq!(
        header.split_whitespace().collect::<Vec<_>>(),
        ["re", "im", "freq_hz", "damping"],
        "{out}"
    );
}

/// x' = −10·Q01·x: one eigenvalue, −10·Q01, and x(t) = e^(−10·Q01·t).
const DECAY: &str =
    "run time=1 dt=1e-3\nintegrator A01 ic=1 <- Q01*10\npot Q01 0.1000 <- A01\nrecord x <- A01\n";

fn json(args: &[&str]) -> serde_json::Value {
    let o = analog(args);
    assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
    serde_json::from_str(stdout(&o).trim()).unwrap()
}

#[test]
fn a_list_or_a_range_of_pot_values_is_one_model_per_value_as_if_run_separately() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "decay.patch", DECAY);
    let p = p.to_str().unwrap();
    let single = |q: &str| json(&["linear", p, "--json", "--pot", &format!("Q01={q}")]);
    let separate = serde_json::Value::Array(vec![single("0.1"), single("0.4"), single("0.7")]);
    let list = json(&["linear", p, "--json", "--pot", "Q01=0.1,0.4,0.7"]);
    let range = json(&["linear", p, "--json", "--pot", "Q01=0.1:0.7:0.3"]);
    assert_eq!(list, separate);
    assert_eq!(range, separate);
    for (model, q) in list.as_array().unwrap().iter().zip([0.1, 0.4, 0.7]) {
        let re = model["eigenvalues"][0]["re"].as_f64().unwrap();
        assert!((re + 10.0 * q).abs() < 1e-9, "{q}: {re}");
    }
}

#[test]
fn every_command_takes_the_same_pot_grammar() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "decay.patch", DECAY);
    let p = p.to_str().unwrap();
    // run: a range is the list it stands for, and each run is x(1) = e^(−10·Q01).
    let csv = |pot: &str, name: &str| {
        let out = dir.path().join(name);
        let o = analog(&[
            "run",
            p,
            "--quiet",
            "--pot",
            pot,
            "--interval",
            "0.25",
            "--csv",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code(&o), 0, "{pot}: {}", stderr(&o));
        std::fs::read_to_string(out).unwrap()
    };
    let list = csv("Q01=0.25,0.75", "list.csv");
    let range = csv("Q01=0.25:0.75:0.5", "range.csv");
    assert!(range == list, "{range}\nvs\n{list}");
    let last = |q: &str| {
        let row = list
            .lines()
            .rfind(|l| l.starts_with(&format!("{q},")))
            .unwrap();
        row.rsplit(',').next().unwrap().parse::<f64>().unwrap()
    };
    for (q, v) in [("0.25", 0.25f64), ("0.75", 0.75)] {
        let x = last(q);
        // RK4 at dt = 1e-3 on e^(−λt): a global error near λ·t·(λ·dt)⁴/120, 4e-10 at most here.
        assert!((x - (-10.0 * v).exp()).abs() < 1e-9, "{q}: {x}");
    }
    // roots: a list is a locus of those settings; --set takes one value.
    let o = analog(&["roots", p, "--pot", "Q01=0.2,0.5"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let rows: Vec<&str> = out.lines().skip(1).take(2).collect();
    assert!(
        rows[0].trim_start().starts_with("0.2000") && rows[0].contains("-2.000000"),
        "{rows:?}"
    );
    assert!(
        rows[1].trim_start().starts_with("0.5000") && rows[1].contains("-5.000000"),
        "{rows:?}"
    );
    // check, freq and roots' --set take one value per pot, in the same words.
    let o = analog(&["check", p, "--pot", "Q01=0.5"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("0.5000"), "{}", stdout(&o));
    for (args, want) in [
        (
            &["check", p, "--pot", "Q01=0.1,0.2"][..],
            "error: --pot Q01=0.1,0.2: give one value here, e.g. --pot Q01=0.5\n",
        ),
        (
            &["check", p, "--pot", "Q01=0:1:0.5"][..],
            "error: --pot Q01=0:1:0.5: give one value here, e.g. --pot Q01=0.5\n",
        ),
        (
            &[
                "freq",
                p,
                "--input",
                "x",
                "--output",
                "x",
                "--from",
                "1",
                "--to",
                "2",
                "--points",
                "2",
                "--pot",
                "Q01=0.1,0.2",
            ][..],
            "error: --pot Q01=0.1,0.2: give one value here, e.g. --pot Q01=0.5\n",
        ),
        (
            &["roots", p, "--pot", "Q01=0:1:0.5", "--set", "Q02=0.1,0.2"][..],
            "error: --set Q02=0.1,0.2: give one value here, e.g. --set Q02=0.5\n",
        ),
        (
            &["linear", p, "--pot", "Q01=0:1"][..],
            "error: --pot Q01=0:1: write the range as ID=FROM:TO:STEP, e.g. --pot Q15=0:1:0.01\n",
        ),
        (
            &["run", p, "--pot", "Q01=1:0:0.5"][..],
            "error: --pot range: FROM 1 is above TO 0\n",
        ),
        (
            &["linear", p, "--pot", "Q01=0:1.5:0.5"][..],
            "error: --pot Q01=1.5: a pot setting must be between 0.0000 and 1.0000\n",
        ),
    ] {
        let o = analog(args);
        assert_eq!(code(&o), 2, "{args:?}");
        assert_eq!(stderr(&o), want, "{args:?}");
    }
}

#[test]
fn freq_obeys_the_step_rules_of_run() {
    // A 0.01 s delay needs a step of at most 0.005 s, whichever command runs the patch.
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "d.patch",
        "run time=2 dt=1e-3\nsine F01 amplitude=10 freq=1\ndelay T01 time=0.01 <- F01\nrecord u <- F01\nrecord y <- T01\n",
    );
    let p = p.to_str().unwrap();
    let want = "error: a delay of 0.01 s needs a step of at most 0.005 s (half the delay); --dt is 0.02 s\n";
    let run = analog(&["run", p, "--dt", "0.02"]);
    let freq = analog(&[
        "freq", p, "--input", "u", "--output", "y", "--from", "0.5", "--to", "1", "--points", "2",
        "--dt", "0.02",
    ]);
    for o in [&run, &freq] {
        assert_eq!(code(o), 2);
        assert_eq!(stderr(o), want);
        assert!(stdout(o).is_empty(), "{}", stdout(o));
    }
}

#[test]
fn check_locates_the_reason_a_run_would_refuse_the_patchs_step() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "d.patch",
        "run time=1 dt=0.01\nsine F01 amplitude=10 freq=1\ndelay T01 time=0.01 <- F01\nrecord y <- T01\n",
    );
    let o = analog(&["check", p.to_str().unwrap()]);
    assert_eq!(code(&o), 1);
    let want = format!(
        "error[bad-timing]: a delay of 0.01 s needs a step of at most 0.005 s (half the delay); the patch's dt is 0.01 s\n  ┌─ {}:1:1\n",
        p.display()
    );
    assert!(stdout(&o).contains(&want), "{}", stdout(&o));
    // `run` refuses it with the same reason, located the same way.
    let o = analog(&["run", p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains(&want), "{}", stderr(&o));
}

#[test]
fn roots_unbounded_lifts_the_range_of_the_varied_pot_only() {
    // x' = −(10·Q01 + Q02)·x: one root, −(10·Q01 + Q02).
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "two.patch",
        "integrator A01 ic=1 <- Q01*10, Q02\npot Q01 0.1000 <- A01\npot Q02 0.1000 <- A01\nrecord x <- A01\n",
    );
    let p = p.to_str().unwrap();
    let o = analog(&["roots", p, "--pot", "Q01=0:2:1", "--unbounded"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let max_re: Vec<f64> = out
        .lines()
        .skip(1)
        .take(3)
        .map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap())
        .collect();
    for (re, q) in max_re.iter().zip([0.0, 1.0, 2.0]) {
        assert!((re + 10.0 * q + 0.1).abs() < 1e-6, "{q}: {re}\n{out}");
    }
    let o = analog(&[
        "roots",
        p,
        "--pot",
        "Q01=0:2:1",
        "--unbounded",
        "--set",
        "Q02=1.5",
    ]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error: --pot Q02=1.5: a pot setting must be between 0.0000 and 1.0000\n"
    );
}

/// The points of every `<polyline>` of `svg` stroked in `stroke`, as pixel pairs.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|p| p.contains(&format!("stroke=\"{stroke}\"")))
        .map(|p| {
            let pts = p.split("points=\"").nth(1).unwrap();
            let pts = &pts[..pts.find('"').unwrap()];
            pts.split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

#[test]
fn a_freq_plot_draws_the_exact_curve_densely_beneath_the_swept_points() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ring4d.patch", RING4_DAMPED);
    let svg = dir.path().join("bode.svg");
    let (from, to) = (0.05f64, 2.0f64);
    let o = analog(&[
        "freq",
        p.to_str().unwrap(),
        "--input",
        "u",
        "--output",
        "y",
        "--from",
        "0.05",
        "--to",
        "2",
        "--points",
        "3",
        "--log",
        "-q",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    // The exact curve (the second colour, #BE1E1E): the legend swatch, then gain and phase.
    let lines = polylines(&text, "#BE1E1E");
    let curves: Vec<&Vec<(f64, f64)>> = lines.iter().filter(|l| l.len() > 2).collect();
    assert_eq!(curves.len(), 2, "{lines:?}");
    let gain = curves[0];
    assert!(gain.len() >= 400, "{} points", gain.len());
    // The swept points are markers only (no line of the first colour, #141414; its legend
    // swatch is a marker too): 3 in each panel and one in the legend.
    assert!(polylines(&text, "#141414").is_empty());
    assert_eq!(text.matches("<circle").count(), 7);
    // |H| of 1/(s⁴ + 1) at s = 1 + 2πif, log-spaced over the sweep; both axes logarithmic,
    // so each pixel is linear in log f and log |H| between the curve's two ends.
    let h = |f: f64| {
        let s = nalgebra::Complex::new(1.0, 2.0 * std::f64::consts::PI * f);
        (nalgebra::Complex::new(1.0, 0.0) / (s.powi(4) + 1.0)).norm()
    };
    let n = gain.len();
    let f = |i: usize| from * (to / from).powf(i as f64 / (n - 1) as f64);
    let (a, b) = (gain[0], gain[n - 1]);
    let (g0, g1) = (h(from).ln(), h(to).ln());
    assert!(
        b.1 - a.1 > 100.0,
        "the gain falls across the panel: {a:?} {b:?}"
    );
    for (i, &(x, y)) in gain.iter().enumerate() {
        let u = i as f64 / (n - 1) as f64;
        let v = (h(f(i)).ln() - g0) / (g1 - g0);
        assert!(
            (x - (a.0 + u * (b.0 - a.0))).abs() <= 1.0,
            "x of point {i}: {x}"
        );
        assert!(
            (y - (a.1 + v * (b.1 - a.1))).abs() <= 1.5,
            "y of point {i} at {} Hz: {y}",
            f(i)
        );
    }
}
