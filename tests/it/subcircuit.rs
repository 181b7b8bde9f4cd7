//! Subcircuits and `include`: expansion (renaming, parameters, nesting, outputs), the include
//! search order, every error with its code and both locations (the definition and the
//! instance), and the standard library `patches/lib/` against closed forms.

use crate::common::run;
use analog::compiler::{compile, Compiled};
use analog::diagnostic::{render, Diagnostic};
use analog::error::Error;
use analog::setup::Request;
use analog::simulate::Run;
use analog::source::{SourceFile, SourceMap};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn build(src: &str) -> Compiled {
    compile(&SourceFile::new("t.patch", src)).unwrap_or_else(|e| match e {
        Error::Patch {
            diagnostics, files, ..
        } => panic!("{}", render(&files, &diagnostics, false)),
        e => panic!("{e}"),
    })
}

fn simulate(src: &str) -> (Compiled, Run) {
    let mut c = build(src);
    let r = run(&mut c, &Request::default()).unwrap();
    (c, r)
}

/// The value of `channel` at every sample from `t0` on, with its time.
fn samples(r: &Run, channel: &str, t0: f64) -> Vec<(f64, f64)> {
    let col = r.trace.column(channel).unwrap();
    r.trace
        .time
        .iter()
        .zip(col)
        .filter(|(t, _)| **t >= t0 - 1e-12)
        .map(|(t, v)| (*t, *v))
        .collect()
}

fn assert_follows(r: &Run, channel: &str, t0: f64, tol: f64, exact: impl Fn(f64) -> f64) {
    let s = samples(r, channel, t0);
    assert!(s.len() > 10, "{channel}: {} samples", s.len());
    for (t, v) in s {
        let want = exact(t);
        assert!(
            (v - want).abs() <= tol,
            "{channel} at t = {t}: {v} vs {want} (tolerance {tol})"
        );
    }
}

/// A diagnostic as a reader sees it: code, the text under the primary span, its file and
/// line, and each label's file, line and message.
#[derive(Debug)]
struct Seen {
    code: &'static str,
    under: String,
    file: String,
    line: usize,
    labels: Vec<(String, usize, String)>,
    hint: String,
}

fn seen(files: &SourceMap, d: &Diagnostic) -> Seen {
    let at = |s: analog::span::Span| (files.name(s.file).to_string(), files.line_col(s).0);
    let (file, line) = at(d.span);
    Seen {
        code: d.code.as_str(),
        under: files.text(d.span.file)[d.span.range()].to_string(),
        file,
        line,
        labels: d
            .labels
            .iter()
            .map(|(s, m)| {
                let (f, l) = at(*s);
                (f, l, m.clone())
            })
            .collect(),
        hint: d.hint.clone().unwrap_or_default(),
    }
}

fn errors_of(file: &SourceFile) -> Vec<Seen> {
    match compile(file) {
        Ok(_) => Vec::new(),
        Err(Error::Patch {
            diagnostics, files, ..
        }) => {
            // Every diagnostic renders, naming its code.
            let text = render(&files, &diagnostics, false);
            for d in &diagnostics {
                assert!(text.contains(d.code.as_str()), "{text}");
            }
            diagnostics
                .iter()
                .filter(|d| d.is_error())
                .map(|d| seen(&files, d))
                .collect()
        }
        Err(e) => panic!("unexpected error {e}"),
    }
}

fn errors(src: &str) -> Vec<Seen> {
    errors_of(&SourceFile::new("t.patch", src))
}

/// The only error of `src`, which must have `code` and lie under `under`.
fn one_error(src: &str, code: &str, under: &str) -> Seen {
    let mut e = errors(src);
    assert_eq!(e.len(), 1, "{src}\n{e:#?}");
    let e = e.remove(0);
    assert_eq!((e.code, e.under.as_str()), (code, under), "{src}\n{e:#?}");
    e
}

const LIB: &str = "<std>/lib/filters.patch";

/// The line of the standard library holding `needle`, in the definition of `def`.
fn lib_line(def: &str, needle: &str) -> usize {
    let text = std::fs::read_to_string(root().join("patches/lib/filters.patch")).unwrap();
    let header = format!("subcircuit {def} ");
    let start = text.lines().position(|l| l.starts_with(&header)).unwrap();
    start
        + text
            .lines()
            .skip(start)
            .position(|l| l.contains(needle))
            .unwrap()
        + 1
}

