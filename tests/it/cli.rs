//! The real binary: every documented error gives its message and exit code.

use crate::common::*;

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

// ── outputs: what a path stands for is kept; nothing coincides; closed pipes; signals ──

/// A lag driven by a sine: y' = −(y + u), so y/u = −1/(s + 1).
const LAG: &str = "run time=2 dt=1e-3 interval=1e-2\n\
    sine F01 amplitude=10 freq=1\n\
    integrator A01 <- A01, F01\n\
    record u <- F01\n\
    record y <- A01\n";

/// OSC's ω: 10 × its pots' setting 0.6283, in rad/s.
const OSC_OMEGA: f64 = 10.0 * 0.6283;

/// The rows a 2 s run of OSC records every 0.01 s (t = 0 and the end included).
const OSC_ROWS: usize = 201;

fn osc_csv(path: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        OSC,
        "--time",
        "2",
        "-q",
        "--csv",
        path.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    analog(&args)
}

/// A whole CSV of a 2 s run of OSC: its header and every row, each with x = cos ωt.
fn assert_whole_osc(text: &str) {
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,x,v");
    assert_eq!(lines.len(), 1 + OSC_ROWS, "{}", lines.last().unwrap());
    for l in &lines[1..] {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        // To the integration error of RK4 at dt = 1 ms.
        assert!((f[1] - (OSC_OMEGA * f[0]).cos()).abs() < 1e-6, "{l}");
    }
    assert!(lines[OSC_ROWS].starts_with("2,"), "{}", lines[OSC_ROWS]);
}

fn temporaries_in(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".analog-"))
        .collect()
}

