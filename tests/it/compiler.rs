//! The compiler, one case per error kind: input → error kind and the text under its span.

use analog::code::Code;
use analog::compiler::compile;
use analog::error::Error;
use analog::setup::{PotRange, Request, Setup, SetupError};
use analog::source::SourceFile;

use crate::common;

fn errors(src: &str) -> Vec<(String, String)> {
    match compile(&SourceFile::new("t.patch", src)) {
        Ok(_) => Vec::new(),
        Err(Error::Patch { diagnostics, .. }) => diagnostics
            .iter()
            .filter(|d| d.is_error())
            .map(|d| (d.code.to_string(), src[d.span.range()].to_string()))
            .collect(),
        Err(e) => panic!("{src:?}: unexpected error {e}"),
    }
}

fn hint(src: &str) -> String {
    match compile(&SourceFile::new("t.patch", src)) {
        Err(Error::Patch { diagnostics, .. }) => diagnostics[0].hint.clone().unwrap_or_default(),
        _ => panic!("{src:?} compiled"),
    }
}

const OK: &str = "integrator A01 ic=1 <- A02\nintegrator A02 <- A03\ninverter A03 <- A01\n";

macro_rules! compile_errors {
    ($($name:ident: $src:expr => [$(($code:expr, $under:expr)),*];)*) => {
        $(
            #[test]
            fn $name() {
                let want: Vec<(String, String)> = vec![$(($code.to_string(), $under.to_string())),*];
                assert_eq!(errors($src), want, "input {:?}", $src);
            }
        )*
    };
}

compile_errors! {
    clean: OK => [];
    forward_references_are_fine: "inverter A03 <- A01\nintegrator A02 <- A03\nintegrator A01 ic=1 <- A02\n" => [];
    unknown_name: "integrator A01 <- A17\nintegrator A17 <- A71\n" => [("unknown-name", "A71")];
    unknown_kind: "integrater A01 <- A01\n" => [("unknown-kind", "integrater")];
    unknown_machine: "machine pace231\nintegrator A01 <- A01\n" => [("unknown-machine", "pace231")];
    duplicate_id: "integrator A01 <- A01\nsummer A01 <- A01\n" => [("duplicate", "A01")];
    duplicate_through_aux: "lead A05 tau=1 aux=A06 <- A01\nintegrator A06 <- A05\ninverter A01 <- A05\n" => [("duplicate", "A06")];
    duplicate_channel: "integrator A01 <- A01\nrecord x <- A01\nrecord x <- A01\n" => [("duplicate", "x")];
    bad_amplifier_id: "summer Q01 <- +REF\n" => [("bad-id", "Q01")];
    bad_pot_id: "pot A01 0.5 <- +REF\n" => [("bad-id", "A01")];
    pot_out_of_range: "pot Q15 1.5 <- +REF\ninverter A01 <- Q15\n" => [("out-of-range", "1.5")];
    negative_pot: "pot Q15 -0.1 <- +REF\ninverter A01 <- Q15\n" => [("out-of-range", "-0.1")];
    ic_beyond_reference: "integrator A01 ic=150 <- A01\n" => [("out-of-range", "150")];
    ic_within_reference_of_the_analog_thing: "machine the-analog-thing\nintegrator A01 ic=15 <- A01\n" => [("out-of-range", "15")];
    gain_the_machine_lacks: "integrator A01 <- A01*4\n" => [("bad-gain", "4")];
    gain_on_a_pot: "pot Q01 0.5 <- +REF*10\ninverter A01 <- Q01\n" => [("bad-gain", "10")];
    gain_on_an_inverter: "inverter A01 <- +REF*10\n" => [("bad-gain", "10")];
    missing_setting: "pot Q01 <- +REF\ninverter A01 <- Q01\n" => [("missing-setting", "Q01")];
    missing_input: "integrator A01 ic=1\n" => [("missing-input", "A01")];
    too_many_inputs: "pot Q01 0.5 <- +REF, -REF\ninverter A01 <- Q01\n" => [("too-many-inputs", "-REF")];
    unknown_setting: "integrator A01 init=1 <- A01\n" => [("unknown-setting", "init")];
    bare_value_where_none_taken: "integrator A01 5 <- A01\n" => [("syntax", "5")];
    setting_twice: "sine F01 amplitude=1 amplitude=2 freq=1\ninverter A01 <- F01\n" => [("duplicate", "amplitude")];
    setting_of_the_wrong_type: "sine F01 amplitude=big freq=1\ninverter A01 <- F01\n" => [("bad-value", "big")];
    record_without_source: "integrator A01 <- A01\nrecord x scale=2\n" => [("missing-input", "x")];
    record_unknown_source: "integrator A01 <- A01\nrecord x <- A02\n" => [("unknown-name", "A02")];
    record_zero_scale: "integrator A01 <- A01\nrecord x <- A01 scale=0\n" => [("bad-value", "0")];
    run_setting_unknown: "run tmie=5\nintegrator A01 <- A01\n" => [("unknown-setting", "tmie")];
    run_bad_method: "run method=rk45\nintegrator A01 <- A01\n" => [("bad-value", "rk45")];
    run_negative_dt: "run dt=-1\nintegrator A01 <- A01\n" => [("bad-value", "-1")];
    empty_patch: "# nothing\n" => [("empty-patch", "")];
    singular_algebraic_loop: "integrator A01 ic=90 <- A03\nsummer A02 <- A01, A03\ninverter A03 <- A02\n" => [("algebraic-loop", "summer A02 <- A01, A03")];
    all_errors_collected: "integrator A01 <- A71\nintegrater A02 <- A01\npot Q01 1.5 <- A01\nsummer A03 <- A01*4 $\n" =>
        [("unexpected-char", "$"), ("unknown-kind", "integrater"), ("unknown-name", "A71"), ("out-of-range", "1.5")];
}