const DAMP: &str = "subcircuit damp c=0.5 <- u -> A1
  integrator A1 \"damped\" <- P1*10, u
  pot P1 $c <- A1
end
";

// ---------------------------------------------------------------------------------------
// Expansion

#[test]
fn an_instance_becomes_elements_under_their_panel_numbers() {
    let c = build(&format!(
        "{DAMP}step S01 level=10\ndamp D1 A1=A40 P1=Q40 c=0.3 <- S01\nrecord d <- D1\n"
    ));
    let ids: Vec<&str> = c.graph.elements.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["S01", "A40", "Q40"]);
    assert_eq!(c.graph.elements[1].label.as_deref(), Some("D1: damped"));
    let q = c.pot("Q40").unwrap();
    assert_eq!(q.setting, 0.3);
    // The instance name is its first output.
    assert_eq!(c.graph.signal_name(c.graph.channels[0].source), "A40");
    // One file (the patch) and one instance.
    assert_eq!(c.files.len(), 2);
    assert_eq!(c.files.origin(1).unwrap().instance, "D1");
}

#[test]
fn parameters_take_their_defaults() {
    // ẋ = −(10·c·x + u) with c = 0.5 by default: x = −(u/5)(1 − e^(−5t)).
    let (c, r) = simulate(&format!(
        "{DAMP}run time=1 dt=1e-3 interval=0.05\nstep S01 level=10\ndamp D1 A1=A40 P1=Q40 <- S01\nrecord d <- D1\n"
    ));
    assert_eq!(c.pot("Q40").unwrap().setting, 0.5);
    assert_follows(&r, "d", 0.0, 1e-7, |t| -2.0 * (1.0 - (-5.0 * t).exp()));
}

#[test]
fn sources_inside_a_subcircuit_are_named_after_the_instance() {
    let c = build(
        "subcircuit kick -> A1\n  step S1 time=0.5 level=20\n  inverter A1 <- S1\nend\nkick K1 A1=A10\nkick K2 A1=A11 S1=S99\nrecord a <- K1\nrecord b <- K2\n",
    );
    let ids: Vec<&str> = c.graph.elements.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["K1.S1", "A10", "S99", "A11"]);
    let names: Vec<&str> = c.sources.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["K1.S1", "S99"]);
}

#[test]
fn outputs_are_named_instance_dot_output() {
    // second_order's outputs are A2 (y) and A1 (−ẏ/ωn): both recorded, by name.
    let c = build(
        "include \"lib/filters.patch\"\nstep S01 level=10\nsecond_order W A1=A40 A2=A41 A3=A42 P1=Q40 P2=Q41 P3=Q42 P4=Q43 P5=Q44 w=0.5 zeta=0.5 <- S01\nrecord y <- W\nrecord y2 <- W.A2\nrecord v <- W.A1\n",
    );
    let src: Vec<String> = c
        .graph
        .channels
        .iter()
        .map(|ch| c.graph.signal_name(ch.source))
        .collect();
    assert_eq!(src, ["A41", "A41", "A40"]);
}

#[test]
fn nested_instances_rename_through_both_levels() {
    // Two lags in series (tests/patches/include/parts/stages.patch): each inverts, so
    // y = p1·p2/((s + p1)(s + p2))·u; for a step U at t0:
    // y = U·(1 − (p2·e^(−p1·τ) − p1·e^(−p2·τ))/(p2 − p1)), τ = t − t0.
    let path = root().join("tests/patches/include/main.patch");
    let mut c = compile(&SourceFile::load(&path).unwrap()).unwrap();
    let mut ids: Vec<&str> = c.graph.elements.iter().map(|e| e.id.as_str()).collect();
    ids.sort_unstable();
    assert_eq!(ids, ["A50", "A51", "Q50", "Q51", "Q52", "Q53", "S01"]);
    assert_eq!(c.pot("Q50").unwrap().setting, 0.25);
    assert_eq!(c.pot("Q53").unwrap().setting, 0.5);
    let label = c.graph.elements.iter().find(|e| e.id == "A51").unwrap();
    assert_eq!(label.label.as_deref(), Some("T1.G: lag output"));
    let r = run(&mut c, &Request::default()).unwrap();
    let (u, p1, p2) = (40.0, 2.5, 5.0);
    assert_follows(&r, "y", 0.1, 1e-6, |t| {
        let tau = t - 0.1;
        u * (1.0 - (p2 * (-p1 * tau).exp() - p1 * (-p2 * tau).exp()) / (p2 - p1))
    });
}

