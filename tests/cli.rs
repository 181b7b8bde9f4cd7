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

/// One slow ramp (Euler is exact for it: A01 = −0.1 V/s · t) recorded on 16 channels, every
/// step: 17 values, 136 bytes a row if a run kept its trace.
fn wide_patch() -> String {
    let mut p = String::from(
        "title \"wide\"\nrun time=1 dt=1e-4 interval=1e-4 method=euler\n\
         integrator A01 \"ramp\" <- Q01\npot Q01 \"rate\" 0.0010 <- +REF\n",
    );
    for i in 1..=16 {
        p += &format!("record c{i:02} <- A01 scale=0.01 unit=V\n");
    }
    p
}

#[cfg(unix)]
#[test]
fn long_runs_stream_in_bounded_memory() {
    const CAP: u64 = 64 << 20;
    let dir = tempfile::tempdir().unwrap();
    let patch = write(dir.path(), "wide.patch", &wide_patch());
    let patch = patch.to_str().unwrap();
    // 5·10⁶ rows: 680 MB as a trace, ten times the cap. The summary and a plot stream.
    let png = dir.path().join("w.png");
    let (code, rss) = peak_rss(&[
        "run",
        patch,
        "--time",
        "500",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(rss < CAP, "peak RSS {} MB for a 5e6-row run", rss >> 20);
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    // 10⁶ rows to a CSV (136 MB as a trace): written as computed, whole at the end.
    let csv = dir.path().join("w.csv");
    let (code, rss) = peak_rss(&[
        "run",
        patch,
        "--time",
        "100",
        "--quiet",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(rss < CAP, "peak RSS {} MB for a 1e6-row CSV", rss >> 20);
    use std::io::BufRead;
    let file = std::io::BufReader::new(std::fs::File::open(&csv).unwrap());
    let (mut rows, mut last) = (0usize, String::new());
    for line in file.lines() {
        last = line.unwrap();
        rows += 1;
    }
    assert_eq!(rows, 1 + 1_000_001, "header and one row per step");
    let cells: Vec<f64> = last.split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(cells.len(), 17);
    assert_eq!(cells[0], 100.0);
    // A01 = −0.1 V/s · 100 s, scaled by 0.01; Euler sums 10⁶ equal increments.
    for &v in &cells[1..] {
        assert!((v + 0.1).abs() < 1e-9, "{v}");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 4, "no temporary file is left");
}

/// The full figure of the README's performance section (about two minutes in release mode):
/// `cargo test --release --test cli -- --ignored fig13_for_5e7_steps`.
#[cfg(unix)]
#[test]
#[ignore]
fn fig13_for_5e7_steps_stays_under_64_mb() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("fig13.csv");
    let run = [
        "run",
        "patches/fig13.patch",
        "--time",
        "5000",
        "--interval",
        "1e-3",
    ];
    let (code, quiet) = peak_rss(&[&run[..], &["--quiet"]].concat());
    assert_eq!(code, 0);
    let (code, with_csv) = peak_rss(&[&run[..], &["--csv", csv.to_str().unwrap()]].concat());
    assert_eq!(code, 0);
    eprintln!(
        "peak RSS: --quiet {:.1} MB, --csv {:.1} MB",
        quiet as f64 / 1048576.0,
        with_csv as f64 / 1048576.0
    );
    let rows = std::fs::read(&csv)
        .unwrap()
        .iter()
        .filter(|&&b| b == b'\n')
        .count();
    assert_eq!(rows, 1 + 5_000_001);
    assert!(quiet < 64 << 20 && with_csv < 64 << 20);
}
