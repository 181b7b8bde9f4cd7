//! Pots set to the machine's digits: written, computed and requested settings rounded, a
//! written literal with more digits warned, `--exact-pots` keeping every digit, the summary
//! showing both, and a run at the rounded setting against its closed form.

use crate::common::{analog, code, run, stderr, stdout, write};
use analog::compiler::{compile_with, Compiled, Options};
use analog::error::Error;
use analog::machine::{self, THE_ANALOG_THING};
use analog::setup::Request;
use analog::source::SourceFile;

const PATCH: &str = "param K = 0.31226\nrun time=1 dt=0.01 method=euler\n\
                     integrator A01 \"x\" ic=0 <- Q01\npot Q01 \"rate\" 0.31226 <- +REF\n\
                     pot Q02 \"computed\" K*1 <- A01\npot Q03 \"plain\" 0.5 <- A01\nrecord x <- A01\n";

fn build(exact: bool, machine: Option<machine::Machine>) -> Compiled {
    let opts = Options {
        exact_pots: exact,
        machine,
        ..Options::default()
    };
    match compile_with(&SourceFile::new("t.patch", PATCH), &opts) {
        Ok(c) => c,
        Err(Error::Patch { diagnostics, .. }) => panic!("{diagnostics:?}"),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn settings_are_set_to_the_dials_digits() {
    let c = build(false, None);
    let pot = |id: &str| c.pot(id).unwrap().clone();
    // The double of the four-digit literal, bit for bit.
    assert_eq!(pot("Q01").setting.to_bits(), 0.3123f64.to_bits());
    assert_eq!(pot("Q01").asked, Some(0.31226));
    assert_eq!(pot("Q02").setting.to_bits(), 0.3123f64.to_bits());
    assert_eq!(pot("Q03").setting, 0.5);
    assert_eq!(pot("Q03").asked, None);
    // The written literal is warned, where it is written; the computed one is not.
    let w: Vec<String> = c
        .warnings
        .iter()
        .map(|d| {
            let (l, col) = c.files.line_col(d.span);
            format!("{l}:{col} {}: {}", d.code, d.message)
        })
        .collect();
    assert_eq!(
        w,
        vec![
            "4:16 pot-digits: pot Q01 is set to 0.3123: a pace231r pot holds 4 digits, not 0.31226"
        ]
    );
    assert_eq!(
        c.warnings[0].hint.as_deref(),
        Some("--exact-pots keeps every digit")
    );
    // The Analog Thing's dials hold three.
    let t = build(false, Some(THE_ANALOG_THING));
    assert_eq!(t.pot("Q01").unwrap().setting.to_bits(), 0.312f64.to_bits());
    // Exact: every digit, no warning.
    let e = build(true, None);
    assert_eq!(e.pot("Q01").unwrap().setting, 0.31226);
    assert_eq!(e.pot("Q02").unwrap().setting, 0.31226);
    assert!(e.warnings.is_empty(), "{:?}", e.warnings);
}

#[test]
fn a_run_uses_the_rounded_setting() {
    // Euler integrates the ramp exactly: x(t) = −100·Q01·t.
    for (exact, q) in [(false, 0.3123), (true, 0.31226)] {
        let mut c = build(exact, None);
        let r = run(&mut c, &Request::default()).unwrap();
        let x = r.trace.column("x").unwrap();
        let last = *x.last().unwrap();
        assert!((last - -100.0 * q).abs() < 1e-9, "{exact}: {last}");
    }
    // A requested setting is rounded too, and the run says what was asked.
    let mut c = build(false, None);
    let request = Request {
        pots: vec![("Q01".into(), 0.123456)],
        ..Request::default()
    };
    let r = run(&mut c, &request).unwrap();
    let last = *r.trace.column("x").unwrap().last().unwrap();
    assert!((last - -12.35).abs() < 1e-9, "{last}");
    assert!(r.asked.contains(&("Q01".to_string(), 0.123456)));
    assert!(r.pots.contains(&("Q01".to_string(), 0.1235)));
}

#[test]
fn the_summary_shows_the_setting_used_and_the_one_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "r.patch", PATCH);
    let p = p.to_str().unwrap();
    let o = analog(&["run", p, "--pot", "Q03=0.123456"]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    assert!(
        out.contains("  Q01    0.3123  rate (asked 0.31226)\n"),
        "{out}"
    );
    assert!(
        out.contains("  Q02    0.3123  computed (asked 0.31226)\n"),
        "{out}"
    );
    assert!(
        out.contains("  Q03    0.1235  plain (asked 0.123456)\n"),
        "{out}"
    );
    assert!(stderr(&o).contains("warning[pot-digits]"), "{}", stderr(&o));
    let o = analog(&["run", p, "--pot", "Q03=0.123456", "--exact-pots"]);
    let out = stdout(&o);
    assert!(out.contains("  Q01    0.31226  rate\n"), "{out}");
    assert!(out.contains("  Q03    0.123456  plain\n"), "{out}");
    assert!(!stderr(&o).contains("pot-digits"), "{}", stderr(&o));
    // A parameter's computed setting is rounded the same way.
    let o = analog(&["run", p, "--param", "K=0.45678"]);
    assert!(stdout(&o).contains("  Q02    0.4568  computed (asked 0.45678)\n"));
}

#[test]
fn roots_draws_its_locus_at_dial_settings() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("l.csv");
    let settings = |extra: &[&str]| -> Vec<String> {
        let mut args = vec![
            "roots",
            "patches/fig13.patch",
            "--pot",
            "Q15=0.00004,0.00006",
            "--csv",
            csv.to_str().unwrap(),
            "-q",
        ];
        args.extend(extra);
        let o = analog(&args);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut s: Vec<String> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_string())
            .collect();
        s.dedup();
        s
    };
    assert_eq!(settings(&[]), vec!["0", "0.0001"]);
    assert_eq!(settings(&["--exact-pots"]), vec!["0.00004", "0.00006"]);
}

#[test]
fn a_profile_gives_its_pot_digits() {
    let base = "name = \"m\"\nreference = 10\ngains = [1, 10]\n[capacity]\npots = 4\n";
    let m = machine::parse(&SourceFile::new("m.toml", base)).unwrap();
    assert_eq!(m.pot_digits, 4, "the default");
    let with = base.replace("gains", "pot_digits = 2\ngains");
    let m = machine::parse(&SourceFile::new("m.toml", with.as_str())).unwrap();
    assert_eq!(m.pot_digits, 2);
    assert_eq!(m.dial(0.123), 0.12);
    let bad = base.replace("gains", "pot_digits = 0\ngains");
    let e = machine::parse(&SourceFile::new("m.toml", bad.as_str())).unwrap_err();
    assert_eq!(
        e.to_string(),
        "m.toml:3:14: `pot_digits` must be a whole number from 1 to 9, not 0"
    );
    assert_eq!(machine::PACE_231R.pot_digits, 4);
    assert_eq!(THE_ANALOG_THING.pot_digits, 3);
}