#[test]
fn a_patch_without_subcircuits_has_one_file() {
    let path = root().join("patches/fig13.patch");
    let c = compile(&SourceFile::load(&path).unwrap()).unwrap();
    assert_eq!(c.files.len(), 1);
    assert!(c.graph.spans.iter().all(|s| s.file == 0));
}

// ---------------------------------------------------------------------------------------
// include

#[test]
fn includes_are_relative_to_the_including_file_and_read_once() {
    // diamond.patch includes stages.patch (which includes common.patch) and common.patch
    // again: `invert` is defined once, not twice.
    let path = root().join("tests/patches/include/diamond.patch");
    let (c, r) = {
        let mut c = compile(&SourceFile::load(&path).unwrap()).unwrap();
        let r = run(&mut c, &Request::default()).unwrap();
        (c, r)
    };
    let names: Vec<&str> = (0..c.files.len() as u32).map(|i| c.files.name(i)).collect();
    assert!(names[1].ends_with("parts/stages.patch"), "{names:?}");
    assert_eq!(names[2], LIB);
    assert!(names[3].ends_with("parts/common.patch"), "{names:?}");
    assert_eq!(names.len(), 5, "{names:?}"); // + the instance I1
    assert_eq!(*r.trace.column("y").unwrap().last().unwrap(), -10.0);
}

#[test]
fn the_standard_library_is_the_fallback_and_matches_the_shipped_file() {
    let c = build("include \"lib/filters.patch\"\nstep S01 level=1\nlag L A1=A01 P1=Q01 P2=Q02 k=0.5 <- S01\n");
    let shipped = std::fs::read_to_string(root().join("patches/lib/filters.patch")).unwrap();
    assert_eq!(c.files.name(1), LIB);
    assert_eq!(c.files.text(1), shipped);
}

#[test]
fn a_missing_include_names_the_places_searched() {
    let e = one_error(
        "include \"lib/filterz.patch\"\nintegrator A01 <- +REF\n",
        "missing-file",
        "\"lib/filterz.patch\"",
    );
    assert!(
        e.hint
            .contains("lib/filterz.patch` in the standard library"),
        "{}",
        e.hint
    );
    assert!(
        e.hint.contains("did you mean `lib/filters.patch`?"),
        "{}",
        e.hint
    );
}

#[test]
fn an_include_cycle_is_located_at_the_include_that_closes_it() {
    let path = root().join("tests/patches/include/cycle_a.patch");
    let e = errors_of(&SourceFile::load(&path).unwrap());
    assert_eq!(e.len(), 1, "{e:#?}");
    assert_eq!(e[0].code, "include-cycle");
    assert!(e[0].file.ends_with("cycle_b.patch"), "{}", e[0].file);
    assert_eq!((e[0].line, e[0].under.as_str()), (2, "\"cycle_a.patch\""));
}

#[test]
fn include_takes_one_file_name() {
    one_error(
        "include \"a.patch\" \"b.patch\"\nintegrator A01 <- +REF\n",
        "syntax",
        "include \"a.patch\" \"b.patch\"",
    );
}

#[test]
fn errors_in_an_included_file_point_into_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.patch"),
        "# a library\nsubcircuit s -> A1\n  summer A1 <- +REF*4\nend\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("main.patch"),
        "include \"bad.patch\"\ns S1 A1=A01\n",
    )
    .unwrap();
    let e = errors_of(&SourceFile::load(&dir.path().join("main.patch")).unwrap());
    assert_eq!(e.len(), 1, "{e:#?}");
    assert_eq!(
        (e[0].code, e[0].under.as_str(), e[0].line),
        ("bad-gain", "4", 3)
    );
    assert!(e[0].file.ends_with("bad.patch"));
    assert_eq!(e[0].labels.len(), 1);
    assert!(e[0].labels[0].0.ends_with("main.patch"));
    assert_eq!(e[0].labels[0].1, 2);
}

// ---------------------------------------------------------------------------------------
// Errors inside instances: the definition and the instance

