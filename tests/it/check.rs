//! `analog check`: the static check against values computed by hand, `check` lines, the
//! inventory against hand counts, every lint on a small broken patch (its code and line) and
//! its absence on the thesis patches, and the exit codes through the real binary.

use crate::common::*;
use analog::check::{check, Report};
use analog::compiler::Options;
use analog::error::Error;
use analog::source::SourceFile;

fn report_of(name: &str, src: &str, pots: &[(&str, f64)]) -> Report {
    let pots: Vec<(String, f64)> = pots.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    match check(&SourceFile::new(name, src), &Options::default(), &pots) {
        Ok(r) => r,
        Err(Error::Patch { diagnostics, .. }) => panic!("{src:?} did not compile: {diagnostics:?}"),
        Err(e) => panic!("{e}"),
    }
}

fn report(src: &str) -> Report {
    report_of("t.patch", src, &[])
}

fn file_report(path: &str, pots: &[(&str, f64)]) -> Report {
    let f = SourceFile::load(std::path::Path::new(path)).unwrap();
    report_of(&f.name, &f.text, pots)
}

/// (code, line) of every finding.
fn findings(r: &Report) -> Vec<(String, usize)> {
    r.findings
        .iter()
        .map(|f| (f.code.to_string(), f.line))
        .collect()
}

fn volts(r: &Report, id: &str) -> f64 {
    r.statics
        .amplifiers
        .iter()
        .find(|a| a.id == id)
        .unwrap_or_else(|| panic!("no amplifier {id}"))
        .volts
}

fn rate(r: &Report, id: &str) -> f64 {
    r.statics
        .amplifiers
        .iter()
        .find(|a| a.id == id)
        .and_then(|a| a.rate)
        .unwrap_or_else(|| panic!("no integrator {id}"))
}

fn used(r: &Report, unit: &str) -> usize {
    r.inventory
        .units
        .iter()
        .find(|u| u.unit == unit)
        .map_or(0, |u| u.used)
}

/// Every output computed by hand (comments): ICs 50 and −20, a step of 5 V at t = 0.
const HAND: &str = "\
integrator A01 ic=50 <- Q01*10
inverter A02 <- A01
pot Q01 0.2000 <- A02
summer A03 <- A01, Q02*10
pot Q02 0.0300 <- +REF
integrator A04 ic=-20 <- A03, S01
step S01 time=0 level=5
record y <- A03 scale=0.5 unit=m
record z <- A04 scale=2 unit=in
";
// A02 = −50; Q01 = 0.2·(−50) = −10; A01' = −(10·(−10)) = +100 V/s;
// Q02 = 0.03·100 = 3; A03 = −(50 + 10·3) = −80; A04' = −(−80 + 5) = +75 V/s;
// y = 0.5·(−80) = −40 m; z = 2·(−20) = −40 in.

#[test]
fn static_check_matches_hand_computed_values() {
    let r = report(HAND);
    assert_eq!(volts(&r, "A01"), 50.0);
    assert_eq!(rate(&r, "A01"), 100.0);
    assert_eq!(volts(&r, "A02"), -50.0);
    assert!((volts(&r, "A03") + 80.0).abs() < 1e-12);
    assert_eq!(volts(&r, "A04"), -20.0);
    assert!((rate(&r, "A04") - 75.0).abs() < 1e-12);
    let q01 = r.statics.pots.iter().find(|p| p.id == "Q01").unwrap();
    assert_eq!((q01.setting, q01.volts), (0.2, -10.0));
    let y = r.statics.channels.iter().find(|c| c.name == "y").unwrap();
    assert!((y.value + 40.0).abs() < 1e-12 && y.unit == "m" && y.source == "A03");
    let a04 = r.statics.amplifiers.iter().find(|a| a.id == "A04").unwrap();
    assert_eq!(a04.recorded[0].channel, "z");
    assert_eq!(a04.recorded[0].value, -40.0);
    // Summers and inverters have no input rate.
    assert!(r
        .statics
        .amplifiers
        .iter()
        .find(|a| a.id == "A03")
        .unwrap()
        .rate
        .is_none());
    assert_eq!(findings(&r), vec![]);
}

