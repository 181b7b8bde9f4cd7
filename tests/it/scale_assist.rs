//! `analog scale`, the scaling assistant: each rescaled patch runs without overload and records
//! the same channels as the original's warn-mode run (every row, to 1e-6 of the channel's peak),
//! the input is never modified, and what cannot be scaled is refused at its line. The answers
//! are the original patch's own run (an independent integration of differently scaled
//! equations) and, for the Van der Pol case, the hand-scaled patches/examples/vanderpol.patch.
//!
//! Pots: a planned setting may have more digits than the 231R's four-digit dials hold (the
//! report lists them), so both runs keep every digit (`--exact-pots`), as the issue's
//! acceptance asks; `a_planned_setting_beyond_the_dial_is_reported` pins the report.

use crate::common::{analog, code, stderr, stdout};
use analog::compiler::{compile_with, Options};
use analog::setup::{PotRange, Request, Setup};
use analog::solver::Overload;
use analog::source::SourceFile;
use std::path::{Path, PathBuf};

/// Runs a patch file in warn mode at `pots`; the run and the amplifiers it overloaded.
fn run(path: &Path, pots: &[(&str, f64)]) -> (analog::simulate::Run, Vec<String>) {
    run_with(path, pots, &[])
}

/// [`run`] with `params` in place of the patch's declared values.
fn run_with(
    path: &Path,
    pots: &[(&str, f64)],
    params: &[(&str, f64)],
) -> (analog::simulate::Run, Vec<String>) {
    let file = SourceFile::load(path).unwrap();
    let exact = Options {
        exact_pots: true,
        params: params.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        ..Options::default()
    };
    let mut c = compile_with(&file, &exact).unwrap_or_else(|e| panic!("{e:?}"));
    let request = Request {
        pots: pots.iter().map(|(id, v)| (id.to_string(), *v)).collect(),
        overload: Some(Overload::Warn),
        ..Request::default()
    };
    let setup = Setup::new(&c, &request, PotRange::Machine).unwrap();
    let r = analog::simulate::run(&mut c, &setup).unwrap();
    let over = c
        .amplifiers
        .iter()
        .zip(&r.report.amps)
        .filter(|(_, a)| a.overloaded())
        .map(|(id, _)| id.clone())
        .collect();
    (r, over)
}

/// Asserts `new` records every channel of `orig`, all rows, within 1e-6 of its peak.
fn same_channels(what: &str, orig: &analog::simulate::Run, new: &analog::simulate::Run) {
    assert_eq!(orig.trace.time, new.trace.time);
    for (k, meta) in orig.trace.channels.iter().enumerate() {
        let a = &orig.trace.columns[k];
        let b = new.trace.column(&meta.name).expect("the same channels");
        let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-6 * peak.max(1e-300),
            "{what} channel {}: differs by {worst} (peak {peak})",
            meta.name
        );
    }
}

/// Scales `patch` at `pots` through the binary into a temporary file; checks the original is
/// untouched, the rescaled patch runs without overload and records every channel (all rows)
/// within 1e-6 of its peak. Returns the rescaled text and the report.
fn scaled(patch: &str, pots: &[(&str, f64)], overloaded: &[&str]) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let out: PathBuf = dir.path().join("scaled.patch");
    let before = std::fs::read(patch).unwrap();
    let mut args = vec![
        "--exact-pots".to_string(),
        "scale".to_string(),
        patch.to_string(),
    ];
    for (id, v) in pots {
        args.push("--pot".into());
        args.push(format!("{id}={v}"));
    }
    args.push("--write".into());
    args.push(out.display().to_string());
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = analog(&args);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(
        std::fs::read(patch).unwrap(),
        before,
        "the input is never modified"
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (orig, over) = run(&root.join(patch), pots);
    assert_eq!(over, overloaded, "the original overloads these");
    let (new, over) = run(&out, &[]);
    assert!(over.is_empty(), "the rescaled patch overloads {over:?}");
    same_channels(patch, &orig, &new);
    (std::fs::read_to_string(&out).unwrap(), stdout(&o))
}

