//! Overload policies: warn (lamps only), clip (saturate like a real amplifier), halt (stop at
//! the located first overload).

use crate::common::run;
use analog::code::Code;
use analog::compiler::compile;
use analog::setup::Request;
use analog::simulate::Run;
use analog::solver::{Outcome, Overload};
use analog::source::SourceFile;

fn simulate(src: &str, overload: Option<Overload>) -> (Run, analog::compiler::Compiled) {
    let mut c = compile(&SourceFile::new("t.patch", src)).unwrap_or_else(|e| panic!("{e:?}"));
    let s = Request {
        overload,
        ..Request::default()
    };
    (run(&mut c, &s).unwrap(), c)
}

fn col<'a>(r: &'a Run, name: &str) -> &'a [f64] {
    r.trace.column(name).unwrap()
}

/// A01 = 60·t (60 V/s from 0) crosses +100 V at t = 5/3; A02 = −2·A01 summed through gain 1
/// twice crosses −100 V at t = 5/6.
const RAMPS: &str = "run time=2.5 dt=0.01 interval=0.01\npot Q01 0.6000 <- -REF\n\
    integrator A01 <- Q01\nsummer A02 <- A01, A01\nrecord x <- A01\nrecord s <- A02\n";

#[test]
fn warn_lights_the_lamps_and_keeps_the_ideal_values() {
    let (w, _) = simulate(RAMPS, None);
    let (w2, _) = simulate(RAMPS, Some(Overload::Warn));
    assert_eq!(col(&w, "x"), col(&w2, "x"));
    assert_eq!(w.report.outcome, Outcome::Completed);
    let x = col(&w, "x");
    assert!((x.last().unwrap() - 150.0).abs() < 1e-9);
    let a = &w.report.amps;
    // The lamp of A02 comes on at the first step past 5/6 s (lamps are read at steps).
    assert!((a[1].first_over.unwrap() - 0.84).abs() < 1e-9);
    assert!((a[0].first_over.unwrap() - 1.67).abs() < 1e-9);
}

#[test]
fn clip_holds_amplifiers_at_exactly_the_overload_level() {
    let (r, _) = simulate(RAMPS, Some(Overload::Clip));
    let (x, s) = (col(&r, "x"), col(&r, "s"));
    let t = &r.trace.time;
    for i in 0..t.len() {
        let want_x = (60.0 * t[i]).min(100.0);
        assert!(
            (x[i] - want_x).abs() < 1e-9,
            "t {}: {} vs {want_x}",
            t[i],
            x[i]
        );
        // The summer sees the clipped integrator: −2·A01, clipped at −100.
        let want_s = (-2.0 * want_x).max(-100.0);
        assert!(
            (s[i] - want_s).abs() < 1e-9,
            "t {}: {} vs {want_s}",
            t[i],
            s[i]
        );
    }
    assert_eq!(*x.last().unwrap(), 100.0);
    assert_eq!(*s.last().unwrap(), -100.0);
    // The lamps light while the amplifiers sit on the limit (read at steps).
    let a = &r.report.amps;
    assert!((a[1].first_over.unwrap() - 0.84).abs() < 1e-9);
    assert!((a[0].first_over.unwrap() - 1.67).abs() < 1e-9);
    assert_eq!((a[0].peak, a[1].peak), (100.0, 100.0));
}

#[test]
fn clipped_integrator_comes_off_the_limit_when_the_input_turns() {
    // 60 V/s up to +100 (t = 5/3), held, then from the step at t = 2 the input is
    // −60 + 10·A03 with A03 = 12 V: −60 V/s, so A01(3) = 100 − 60 = 40.
    let src =
        "run time=3 dt=0.01 interval=0.01\npot Q01 0.6000 <- -REF\nstep ST time=2 level=-100\n\
               pot Q02 0.1200 <- ST\nsummer A03 <- Q02\n\
               integrator A01 <- Q01, A03*10\nrecord x <- A01\n";
    let (r, _) = simulate(src, Some(Overload::Clip));
    let x = col(&r, "x");
    assert!(
        (x.last().unwrap() - 40.0).abs() < 1e-9,
        "{}",
        x.last().unwrap()
    );
    // With A03 = 120 V it saturates at 100 V: the integrand is −60 + 100 = 40 V/s, A01(3) = 60.
    let src = src
        .replace("0.1200", "0.6000")
        .replace("A03*10", "Q01, A03");
    let src = src.replace("<- Q01, Q01, A03", "<- Q01, A03");
    let src = src.replace("summer A03 <- Q02", "summer A03 <- Q02, Q02");
    let (r, _) = simulate(&src, Some(Overload::Clip));
    let x = col(&r, "x");
    assert!(
        (x.last().unwrap() - 60.0).abs() < 1e-9,
        "{}",
        x.last().unwrap()
    );
}