#[test]
fn fig13_at_ic_is_all_zero_and_q08_drives_only_a08() {
    // All ICs are 0 and the step comes at 0.1 s: every amplifier is 0 V, every rate 0 V/s.
    let r = file_report("patches/fig13.patch", &[]);
    assert_eq!(r.statics.amplifiers.len(), 14);
    for a in &r.statics.amplifiers {
        assert_eq!(a.volts, 0.0, "{}", a.id);
        assert_eq!(a.rate.unwrap_or(0.0), 0.0, "{}", a.id);
    }
    // Q08 = 0.5 from −REF into A08 at gain 1: A08' = −(0.5·(−100)) = +50 V/s; A08 is still 0 V,
    // so nothing else moves yet.
    let r = file_report("patches/fig13.patch", &[("Q08", 0.5)]);
    assert_eq!(rate(&r, "A08"), 50.0);
    for a in r.statics.amplifiers.iter().filter(|a| a.id != "A08") {
        assert_eq!((a.volts, a.rate.unwrap_or(0.0)), (0.0, 0.0), "{}", a.id);
    }
    // With Q08 set, its dead-input warning is gone.
    assert_eq!(findings(&r), vec![]);
}

#[test]
fn check_lines_match_and_mismatch() {
    let ok = format!("{HAND}check A03=-80 A01.rate=100 A04.rate=75 Q01=-10\ncheck A02=-50\n");
    let r = report(&ok);
    assert_eq!(r.statics.expects.len(), 5);
    assert!(r.statics.expects.iter().all(|e| e.ok));
    assert_eq!(r.errors, 0);

    let bad = format!("{HAND}check A03=-79 A01.rate=100\n");
    let r = report(&bad);
    assert_eq!(findings(&r), vec![("check-mismatch".into(), 10)]);
    let f = &r.findings[0];
    assert_eq!(f.column, 7, "points at `A03=-79`");
    assert!(f.message.contains("A03 is -80"), "{}", f.message);
    // Within a tolerance of 1.5 V the same value passes.
    let r = report(&format!("{HAND}check A03=-79 tol=1.5\n"));
    assert_eq!(r.errors, 0);
    assert_eq!(r.statics.expects[0].tol, 1.5);
    // Default tolerance 0.01 V: 0.005 off passes, 0.02 off fails.
    assert_eq!(report(&format!("{HAND}check A02=-50.005\n")).errors, 0);
    assert_eq!(report(&format!("{HAND}check A02=-50.02\n")).errors, 1);
}