#[test]
fn hints_suggest_the_closest_name() {
    assert_eq!(hint("integrator A17 <- A71\n"), "did you mean `A17`?");
    assert_eq!(
        hint("integrater A01 <- A01\n"),
        "did you mean `integrator`?"
    );
    assert_eq!(
        hint("integrator A01 <- A01\nrecord x <- A01 sacle=2\n"),
        "did you mean `scale`?"
    );
    assert!(hint("integrator A01 <- A01*4\n").contains("input gains: 1, 10"));
}

#[test]
fn a_solvable_algebraic_loop_is_solved_exactly_and_reported_with_its_cycle() {
    // x' = −A03 = A02 = −(x + 0.5·A02)  ⇒  x' = −x/1.5, x(1) = 90·e^(−1/1.5).
    let src = "run time=1 dt=1e-3\nintegrator A01 ic=90 <- A03\nsummer A02 <- A01, Q01\npot Q01 0.5 <- A02\ninverter A03 <- A02\nrecord x <- A01\n";
    let mut c = compile(&SourceFile::new("t", src)).unwrap();
    assert_eq!(c.loops.len(), 1);
    assert_eq!(c.loops[0].path, vec!["A02", "Q01", "A02"]);
    let run = common::run(&mut c, &Default::default()).unwrap();
    let x = *run.trace.column("x").unwrap().last().unwrap();
    let exact = 90.0 * (-1.0f64 / 1.5).exp();
    assert!((x - exact).abs() < 1e-9, "{x} vs {exact}");
}

#[test]
fn pot_settings_are_parameters_set_before_the_run() {
    let src = "run time=1 dt=1e-3\nintegrator A01 <- Q01\npot Q01 0.5 <- +REF\nrecord x <- A01\n";
    let mut c = compile(&SourceFile::new("t", src)).unwrap();
    assert_eq!(c.pot("Q01").unwrap().setting, 0.5);
    let s = Request {
        pots: vec![("Q01".into(), 0.25)],
        ..Default::default()
    };
    let run = common::run(&mut c, &s).unwrap();
    // −∫ 0.25·100 V dt over 1 s.
    assert!((run.trace.column("x").unwrap().last().unwrap() + 25.0).abs() < 1e-9);
    let refused = |id: &str, v: f64| {
        let s = Request {
            pots: vec![(id.into(), v)],
            ..Default::default()
        };
        Setup::new(&c, &s, PotRange::Machine).unwrap_err()
    };
    assert_eq!(
        refused("Q02", 0.5),
        SetupError::UnknownPot {
            id: "Q02".into(),
            hint: Some("did you mean `Q01`?".into()),
            known: vec!["Q01".into()],
        }
    );
    for v in [1.5, -0.01] {
        assert_eq!(
            refused("Q01", v),
            SetupError::PotOutOfRange {
                id: "Q01".into(),
                value: v,
                range: PotRange::Machine
            }
        );
    }
}

#[test]
fn a_channel_named_like_a_csv_column_is_refused_where_it_is_named() {
    for name in ["t", "t_problem", "segment", "mode", "rep"] {
        let src = format!("integrator A01 <- +REF\nrecord {name} <- A01\n");
        let e = compile(&SourceFile::new("c.patch", src.as_str())).unwrap_err();
        let Error::Patch { diagnostics, .. } = e else {
            panic!("{name}: {e}")
        };
        assert_eq!(diagnostics.len(), 1, "{name}: {diagnostics:?}");
        let d = &diagnostics[0];
        assert_eq!(d.code, Code::BadId);
        assert_eq!(&src[d.span.range()], name);
        assert!(d.message.contains("column"), "{}", d.message);
    }
    // A name that merely starts like one is fine.
    assert!(compile(&SourceFile::new(
        "c.patch",
        "integrator A01 <- +REF\nrecord time <- A01\n"
    ))
    .is_ok());
}