#[cfg(unix)]
#[test]
fn a_symlinked_output_is_written_through_to_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("data");
    std::fs::create_dir(&sub).unwrap();
    let target = write(&sub, "trace.csv", "old\n");
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink("data/trace.csv", &link).unwrap();
    let o = osc_csv(&link, &[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(
        std::fs::read_link(&link).unwrap(),
        std::path::Path::new("data/trace.csv")
    );
    assert_whole_osc(&std::fs::read_to_string(&target).unwrap());
    assert!(temporaries_in(&sub).is_empty() && temporaries_in(dir.path()).is_empty());
    // A dangling link creates its target, as `>` does.
    let dangling = dir.path().join("new.csv");
    std::os::unix::fs::symlink("data/fresh.csv", &dangling).unwrap();
    let o = osc_csv(&dangling, &[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_whole_osc(&std::fs::read_to_string(sub.join("fresh.csv")).unwrap());
    // A loop of links is an output error, not a hang.
    std::os::unix::fs::symlink("loop2", dir.path().join("loop1")).unwrap();
    std::os::unix::fs::symlink("loop1", dir.path().join("loop2")).unwrap();
    let o = osc_csv(&dir.path().join("loop1"), &[]);
    assert_eq!(code(&o), 4, "{}", stderr(&o));
    assert!(
        stderr(&o).ends_with(": too many levels of symbolic links\n"),
        "{}",
        stderr(&o)
    );
}

#[cfg(unix)]
#[test]
fn a_hard_linked_output_keeps_its_links() {
    use std::os::unix::fs::MetadataExt;
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.csv", "old content, longer than nothing\n");
    let b = dir.path().join("b.csv");
    std::fs::hard_link(&a, &b).unwrap();
    let ino = std::fs::metadata(&a).unwrap().ino();
    let o = osc_csv(&b, &[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for p in [&a, &b] {
        let m = std::fs::metadata(p).unwrap();
        assert_eq!((m.ino(), m.nlink()), (ino, 2), "{}", p.display());
        assert_whole_osc(&std::fs::read_to_string(p).unwrap());
    }
    assert!(temporaries_in(dir.path()).is_empty());
}

#[cfg(unix)]
#[test]
fn a_read_only_output_is_refused_unless_forced() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let golden = write(dir.path(), "golden.csv", "t,x\n0,1\n");
    std::fs::set_permissions(&golden, std::fs::Permissions::from_mode(0o444)).unwrap();
    // Refused before the run (also as root, who could write it): exit 4, the file unchanged.
    let o = osc_csv(&golden, &[]);
    assert_eq!(code(&o), 4, "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "error: {}: the file is read-only (mode 0444); it is left as it is — add --force to replace it\n",
            golden.display()
        )
    );
    assert_eq!(std::fs::read_to_string(&golden).unwrap(), "t,x\n0,1\n");
    // Every command that writes refuses it.
    let g = golden.to_str().unwrap();
    let lag = write(dir.path(), "lag.patch", LAG);
    for args in [
        vec![
            "roots",
            "patches/mode1.patch",
            "--pot",
            "Q15=0:1:0.5",
            "--csv",
            g,
        ],
        vec![
            "freq",
            lag.to_str().unwrap(),
            "--input",
            "u",
            "--output",
            "y",
            "--from",
            "1",
            "--to",
            "1",
            "--points",
            "1",
            "--csv",
            g,
        ],
    ] {
        let o = analog(&args);
        assert_eq!(code(&o), 4, "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("read-only"), "{}", stderr(&o));
    }
    // --force replaces it and keeps its mode.
    let o = osc_csv(&golden, &["--force"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_whole_osc(&std::fs::read_to_string(&golden).unwrap());
    let mode = std::fs::metadata(&golden).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o444);
}

#[cfg(unix)]
#[test]
fn special_files_are_written_directly_never_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    // A FIFO: a reader gets the whole CSV, and the FIFO stays a FIFO.
    let fifo = dir.path().join("f");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = osc_csv(&fifo, &[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_whole_osc(&reader.join().unwrap());
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    assert!(temporaries_in(dir.path()).is_empty());
    // A character device: our own copy of the null device where we may make one (root), so a
    // failure could never replace the real /dev/null.
    let null = dir.path().join("null");
    let mknod = std::process::Command::new("mknod")
        .arg(&null)
        .args(["c", "1", "3"])
        .output();
    if mknod.is_ok_and(|m| m.status.success()) {
        let o = osc_csv(&null, &[]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let t = std::fs::symlink_metadata(&null).unwrap().file_type();
        assert!(t.is_char_device(), "{t:?}");
        assert!(temporaries_in(dir.path()).is_empty());
    }
}

#[test]
fn a_dash_writes_each_csv_to_standard_output() {
    // run: the CSV alone on stdout, the summary moved to stderr.
    let o = analog(&["run", OSC, "--time", "2", "--csv", "-"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_whole_osc(&stdout(&o));
    assert!(stderr(&o).contains("overloads: none"), "{}", stderr(&o));
    // linear: y/u = −1/(s + 1), gain 1/√(1 + ω²).
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "lag.patch", LAG);
    let o = analog(&[
        "linear",
        p.to_str().unwrap(),
        "--input",
        "u",
        "--output",
        "y",
        "--from",
        "0.1",
        "--to",
        "10",
        "--points",
        "3",
        "--log",
        "--csv",
        "-",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "freq_hz,gain,phase_deg");
    assert_eq!(lines.len(), 4, "{out}");
    for l in &lines[1..] {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let w = 2.0 * std::f64::consts::PI * f[0];
        assert!((f[1] - 1.0 / (1.0 + w * w).sqrt()).abs() < 1e-6, "{l}");
    }
    // roots: `pot,re,im`; mode1 has its rows for each of the 3 settings.
    let o = analog(&[
        "roots",
        "patches/mode1.patch",
        "--pot",
        "Q15=0:1:0.5",
        "--csv",
        "-",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("Q15,re,im\n"), "{out}");
    assert!(
        stderr(&o).contains("stability limit: Q15 = 0.9240"),
        "{}",
        stderr(&o)
    );
    // --measure-csv - as well.
    let o = analog(&["run", OSC, "--time", "2", "--measure", "--measure-csv", "-"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stdout(&o).starts_with("channel,setting,peak,"),
        "{}",
        stdout(&o)
    );
    // Two outputs cannot share stdout, and a plot is never written there.
    let o = analog(&["run", OSC, "--csv", "-", "--measure", "--measure-csv", "-"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("are the same file"), "{}", stderr(&o));
    let o = analog(&["run", OSC, "--plot", "-"]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error: --plot -: a plot is written to a file (.png or .svg); `-` (standard output) is for CSV\n"
    );
}

#[test]
fn outputs_that_coincide_with_each_other_or_an_input_are_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let golden = write(dir.path(), "g.csv", "t,x,v\n0,1,0\n");
    let inc = write(
        dir.path(),
        "osc.inc",
        &std::fs::read_to_string(OSC).unwrap(),
    );
    let patch = write(dir.path(), "p.patch", "include \"osc.inc\"\n");
    let p = patch.to_str().unwrap();
    let g = golden.to_str().unwrap();
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec!["--csv".into(), g.into(), "--expect".into(), g.into()],
            format!("error: --csv {g} is the golden trace of --expect {g}: the run would replace it and then compare with itself; write the trace to another file\n"),
        ),
        (
            // Another spelling of the same file.
            vec!["--csv".into(), format!("{}/./g.csv", dir.path().display()), "--expect".into(), g.into()],
            "is the golden trace of --expect".into(),
        ),
        (
            vec!["--pot".into(), "Q01=0.5,0.6".into(), "--plot".into(), d("a.svg"), "--measure".into(), "--measure-plot".into(), d("a.svg")],
            format!("error: --plot {0} and --measure-plot {0} are the same file: one would overwrite the other; give each output its own file\n", d("a.svg")),
        ),
        (
            vec!["--csv".into(), d("x"), "--measure".into(), "--measure-csv".into(), d("x")],
            format!("error: --csv {0} and --measure-csv {0} are the same file: one would overwrite the other; give each output its own file\n", d("x")),
        ),
        (
            vec!["--csv".into(), inc.to_str().unwrap().into()],
            format!("error: {}: refusing to overwrite the included file {} with an output (--csv)\n", inc.display(), dir.path().join("osc.inc").display()),
        ),
        (
            vec!["--csv".into(), p.into()],
            format!("error: {p}: refusing to overwrite the input patch with an output (--csv)\n"),
        ),
    ];
    for (extra, want) in cases {
        let mut args = vec!["run".to_string(), p.to_string(), "-q".into()];
        args.extend(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = analog(&args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        if want.starts_with("error:") {
            assert_eq!(stderr(&o), want, "{args:?}");
        } else {
            assert!(stderr(&o).contains(&want), "{args:?}: {}", stderr(&o));
        }
        assert!(stdout(&o).is_empty(), "it did not run: {}", stdout(&o));
    }
    assert_eq!(std::fs::read_to_string(&golden).unwrap(), "t,x,v\n0,1,0\n");
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["g.csv", "osc.inc", "p.patch"]);
    #[cfg(unix)]
    {
        // A hard link to the golden file, and a symlink to the patch, are the same files.
        let hard = dir.path().join("hard.csv");
        std::fs::hard_link(&golden, &hard).unwrap();
        let o = analog(&[
            "run",
            p,
            "-q",
            "--csv",
            hard.to_str().unwrap(),
            "--expect",
            g,
        ]);
        assert_eq!(code(&o), 2, "{}", stderr(&o));
        let soft = dir.path().join("soft.patch");
        std::os::unix::fs::symlink("p.patch", &soft).unwrap();
        let o = analog(&["run", p, "-q", "--csv", soft.to_str().unwrap()]);
        assert_eq!(code(&o), 2, "{}", stderr(&o));
        assert!(stderr(&o).contains("refusing to overwrite the input patch"));
        assert_eq!(std::fs::read_to_string(&golden).unwrap(), "t,x,v\n0,1,0\n");
    }
    // The machine profile (from --machine or the patch's `machine` line) is an input too.
    let profile = dir.path().join("m.toml");
    std::fs::copy("patches/profiles/pace231r-gain4.toml", &profile).unwrap();
    let before = std::fs::read(&profile).unwrap();
    let m = profile.to_str().unwrap();
    let o = analog(&["run", OSC, "-q", "--machine", m, "--csv", m]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "error: {m}: refusing to overwrite the machine profile {m} with an output (--csv)\n"
        )
    );
    assert_eq!(std::fs::read(&profile).unwrap(), before);
    // The analyses check their outputs the same way.
    let o = analog(&[
        "roots",
        "patches/mode1.patch",
        "--pot",
        "Q15=0:1:0.5",
        "--csv",
        "patches/mode1.patch",
    ]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("refusing to overwrite the input patch"),
        "{}",
        stderr(&o)
    );
}

/// Runs `analog` with its standard output a pipe whose reader is already gone.
#[cfg(unix)]
fn with_closed_stdout(args: &[&str]) -> std::process::Output {
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_analog"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

#[cfg(unix)]
#[test]
fn a_closed_standard_output_ends_the_report_quietly_and_costs_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("o.csv");
    let c = csv.to_str().unwrap();
    let lag = write(dir.path(), "lag.patch", LAG);
    let l = lag.to_str().unwrap();
    let quiet = |o: &std::process::Output, what: &str| {
        assert_eq!(code(o), 0, "{what}: {}", stderr(o));
        assert!(!stderr(o).contains("panicked"), "{what}: {}", stderr(o));
        assert!(!stderr(o).contains("Broken pipe"), "{what}: {}", stderr(o));
    };
    // roots: 1001 settings, every eigenvalue of each in the CSV.
    let o = with_closed_stdout(&[
        "roots",
        "patches/fig12.patch",
        "--pot",
        "Q15=0:1:0.001",
        "--csv",
        c,
    ]);
    quiet(&o, "roots");
    let text = std::fs::read_to_string(&csv).unwrap();
    let settings: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    let mut distinct = settings.clone();
    distinct.dedup();
    assert_eq!(distinct.len(), 1001);
    assert_eq!(settings.len() % 1001, 0);
    assert_eq!(*distinct.last().unwrap(), "1");
    // run with a pot list: the long CSV holds every run.
    let o = with_closed_stdout(&[
        "run",
        OSC,
        "--time",
        "2",
        "--pot",
        "Q01=0.6283,0.6283,0.6283",
        "--csv",
        c,
    ]);
    quiet(&o, "run");
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().count(),
        1 + 3 * OSC_ROWS
    );
    // linear and freq.
    let o = with_closed_stdout(&[
        "linear", l, "--input", "u", "--output", "y", "--from", "0.1", "--to", "10", "--points",
        "50", "--csv", c,
    ]);
    quiet(&o, "linear");
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 51);
    let o = with_closed_stdout(&[
        "freq", l, "--input", "u", "--output", "y", "--from", "0.5", "--to", "1", "--points", "2",
        "--csv", c,
    ]);
    quiet(&o, "freq");
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 3);
    // --realtime streams its table into the closed pipe and still writes the whole trace.
    let o = with_closed_stdout(&["run", OSC, "--time", "2", "--realtime=100", "--csv", c]);
    quiet(&o, "realtime");
    assert_whole_osc(&std::fs::read_to_string(&csv).unwrap());
    // A failed comparison keeps its exit code.
    let golden = write(dir.path(), "g.csv", "t,x,v\n0,0,0\n2,0,0\n");
    let o = with_closed_stdout(&[
        "run",
        OSC,
        "--time",
        "2",
        "--expect",
        golden.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

#[cfg(unix)]
fn signal(child: &std::process::Child, sig: &str) {
    let ok = std::process::Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

#[cfg(unix)]
#[test]
fn a_signal_while_a_large_csv_is_written_leaves_no_temporary_file() {
    use std::process::{Command, Stdio};
    for sig in ["-INT", "-TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let csv = write(dir.path(), "big.csv", "the old trace\n");
        // 2·10⁶ rows: long enough to be caught while it is written.
        let mut child = Command::new(env!("CARGO_BIN_EXE_analog"))
            .args([
                "run",
                OSC,
                "-q",
                "--time",
                "200",
                "--dt",
                "1e-4",
                "--interval",
                "1e-4",
                "--csv",
            ])
            .arg(&csv)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait for the temporary file, then interrupt.
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                panic!("{sig}: the run ended ({s}) before its temporary file was seen");
            }
            if !temporaries_in(dir.path()).is_empty() {
                signal(&child, sig);
                break child.wait().unwrap();
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        };
        assert_eq!(status.code(), Some(130), "{sig}");
        assert!(
            temporaries_in(dir.path()).is_empty(),
            "{sig}: {:?}",
            temporaries_in(dir.path())
        );
        assert_eq!(
            std::fs::read_to_string(&csv).unwrap(),
            "the old trace\n",
            "{sig}"
        );
    }
}

#[cfg(unix)]
#[test]
fn a_signal_stops_a_realtime_run_with_its_outputs_and_exit_130() {
    use std::io::BufRead;
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("rt.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_analog"))
        .args(["run", OSC, "--time", "1000", "--realtime=10", "--csv"])
        .arg(&csv)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The table's header and first row: the run is under way.
    let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    for _ in 0..2 {
        line.clear();
        out.read_line(&mut line).unwrap();
    }
    signal(&child, "-INT");
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut out, &mut rest).unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let err = stderr(&o);
    let stopped: f64 = err
        .split("stopped at ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .unwrap_or_else(|| panic!("{err}"))
        .parse()
        .unwrap();
    assert!(stopped < 1000.0, "{err}");
    assert!(
        rest.contains("overloads: none"),
        "the summary follows: {rest}"
    );
    // The CSV is whole up to the stop: one row per 0.01 s, the last at the stopped time.
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    let last: f64 = rows
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((last - stopped).abs() < 1e-9, "{last} vs {stopped}");
    assert_eq!(rows.len(), (stopped / 0.01).round() as usize + 1);
    for r in &rows {
        let f: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        assert!((f[1] - (OSC_OMEGA * f[0]).cos()).abs() < 1e-6, "{r}");
    }
    assert!(temporaries_in(dir.path()).is_empty());
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_behind_standard_output_is_an_output_error() {
    use std::process::{Command, Stdio};
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_analog"))
        .args(["run", OSC])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::from(full))
        .output()
        .unwrap();
    assert_eq!(code(&o), 4, "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        "error: standard output: No space left on device (os error 28)\n"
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
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["w.csv", "w.png", "wide.patch"],
        "no temporary file is left"
    );
}

/// The full figure of the README's performance section (about two minutes in release mode):
/// `cargo test --release --test it -- --ignored cli::fig13_for_5e7_steps`.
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