#[test]
fn an_out_of_range_parameter_points_at_the_definition_and_the_instance() {
    let e = errors(
        "include \"lib/filters.patch\"\nstep S01 level=50\nlag L1 A1=A30 P1=Q30 P2=Q31 k=1.5 <- S01\nrecord y <- L1\n",
    );
    assert_eq!(e.len(), 2, "{e:#?}");
    for (e, needle) in e.iter().zip(["pot P1", "pot P2"]) {
        assert_eq!((e.code, e.under.as_str()), ("out-of-range", "$k"));
        assert_eq!((e.file.as_str(), e.line), (LIB, lib_line("lag", needle)));
        let labels: Vec<(&str, usize, &str)> = e
            .labels
            .iter()
            .map(|(f, l, m)| (f.as_str(), *l, m.as_str()))
            .collect();
        assert_eq!(
            labels,
            [
                ("t.patch", 3, "in instance `L1` of `lag`, instantiated here"),
                ("t.patch", 3, "`k` is given here")
            ]
        );
        assert_eq!(e.labels[1].0, "t.patch");
    }
}

#[test]
fn two_instances_of_one_definition_are_told_apart() {
    // Only the second instance is wrong: one error per pot, both labelled with L2.
    let e = errors(&format!(
        "{DAMP}step S01 level=1\ndamp D1 A1=A40 P1=Q40 c=0.3 <- S01\ndamp D2 A1=A41 P1=Q41 c=-1 <- S01\n"
    ));
    assert_eq!(e.len(), 1, "{e:#?}");
    assert_eq!((e[0].code, e[0].line), ("out-of-range", 3));
    assert_eq!(e[0].labels[0].1, 7);
    assert!(e[0].labels[0].2.contains("`D2`"));
    assert_eq!(
        (e[0].labels[1].1, e[0].labels[1].2.as_str()),
        (7, "`c` is given here")
    );
}

#[test]
fn an_error_in_a_nested_instance_names_every_instance_around_it() {
    let dir = root().join("tests/patches/include");
    let text = std::fs::read_to_string(dir.join("main.patch"))
        .unwrap()
        .replace("k2=0.5", "k2=2");
    let file = SourceFile::new(dir.join("main.patch").display().to_string(), text);
    let e = errors_of(&file);
    assert_eq!(e.len(), 2, "{e:#?}");
    for e in &e {
        assert_eq!((e.code, e.file.as_str()), ("out-of-range", LIB));
        let where_: Vec<(usize, &str)> = e.labels.iter().map(|l| (l.1, l.2.as_str())).collect();
        // Both instance lines, then the parameter through both levels: `k=$k2` in the
        // definition of two_lags, `k2=2` at the instance.
        assert_eq!(
            where_,
            [
                (6, "in instance `T1.G` of `lag`, instantiated here"),
                (6, "in instance `T1` of `two_lags`, instantiated here"),
                (6, "`k` is given here"),
                (6, "`k2` is given here"),
            ]
        );
        for (label, file) in e.labels.iter().zip([
            "parts/stages.patch",
            "main.patch",
            "parts/stages.patch",
            "main.patch",
        ]) {
            assert!(label.0.ends_with(file), "{label:?}");
        }
    }
}

#[test]
fn a_panel_number_used_twice_points_at_both_mappings() {
    let e = one_error(
        &format!(
            "{DAMP}step S01 level=1\ndamp D1 A1=A40 P1=Q40 <- S01\ndamp D2 A1=A40 P1=Q41 <- S01\n"
        ),
        "duplicate",
        "A40",
    );
    assert_eq!(e.line, 7);
    assert_eq!(e.labels[0].1, 6);
    assert_eq!(e.labels[0].2, "first declared here");
}

#[test]
fn a_panel_number_clashing_with_a_plain_element() {
    let e = one_error(
        &format!("{DAMP}integrator A40 <- +REF\ndamp D1 A1=A40 P1=Q40 <- A40\n"),
        "duplicate",
        "A40",
    );
    assert_eq!(e.line, 6);
}

#[test]
fn a_missing_mapping_lists_every_unmapped_unit() {
    let e = one_error(
        "include \"lib/filters.patch\"\nlag L1 A1=A30 k=0.5 <- +REF\n",
        "missing-setting",
        "L1",
    );
    assert!(e.hint.contains("add `P1=P.. P2=P..`"), "{}", e.hint);
}

#[test]
fn a_missing_parameter_points_at_its_declaration_too() {
    let e = one_error(
        "include \"lib/filters.patch\"\nlag L1 A1=A30 P1=Q1 P2=Q2 <- +REF\n",
        "missing-setting",
        "L1",
    );
    assert_eq!(e.labels[0].0, LIB);
    assert_eq!(e.labels[0].1, lib_line("lag", "subcircuit lag"));
    assert_eq!(e.hint, "add `k=...` to the line");
}

