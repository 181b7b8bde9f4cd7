//! Machine profiles: the built-in machines' documented numbers, profile files (the shipped
//! example, every invalid field with its line and column), the `machine "file"` line and the
//! `--machine` override, and gain 4 accepted only on a machine that offers it.

use crate::common::*;
use analog::check::check;
use analog::code::Code;
use analog::compiler::{compile, compile_with, Options};
use analog::elements::Unit;
use analog::error::Error;
use analog::machine::{self, Machine, ProfileError};
use analog::source::SourceFile;

const GAIN4: &str = "patches/profiles/pace231r-gain4.toml";

#[test]
fn the_analog_thing_has_its_documented_equipment() {
    let m = machine::lookup("the-analog-thing").unwrap();
    assert_eq!((m.reference, m.overload), (10.0, 10.0));
    assert_eq!(m.gains.as_ref(), &[1.0, 10.0]);
    // k0 = 10³ s⁻¹, or 10 s⁻¹ with SLOW: a factor of 100.
    assert_eq!(m.time_scales.as_ref(), &[1.0, 100.0]);
    let counts: Vec<Option<usize>> = [
        Unit::Integrator,
        Unit::Summer,
        Unit::Inverter,
        Unit::Multiplier,
        Unit::Comparator,
        Unit::Pot,
        Unit::FunctionGenerator,
    ]
    .iter()
    .map(|&u| m.capacity(u))
    .collect();
    assert_eq!(
        counts,
        vec![Some(5), Some(4), Some(4), Some(2), Some(2), Some(8), None]
    );
    assert_eq!(m.amplifier_pool, None);
    let p = machine::lookup("pace231r").unwrap();
    assert_eq!((p.reference, p.amplifier_pool), (100.0, Some(60)));
    assert_eq!(p.capacity(Unit::Summer), None, "summers come from the pool");
}

fn parse(text: &str) -> Result<Machine, ProfileError> {
    machine::parse(&SourceFile::new("m.toml", text))
}

#[test]
fn the_gain4_profile_is_a_231r_with_gain_4() {
    let m = machine::load(std::path::Path::new(GAIN4)).unwrap();
    let base = &machine::PACE_231R;
    assert_eq!(m.name, "pace231r-gain4");
    assert_eq!(m.gains.as_ref(), &[1.0, 4.0, 10.0]);
    assert_eq!(m.file.as_deref(), Some(GAIN4));
    // Everything else is the built-in 231R.
    assert_eq!(
        (m.reference, m.overload, m.dfg_segments, m.amplifier_pool),
        (
            base.reference,
            base.overload,
            base.dfg_segments,
            base.amplifier_pool
        )
    );
    assert_eq!(m.time_scales, base.time_scales);
    assert_eq!(m.capacity, base.capacity);
}

const MINIMAL: &str = "name = \"m\"\nreference = 10\ngains = [1]\n[capacity]\n";

#[test]
fn every_unit_key_of_the_table_reaches_its_capacity() {
    for (i, info) in analog::elements::UNIT_INFO.iter().enumerate() {
        let text = format!(
            "name = \"m\"\nreference = 10\ngains = [1]\n[capacity]\n{} = {}\n",
            info.key,
            i + 2
        );
        let m = parse(&text).unwrap_or_else(|e| panic!("{}: {e}", info.key));
        assert_eq!(m.capacity(info.unit), Some(i + 2), "{}", info.key);
        assert_eq!(machine::unit_name(info.unit, 1), format!("1 {}", info.one));
    }
    assert_eq!(machine::unit_name(Unit::Switch, 3), "3 switches");
    assert_eq!(machine::unit_name(Unit::Delay, 2), "2 delay units");
}

#[test]
fn defaults_of_a_minimal_profile() {
    let m = parse(MINIMAL).unwrap();
    assert_eq!(m.overload, 10.0, "overload defaults to the reference");
    assert_eq!(m.time_scales.as_ref(), &[1.0]);
    assert_eq!((m.dfg_segments, m.amplifier_pool), (0, None));
    assert_eq!(m.capacity(Unit::Integrator), None);
    assert_eq!(m.description, "");
}

