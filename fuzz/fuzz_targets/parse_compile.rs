//! Arbitrary bytes → if UTF-8: parse, compile, render the diagnostics, and run a patch that
//! compiles for ten steps. The same invariants as tests/it/fuzz.rs: nothing panics, every span
//! lies inside the text on character boundaries.

#![no_main]

use analog::compiler::compile;
use analog::diagnostic::{render, Diagnostic};
use analog::error::Error;
use analog::setup::{PotRange, Request, Setup};
use analog::simulate::run;
use analog::source::{SourceFile, SourceMap};
use libfuzzer_sys::fuzz_target;

fn check(files: &SourceMap, diags: &[Diagnostic]) {
    for d in diags {
        for s in std::iter::once(d.span).chain(d.labels.iter().map(|l| l.0)) {
            assert!((s.file as usize) < files.len(), "[{}] unknown file {}", d.code, s.file);
            let text = files.text(s.file);
            assert!(
                s.start <= s.end && s.end <= text.len(),
                "[{}] span {s:?} outside the text",
                d.code
            );
            assert!(
                text.is_char_boundary(s.start) && text.is_char_boundary(s.end),
                "[{}] span {s:?} splits a character",
                d.code
            );
        }
        let _ = files.line_col(d.span);
    }
    let rendered = render(files, diags, false);
    assert!(diags.iter().all(|d| rendered.contains(d.code.as_str())));
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = SourceFile::new("fuzz.patch", text);
    let (_, parse_diags) = analog::parser::parse(text);
    check(&SourceMap::new(&file), &parse_diags);
    match compile(&file) {
        Err(Error::Patch {
            diagnostics, files, ..
        }) => {
            assert!(diagnostics.iter().any(Diagnostic::is_error));
            assert_eq!(&diagnostics[..parse_diags.len()], &parse_diags[..]);
            check(&files, &diagnostics);
        }
        Err(e) => panic!("compile returned a non-patch error: {e}"),
        Ok(mut compiled) => {
            assert!(parse_diags.is_empty());
            check(&compiled.files, &compiled.warnings);
            let request = Request {
                time: Some(0.01),
                dt: Some(1e-3),
                ..Request::default()
            };
            let ran = Setup::new(&compiled, &request, PotRange::Machine)
                .map_err(Error::from)
                .and_then(|setup| run(&mut compiled, &setup));
            if let Err(e) = ran {
                panic!("a compiled patch failed to run: {e}");
            }
        }
    }
});