#[test]
fn an_unknown_parameter_or_element_is_suggested() {
    let e = one_error(
        "include \"lib/filters.patch\"\nlag L1 A1=A30 P1=Q1 P2=Q2 kk=0.5 <- +REF\n",
        "unknown-setting",
        "kk",
    );
    assert_eq!(e.hint, "did you mean `k`?");
}

#[test]
fn an_unknown_subcircuit_is_suggested() {
    let e = one_error(
        "include \"lib/filters.patch\"\nlga L1 A1=A30 <- +REF\n",
        "unknown-kind",
        "lga",
    );
    assert_eq!(e.hint, "did you mean `lag`?");
}

#[test]
fn port_counts_are_checked() {
    let lag = "include \"lib/filters.patch\"\nlag L1 A1=A30 P1=Q1 P2=Q2 k=0.5";
    one_error(&format!("{lag}\n"), "missing-input", "L1");
    one_error(&format!("{lag} <- +REF, -REF\n"), "too-many-inputs", "-REF");
    one_error(&format!("{lag} <- +REF*10\n"), "bad-gain", "10");
}

#[test]
fn an_instance_takes_no_bare_value_and_maps_to_names() {
    let lag = "include \"lib/filters.patch\"\nlag L1 A1=A30 P2=Q2 k=0.5";
    one_error(&format!("{lag} P1=5 <- +REF\n"), "bad-value", "5");
    one_error(&format!("{lag} P1=Q1 7 <- +REF\n"), "syntax", "7");
    one_error(&format!("{lag} P1=Q1 k=0.1 <- +REF\n"), "duplicate", "k");
    // A panel name of the wrong form is the resolver's bad-id, at the mapping (and, as in
    // any patch, the pot it failed to declare is then unknown where it is used).
    let e = errors(&format!("{lag} P1=A31 <- +REF\n"));
    let got: Vec<(&str, &str, usize)> = e
        .iter()
        .map(|e| (e.code, e.under.as_str(), e.line))
        .collect();
    let cord = lib_line("lag", "integrator A1");
    assert_eq!(got, [("bad-id", "A31", 2), ("unknown-name", "P1", cord)]);
    assert_eq!(e[1].file, LIB);
}

#[test]
fn instance_names_are_unique() {
    let e = one_error(
        &format!("{DAMP}damp D1 A1=A40 P1=Q40 <- +REF\ndamp D1 A1=A41 P1=Q41 <- +REF\n"),
        "duplicate",
        "D1",
    );
    assert_eq!((e.line, e.labels[0].1), (6, 5));
}

#[test]
fn definitions_are_checked_once_whatever_their_instances() {
    // A name outside the definition, an undeclared parameter, an output that is no element.
    let e = errors(
        "integrator A01 <- +REF\nsubcircuit s k <- u -> A1, B\n  summer A1 <- A01, u\n  pot P1 $kk <- A1\nend\n",
    );
    let got: Vec<(&str, &str, usize)> = e
        .iter()
        .map(|e| (e.code, e.under.as_str(), e.line))
        .collect();
    assert_eq!(
        got,
        [
            ("unknown-name", "A01", 3),
            ("unknown-name", "$kk", 4),
            ("unknown-name", "B", 2)
        ]
    );
    assert_eq!(
        e[0].hint,
        "did you mean `A1`? (a subcircuit's lines refer only to its own elements, its ports and +REF / -REF)"
    );
    assert_eq!(e[1].hint, "did you mean `k`?");
}

#[test]
fn duplicate_and_reserved_definition_names() {
    let e = errors(
        "subcircuit s -> A1\n  inverter A1 <- +REF\nend\nsubcircuit s -> A1\n  inverter A1 <- -REF\nend\nsubcircuit lead -> A1\n  inverter A1 <- +REF\nend\ninverter A01 <- +REF\n",
    );
    let got: Vec<(&str, &str, usize)> = e
        .iter()
        .map(|e| (e.code, e.under.as_str(), e.line))
        .collect();
    assert_eq!(got, [("duplicate", "s", 4), ("duplicate", "lead", 7)]);
    assert_eq!(e[0].labels[0].1, 1);
}