#[test]
fn halt_stops_at_the_located_crossing() {
    let (r, c) = simulate(RAMPS, Some(Overload::Halt));
    let Outcome::Halted { monitor, t, value } = r.report.outcome else {
        panic!("{:?}", r.report.outcome)
    };
    assert_eq!(c.amplifiers[monitor], "A02");
    assert!((t - 5.0 / 6.0).abs() < 1e-9, "t = {t}");
    assert!((value + 100.0).abs() < 1e-6, "{value}");
    // The trace is kept up to the halt, and ends there.
    assert!((r.trace.time.last().unwrap() - 5.0 / 6.0).abs() < 1e-9);
    assert!(r.trace.time.len() > 80);
    let halt = r
        .halt(&c)
        .expect("the halt, for the summary and the CLI's error");
    assert!(
        halt.starts_with("HALT: A02 overloaded (-100 V) at t = 0.8333"),
        "{halt}"
    );
}

#[test]
fn halt_from_the_patch_run_line() {
    let src = RAMPS.replace("run time=2.5", "run overload=halt time=2.5");
    let (r, _) = simulate(&src, None);
    assert!(matches!(r.report.outcome, Outcome::Halted { .. }));
    let (r, _) = simulate(&src, Some(Overload::Warn));
    assert_eq!(r.report.outcome, Outcome::Completed);
}

#[test]
fn unknown_policy_in_the_run_line_is_located() {
    let src = "run overload=stop\nintegrator A01 <- +REF\nrecord x <- A01\n";
    match compile(&SourceFile::new("t.patch", src)) {
        Err(analog::error::Error::Patch { diagnostics, .. }) => {
            let d = &diagnostics[0];
            assert_eq!(d.code, Code::BadValue);
            assert_eq!(&src[d.span.start..d.span.end], "stop");
        }
        _ => panic!("compiled"),
    }
}

use crate::common;

#[test]
fn cli_halt_exits_3_with_the_trace_up_to_the_halt() {
    let dir = tempfile::tempdir().unwrap();
    let patch = common::write(dir.path(), "h.patch", RAMPS);
    let csv = dir.path().join("h.csv");
    let o = common::analog(&[
        "run",
        patch.to_str().unwrap(),
        "--overload",
        "halt",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(common::code(&o), 3, "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("HALT: A02 overloaded (-100 V) at t = 0.8333"),
        "{}",
        common::stderr(&o)
    );
    assert!(common::stdout(&o).contains("HALT: A02"));
    let text = std::fs::read_to_string(&csv).unwrap();
    let last: f64 = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((last - 5.0 / 6.0).abs() < 1e-8, "{last}");
    let o = common::analog(&["run", patch.to_str().unwrap(), "--overload", "clip"]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    assert!(common::stdout(&o).contains("overload policy: clip"));
    let o = common::analog(&["run", patch.to_str().unwrap(), "--overload", "stop"]);
    assert_eq!(common::code(&o), 2);
}

/// The lamps and the clip follow the profile's overload level, not its reference: a machine
/// whose amplifiers run to ±110 V on a ±100 V reference lights A01 (60 V/s) at 110/60 s.
#[test]
fn lamps_and_clipping_use_the_profiles_overload_level() {
    let dir = tempfile::tempdir().unwrap();
    let profile = "name = \"wide\"\ndescription = \"±100 V reference, amplifiers to ±110 V\"\n\
        reference = 100\ngains = [1, 10]\noverload = 110\ntime_scales = [1]\n\
        dfg_segments = 10\n[capacity]\nintegrators = 4\n";
    std::fs::write(dir.path().join("wide.toml"), profile).unwrap();
    let path = dir.path().join("ramp.patch");
    std::fs::write(&path, format!("machine \"wide.toml\"\n{RAMPS}")).unwrap();
    let file = SourceFile::load(&path).unwrap();
    for (policy, top) in [(Overload::Warn, 150.0), (Overload::Clip, 110.0)] {
        let mut c = compile(&file).unwrap_or_else(|e| panic!("{e}"));
        let s = Request {
            overload: Some(policy),
            ..Request::default()
        };
        let r = run(&mut c, &s).unwrap();
        let first = r.report.amps[0].first_over.unwrap();
        // Lamps are read at the steps: the first step past 110/60 = 1.8333 s.
        assert!((first - 1.84).abs() < 1e-9, "{policy:?}: lamp at {first}");
        let x = col(&r, "x");
        assert!(
            (x.last().unwrap() - top).abs() < 1e-9,
            "{policy:?}: {}",
            x.last().unwrap()
        );
    }
}

/// The folded step computes a lamp row only where a bound cannot prove it quiet; its lamps must
/// be exactly those of the plain solver, which computes every amplifier at every step. fig13 at
/// Q15 = 0.5 (k_c = 50) overloads five amplifiers after the 1 g step: the same ones, at the same
/// grid times, for as long, with the same peaks (to the rounding of the two step forms).
#[test]
fn the_folded_lamps_are_the_per_step_lamps() {
    use analog::setup::{PotRange, Setup};
    let file = SourceFile::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/patches/fig13.patch"
    )))
    .unwrap();
    let mut c = compile(&file).unwrap();
    let request = Request {
        pots: vec![("Q15".into(), 0.5)],
        time: Some(10.0),
        dt: Some(1e-4),
        ..Default::default()
    };
    let setup = Setup::new(&c, &request, PotRange::Machine).unwrap();
    setup.apply(&mut c).unwrap();
    let folded_program = c.program.clone();
    assert!(
        folded_program.folds_its_step(),
        "fig13 takes the folded step"
    );
    let plain_program = folded_program.without_kernel();
    let cfg = *setup.config();
    let folded = analog::solver::solve(&folded_program, &cfg, &mut analog::solver::Discard);
    let plain = analog::solver::solve(&plain_program, &cfg, &mut analog::solver::Discard);
    assert_eq!(folded.outcome, Outcome::Completed);
    assert_eq!(folded.steps, plain.steps);
    let lit = plain.amps.iter().filter(|a| a.overloaded()).count();
    assert_eq!(lit, 5, "five lamps light at k_c = 50");
    for (m, (a, b)) in folded.amps.iter().zip(&plain.amps).enumerate() {
        assert!(
            (a.peak - b.peak).abs() <= 1e-11 * b.peak.max(1.0),
            "amp {m}: peak {} vs {}",
            a.peak,
            b.peak
        );
        assert_eq!(a.peak_time, b.peak_time, "amp {m}");
        assert_eq!(a.first_over, b.first_over, "amp {m}");
        assert_eq!(a.time_over, b.time_over, "amp {m}");
    }
}

