//! Values that only make sense together, each refused at the value at fault: an integrator's
//! IC outside its own limits, a negative rms noise amplitude, a `check` key given twice, a
//! negative expected peak, a subcircuit output listed twice.

use analog::compiler::compile;
use analog::error::Error;
use analog::source::SourceFile;

/// The (code, text under the primary span) of every diagnostic of `src`, which must fail.
fn errors(src: &str) -> Vec<(&'static str, String)> {
    match compile(&SourceFile::new("v.patch", src)) {
        Err(Error::Patch { diagnostics, .. }) => diagnostics
            .iter()
            .map(|d| (d.code.as_str(), src[d.span.range()].to_string()))
            .collect(),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("{src:?} compiled"),
    }
}

#[test]
fn an_initial_condition_outside_the_limits_is_refused_at_ic() {
    let want = vec![("bad-limits", "50".to_string())];
    assert_eq!(errors("integrator A06 ic=50 lo=-10 hi=10 <- +REF\n"), want);
    assert_eq!(errors("integrator A06 hi=10 ic=50 <- +REF\n"), want);
    let low = vec![("bad-limits", "-20".to_string())];
    assert_eq!(errors("integrator A06 ic=-20 lo=-10 <- +REF\n"), low);
    // On a limit is inside.
    assert!(compile(&SourceFile::new(
        "v.patch",
        "integrator A06 ic=10 hi=10 <- +REF\n"
    ))
    .is_ok());
}

#[test]
fn a_negative_noise_amplitude_is_out_of_range() {
    assert_eq!(
        errors("noise N01 amplitude=-1 bandwidth=10 seed=1\nsummer A01 <- N01\n"),
        vec![("out-of-range", "-1".to_string())]
    );
}

#[test]
fn a_check_key_given_twice_is_a_duplicate_even_across_lines() {
    let base = "integrator A01 ic=10 <- Q01\npot Q01 0.05 <- -REF\nrecord x <- A01\n";
    assert_eq!(
        errors(&format!("{base}check A01=10\ncheck A01=11\n")),
        vec![("duplicate", "A01".to_string())]
    );
    assert_eq!(
        errors(&format!("{base}check A01.rate=5 A01.rate=5\n")),
        vec![("duplicate", "A01.rate".to_string())]
    );
    assert_eq!(
        errors(&format!("{base}check x.peak=-3\n")),
        vec![("bad-value", "-3".to_string())]
    );
}

#[test]
fn a_subcircuit_output_listed_twice_is_a_duplicate() {
    let src = "subcircuit a <- u -> A1, A1\n  inverter A1 <- u\nend\na Z1 A1=A05 <- +REF\nrecord y <- Z1\n";
    assert_eq!(errors(src), vec![("duplicate", "A1".to_string())]);
}