/// Each invalid field: the message names it, the location is the value's line and column.
#[test]
fn every_invalid_field_is_located() {
    let cases: &[(&str, &str, (usize, usize))] = &[
        ("name = \"\"\nreference = 10\ngains = [1]\n[capacity]\n", "`name` must not be empty", (1, 8)),
        ("name = \"m\"\nreference = -10\ngains = [1]\n[capacity]\n", "`reference` must be a positive number of volts, not -10", (2, 13)),
        ("name = \"m\"\nreference = nan\ngains = [1]\n[capacity]\n", "`reference` must be a positive", (2, 13)),
        ("name = \"m\"\nreference = \"ten\"\ngains = [1]\n[capacity]\n", "`reference`: invalid type: string \"ten\", expected a number", (2, 13)),
        ("name = \"m\"\nreference = 10\ngains = [1, 0]\n[capacity]\n", "`gains`: an input gain must be a positive number, not 0", (3, 13)),
        ("name = \"m\"\nreference = 10\ngains = [1, 10, 10]\n[capacity]\n", "the input gain 10 is listed twice", (3, 17)),
        ("name = \"m\"\nreference = 10\ngains = [10]\n[capacity]\n", "`gains` must include 1", (3, 9)),
        ("name = \"m\"\nreference = 10\ngains = [1]\noverload = 9\n[capacity]\n", "`overload` must be a number of volts at or above the reference (10), not 9", (4, 12)),
        ("name = \"m\"\nreference = 10\ngains = [1]\ntime_scales = [10, 100]\n[capacity]\n", "`time_scales` must include 1", (4, 15)),
        ("name = \"m\"\nreference = 10\ngains = [1]\ntime_scales = [1, -1]\n[capacity]\n", "a time scale must be a positive number, not -1", (4, 19)),
        ("name = \"m\"\nreference = 10\ngains = [1]\ndfg_segments = -2\n[capacity]\n", "`dfg_segments` must be a count of 0 or more, not -2", (4, 16)),
        ("name = \"m\"\nreference = 10\ngains = [1]\namplifier_pool = 0\n[capacity]\n", "`amplifier_pool` must be at least 1", (4, 18)),
        ("name = \"m\"\nreference = 10\ngains = [1]\namplifier_pool = 4\n[capacity]\nintegrators = 5\n", "`capacity.integrators` = 5 is more than the amplifier_pool of 4", (6, 15)),
        ("name = \"m\"\nreference = 10\ngains = [1]\n[capacity]\npots = -1\n", "`capacity.pots` must be a count of 0 or more, not -1", (5, 8)),
        ("name = \"m\"\nreference = 10\ngains = [1]\n[capacity]\nintegrators = 2.5\n", "`integrators`: invalid type: floating point `2.5`, expected a whole number", (5, 15)),
        ("name = \"m\"\nreference = 10\ngains = [1]\n[capacity]\nintegrator = 5\n", "unknown field `integrator`", (5, 1)),
        ("name = \"m\"\nrefrence = 10\ngains = [1]\n[capacity]\n", "unknown field `refrence`", (2, 1)),
        ("name = \"m\"\nreference = 10\ngains = [1]\n", "missing field `capacity`", (1, 1)),
        ("name = \"m\"\nreference = 10\ngains = [1\n", "", (3, 11)),
    ];
    for (text, want, at) in cases {
        let e = parse(text).expect_err(text);
        assert!(e.message.contains(want), "{text:?}: {}", e.message);
        assert_eq!(e.at, Some(*at), "{text:?}: {e}");
        assert!(
            e.to_string()
                .starts_with(&format!("m.toml:{}:{}: ", at.0, at.1)),
            "{e}"
        );
    }
    let e = machine::load(std::path::Path::new("no/such.toml")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "no/such.toml: No such file or directory (os error 2)"
    );
}

/// `integrator A01 <- Q01*4` with Q01 = 0.25 from +REF: A01' = −(4·0.25·100) = −100 V/s.
const GAIN4_PATCH: &str = "integrator A01 <- Q01*4\npot Q01 0.2500 <- +REF\nrecord x <- A01\n";

