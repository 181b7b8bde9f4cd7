//! Property tests over the parser, the compiler and a short run: patches built from a grammar
//! of random elements and wiring, a realistic patch mutated character by character, line by
//! line and number by number, token soup and arbitrary text and bytes.
//!
//! Whatever the input: nothing panics; every diagnostic's span (and label) lies inside the
//! text on character boundaries, so rendering works; rendering does not panic; the parser's
//! errors come first among the compiler's; a patch that compiles runs for ten steps.
//!
//! The crashes these found are kept as named regression tests at the end of the file.
//! `PROPTEST_CASES=10000 cargo test --release --test it fuzz::` runs a longer campaign.

use crate::common::run;
use analog::code::Code;
use analog::compiler::compile;
use analog::diagnostic::{render, Diagnostic};
use analog::error::{Error, FileProblem};
use analog::parser::parse;
use analog::setup::{Request, SetupError};
use analog::solver::Outcome;
use analog::source::{SourceFile, SourceMap};
use proptest::prelude::*;
use proptest::sample::select;
use proptest::test_runner::{FileFailurePersistence, TestCaseError};

/// A realistic patch: directives, the linear elements, sine, step and ramp, a comparator and a
/// sample-and-hold, labels, comments, two algebraic loops,
/// a subcircuit defined here and one included from the standard library.
const BASE: &str = r#"# Mass-spring-damper with a lead network, driven by a step, a sine and a ramp
title "Fuzz base: isolator, 1 g step"
machine pace231r
run time=6 dt=1e-4 interval=1e-3 method=rk4

integrator A06 "payload relative velocity" ic=0 <- A22, Q06*10
integrator A07 "payload displacement" ic=-0.5 <- A06     # x
summer     A22 "payload acceleration" <- A06, Q03*10, Q15*10, S01
inverter   A23 <- A22
pot        Q03 "c / 10" 0.4500 <- A23
pot        Q06 "k / 10" 0.2500 <- A07
pot        Q15 "k_c / 100" 0.0231 <- A20
lead       A20 "lead network" tau=1 aux=A21 <- Q16*10
pot        Q16 0.5 <- A22
step       S01 "1 g at 0.1 s" time=0.1 level=-50
sine       F01 amplitude=50 freq=4.775 phase=0
ramp       R01 time=0 slope=1
summer     A30 <- F01, R01, -REF
comparator C01 "trigger" <- F01
samplehold A31 "sampled displacement" control=C01 ic=1 <- A07
record     s <- A31
record     xdd_g "payload acceleration" <- A22 scale=-0.02 unit=g
record     x "displacement" <- A07 scale=0.5 unit=in
record     f <- A30

subcircuit damp c=0.5 <- u -> A1
  integrator A1 "damped" ic=0 <- P1*10, u
  pot        P1 "c / 10" $c <- A1
  step       S1 time=0.2 level=-1
end
damp       D1 A1=A40 P1=Q40 c=0.3 <- A23
include    "lib/filters.patch"
lag        L1 A1=A41 P1=Q41 P2=Q42 k=0.25 <- D1
record     d <- L1
"#;

/// Ten steps, whatever the patch's own `run` line says.
fn short() -> Request {
    Request {
        time: Some(0.01),
        dt: Some(1e-3),
        ..Request::default()
    }
}

/// Spans inside their file's text and on character boundaries; rendering works and names the
/// code.
fn check_diagnostics(files: &SourceMap, diags: &[Diagnostic]) -> Result<(), TestCaseError> {
    for d in diags {
        let spans = std::iter::once(d.span).chain(d.labels.iter().map(|l| l.0));
        for s in spans {
            prop_assert!(
                (s.file as usize) < files.len(),
                "[{}] unknown file {}",
                d.code,
                s.file
            );
            let text = files.text(s.file);
            prop_assert!(
                s.start <= s.end && s.end <= text.len(),
                "[{}] span {}..{} outside the text of {} bytes",
                d.code,
                s.start,
                s.end,
                text.len()
            );
            prop_assert!(
                text.is_char_boundary(s.start) && text.is_char_boundary(s.end),
                "[{}] span {}..{} splits a character",
                d.code,
                s.start,
                s.end
            );
        }
        prop_assert!(!d.message.is_empty(), "[{}] empty message", d.code);
    }
    let plain = render(files, diags, false);
    // Past the cap the rest are only counted.
    for d in diags.iter().take(analog::diagnostic::MAX_SHOWN) {
        prop_assert!(
            plain.contains(d.code.as_str()),
            "rendering lost [{}]:\n{plain}",
            d.code
        );
        let (line, col) = files.line_col(d.span);
        prop_assert!(line >= 1 && col >= 1);
    }
    let _ = render(files, diags, true);
    Ok(())
}

