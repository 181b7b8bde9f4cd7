//! The real binary: every documented error gives its message and exit code.

mod common;
use common::*;

const OSC: &str = "patches/examples/oscillator.patch";

#[test]
fn a_good_run_prints_the_summary() {
    let o = analog(&["run", OSC]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("Sine–cosine generator, 1 Hz\n"), "{out}");
    for want in [
        "pots:",
        "Q01    0.6283",
        "channels:",
        "amplifier peaks |V|:",
        "A01 80.00",
        "overloads: none",
        "10000 steps",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
}

#[test]
fn a_garbage_line_is_reported_at_its_line_with_a_caret() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "g.patch", "integrator A01 ic=10 <- A02\nintegrator A02 <- A03\nthis is garbage !\ninverter A03 <- A01\n");
    let o = analog(&["run", p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let name = p.display();
    let want = format!(
        "error[unexpected-char]: unexpected character `!`\n  ┌─ {name}:3:17\n  │\n3 │ this is garbage !\n  │                 ^\n  │\n  = hint: a patch line is `kind ID [\"label\"] [key=value]... [<- SOURCE[*GAIN]...]`; comments start with #\n\nerror: 1 error(s) in {name}\n"
    );
    assert_eq!(stderr(&o), want);
    assert!(stdout(&o).is_empty());
}

#[test]
fn all_errors_of_a_file_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "e.patch",
        "integrator A17 <- A71\npot Q01 1.5 <- A17\nsummer A02 <- A17*4\n",
    );
    let o = analog(&["run", p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    let name = p.display();
    for want in [
        format!("error[unknown-name]: unknown name `A71`\n  ┌─ {name}:1:19"),
        "= hint: did you mean `A17`?".to_string(),
        format!("error[out-of-range]: `setting` = 1.5 is out of range: it must be between 0.0000 and 1.0000\n  ┌─ {name}:2:9"),
        format!("error[bad-gain]: pace231r has no input gain 4\n  ┌─ {name}:3:19"),
        format!("error: 3 error(s) in {name}"),
    ] {
        assert!(err.contains(&want), "missing {want:?} in\n{err}");
    }
}

#[test]
fn bad_pot_values_are_errors_that_list_the_pots() {
    for (arg, want) in [
        ("Q9=0.5", "error: --pot: this patch has no pot `Q9`; its pots are: Q01, Q02\n"),
        ("Q0l=0.5", "error: --pot: this patch has no pot `Q0l` (did you mean `Q01`?); its pots are: Q01, Q02\n"),
        ("Q01=1.5", "error: --pot Q01=1.5: a pot setting must be between 0.0000 and 1.0000\n"),
        ("Q01=-0.1", "error: --pot Q01=-0.1: a pot setting must be between 0.0000 and 1.0000\n"),
        ("Q01=abc", "error: --pot Q01=abc: `abc` is not a number; a pot setting is 0.0000 to 1.0000\n"),
        ("Q01=NaN", "error: --pot Q01=NaN: a pot setting must be a finite number from 0 to 1\n"),
        ("Q01", "error: --pot Q01: write it as ID=VALUE, e.g. --pot Q15=0.231\n"),
    ] {
        let o = analog(&["run", OSC, "--pot", arg]);
        assert_eq!(code(&o), 2, "{arg}");
        assert_eq!(stderr(&o), want, "{arg}");
    }
}

#[test]
fn a_pot_on_the_command_line_changes_the_run() {
    let o = analog(&[
        "run",
        OSC,
        "--pot",
        "Q01=0.3142",
        "--pot",
        "Q02=0.3142",
        "--time",
        "1",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("Q01    0.3142"));
}

#[test]
fn bad_timing_values_are_errors() {
    for (args, want) in [
        (
            &["--dt", "0"][..],
            "error: --dt must be a positive number of seconds, not 0\n",
        ),
        (
            &["--dt", "-1e-3"][..],
            "error: --dt must be a positive number of seconds, not -0.001\n",
        ),
        (
            &["--time", "0"][..],
            "error: --time must be a positive number of seconds, not 0\n",
        ),
        (
            &["--time", "NaN"][..],
            "error: --time must be a positive number of seconds, not NaN\n",
        ),
        (
            &["--time", "1", "--dt", "2"][..],
            "error: --dt 2 is longer than the run (1 s); make the step smaller than the run\n",
        ),
        (
            &["--interval", "0"][..],
            "error: --interval must be a positive number of seconds, not 0\n",
        ),
    ] {
        let mut a = vec!["run", OSC];
        a.extend_from_slice(args);
        let o = analog(&a);
        assert_eq!(code(&o), 2, "{args:?}");
        assert_eq!(stderr(&o), want, "{args:?}");
    }
}

#[test]
fn bad_flags_are_usage_errors() {
    for args in [
        &["run", OSC, "--method", "rk5"][..],
        &["run", OSC, "--dt", "fast"],
        &["run", OSC, "--bogus"],
        &["fly"],
    ] {
        let o = analog(args);
        assert_eq!(code(&o), 2, "{args:?}");
        assert!(stderr(&o).starts_with("error:"), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn unreadable_inputs_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let o = analog(&["run", "no/such.patch"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).starts_with("error: no/such.patch: No such file or directory"));
    let bin = dir.path().join("b.patch");
    std::fs::write(&bin, [0x7f, b'E', b'L', b'F', 0, 1, 2]).unwrap();
    let o = analog(&["run", bin.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("looks like a binary file"),
        "{}",
        stderr(&o)
    );
    let latin1 = dir.path().join("l.patch");
    std::fs::write(&latin1, b"# caf\xe9\nintegrator A01 <- A01\n").unwrap();
    let o = analog(&["run", latin1.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("l.patch:1: not valid UTF-8"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn csv_has_a_header_and_one_row_per_interval() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("o.csv");
    let o = analog(&[
        "run",
        OSC,
        "--time",
        "2",
        "--csv",
        csv.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).is_empty());
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,x,v");
    assert_eq!(lines.len(), 1 + 201);
    assert_eq!(lines[1], "0,1,0");
    assert!(lines[100].starts_with("0.99,"), "{}", lines[100]);
    assert!(lines[201].starts_with("2,"));
}

#[test]
fn outputs_are_never_half_written_and_never_replace_the_patch() {
    let dir = tempfile::tempdir().unwrap();
    let patch = write(
        dir.path(),
        "p.patch",
        &std::fs::read_to_string(OSC).unwrap(),
    );
    let before = std::fs::read(&patch).unwrap();
    let o = analog(&[
        "run",
        patch.to_str().unwrap(),
        "--csv",
        patch.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("refusing to overwrite the input patch"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&patch).unwrap(), before);

    let missing = dir.path().join("nodir").join("o.csv");
    let o = analog(&["run", OSC, "-q", "--csv", missing.to_str().unwrap()]);
    assert_eq!(code(&o), 4);
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));

    let o = analog(&[
        "run",
        OSC,
        "-q",
        "--plot",
        dir.path().join("o.jpg").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains(".png or .svg"));
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the patch is left"
    );
}

#[test]
fn a_diverging_run_exits_3_and_keeps_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "d.patch",
        "run time=5 dt=1e-3\nintegrator A01 ic=1 <- A02*10\ninverter A02 <- A01\nrecord x <- A01\n",
    );
    let csv = dir.path().join("d.csv");
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "-q",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 3);
    assert!(stderr(&o).contains("amplifier A01"), "{}", stderr(&o));
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert!(rows > 1800 && rows < 1900, "{rows}");
}

#[test]
fn expect_compares_with_a_golden_trace() {
    let dir = tempfile::tempdir().unwrap();
    // The golden here is the closed form x = cos 2πft, v = −2πf sin 2πft, not a run.
    // ω is what the pots realise: 0.6283 × gain 10.
    let mut exact = String::from("t,x,v\n");
    let mut off = String::from("t,x,v\n");
    for i in 0..=100 {
        let t = i as f64 * 0.01;
        let omega = 0.6283 * 10.0;
        let (x, v) = ((omega * t).cos(), -omega * (omega * t).sin());
        exact += &format!("{t},{x},{v}\n");
        off += &format!("{t},{},{v}\n", x + if i == 50 { 0.01 } else { 0.0 });
    }
    let good = write(dir.path(), "good.csv", &exact);
    let bad = write(dir.path(), "bad.csv", &off);
    let o = analog(&[
        "run",
        OSC,
        "--time",
        "1",
        "-q",
        "--expect",
        good.to_str().unwrap(),
        "--tol",
        "1e-6",
    ]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("ok    x"), "{}", stdout(&o));
    let o = analog(&[
        "run",
        OSC,
        "--time",
        "1",
        "-q",
        "--expect",
        bad.to_str().unwrap(),
        "--tol",
        "1e-3",
    ]);
    assert_eq!(code(&o), 1);
    let out = stdout(&o);
    assert!(out.contains("FAIL  x"), "{out}");
    assert!(out.contains("at t = 0.5 s"), "{out}");
    assert!(out.contains("ok    v"), "{out}");
    // A golden trace of another length is a mismatch, not a silent partial comparison.
    let o = analog(&[
        "run",
        OSC,
        "--time",
        "2",
        "-q",
        "--expect",
        good.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 1);
    assert!(stdout(&o).contains("covers"), "{}", stdout(&o));
}

#[test]
fn a_byte_order_mark_is_not_an_error_and_a_file_of_bad_lines_is_not_also_empty() {
    let dir = tempfile::tempdir().unwrap();
    let bom = dir.path().join("bom.patch");
    std::fs::write(
        &bom,
        "\u{feff}run time=0.1\nintegrator A01 ic=1 <- A01\nrecord x <- A01\n",
    )
    .unwrap();
    let o = analog(&["run", bom.to_str().unwrap(), "-q"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let bad = write(dir.path(), "bad.patch", "$$$\n!!!\n");
    let o = analog(&["run", bad.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(!stderr(&o).contains("empty-patch"), "{}", stderr(&o));
    assert!(stderr(&o).contains("error: 2 error(s)"), "{}", stderr(&o));
}

#[test]
fn a_patch_over_the_size_cap_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.patch");
    // A sparse file: the cap is checked on the size, before any byte is read.
    std::fs::File::create(&big)
        .unwrap()
        .set_len(analog::source::MAX_PATCH_BYTES + 1)
        .unwrap();
    let o = analog(&["run", big.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("is over the 64 MiB limit for a patch file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_include_chain_deeper_than_the_cap_is_one_located_error_not_a_crash() {
    let dir = tempfile::tempdir().unwrap();
    // 8000 files deep overflowed the stack (exit 134) before includes were capped.
    for i in 0..8000 {
        write(
            dir.path(),
            &format!("f{i}.patch"),
            &format!("include \"f{}.patch\"\n", i + 1),
        );
    }
    write(dir.path(), "f8000.patch", "integrator A01 ic=1 <- A01\n");
    let p = dir.path().join("f0.patch");
    let name = |i: usize| dir.path().join(format!("f{i}.patch")).display().to_string();
    let cap = analog::compiler::include::MAX_INCLUDE_DEPTH;
    for cmd in ["run", "check"] {
        let o = analog(&[cmd, p.to_str().unwrap()]);
        assert!([1, 2].contains(&code(&o)), "{cmd}: {}", stderr(&o));
        // `check` prints its findings as its report, on stdout.
        let err = stderr(&o) + &stdout(&o);
        let want = format!(
            "error[include-depth]: includes are nested more than {cap} deep: {} -> {} -> {} -> ... -> {} -> {} -> {} ({} files)\n  ┌─ {}:1:9",
            name(0), name(1), name(2), name(cap - 2), name(cap - 1), name(cap), cap + 1, name(cap)
        );
        assert!(err.contains(&want), "{cmd}: missing {want:?} in\n{err}");
        assert_eq!(err.matches("error[").count(), 1, "{err}");
    }
}

#[test]
fn a_file_that_is_not_a_patch_is_one_error_with_a_hint_not_a_flood() {
    let dir = tempfile::tempdir().unwrap();
    // A trace CSV as the patch: 2001 lines, each an error, was 1.9 MB of diagnostics.
    let mut text = String::from("t,x,y\n");
    for i in 0..2000 {
        text.push_str(&format!("{},{},{}\n", i as f64 * 1e-3, i % 7, i % 5));
    }
    let csv = write(dir.path(), "t.csv", &text);
    let name = csv.display();
    let o = analog(&["run", csv.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    let want = format!(
        "error[not-a-patch]: `{name}` does not look like a patch: 2 001 of its 2 001 lines fail to parse (2 001 errors; the first 3 follow)\n  ┌─ {name}:1:1\n  │\n1 │ t,x,y\n  │ ^^^^^\n  │\n  = hint: this looks like a CSV file (comma-separated columns), not a patch;"
    );
    assert!(err.starts_with(&want), "{err}");
    assert_eq!(err.matches("error[").count(), 4, "{err}");
    assert!(
        err.ends_with(&format!("error: 4 error(s) in {name}\n")),
        "{err}"
    );
    let o = analog(&["check", csv.to_str().unwrap()]);
    assert_eq!(code(&o), 1);
    assert!(stdout(&o).contains("error[not-a-patch]"), "{}", stdout(&o));
    assert!(stdout(&o).len() < 3000, "{}", stdout(&o));
    // Printable garbage (1 MB): one not-a-patch error, a few kept, a few kilobytes in all.
    let mut g = String::new();
    let mut x: u32 = 12345;
    while g.len() < 1_000_000 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        g.push(b"abcdefghij KLMNOP0123456789=<-,.\"#!$\n"[(x >> 16) as usize % 37] as char);
    }
    let garbage = write(dir.path(), "g.patch", &g);
    let o = analog(&["run", garbage.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(err.starts_with("error[not-a-patch]"), "{err}");
    assert!(err.contains("is this the right file?"), "{err}");
    assert!(err.len() < 8000, "{} bytes", err.len());
}

#[test]
fn many_errors_are_shown_up_to_the_cap_and_the_rest_counted() {
    let dir = tempfile::tempdir().unwrap();
    // 300 well-formed lines, each naming a source that does not exist: a patch, not noise.
    let mut text = String::new();
    for i in 1..=300 {
        text.push_str(&format!("integrator A{i:02} <- B{i:02}\n"));
    }
    let p = write(dir.path(), "many.patch", &text);
    let o = analog(&["run", p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    let cap = analog::diagnostic::MAX_SHOWN;
    assert_eq!(err.matches("error[unknown-name]").count(), cap, "{err}");
    let name = p.display();
    assert!(
        err.ends_with(&format!(
            "… and {} more errors (not shown)\n\nerror: 300 error(s) in {name}\n",
            300 - cap
        )),
        "{err}"
    );
    // --json stays complete: every finding, for machines.
    let o = analog(&["check", "--json", p.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["findings"].as_array().unwrap().len(), 300);
}

#[test]
fn a_hint_suggests_only_a_name_of_the_same_kind() {
    let dir = tempfile::tempdir().unwrap();
    // Q01's line fails to parse, so Q01 is unknown where A01 reads it: A01 is one edit away
    // but is an amplifier; the hint may only offer a pot.
    let p = write(
        dir.path(),
        "h.patch",
        "integrator A01 ic=1 <- Q01\npot Q01 0.5x <- A01\npot Q02 0.5 <- A01\nintegrator A02 <- Q02, C01\ncomparator C02 <- A01\n",
    );
    let o = analog(&["run", p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    let name = p.display();
    for want in [
        format!("error[unknown-name]: unknown name `Q01`\n  ┌─ {name}:1:24\n  │\n1 │ integrator A01 ic=1 <- Q01\n  │                        ^^^\n  │\n  = hint: did you mean `Q02`?\n"),
        format!("error[unknown-name]: unknown name `C01`\n  ┌─ {name}:4:24\n  │\n4 │ integrator A02 <- Q02, C01\n  │                        ^^^\n  │\n  = hint: did you mean `C02`?\n"),
    ] {
        assert!(err.contains(&want), "missing {want:?} in\n{err}");
    }
    assert!(!err.contains("`A01`?"), "{err}");
    // A line of unknown kind declares nothing: its uses point at it, with no guess.
    let p = write(
        dir.path(),
        "k.patch",
        "integrator A01 ic=1 <- Q01\npott Q01 0.5 <- A01\n",
    );
    let o = analog(&["run", p.to_str().unwrap()]);
    let err = stderr(&o);
    let name = p.display();
    let want = format!("error[unknown-name]: `Q01` is not declared: its line has an error\n  ┌─ {name}:1:24\n  │\n1 │ integrator A01 ic=1 <- Q01\n  │                        ^^^\n2 │ pott Q01 0.5 <- A01\n  │      --- declared here with an unknown kind\n  │\n  = hint: fix that line and this use resolves\n");
    assert!(err.contains(&want), "missing {want:?} in\n{err}");
    assert!(
        err.ends_with(&format!("error: 2 error(s) in {name}\n")),
        "{err}"
    );
}

#[test]
fn every_command_reports_every_error_of_the_file_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "t.patch",
        "run time=0.001 dt=0.01\nintegrator A01 ic=1 <- A01*4\nrecord x <- A01\n",
    );
    let name = p.display();
    let timing = format!("error[bad-timing]: the patch's dt 0.01 is longer than the run (0.001 s); make the step smaller than the run\n  ┌─ {name}:1:1\n");
    let gain = format!("error[bad-gain]: pace231r has no input gain 4\n  ┌─ {name}:2:28\n");
    let o = analog(&["check", p.to_str().unwrap()]);
    assert_eq!(code(&o), 1);
    let out = stdout(&o);
    assert!(!out.contains("error(s) in"), "the reason is lost:\n{out}");
    for want in [&timing, &gain] {
        assert!(
            out.contains(want.as_str()),
            "check: missing {want:?} in\n{out}"
        );
    }
    assert!(out.ends_with("FAILED: 2 error(s), 0 warning(s)\n"), "{out}");
    for cmd in [
        &["run"][..],
        &["linear"],
        &["roots", "--pot", "Q01=0:1:0.5"],
    ] {
        let mut args = cmd.to_vec();
        args.insert(1, p.to_str().unwrap());
        let o = analog(&args);
        assert_eq!(code(&o), 2, "{cmd:?}");
        let err = stderr(&o);
        for want in [&timing, &gain] {
            assert!(
                err.contains(want.as_str()),
                "{cmd:?}: missing {want:?} in\n{err}"
            );
        }
        assert!(
            err.ends_with(&format!("error: 2 error(s) in {name}\n")),
            "{err}"
        );
    }
}