#[test]
fn fig13_at_q15_half_runs_without_overload_and_records_the_same() {
    let (text, report) = scaled(
        "patches/fig13.patch",
        &[("Q15", 0.5)],
        &["A19", "A14", "A17", "A15", "A13"],
    );
    assert!(report.contains("it runs with no overload"), "{report}");
    assert!(
        report.contains("its channels are the original's within "),
        "{report}"
    );
    // The --pot value becomes the patch's own (0.5 × the factor 0.4 of A19 over A20's 1).
    assert!(
        text.contains(
            "pot Q15 \"loop gain k_c / 100\" 0.2000 name=k_c factor=100 <- A20    # scaled"
        ),
        "{text}"
    );
    // A18 is a summer without pots: it follows A19 and A14 (×0.4), so no pot is needed there.
    assert!(!text.contains("new pot"), "{text}");
    // Changed lines are marked; unchanged lines are the original's.
    let original = std::fs::read_to_string("patches/fig13.patch").unwrap();
    let kept = text.lines().filter(|l| !l.ends_with("# scaled: new pot"));
    assert_eq!(kept.clone().count(), original.lines().count());
    for (a, b) in original.lines().zip(kept) {
        assert!(a == b || b.contains("# scaled"), "unmarked change: {b}");
    }
}

#[test]
fn a_planned_setting_beyond_the_dial_is_reported() {
    // A17's group takes ×0.5 and A14's ×0.4: Q18 between them is 0.125 × 1.25 = 0.15625,
    // a fifth digit the 231R's dial does not hold.
    let (_, report) = scaled(
        "patches/fig13.patch",
        &[("Q15", 0.5)],
        &["A19", "A14", "A17", "A15", "A13"],
    );
    assert!(
        report.contains("pots the machine sets only to four digits: Q18 = 0.15625"),
        "{report}"
    );
}