/// How far an input got.
#[derive(Debug, PartialEq)]
enum Reached {
    ParseErrors,
    CompileErrors(Vec<&'static str>),
    Ran,
}

/// Parses, compiles and (if it compiles) runs `text` briefly, checking every invariant.
fn exercise(text: &str) -> Result<Reached, TestCaseError> {
    let (_, parse_diags) = parse(text);
    let file = SourceFile::new("fuzz.patch", text);
    check_diagnostics(&SourceMap::new(&file), &parse_diags)?;
    match compile(&file) {
        Err(Error::Patch {
            diagnostics, files, ..
        }) => {
            check_diagnostics(&files, &diagnostics)?;
            prop_assert!(
                !diagnostics.is_empty(),
                "a failed compile without a diagnostic"
            );
            prop_assert!(
                diagnostics.iter().any(Diagnostic::is_error),
                "failed on warnings only"
            );
            // A file that fails on most lines is summed up: `not-a-patch` and the first few
            // of the parser's errors, unchanged.
            if diagnostics[0].code == Code::NotAPatch {
                prop_assert!(
                    parse_diags.len() >= 10,
                    "not-a-patch for {} errors",
                    parse_diags.len()
                );
                prop_assert_eq!(&diagnostics[1..4], &parse_diags[..3]);
            } else {
                prop_assert_eq!(
                    &diagnostics[..parse_diags.len()],
                    &parse_diags[..],
                    "the parser's errors come first, unchanged"
                );
            }
            Ok(if parse_diags.is_empty() {
                Reached::CompileErrors(diagnostics.iter().map(|d| d.code.as_str()).collect())
            } else {
                Reached::ParseErrors
            })
        }
        Err(e) => Err(TestCaseError::fail(format!(
            "compile returned a non-patch error: {e}"
        ))),
        Ok(mut compiled) => {
            prop_assert!(parse_diags.is_empty(), "compiled despite parse errors");
            check_diagnostics(&compiled.files, &compiled.warnings)?;
            // Every compiled patch can be drawn, collapsed and expanded.
            for expand in [false, true] {
                let svg = analog::diagram::svg(&compiled, analog::diagram::Options { expand });
                prop_assert!(svg.ends_with("</svg>\n"));
            }
            let r = run(&mut compiled, &short());
            let r = match r {
                Ok(r) => r,
                Err(e) => {
                    return Err(TestCaseError::fail(format!(
                        "a compiled patch failed to run: {e}"
                    )))
                }
            };
            if r.report.outcome == Outcome::Completed {
                prop_assert!(r.report.steps >= 10, "{} steps", r.report.steps);
            }
            prop_assert!(!r.trace.is_empty());
            prop_assert_eq!(r.trace.columns.len(), compiled.graph.channels.len());
            let _ = r.halt(&compiled);
            Ok(Reached::Ran)
        }
    }
}

/// A position in a list of any length: scaled like `proptest::sample::Index`, but constructible,
/// so the fixed tests can name one.
#[derive(Clone, Copy, Debug)]
struct Pick(u32);

impl Pick {
    fn index(self, len: usize) -> usize {
        assert!(len > 0, "pick from an empty list");
        ((u64::from(self.0) * len as u64) >> 32) as usize
    }