fn compile_errors(src: &str) -> Vec<(String, String)> {
    match check(&SourceFile::new("t.patch", src), &Options::default(), &[]) {
        Err(Error::Patch { diagnostics, .. }) => diagnostics
            .iter()
            .filter(|d| d.is_error())
            .map(|d| (d.code.to_string(), src[d.span.range()].to_string()))
            .collect(),
        Ok(_) => panic!("{src:?} compiled"),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn unknown_names_in_check_lines_are_located_errors() {
    let src = format!("{HAND}check A05=0 A01.rate=1 A03.rate=0 y.peak=x\n");
    let errs = compile_errors(&src);
    assert_eq!(
        errs,
        vec![
            ("unknown-name".into(), "A05".into()),
            ("bad-value".into(), "A03.rate".into()),
            ("bad-value".into(), "x".into()),
        ]
    );
    let lead = "integrator A01 ic=1 <- -REF\nlead A02 tau=1 aux=A03 <- A01\nrecord x <- A02\ncheck A03=0\n";
    assert_eq!(
        compile_errors(lead),
        vec![("unknown-name".into(), "A03".into())]
    );
    let d = match check(
        &SourceFile::new("t.patch", format!("{HAND}check A0l=0\n")),
        &Options::default(),
        &[],
    ) {
        Err(Error::Patch { diagnostics, .. }) => diagnostics,
        _ => panic!(),
    };
    assert_eq!(d[0].hint.as_deref(), Some("did you mean `A01`?"));
}

#[test]
fn inventory_counts_the_thesis_patches() {
    // Counted by hand from the patch files; the lead network is a summer and an integrator.
    let r = file_report("patches/fig13.patch", &[]);
    let got: Vec<usize> = ["integrators", "summers", "inverters", "pots"]
        .iter()
        .map(|u| used(&r, u))
        .collect();
    assert_eq!(got, vec![6, 5, 3, 10]);
    let pool = r.inventory.pool.as_ref().unwrap();
    assert_eq!((pool.used, pool.capacity, pool.over), (14, 60, false));
    assert_eq!(
        r.inventory.amplifiers.join(" "),
        "A05 A06 A07 A08 A13 A14 A15 A16 A17 A18 A19 A20 A21 A22"
    );
    assert_eq!(
        r.inventory.pots.join(" "),
        "Q06 Q08 Q09 Q13 Q14 Q15 Q17 Q18 Q22 Q23"
    );
    let r = file_report("patches/fig17.patch", &[]);
    let got: Vec<usize> = ["integrators", "summers", "inverters", "pots"]
        .iter()
        .map(|u| used(&r, u))
        .collect();
    assert_eq!(got, vec![7, 7, 4, 13]);
    // The others against a count of their lines by keyword, done here on the text.
    for path in [
        "patches/fig12.patch",
        "patches/mode1.patch",
        "patches/examples/oscillator.patch",
    ] {
        let text = std::fs::read_to_string(path).unwrap();
        let n = |kw: &str| {
            text.lines()
                .filter(|l| l.split_whitespace().next() == Some(kw))
                .count()
        };
        let r = file_report(path, &[]);
        assert_eq!(
            used(&r, "integrators"),
            n("integrator") + n("lead"),
            "{path}"
        );
        assert_eq!(used(&r, "summers"), n("summer") + n("lead"), "{path}");
        assert_eq!(used(&r, "inverters"), n("inverter"), "{path}");
        assert_eq!(used(&r, "pots"), n("pot"), "{path}");
    }
}

#[test]
fn six_integrators_overflow_the_analog_thing() {
    let mut src = String::from("machine the-analog-thing\n");
    for i in 1..=6 {
        src.push_str(&format!(
            "integrator A0{i} ic=1 <- -REF\nrecord x{i} <- A0{i}\n"
        ));
    }
    let r = report(&src);
    assert_eq!(
        findings(&r),
        vec![("over-capacity".into(), 12)],
        "the 6th integrator's line"
    );
    assert_eq!(
        r.findings[0].message,
        "this patch needs 6 integrators; the-analog-thing has 5"
    );
    let row = r
        .inventory
        .units
        .iter()
        .find(|u| u.unit == "integrators")
        .unwrap();
    assert_eq!((row.used, row.capacity, row.over), (6, Some(5), true));
    // Five fit.
    let five: String = src.lines().take(11).map(|l| format!("{l}\n")).collect();
    assert_eq!(report(&five).errors, 0);
    // A lead is a summer and an integrator: four integrators and a lead also need six... of
    // amplifiers, but five integrators, which fit.
    let lead = "machine the-analog-thing\nintegrator A01 <- -REF\nintegrator A02 <- -REF\nintegrator A03 <- -REF\nintegrator A04 <- -REF\nlead A05 tau=1 aux=A06 <- A01, A02, A03, A04\nrecord y <- A05\n";
    let r = report(lead);
    assert_eq!((used(&r, "integrators"), used(&r, "summers")), (5, 1));
    assert_eq!(r.errors, 0);
}

#[test]
fn a_pool_overflow_is_an_error_at_the_first_amplifier_past_it() {
    let mut src = String::from("integrator A01 ic=1 <- -REF\n");
    for i in 2..=61 {
        src.push_str(&format!("inverter A{i:02} <- A{:02}\n", i - 1));
    }
    src.push_str("record y <- A61\n");
    let r = report(&src);
    assert_eq!(findings(&r), vec![("over-capacity".into(), 61)]);
    assert!(
        r.findings[0].message.contains("needs 61 amplifiers"),
        "{}",
        r.findings[0].message
    );
}

/// Each lint: a small broken patch, the code and the line it points at, and nothing else.
#[test]
fn each_lint_fires_where_it_should() {
    let cases: &[(&str, &[(&str, usize)])] = &[
        // unused: A03 feeds nothing and is not recorded.
        ("integrator A01 ic=1 <- -REF\ninverter A03 <- A01\nrecord x <- A01\n", &[("unused", 2)]),
        // ... and one whose output feeds only its own input.
        ("integrator A01 ic=1 <- -REF\nrecord x <- A01\nintegrator A02 ic=1 <- A02, A01\n", &[("unused", 3)]),
        // dead-input: A02's only input is Q01 at 0 (no separate pot-zero for the same cause).
        ("pot Q01 0 <- +REF\nintegrator A02 <- Q01\nrecord x <- A02\n", &[("dead-input", 2)]),
        // ... also through a second pot, and not again downstream (A03 follows dead A02).
        ("pot Q01 0 <- +REF\npot Q02 0.5 <- Q01\nsummer A02 <- Q02\ninverter A03 <- A02\nrecord x <- A03\n", &[("dead-input", 3)]),
        // pot-zero: one of two inputs of A02 is dead.
        ("pot Q01 0 <- +REF\nsummer A02 <- Q01, A03\nintegrator A03 ic=1 <- A02\nrecord x <- A03\n", &[("pot-zero", 1)]),
        // pot-one: a pot passing its input unchanged.
        ("integrator A01 ic=1 <- Q01\npot Q01 1 <- A02\ninverter A02 <- A01\nrecord x <- A01\n", &[("pot-one", 2)]),
        // bad-gain: a gain the 231R lacks; the report goes on.
        ("integrator A01 ic=1 <- A02*4\ninverter A02 <- A01\nrecord x <- A01\n", &[("bad-gain", 1)]),
        // unknown-name: a recorder channel with no such source.
        ("integrator A01 ic=1 <- -REF\nrecord x <- A01\nrecord y <- A10\n", &[("unknown-name", 3)]),
        // algebraic-loop: A01 -> A02 -> Q01 -> A01, no integrator.
        ("summer A01 <- Q01, S01\ninverter A02 <- A01\npot Q01 0.5 <- A02\nstep S01 level=1\nrecord x <- A01\n", &[("algebraic-loop", 1)]),
        // scale-range: 50 m at 0.1 m/V is 500 V.
        ("integrator A01 ic=1 <- -REF\nrecord x <- A01 scale=0.1 unit=m\ncheck x.peak=50\n", &[("scale-range", 3)]),
        // static-overload: A02 = −10·50 = −500 V at IC.
        ("integrator A01 ic=50 <- -REF\nsummer A02 <- A01*10\nrecord x <- A02\n", &[("static-overload", 2)]),
        // ic-at-reference.
        ("integrator A01 ic=-100 <- Q01\npot Q01 0.1 <- +REF\nrecord x <- A01\n", &[("ic-at-reference", 1)]),
    ];
    for (src, want) in cases {
        let want: Vec<(String, usize)> = want.iter().map(|(c, l)| (c.to_string(), *l)).collect();
        assert_eq!(findings(&report(src)), want, "{src}");
    }
}

#[test]
fn lints_stay_quiet_where_they_should() {
    for src in [
        // A stated peak that fits: 5 m at 0.1 m/V is 50 V.
        "integrator A01 ic=1 <- -REF\nrecord x <- A01 scale=0.1 unit=m\ncheck x.peak=5\n",
        // An integrator at 0 V fed by a live pot is not dead; a pot at 0.9999 is not "1".
        "pot Q01 0.9999 <- +REF\nintegrator A02 <- Q01\nrecord x <- A02\n",
        // An ic just inside the reference, and a loop through an integrator.
        "integrator A01 ic=99.99 <- A02\ninverter A02 <- A01\nrecord x <- A01\n",
    ] {
        assert_eq!(findings(&report(src)), vec![], "{src}");
    }
}

#[test]
fn recoverable_errors_still_give_the_report() {
    // Gain 4 is kept as patched: A01' = −(4·A02) = −4·(−1) = +4 V/s.
    let r = report(
        "integrator A01 ic=1 <- A02*4\ninverter A02 <- A01\nrecord x <- A01\nrecord y <- A2\n",
    );
    assert_eq!(
        findings(&r),
        vec![("bad-gain".into(), 1), ("unknown-name".into(), 4)]
    );
    assert_eq!(rate(&r, "A01"), 4.0);
    assert_eq!(r.findings[1].hint.as_deref(), Some("did you mean `A02`?"));
    assert_eq!(
        r.statics.channels.len(),
        1,
        "the channel with no source is dropped"
    );
}

#[test]
fn the_thesis_patches_are_clean() {
    // fig12: its lead network passes the payload acceleration straight through (τs/(τs+1)
    // has a direct path), so the loop A22 → lead → actuator → A22 has no integrator in it:
    // a real algebraic loop, reported. fig13: Q08 (the optional steady acceleration) is 0,
    // so integrator A08 has only a dead input — on purpose, and said so.
    let want: &[(&str, &[(&str, usize)])] = &[
        ("patches/fig12.patch", &[("algebraic-loop", 83)]),
        ("patches/fig13.patch", &[("dead-input", 111)]),
        ("patches/fig17.patch", &[]),
        ("patches/mode1.patch", &[]),
        ("patches/examples/oscillator.patch", &[]),
        // The nonlinear examples: a comparator that only drives switches (`control=`) is
        // used, and a limiter at IC reads its limited value, not the unlimited sum.
        ("patches/examples/bouncing_ball.patch", &[]),
        ("patches/examples/vanderpol.patch", &[]),
        ("patches/examples/lorenz.patch", &[]),
        ("patches/examples/pendulum.patch", &[]),
        ("patches/examples/oscilloscope.patch", &[]),
    ];
    for (path, codes) in want {
        let r = file_report(path, &[]);
        let codes: Vec<(String, usize)> = codes.iter().map(|(c, l)| (c.to_string(), *l)).collect();
        assert_eq!(findings(&r), codes, "{path}");
        assert_eq!(r.errors, 0, "{path}");
    }
}

#[test]
fn exit_codes_through_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let clean = write(
        dir.path(),
        "c.patch",
        "integrator A01 ic=1 <- -REF\nrecord x <- A01\n",
    );
    let warn = write(
        dir.path(),
        "w.patch",
        "integrator A01 ic=1 <- -REF\ninverter A02 <- A01\nrecord x <- A01\n",
    );
    let err = write(
        dir.path(),
        "e.patch",
        "integrator A01 ic=1 <- -REF\nrecord x <- A01\ncheck A01=2\n",
    );
    let fatal = write(dir.path(), "f.patch", "integrator A01 ic=1 <- A07\n");
    let p = |x: &std::path::PathBuf| x.to_str().unwrap().to_string();
    let o = analog(&["check", &p(&clean)]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
    assert!(
        stdout(&o).contains("ok: 0 error(s), 0 warning(s)"),
        "{}",
        stdout(&o)
    );
    let o = analog(&["check", &p(&warn)]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("warning[unused]"), "{}", stdout(&o));
    let o = analog(&["check", &p(&err)]);
    assert_eq!(code(&o), 1);
    assert!(
        stdout(&o).contains("error[check-mismatch]"),
        "{}",
        stdout(&o)
    );
    assert!(stdout(&o).contains("FAIL  A01"), "{}", stdout(&o));
    let o = analog(&["check", &p(&fatal)]);
    assert_eq!(code(&o), 1);
    assert!(stdout(&o).contains("error[unknown-name]"), "{}", stdout(&o));
    let o = analog(&["check", "no/such.patch"]);
    assert_eq!(code(&o), 2);
    let o = analog(&["check", "--machine", "pace231", &p(&clean)]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("did you mean `pace231r`?"),
        "{}",
        stderr(&o)
    );
    // On The Analog Thing an IC of 1 V is fine, its 6th integrator is not.
    let o = analog(&["check", "--machine", "the-analog-thing", &p(&clean)]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
}

#[test]
fn json_report() {
    let o = analog(&["check", "patches/fig13.patch", "--json"]);
    assert_eq!(code(&o), 0);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["compiled"], true);
    assert_eq!(v["machine"]["name"], "pace231r");
    assert_eq!(v["machine"]["reference"], 100.0);
    assert_eq!(v["errors"], 0);
    assert_eq!(v["warnings"], 1);
    assert_eq!(v["findings"][0]["code"], "dead-input");
    assert_eq!(v["findings"][0]["line"], 111);
    assert_eq!(v["static"]["amplifiers"].as_array().unwrap().len(), 14);
    assert_eq!(v["static"]["amplifiers"][0]["id"], "A05");
    assert_eq!(v["static"]["amplifiers"][0]["rate"], 0.0);
    let integrators = v["inventory"]["units"]
        .as_array()
        .unwrap()
        .iter()
        .find(|u| u["unit"] == "integrators")
        .unwrap()
        .clone();
    assert_eq!(integrators["used"], 6);
    assert_eq!(integrators["capacity"], 20);
    let dir = tempfile::tempdir().unwrap();
    let fatal = write(dir.path(), "f.patch", "integrator A01 ic=1 <- A07\n");
    let o = analog(&["check", fatal.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 1);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["compiled"], false);
    assert_eq!(v["findings"][0]["code"], "unknown-name");
    assert_eq!(v["findings"][0]["column"], 24);
}

#[test]
fn timing_that_run_would_refuse_is_a_located_error() {
    let src = "run dt=1e-3\nmodes ic=0.1 op=0.0005\nintegrator A01 ic=10 <- Q01\n\
               pot Q01 0.05 <- -REF\nrecord x <- A01\n";
    let r = report(src);
    assert_eq!(findings(&r), vec![("bad-timing".to_string(), 1)]);
    assert_eq!(r.errors, 1);
    // Fine once the step fits the OP segment.
    let ok = report(&src.replace("dt=1e-3", "dt=1e-4"));
    assert_eq!(findings(&ok), vec![]);
}

#[test]
fn a_recorded_integrators_input_is_shown_in_physical_units_per_problem_second() {
    // The bouncing ball at rest at 1 m: its velocity channel (0.05 m/s per volt) falls at
    // g = 9.81 m/s², through an integrator at k0 = 10; the height does not move yet.
    let r = file_report("patches/examples/bouncing_ball.patch", &[]);
    let rate = |id: &str| {
        let a = r.statics.amplifiers.iter().find(|a| a.id == id).unwrap();
        a.recorded[0].rate.unwrap()
    };
    assert!((rate("A02") + 9.81).abs() < 1e-12, "{}", rate("A02"));
    assert_eq!(rate("A01"), 0.0);
    // Under a global time scale of 10 the same input is per tenth of a machine second.
    let src = "run timescale=10\nintegrator A01 ic=10 <- Q01\npot Q01 0.05 <- -REF\nrecord x <- A01 scale=2 unit=m\n";
    let r = report(src);
    let a = &r.statics.amplifiers[0];
    // 5 V/s per problem second, 50 V/s per machine second; x = 2 m/V.
    assert!((a.rate.unwrap() - 50.0).abs() < 1e-12);
    assert!((a.recorded[0].rate.unwrap() - 10.0).abs() < 1e-12);
}

#[test]
fn the_static_check_lists_the_panel_by_letter_then_number() {
    let src = "integrator A05 <- M02\nmultiplier M02 <- A05, A05\nmultiplier M01 <- A05, A10\n\
               summer A10 <- A05\nrecord x <- A05\nrecord y <- M01\n";
    let r = report(src);
    let ids: Vec<&str> = r.statics.amplifiers.iter().map(|a| a.id.as_str()).collect();
    assert_eq!(ids, ["A05", "A10", "M01", "M02"]);
}