/// The folded step's stretch (plain grid points taken in a loop of the step, the recorder and
/// the lamps alone) does the general loop's arithmetic: with and without it, every recorded row,
/// the final state and every lamp are the same bits — fig13 at k_c = 50 (five lamps lit, the 1 g
/// step), fig12 driven by its sine at k_c = 0 (the control loop's columns frozen at 0) and at
/// k_c = 23.1, each recorded every step, every 7 steps (the point after the 1 g step at 0.1 s
/// is not recorded) and every 20 steps.
#[test]
fn the_stretch_changes_no_bit() {
    use analog::setup::{PotRange, Setup};
    use analog::solver::{self, Sink};
    struct Rows(Vec<(f64, Vec<f64>)>);
    impl Sink for Rows {
        fn sample(&mut self, t: f64, values: &[f64]) {
            self.0.push((t, values.to_vec()));
        }
    }
    let cases = [
        ("fig13", 0.5, 4.0, 5),
        ("fig12", 0.0, 2.0, 0),
        ("fig12", 0.231, 2.0, 0),
    ];
    for (name, q15, time, lit) in cases {
        let file = SourceFile::load(std::path::Path::new(&format!(
            "{}/patches/{name}.patch",
            env!("CARGO_MANIFEST_DIR")
        )))
        .unwrap();
        let mut c = compile(&file).unwrap();
        let request = Request {
            pots: vec![("Q15".into(), q15)],
            time: Some(time),
            dt: Some(1e-4),
            ..Default::default()
        };
        let setup = Setup::new(&c, &request, PotRange::Machine).unwrap();
        setup.apply(&mut c).unwrap();
        assert!(c.program.folds_its_step(), "{name} takes the folded step");
        for every in [1, 7, 20] {
            let cfg = solver::RunConfig {
                every,
                ..*setup.config()
            };
            let (mut a, mut b) = (Rows(Vec::new()), Rows(Vec::new()));
            let with = solver::solve(&c.program, &cfg, &mut a);
            let without = solver::solve_unstretched(&c.program, &cfg, &mut b);
            let case = format!("{name} Q15 = {q15}, every {every}");
            assert_eq!(with.outcome, Outcome::Completed, "{case}");
            assert_eq!(with.steps, without.steps, "{case}");
            assert_eq!(with.state, without.state, "{case}");
            assert_eq!(with.amps, without.amps, "{case}");
            assert_eq!(
                with.amps.iter().filter(|a| a.overloaded()).count(),
                lit,
                "{case}"
            );
            assert_eq!(a.0.len(), (time / 1e-4 / every as f64).ceil() as usize + 1);
            for (k, (x, y)) in a.0.iter().zip(&b.0).enumerate() {
                assert_eq!(x.0.to_bits(), y.0.to_bits(), "{case}: time of row {k}");
                for (u, v) in x.1.iter().zip(&y.1) {
                    assert_eq!(u.to_bits(), v.to_bits(), "{case}: row {k}");
                }
            }
        }
    }
}