#[test]
fn a_param_given_becomes_the_patchs_own_and_the_scaled_patch_records_the_same() {
    // k_c = 50 through the physics parameter rather than the pot: the same overloads as
    // Q15 = 0.5; the written patch declares K_C = 50 and needs no --param.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("kc50.patch");
    let o = analog(&[
        "--exact-pots",
        "--param",
        "K_C=50",
        "scale",
        "patches/fig13.patch",
        "--write",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("param K_C = 50 \"loop gain k_c")
            && text.contains("# scaled of --param: was 2.31"),
        "{text}"
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (orig, over) = run_with(&root.join("patches/fig13.patch"), &[], &[("K_C", 50.0)]);
    assert_eq!(over, ["A19", "A14", "A17", "A15", "A13"]);
    let (new, over) = run(&out, &[]);
    assert!(over.is_empty(), "the rescaled patch overloads {over:?}");
    same_channels("fig13 at K_C = 50", &orig, &new);
}

#[test]
fn fig12_with_its_velocity_pot_high_runs_without_overload() {
    scaled("patches/fig12.patch", &[("Q01", 0.5)], &["A17", "A16"]);
}

#[test]
fn fig17_at_q15_half_runs_without_overload() {
    scaled(
        "patches/fig17.patch",
        &[("Q15", 0.5)],
        &["A19", "A14", "A17", "A15", "A13"],
    );
}

#[test]
fn a_multiplier_patch_scaled_wrong_by_five_comes_back_to_the_hand_scaling() {
    let (text, report) = scaled(
        "tests/it/scale_assist/vanderpol_x5.patch",
        &[],
        &["A01", "A04", "M02"],
    );
    // V = 160 v → 32 v is a factor 0.2; the multiplier M02 = M01·A01 follows at 1 × 0.2.
    assert!(
        report.contains("M02           123.08      0.2        24.62"),
        "{report}"
    );
    // The hand-scaled example has these settings (Q04 0.8 into gain 1 there, 0.08 into 10 here).
    assert!(
        text.contains("pot Q02 \"0.25 / 10\" 0.1250 <- A01"),
        "{text}"
    );
    assert!(text.contains("pot Q04 \"4/10\" 0.0800 <- A03"), "{text}");
    assert!(text.contains("scale=0.03125"), "{text}");
}

#[test]
fn a_dry_run_writes_nothing_and_the_input_cannot_be_the_output() {
    let o = analog(&["scale", "patches/fig13.patch", "--pot", "Q15=0.5"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).ends_with("dry run: give --write FILE to write the rescaled patch\n"));
    let o = analog(&[
        "scale",
        "patches/fig13.patch",
        "--write",
        "patches/fig13.patch",
    ]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error: patches/fig13.patch: refusing to overwrite the input patch with an output (--write)\n"
    );
}

#[test]
fn a_fixed_function_generator_that_would_overload_is_refused_at_its_line() {
    let o = analog(&["scale", "tests/it/scale_assist/sine.patch"]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error[unscalable]: A01 would peak at 150.00 V, beyond ±100 V, and cannot be scaled down: F01 is a fixed function generator: its input and output are in machine units
  ┌─ tests/it/scale_assist/sine.patch:7:1
  │
7 │ function F01 \"sine\" f=sin <- A01
  │ ^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^
  │
  = hint: scale this part of the patch by hand (docs/scaling.md)

error: 1 error(s) in tests/it/scale_assist/sine.patch
"
    );
    assert!(stdout(&o).is_empty());
}

#[test]
fn a_diode_function_generator_scaled_five_times_too_small_is_rescaled_and_cut_to_the_reference() {
    let (text, _) = scaled("tests/it/scale_assist/dfg_small.patch", &[], &[]);
    // ×5 on both sides: (−200, −200) and (200, 200) are cut to their segments' points at ±100 V.
    assert!(
        text.contains("x=[-100, 0, 25, 50, 100] y=[-100, 0, 5, 20, 80] <- A01"),
        "{text}"
    );
}

#[test]
fn a_bad_target_band_is_refused() {
    let o = analog(&["scale", "patches/fig13.patch", "--target", "50..60"]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error: --target 50..60: give the band as LO..HI in percent of the reference, 0 < LO < HI ≤ 100, HI/LO ≥ 2.5 (e.g. 30..90)\n"
    );
}

#[test]
fn ics_limits_hysteresis_sources_checks_and_records_are_rescaled() {
    let (text, _) = scaled("tests/it/scale_assist/paths.patch", &[], &["A01"]);
    // A01 = 10 − 200t reaches −390 V: ×0.2. Its IC, the comparator's hysteresis (its junction
    // takes A01's factor) and the threshold pot follow; the step (20 V, below the band) is ×4
    // and reaches A01 through a new pot of 0.5 (weight 10 × 0.2/4).
    for line in [
        "step S01 \"drive\" time=0 level=80    # scaled level ×4: was 20",
        "integrator A01 \"ramp\" ic=2 <- Q02    # scaled ic ×0.2: was 10; inputs were S01*10",
        "pot Q02 \"S01 into A01, ×0.05\" 0.5000 <- S01    # scaled: new pot",
        "comparator C01 \"below -100 V\" hysteresis=0.4 <- A01, Q01    # scaled hysteresis ×0.2: was 2",
        "pot Q01 \"threshold 100 V\" 0.2000 <- +REF    # scaled ×0.2: was 1.0000",
        "check A01=2    # scaled A01 ×0.2: was 10",
        "record ramp <- A01 scale=5    # scaled scale ÷0.2: was 1",
        "limiter A02 \"clamped\" lo=-50 hi=50 <- Q03*10    # scaled inputs were A01",
    ] {
        assert!(text.lines().any(|l| l == line), "no line {line:?} in\n{text}");
    }
    // The static check of the rescaled patch agrees with its rescaled check line.
    let dir = tempfile::tempdir().unwrap();
    let p = crate::common::write(dir.path(), "p.patch", &text);
    let o = analog(&["check", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
}

#[test]
fn an_instance_that_would_need_a_factor_is_refused_at_the_instance() {
    let o = analog(&["scale", "tests/it/scale_assist/instance.patch"]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(err.starts_with("error[unscalable]: A30 would peak at 495.67 V, beyond ±100 V, and cannot be scaled down: it is declared in another file (an included file or a subcircuit instance), whose text `scale` does not rewrite\n"), "{err}");
    assert!(
        err.contains("in instance `L1` of `lag`, instantiated here"),
        "{err}"
    );
    assert!(
        err.contains("tests/it/scale_assist/instance.patch:8:1"),
        "{err}"
    );
}

#[test]
fn an_instance_output_keeps_its_name_in_a_rewritten_cord() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string("tests/it/scale_assist/instance.patch")
        .unwrap()
        .replace("<- A03\n", "<- S01\n");
    // Included files are found beside the patch, else in the built-in library.
    let p = crate::common::write(dir.path(), "ok.patch", &src);
    let out = dir.path().join("out.patch");
    let o = analog(&[
        "scale",
        p.to_str().unwrap(),
        "--write",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    // A02 = −10·L1 peaks at 496 V: ×0.1, so its weight from the lag is 1.
    assert!(
        text.contains("summer A02 <- L1    # scaled inputs were L1*10"),
        "{text}"
    );
}

/// The rate report against closed forms: oscillator.patch's A01 = 80 cos 2πt moves at most at
/// 80·6.283 = 502.6 V/s (ω as its pots set it); the same patch at `timescale=20` moves at 10053 V/s, beyond the pen's
/// 2π·10·100 = 6283 V/s, and is told to run at 20 × 0.5 = 10 (the largest nice factor within
/// 6283/10053 = 0.625).
#[test]
fn integrator_rates_and_the_time_scale_advice_follow_the_closed_form() {
    let o = analog(&["scale", "patches/examples/oscillator.patch"]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    let rate = |id: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(id) && l.ends_with("V/s"))
            .unwrap_or_else(|| panic!("no rate of {id} in {out}"));
        line.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    let w = 0.6283 * 10.0; // ω as patched: pot 0.6283 into gain 10
    for id in ["A01", "A02"] {
        let r = rate(id);
        assert!((r - 80.0 * w).abs() < 0.002 * 80.0 * w, "{id}: {r}");
    }
    assert!(out.contains("time scale: as patched"), "{out}");
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string("patches/examples/oscillator.patch")
        .unwrap()
        .replace("run time=10 dt=1e-3", "run time=0.5 dt=1e-5 timescale=20");
    let p = crate::common::write(dir.path(), "fast.patch", &src);
    let o = analog(&["scale", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("time scale: use timescale=10 (the fastest integrator moves at 100"),
        "{out}"
    );
}

#[test]
fn a_pot_of_an_instance_set_from_the_command_line_is_refused() {
    let o = analog(&[
        "scale",
        "tests/it/scale_assist/instance.patch",
        "--pot",
        "Q30=0.5",
    ]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(err.starts_with("error[unscalable]: Q30 is set from the command line, but it is declared in another file"), "{err}");
    assert!(
        err.contains("in instance `L1` of `lag`, instantiated here"),
        "{err}"
    );
}

/// The rate limit is the profile's `recorder_hz`: at 0.5 Hz a pen follows 2π·0.5·100 = 314 V/s,
/// so the oscillator's 502.6 V/s is told to run at the largest nice factor within 314/502.6 =
/// 0.625, that is 0.5; a `recorder_hz` of 0 is refused at its line.
#[test]
fn the_recorder_limit_is_a_profile_field() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string("patches/profiles/pace231r-gain4.toml").unwrap();
    let with = |hz: &str| {
        base.replace(
            "dfg_segments = 10",
            &format!("dfg_segments = 10\nrecorder_hz = {hz}"),
        )
    };
    let slow = crate::common::write(dir.path(), "slow.toml", &with("0.5"));
    let o = analog(&[
        "--machine",
        slow.to_str().unwrap(),
        "scale",
        "patches/examples/oscillator.patch",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("time scale: use timescale=0.5 (the fastest integrator moves at 503 V/s, beyond the 314 V/s a recorder pen follows (0.5 Hz at full scale)"), "{}", stdout(&o));
    let bad = crate::common::write(dir.path(), "bad.toml", &with("0"));
    let o = analog(&[
        "--machine",
        bad.to_str().unwrap(),
        "scale",
        "patches/examples/oscillator.patch",
    ]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).ends_with("bad.toml:15:15: `recorder_hz` must be a frequency > 0 (Hz), not 0\n"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_multiplier_whose_derived_scale_a_fixed_generator_contradicts_is_refused_at_it() {
    let o = analog(&["scale", "tests/it/scale_assist/product.patch"]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error[unscalable]: M01's output scale must be ×0.25 (from its inputs' factors), but it is held at ×1 by F01, which is a fixed function generator: its input and output are in machine units
  ┌─ tests/it/scale_assist/product.patch:8:1
  │
8 │ multiplier M01 \"A01^2/100\" <- A01, A01
  │ ^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^
  │
  = hint: put a pot after the element to absorb its factor, or scale this part of the patch by hand

error: 1 error(s) in tests/it/scale_assist/product.patch
"
    );
}

#[test]
fn a_pot_after_the_multiplier_absorbs_its_derived_factor() {
    let (text, report) = scaled(
        "tests/it/scale_assist/product_pot.patch",
        &[],
        &["A01", "M01"],
    );
    // A01 150 → 75 V (×0.5); M01 = A01²/100 follows at ×0.25; Q02 = 0.2 / 0.25 keeps F01's input.
    assert!(
        report.contains("M01           225.00     0.25        56.25"),
        "{report}"
    );
    assert!(
        text.contains("pot Q02 0.8000 <- M01    # scaled ×4: was 0.2000"),
        "{text}"
    );
}