    fn get<T>(self, items: &[T]) -> &T {
        &items[self.index(items.len())]
    }
}

fn pick() -> impl Strategy<Value = Pick> {
    any::<u32>().prop_map(Pick)
}

// ---------------------------------------------------------------------------------------
// Patches from a grammar: valid by construction (up to singular algebraic loops).

#[derive(Clone, Copy, Debug, PartialEq)]
enum AmpKind {
    Integrator,
    Summer,
    Inverter,
    Lead,
}

#[derive(Clone, Debug)]
struct Wiring {
    /// Index into the pool of outputs, and the gain written after `*` (if any).
    inputs: Vec<(Pick, Option<u8>)>,
}

#[derive(Clone, Debug)]
struct Amp {
    kind: AmpKind,
    value: f64,
    wiring: Wiring,
    label: Option<String>,
}

#[derive(Clone, Debug)]
enum Source {
    Sine {
        amplitude: f64,
        freq: f64,
        phase: f64,
    },
    Step {
        time: f64,
        level: f64,
    },
    Ramp {
        time: f64,
        slope: f64,
    },
}

#[derive(Clone, Debug)]
struct Design {
    /// Reference of the machine (the volt ranges scale with it).
    machine: Option<bool>,
    title: Option<String>,
    run: Option<(f64, f64, &'static str)>,
    amps: Vec<Amp>,
    pots: Vec<(f64, Pick)>,
    sources: Vec<Source>,
    records: Vec<(Pick, Option<f64>)>,
    order: Vec<Pick>,
}

fn wiring(max: usize) -> impl Strategy<Value = Wiring> {
    prop::collection::vec((pick(), prop::option::of(select(vec![1u8, 10]))), 1..=max)
        .prop_map(|inputs| Wiring { inputs })
}

fn amp() -> impl Strategy<Value = Amp> {
    let kind = prop_oneof![
        3 => Just(AmpKind::Integrator),
        2 => Just(AmpKind::Summer),
        1 => Just(AmpKind::Inverter),
        1 => Just(AmpKind::Lead),
    ];
    let label = prop::option::of(select(vec![
        "x",
        "velocity",
        "Δx / 10",
        "ẍ (g)",
        "über ∫",
        "",
    ]));
    (kind, -1.0..=1.0f64, wiring(4), label).prop_map(|(kind, value, mut wiring, label)| {
        if kind == AmpKind::Inverter {
            wiring.inputs.truncate(1);
            wiring.inputs[0].1 = None;
        }
        Amp {
            kind,
            value,
            wiring,
            label: label.map(str::to_string),
        }
    })
}

fn source() -> impl Strategy<Value = Source> {
    prop_oneof![
        (-1.0..=1.0f64, 0.0..50.0f64, -360.0..360.0f64).prop_map(|(amplitude, freq, phase)| {
            Source::Sine {
                amplitude,
                freq,
                phase,
            }
        }),
        (0.0..0.02f64, -1.0..=1.0f64).prop_map(|(time, level)| Source::Step { time, level }),
        (0.0..0.02f64, -1e3..1e3f64).prop_map(|(time, slope)| Source::Ramp { time, slope }),
    ]
}

fn design() -> impl Strategy<Value = Design> {
    let run = prop::option::of((
        1e-3..100.0f64,
        1e-5..1e-3f64,
        select(vec!["rk4", "heun", "euler", "RK4"]),
    ));
    (
        prop::option::of(any::<bool>()),
        prop::option::of(
            select(vec!["Fig. 13", "", "x'' = -x", "Schwingung – 1 Hz"]).prop_map(str::to_string),
        ),
        run,
        prop::collection::vec(amp(), 1..12),
        prop::collection::vec((0.0..=1.0f64, pick()), 0..8),
        prop::collection::vec(source(), 0..4),
        prop::collection::vec((pick(), prop::option::of(-10.0..10.0f64)), 0..4),
        prop::collection::vec(pick(), 40),
    )
        .prop_map(
            |(machine, title, run, amps, pots, sources, records, order)| Design {
                machine,
                title,
                run,
                amps,
                pots,
                sources,
                records,
                order,
            },
        )
}

impl Design {
    /// The patch text, lines shuffled (the language allows any order).
    fn text(&self) -> String {
        let reference = if self.machine == Some(false) {
            10.0
        } else {
            100.0
        };
        let volts = |v: f64| format!("{:.4}", v * reference);
        let mut pool: Vec<String> = Vec::new();
        pool.extend((0..self.amps.len()).map(|i| format!("A{:02}", i + 1)));
        pool.extend((0..self.pots.len()).map(|i| format!("Q{:02}", i + 1)));
        pool.extend((0..self.sources.len()).map(|i| format!("F{:02}", i + 1)));
        pool.push("+REF".into());
        pool.push("-REF".into());
        let cords = |w: &Wiring| {
            let c: Vec<String> = w
                .inputs
                .iter()
                .map(|(i, g)| match g {
                    Some(g) => format!("{}*{g}", i.get(&pool)),
                    None => i.get(&pool).clone(),
                })
                .collect();
            c.join(", ")
        };
        let mut lines: Vec<String> = Vec::new();
        for (i, a) in self.amps.iter().enumerate() {
            let label = a
                .label
                .as_ref()
                .map(|l| format!(" \"{l}\""))
                .unwrap_or_default();
            let id = format!("A{:02}", i + 1);
            lines.push(match a.kind {
                AmpKind::Integrator => format!(
                    "integrator {id}{label} ic={} <- {}",
                    volts(a.value),
                    cords(&a.wiring)
                ),
                AmpKind::Summer => format!("summer {id}{label} <- {}", cords(&a.wiring)),
                AmpKind::Inverter => format!("inverter {id}{label} <- {}", cords(&a.wiring)),
                AmpKind::Lead => format!(
                    "lead {id}{label} tau={:.4} aux=A{} <- {}",
                    0.01 + a.value.abs(),
                    50 + i,
                    cords(&a.wiring)
                ),
            });
        }
        for (i, (setting, input)) in self.pots.iter().enumerate() {
            lines.push(format!(
                "pot Q{:02} {setting:.4} <- {}",
                i + 1,
                input.get(&pool)
            ));
        }
        for (i, s) in self.sources.iter().enumerate() {
            let id = format!("F{:02}", i + 1);
            lines.push(match s {
                Source::Sine {
                    amplitude,
                    freq,
                    phase,
                } => format!(
                    "sine {id} amplitude={} freq={freq} phase={phase}",
                    volts(*amplitude)
                ),
                Source::Step { time, level } => {
                    format!("step {id} time={time} level={}", volts(*level))
                }
                Source::Ramp { time, slope } => format!("ramp {id} time={time} slope={slope}"),
            });
        }
        for (i, (src, scale)) in self.records.iter().enumerate() {
            let scale = scale
                .map(|s| format!(" scale={}", if s == 0.0 { 1.0 } else { s }))
                .unwrap_or_default();
            lines.push(format!("record ch{i} <- {}{scale} unit=V", src.get(&pool)));
        }
        if let Some(t) = &self.title {
            lines.push(format!("title \"{t}\""));
        }
        match self.machine {
            Some(true) => lines.push("machine pace231r".into()),
            Some(false) => lines.push("machine the-analog-thing".into()),
            None => {}
        }
        if let Some((time, dt, method)) = self.run {
            lines.push(format!(
                "run time={time} dt={dt} interval={} method={method}",
                dt * 10.0
            ));
        }
        // Fisher–Yates with the drawn indices; then a comment and a blank line or two.
        for k in (1..lines.len()).rev() {
            let j = self.order[k % self.order.len()].index(k + 1);
            lines.swap(k, j);
        }
        lines.insert(0, "# generated".into());
        lines.push(String::new());
        lines.join("\n")
    }
}

// ---------------------------------------------------------------------------------------
// Mutations of a valid patch.

/// Numbers worth trying where a number stands.
const NUMBERS: &[&str] = &[
    "1e308",
    "1e309",
    "-1e309",
    "1e400",
    "1e-320",
    "4.9e-324",
    "-0",
    "-0.0",
    "0",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "infinity",
    "-50",
    "-1",
    "1",
    "10",
    "100.0001",
    "99999999999999999999999999999999",
    "0.000000000000000000000000000001",
    "1.",
    ".5",
    "-.5",
    "1e",
    "1e+",
    "0x10",
    "1_000",
    "١٢",
    "10x",
    "1.5e-4.2",
    "--1",
    "+-1",
];

/// Characters worth inserting: the language's punctuation, whitespace, controls, unicode.
const CHARS: &[char] = &[
    '"', '#', '=', '<', '-', '*', ',', '+', '.', ' ', '\t', '\r', '\n', '\0', '\u{7}', '\u{1b}',
    '\u{7f}', 'é', 'ß', '∫', 'Ω', '😀', '\u{200b}', '\u{feff}', '\u{202e}', '\u{301}', '\u{fffd}',
    'A', 'Q', '0', '9', 'e',
];

#[derive(Clone, Debug)]
enum Mutation {
    DeleteChar(Pick),
    InsertChar(Pick, char),
    InsertText(Pick, String),
    SwapChars(Pick),
    DeleteLine(Pick),
    DuplicateLine(Pick),
    SwapLines(Pick, Pick),
    ReplaceNumber(Pick, &'static str),
    TruncateAt(Pick),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let ch = prop_oneof![3 => select(CHARS), 1 => any::<char>()];
    prop_oneof![
        3 => pick().prop_map(Mutation::DeleteChar),
        3 => (pick(), ch).prop_map(|(i, c)| Mutation::InsertChar(i, c)),
        1 => (pick(), "\\PC{0,6}|[\\x00-\\x1f\\x7f]{1,3}|\"[^\"\n]{0,5}").prop_map(|(i, s)| Mutation::InsertText(i, s)),
        2 => pick().prop_map(Mutation::SwapChars),
        2 => pick().prop_map(Mutation::DeleteLine),
        2 => pick().prop_map(Mutation::DuplicateLine),
        2 => (pick(), pick()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        4 => (pick(), select(NUMBERS)).prop_map(|(i, n)| Mutation::ReplaceNumber(i, n)),
        1 => pick().prop_map(Mutation::TruncateAt),
    ]
}

/// Byte ranges of the numbers in `text` (runs of digits not inside a word like `A06`).
fn numbers(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit()
            || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts {
            i += 1;
            continue;
        }
        let start = i;
        i += 1;
        while i < b.len()
            && (b[i].is_ascii_digit()
                || b[i] == b'.'
                || b[i] == b'e'
                || (b[i] == b'-' && b[i - 1] == b'e'))
        {
            i += 1;
        }
        out.push(start..i);
    }
    out
}

/// Byte offsets of every character boundary of `s`, the end included.
fn boundaries(s: &str) -> Vec<usize> {
    s.char_indices().map(|(i, _)| i).chain([s.len()]).collect()
}

fn apply(text: &mut String, m: &Mutation) {
    let b = boundaries(text);
    let at = |i: &Pick| b[i.index(b.len())];
    match m {
        Mutation::DeleteChar(i) if !text.is_empty() => {
            let k = i.index(b.len() - 1);
            text.replace_range(b[k]..b[k + 1], "");
        }
        Mutation::InsertChar(i, c) => text.insert(at(i), *c),
        Mutation::InsertText(i, s) => text.insert_str(at(i), s),
        Mutation::SwapChars(i) if b.len() > 2 => {
            let k = i.index(b.len() - 2);
            let (x, y) = (&text[b[k]..b[k + 1]], &text[b[k + 1]..b[k + 2]]);
            let swapped = format!("{y}{x}");
            text.replace_range(b[k]..b[k + 2], &swapped);
        }
        Mutation::TruncateAt(i) => text.truncate(at(i)),
        Mutation::ReplaceNumber(i, n) => {
            let spans = numbers(text);
            if !spans.is_empty() {
                let r = spans[i.index(spans.len())].clone();
                text.replace_range(r, n);
            }
        }
        Mutation::DeleteLine(_) | Mutation::DuplicateLine(_) | Mutation::SwapLines(..) => {
            let mut lines: Vec<&str> = text.split('\n').collect();
            let n = lines.len();
            match m {
                Mutation::DeleteLine(i) => {
                    lines.remove(i.index(n));
                }
                Mutation::DuplicateLine(i) => {
                    let k = i.index(n);
                    lines.insert(k, lines[k]);
                }
                Mutation::SwapLines(a, c) => lines.swap(a.index(n), c.index(n)),
                _ => unreachable!(),
            }
            *text = lines.join("\n");
        }
        _ => {}
    }
}

// ---------------------------------------------------------------------------------------
// Token soup: the language's own words in the shape of a line, so the compiler sees deep
// errors (unknown names, duplicates, ranges, loops) rather than only syntax errors.

const KINDS: &[&str] = &[
    "integrator",
    "integrator",
    "summer",
    "summer",
    "inverter",
    "pot",
    "pot",
    "lead",
    "sine",
    "step",
    "ramp",
    "comparator",
    "samplehold",
    "record",
    "integrater",
    "lag",
    "leadlag",
    "lga",
];

const IDS: &[&str] = &[
    "A01", "A02", "A03", "A21", "Q01", "Q02", "P03", "F01", "S01", "x", "A01", "A02", "Q01",
    "+REF", "L1", "A1", "P1",
];

const DIRECTIVES: &[&str] = &[
    "title \"t\"",
    "machine pace231r",
    "machine the-analog-thing",
    "run time=1 dt=1e-3",
    "run dt=0",
    "title x",
    "machine x",
    "run x=1",
    "# comment",
    "",
    "include \"lib/filters.patch\"",
    "include \"no/such.patch\"",
    "include lib/filters.patch extra",
    "subcircuit s k=0.5 <- u -> A1",
    "subcircuit s <- u",
    "subcircuit lead <- u -> A1",
    "end",
];

const ARGS: &[&str] = &[
    "ic=0",
    "ic=1e308",
    "ic=-100",
    "ic=101",
    "tau=1",
    "tau=0",
    "aux=A21",
    "aux=A01",
    "aux=Q01",
    "amplitude=50",
    "freq=1",
    "phase=90",
    "time=0",
    "time=-1",
    "level=10",
    "slope=1",
    "dt=1e-3",
    "time=0.1",
    "interval=1",
    "method=rk4",
    "method=x",
    "scale=0",
    "scale=-0.02",
    "unit=g",
    "unit=\"in/s\"",
    "0.5",
    "1",
    "1.5",
    "x",
    "\"label\"",
    "rk4",
    "setting=0.5",
    "k=0.5",
    "k=2",
    "$k",
    "$u",
    "A1=A40",
    "A1=A01",
    "P1=Q40",
    "P2=Q41",
    "P1=7",
];

const INPUTS: &[&str] = &[
    "A01", "A02", "A03", "A21", "Q01", "Q02", "P03", "F01", "S01", "+REF", "-REF", "REF", "A01*10",
    "Q01*10", "A02*1", "A03*3", "Q02*10", "x", "u", "L1", "L1.A1", "A1",
];

const NOISE: &[&str] = &["=", ",", "*", "<-", "\"", "#", "1e999", "$", "*10"];

fn soup() -> impl Strategy<Value = String> {
    let element = (
        select(KINDS),
        select(IDS),
        prop::collection::vec(select(ARGS), 0..3),
        prop::option::weighted(0.9, prop::collection::vec(select(INPUTS), 1..4)),
        prop::option::weighted(0.03, select(NOISE)),
    )
        .prop_map(|(kind, id, args, inputs, noise)| {
            let mut words = vec![kind.to_string(), id.to_string()];
            words.extend(args.iter().map(|a| a.to_string()));
            if let Some(inputs) = inputs {
                words.push(format!("<- {}", inputs.join(", ")));
            }
            if let Some(n) = noise {
                let at = words.len() / 2;
                words.insert(at, n.to_string());
            }
            words.join(" ")
        });
    let line = prop_oneof![6 => element, 1 => select(DIRECTIVES).prop_map(str::to_string)];
    prop::collection::vec(line, 0..10).prop_map(|lines| lines.join("\n"))
}

/// `cases` per property, unless `PROPTEST_CASES` asks for a longer campaign.
fn config(cases: u32) -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    ProptestConfig {
        cases,
        max_shrink_iters: 2048,
        // Failures become named regression tests below, not files next to the sources.
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(1024))]