#[test]
fn names_inside_a_definition_are_declared_once() {
    one_error(
        "subcircuit s k <- k -> A1\n  inverter A1 <- k\nend\ninverter A01 <- +REF\n",
        "duplicate",
        "k",
    );
}

#[test]
fn recursion_is_an_error_at_the_nested_instance() {
    let e = one_error(
        "subcircuit s <- u -> A1\n  inverter A1 <- u\n  s T A1=A2 <- A1\nend\ns S1 A1=A01 A2=A02 <- +REF\n",
        "subcircuit-recursion",
        "s",
    );
    assert_eq!(e.line, 3);
    assert_eq!(e.labels[0].1, 5);
}

#[test]
fn a_parameter_outside_a_definition_has_no_value() {
    one_error(
        "pot Q01 $k <- +REF\ninverter A01 <- Q01\n",
        "unknown-name",
        "$k",
    );
}

#[test]
fn block_structure_errors() {
    one_error(
        "subcircuit s -> A1\n  inverter A1 <- +REF\n",
        "syntax",
        "subcircuit s -> A1",
    );
    one_error("end\ninverter A01 <- +REF\n", "syntax", "end");
    let e = one_error(
        "subcircuit s -> A1\n  inverter A1 <- +REF\n  record x <- A1\nend\ninverter A01 <- +REF\n",
        "syntax",
        "record x <- A1",
    );
    assert!(e.hint.contains("record y <- L1"), "{}", e.hint);
    // A broken header costs only itself: its body and `end` are not reported again.
    one_error(
        "subcircuit s <- u\n  inverter A1 <- u\nend\ninverter A01 <- +REF\n",
        "syntax",
        "",
    );
}