#[test]
fn gain_4_only_on_the_gain4_profile() {
    // The patch's own line, relative to the patch (here patches/).
    let src = format!("machine \"profiles/pace231r-gain4.toml\"\n{GAIN4_PATCH}");
    let f = SourceFile::new("patches/g.patch", src.clone());
    let c = compile(&f).expect("gain 4 on the gain-4 profile");
    assert_eq!(c.graph.machine.name, "pace231r-gain4");
    let r = check(&f, &Options::default(), &[]).unwrap();
    let a01 = r.statics.amplifiers.iter().find(|a| a.id == "A01").unwrap();
    assert_eq!(a01.rate, Some(-100.0));
    assert_eq!(r.errors, 0);
    // The built-in 231R has no gain 4.
    match compile(&SourceFile::new("patches/g.patch", GAIN4_PATCH)) {
        Err(Error::Patch { diagnostics, .. }) => assert_eq!(diagnostics[0].code, Code::BadGain),
        _ => panic!("gain 4 accepted on the 231R"),
    }
    // An override replaces the patch's line: the 231R again refuses gain 4 …
    let on_231r = Options {
        machine: Some(machine::PACE_231R),
        ..Options::default()
    };
    assert!(compile_with(&f, &on_231r).is_err());
    // … and the profile accepts it in a patch that names no machine.
    let on_gain4 = Options {
        machine: Some(machine::load(std::path::Path::new(GAIN4)).unwrap()),
        ..Options::default()
    };
    assert!(compile_with(&SourceFile::new("x.patch", GAIN4_PATCH), &on_gain4).is_ok());
}

#[test]
fn a_bad_profile_in_a_patch_is_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "m.toml",
        "name = \"m\"\nreference = 0\ngains = [1]\n[capacity]\n",
    );
    let p = write(
        dir.path(),
        "p.patch",
        "machine \"m.toml\"\nintegrator A01 <- -REF\n",
    );
    let o = analog(&["run", p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(
        err.contains("error[bad-profile]: machine profile "),
        "{err}"
    );
    assert!(
        err.contains("m.toml:2:13: `reference` must be a positive number of volts, not 0"),
        "{err}"
    );
    assert!(err.contains("p.patch:1:9"), "{err}");
    // A path written as a bare word is a name, with a hint to quote it.
    let p = write(
        dir.path(),
        "q.patch",
        "machine m.toml\nintegrator A01 <- -REF\n",
    );
    let err = stderr(&analog(&["run", p.to_str().unwrap()]));
    assert!(
        err.contains("error[unknown-machine]") && err.contains("machine \"m.toml\""),
        "{err}"
    );
}

#[test]
fn machine_override_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "g.patch", GAIN4_PATCH);
    let p = p.to_str().unwrap();
    // Without the profile: bad gain, exit 2. With it (a file: contains `/`): runs.
    assert_eq!(code(&analog(&["run", p, "--time", "0.1", "--quiet"])), 2);
    let o = analog(&["run", p, "--time", "0.1", "--machine", GAIN4]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("pace231r-gain4"), "{}", stdout(&o));
    // Before the subcommand too (a global option).
    assert_eq!(code(&analog(&["--machine", GAIN4, "check", p])), 0);
    // A built-in name overrides the patch's machine: fig13's 77 V step is out of range on THAT.
    let o = analog(&[
        "run",
        "patches/fig13.patch",
        "--machine",
        "the-analog-thing",
    ]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("out-of-range"), "{}", stderr(&o));
    // Unknown names and unreadable or invalid files are bad input.
    let o = analog(&["run", p, "--machine", "the-analog-thin"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("did you mean `the-analog-thing`?"),
        "{}",
        stderr(&o)
    );
    let o = analog(&["linear", p, "--machine", "nope.toml"]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error: nope.toml: No such file or directory (os error 2)\n"
    );
}

#[test]
fn the_machine_line_takes_a_name_or_a_quoted_file() {
    use analog::parser::{parse, Statement};
    let machine = |line: &str| {
        let (ast, diags) = parse(line);
        assert!(diags.is_empty(), "{line}: {diags:?}");
        match &ast.statements[..] {
            [Statement::Machine { name, file, span }] => (
                name.node.clone(),
                *file,
                line[name.span.range()].to_string(),
                span.start,
            ),
            other => panic!("{other:?}"),
        }
    };
    assert_eq!(
        machine("machine pace231r"),
        ("pace231r".into(), false, "pace231r".into(), 0)
    );
    assert_eq!(
        machine("machine \"profiles/m.toml\"  # a file"),
        (
            "profiles/m.toml".into(),
            true,
            "\"profiles/m.toml\"".into(),
            0
        )
    );
    let (_, diags) = parse("machine 231");
    assert_eq!(diags[0].code, Code::Syntax);
}