    /// Generated patches parse cleanly, compile (unless a loop is singular) and run.
    #[test]
    fn generated_patches_compile_and_run(d in design()) {
        let text = d.text();
        let (_, diags) = parse(&text);
        prop_assert!(diags.is_empty(), "{text}\n{diags:?}");
        match exercise(&text)? {
            Reached::Ran => {}
            Reached::CompileErrors(codes) => prop_assert!(
                codes.iter().all(|&c| c == "algebraic-loop"),
                "a generated patch failed with {codes:?}:\n{text}"
            ),
            Reached::ParseErrors => prop_assert!(false, "parse errors in\n{text}"),
        }
    }

    /// Generated patches run again with every pot at its extreme settings.
    #[test]
    fn generated_patches_survive_extreme_pots(d in design(), at_one in any::<bool>()) {
        let text = d.text();
        if let Ok(mut c) = compile(&SourceFile::new("gen.patch", text.as_str())) {
            let pots = c.pots.iter().map(|p| (p.id.clone(), if at_one { 1.0 } else { 0.0 })).collect();
            match run(&mut c, &Request { pots, ..short() }) {
                Ok(r) => prop_assert!(r.report.steps >= 10 || r.report.outcome != Outcome::Completed),
                Err(Error::Setup(SetupError::SingularLoop { .. })) => {}
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }

    /// The realistic patch, mutated: characters, lines, numbers.
    #[test]
    fn mutated_patches_never_panic(ms in prop::collection::vec(mutation(), 1..6)) {
        let mut text = BASE.to_string();
        for m in &ms {
            apply(&mut text, m);
        }
        exercise(&text)?;
    }

    /// One number of the realistic patch replaced by an extreme or malformed one.
    #[test]
    fn extreme_numbers_are_errors_or_run(i in pick(), n in select(NUMBERS)) {
        let mut text = BASE.to_string();
        apply(&mut text, &Mutation::ReplaceNumber(i, n));
        exercise(&text)?;
    }

    /// The language's own tokens in random order.
    #[test]
    fn token_soup_never_panics(text in soup()) {
        exercise(&text)?;
    }

    /// Arbitrary text, including control characters and any unicode.
    #[test]
    fn arbitrary_text_never_panics(text in prop_oneof![any::<String>(), "\\PC{0,200}", "[ -~\t\r\n]{0,200}"]) {
        exercise(&text)?;
    }

    /// Arbitrary bytes through the file loader: refused (NUL, not UTF-8) or compiled.
    #[test]
    fn arbitrary_files_load_or_are_refused(bytes in prop_oneof![
        prop::collection::vec(any::<u8>(), 0..300),
        prop::collection::vec(any::<u8>(), 0..300).prop_map(|mut b| { b.splice(0..0, BASE.bytes()); b }),
    ]) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.patch");
        std::fs::write(&path, &bytes).unwrap();
        match SourceFile::load(&path) {
            Ok(f) => {
                prop_assert!(!bytes.contains(&0));
                prop_assert_eq!(f.text.as_bytes(), &bytes[..]);
                exercise(&f.text)?;
            }
            Err(ref e @ Error::File { ref path, ref problem, .. }) => {
                match problem {
                    FileProblem::Binary => prop_assert!(bytes.contains(&0), "{e}"),
                    FileProblem::NotUtf8 => {
                        prop_assert!(std::str::from_utf8(&bytes).is_err(), "{e}")
                    }
                    _ => prop_assert!(false, "{e}"),
                }
                prop_assert!(path.ends_with("f.patch"), "{e}");
                prop_assert!(e.to_string().contains("f.patch"), "{e}");
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Fixed cases.

fn must_pass(text: &str) -> Reached {
    match exercise(text) {
        Ok(r) => r,
        Err(e) => panic!("{e}\ninput: {text:?}"),
    }
}

#[test]
fn the_base_patch_compiles_and_runs() {
    assert_eq!(must_pass(BASE), Reached::Ran);
}

#[test]
fn the_mutation_helpers_find_numbers_and_keep_utf8() {
    let spans = numbers("integrator A06 ic=-0.5 <- Q06*10\nrun dt=1e-4\n");
    let text = "integrator A06 ic=-0.5 <- Q06*10\nrun dt=1e-4\n";
    let found: Vec<&str> = spans.iter().map(|r| &text[r.clone()]).collect();
    assert_eq!(found, ["-0.5", "10", "1e-4"]);
    let mut s = "é∫😀".to_string();
    for k in 0..8 {
        apply(&mut s, &Mutation::SwapChars(Pick(k << 29)));
        apply(&mut s, &Mutation::DeleteChar(Pick(1 << 31)));
        apply(&mut s, &Mutation::InsertChar(Pick(1 << 30), '∫'));
    }
}

#[test]
fn every_extreme_number_in_every_place() {
    let count = numbers(BASE).len();
    for k in 0..count {
        for n in NUMBERS {
            let mut text = BASE.to_string();
            let r = numbers(&text)[k].clone();
            text.replace_range(r, n);
            must_pass(&text);
        }
    }
}

#[test]
fn empty_and_blank_inputs() {
    for text in [
        "", "\n", "\r\n", "#", "   ", "\u{feff}", "\0", "\"", "<-", "=", "*",
    ] {
        must_pass(text);
    }
}

#[test]
fn line_col_of_an_offset_inside_a_character() {
    // Once a panic (a string sliced inside `∫`): the column is that of the character.
    let f = SourceFile::new("u.patch", "title \"∫\"\nsummer A1 <- A2\n");
    assert_eq!(f.line_col(7), (1, 8));
    assert_eq!(f.line_col(8), (1, 8));
    assert_eq!(f.line_col(9), (1, 8));
    assert_eq!(f.line_col(10), (1, 9));
    assert_eq!(f.line_col(1_000), (3, 1));
}