#[test]
fn the_cli_shows_the_definition_and_the_instance() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_analog"))
        .current_dir(root())
        .args(["run", "tests/patches/include/bad_instance.patch"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    let line = lib_line("lag", "pot P1");
    for want in [
        "error[out-of-range]: `setting` = 1.5 is out of range".to_string(),
        format!("┌─ {LIB}:{line}:"),
        "┌─ tests/patches/include/bad_instance.patch:3:1".to_string(),
        "in instance `L1` of `lag`, instantiated here".to_string(),
        "error: 2 error(s) in tests/patches/include/bad_instance.patch".to_string(),
    ] {
        assert!(err.contains(&want), "missing {want:?} in\n{err}");
    }
}

// ---------------------------------------------------------------------------------------
// The standard library against closed forms

const LAG: &str = "lag L1 A1=A30 P1=Q30 P2=Q31";

#[test]
fn lag_step_response() {
    // A1 = −p/(s + p)·u, p = 10·k: for a step U at t0, A1 = −U·(1 − e^(−p·(t − t0))).
    for k in [0.1, 0.25, 0.8] {
        let (_, r) = simulate(&format!(
            "include \"lib/filters.patch\"\nrun time=2 dt=1e-3 interval=0.01\nstep S01 time=0.1 level=60\n{LAG} k={k} <- S01\nrecord y <- L1\n"
        ));
        let p = 10.0 * k;
        assert_follows(&r, "y", 0.1, 1e-6, |t| {
            -60.0 * (1.0 - (-p * (t - 0.1)).exp())
        });
        assert!(samples(&r, "y", 0.0)[0].1 == 0.0);
    }
}

#[test]
fn lag_sine_steady_state() {
    // u = 50·sin ωt; once the transient e^(−p·t) has died:
    // A1 = −50·p/√(ω² + p²)·sin(ωt − atan(ω/p)), exactly, at every sample.
    let (k, f) = (0.25, 0.6);
    let (p, w) = (10.0 * k, 2.0 * std::f64::consts::PI * f);
    let (_, r) = simulate(&format!(
        "include \"lib/filters.patch\"\nrun time=10 dt=1e-3 interval=0.01\nsine F01 amplitude=50 freq={f}\n{LAG} k={k} <- F01\nrecord y <- L1\n"
    ));
    let gain = p / (w * w + p * p).sqrt();
    assert_follows(&r, "y", 7.0, 1e-6, |t| {
        -50.0 * gain * (w * t - (w / p).atan()).sin()
    });
}

#[test]
fn leadlag_step_response_as_lead_and_as_lag() {
    // A3 = (hf·s + dc·p)/(s + p)·u: for a step U, A3 = U·(dc + (hf − dc)·e^(−p·τ)).
    for (hf, dc) in [(0.9, 0.3), (0.2, 0.7), (0.5, 0.0)] {
        let k = 0.4;
        let (_, r) = simulate(&format!(
            "include \"lib/filters.patch\"\nrun time=1.5 dt=1e-3 interval=0.01\nstep S01 time=0.1 level=-80\nleadlag C1 A1=A10 A2=A11 A3=A12 P1=Q10 P2=Q11 P3=Q12 P4=Q13 k={k} hf={hf} dc={dc} <- S01\nrecord y <- C1\n"
        ));
        let p = 10.0 * k;
        assert_follows(&r, "y", 0.1, 1e-6, |t| {
            -80.0 * (dc + (hf - dc) * (-p * (t - 0.1)).exp())
        });
    }
}

#[test]
fn leadlag_defaults_pass_the_signal_through() {
    // hf = dc = 1 by default: G(s) = 1.
    let (_, r) = simulate(
        "include \"lib/filters.patch\"\nrun time=1 dt=1e-3 interval=0.01\nsine F01 amplitude=70 freq=1.3\nleadlag C1 A1=A10 A2=A11 A3=A12 P1=Q10 P2=Q11 P3=Q12 P4=Q13 k=0.3 <- F01\nrecord y <- C1\n",
    );
    let w = 2.0 * std::f64::consts::PI * 1.3;
    assert_follows(&r, "y", 0.0, 1e-9, |t| 70.0 * (w * t).sin());
}

#[test]
fn second_order_step_response() {
    // y = ωn²/(s² + 2ζωn·s + ωn²)·u, ωn = 10·w; for a step U (ζ < 1, ωd = ωn√(1 − ζ²)):
    // y = U·(1 − e^(−ζωn·τ)·(cos ωd·τ + ζ/√(1 − ζ²)·sin ωd·τ)),
    // and the second output A1 = −ẏ/ωn = −U/√(1 − ζ²)·e^(−ζωn·τ)·sin ωd·τ.
    for (w, zeta) in [(0.5f64, 0.2f64), (0.3, 0.7), (0.8, 0.05)] {
        let (c, r) = simulate(&format!(
            "include \"lib/filters.patch\"\nrun time=3 dt=1e-3 interval=0.01\nstep S01 time=0.1 level=45\nsecond_order W1 A1=A40 A2=A41 A3=A42 P1=Q40 P2=Q41 P3=Q42 P4=Q43 P5=Q44 w={w} zeta={zeta} <- S01\nrecord y <- W1\nrecord v <- W1.A1\n"
        ));
        let (wn, u) = (10.0 * w, 45.0);
        let s = (1.0 - zeta * zeta).sqrt();
        let wd = wn * s;
        assert_follows(&r, "y", 0.1, 1e-5, |t| {
            let tau = t - 0.1;
            u * (1.0 - (-zeta * wn * tau).exp() * ((wd * tau).cos() + zeta / s * (wd * tau).sin()))
        });
        assert_follows(&r, "v", 0.1, 1e-5, |t| {
            let tau = t - 0.1;
            -u / s * (-zeta * wn * tau).exp() * (wd * tau).sin()
        });
        // Scaled for the reference: the peak 1 + e^(−ζπ/√(1−ζ²)) of 45 V stays under 100 V.
        let peak = u * (1.0 + (-zeta * std::f64::consts::PI / s).exp());
        let a41 = c.amplifiers.iter().position(|a| a == "A41").unwrap();
        assert!(
            (r.report.amps[a41].peak - peak).abs() < 1e-3 * peak,
            "{} vs {peak}",
            r.report.amps[a41].peak
        );
        assert!(r.report.amps.iter().all(|a| !a.overloaded()));
    }
}

#[test]
fn a_bad_default_is_labelled_at_the_header() {
    let e = one_error(
        "subcircuit d c=1.5 <- u -> A1\n  inverter A1 <- P1\n  pot P1 $c <- u\nend\nd D1 A1=A01 P1=Q01 <- +REF\n",
        "out-of-range",
        "$c",
    );
    let labels: Vec<(usize, &str)> = e.labels.iter().map(|l| (l.1, l.2.as_str())).collect();
    assert_eq!(
        labels,
        [
            (5, "in instance `D1` of `d`, instantiated here"),
            (1, "`c` is given here")
        ]
    );
    one_error(
        "subcircuit d c=$x <- u -> A1\n  inverter A1 <- u\nend\ninverter A01 <- +REF\n",
        "bad-value",
        "$x",
    );
}
