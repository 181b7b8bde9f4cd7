//! Mode control: IC, OP and HOLD sequences and rep-op, against closed forms.
#![allow(clippy::needless_range_loop)] // rows are indexed across several columns

use crate::common::run;
use crate::common::*;
use analog::compiler::{compile, Compiled};
use analog::error::Error;
use analog::modes::{Mode, Schedule};
use analog::setup::Request;
use analog::simulate::Run;
use analog::source::SourceFile;

/// dx/dt = +5 V/s from ic = 10 V: −(0.05 · −100 V) at gain 1.
const RAMP: &str = "run dt=0.01 interval=0.1\n\
    modes ic=0.5 op=2 hold=1 op=1\n\
    integrator A01 ic=10 <- Q01\n\
    pot Q01 0.05 <- -REF\n\
    record x <- A01\n";

/// ẍ = −x from x = 100, ẋ = 0: x = 100 cos t.
const OSC: &str = "run dt=1e-3 interval=1e-2\n\
    integrator A01 ic=100 <- A02\n\
    integrator A02 <- A03\n\
    inverter A03 <- A01\n\
    record x <- A01\n\
    record v <- A02\n";

fn compiled(text: &str) -> Compiled {
    compile(&SourceFile::new("t.patch", text)).unwrap_or_else(|e| panic!("{e}"))
}

fn sequence(pairs: &[(&str, f64)]) -> Option<Schedule> {
    Some(Schedule::sequence(pairs).unwrap())
}

fn with(schedule: Option<Schedule>) -> Request {
    Request {
        schedule,
        ..Request::default()
    }
}

fn run_ok(c: &mut Compiled, s: &Request) -> Run {
    run(c, s).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_ramp_is_held_in_ic_and_hold_and_continues_after_hold() {
    let r = run_ok(&mut compiled(RAMP), &Request::default());
    let tr = &r.trace;
    let x = tr.column("x").unwrap();
    // Closed form over machine time m: held at 10 in IC, +5 V/s in OP, held in HOLD.
    let expect = |m: f64| -> (f64, f64, Mode) {
        if m < 0.5 - 1e-9 {
            (10.0, 0.0, Mode::Ic)
        } else if m <= 2.5 + 1e-9 {
            (10.0 + 5.0 * (m - 0.5), m - 0.5, Mode::Op)
        } else if m <= 3.5 + 1e-9 {
            (20.0, 2.0, Mode::Hold)
        } else {
            (20.0 + 5.0 * (m - 3.5), 2.0 + (m - 3.5), Mode::Op)
        }
    };
    // One row every 0.1 s from 0 to 4.5 s: the boundaries are recorded once.
    assert_eq!(tr.len(), 46);
    for i in 0..tr.len() {
        let m = tr.time[i];
        assert!((m - 0.1 * i as f64).abs() < 1e-9, "row {i} at {m}");
        let (want, problem, mode) = expect(m);
        assert!((x[i] - want).abs() < 1e-9, "x({m}) = {} not {want}", x[i]);
        assert!(
            (tr.problem_time[i] - problem).abs() < 1e-9,
            "t_problem({m})"
        );
        let (_, got) = tr.segment_of(i).unwrap();
        // A boundary row belongs to the segment that ends there (IC's end, OP's end).
        if (m - 0.5).abs() > 1e-9 && (m - 2.5).abs() > 1e-9 && (m - 3.5).abs() > 1e-9 {
            assert_eq!(got, mode, "mode at {m}");
        }
    }
    assert_eq!(tr.segment_of(5), Some((1, Mode::Ic)));
    assert_eq!(tr.segment_of(25), Some((2, Mode::Op)));
    assert_eq!(tr.segment_of(35), Some((3, Mode::Hold)));
    assert_eq!(tr.segment_of(45), Some((4, Mode::Op)));
    // OP steps only: 2 s + 1 s at 0.01 s.
    assert_eq!(r.report.steps, 300);
    assert!((r.problem_time() - 3.0).abs() < 1e-12);
    assert!((r.config.time - 4.5).abs() < 1e-12);
}

#[test]
fn an_oscillator_held_mid_period_resumes_on_the_same_sine() {
    let mut c = compiled(OSC);
    let r = run_ok(
        &mut c,
        &with(sequence(&[("op", 2.0), ("hold", 1.5), ("op", 3.0)])),
    );
    let tr = &r.trace;
    let (x, v) = (tr.column("x").unwrap(), tr.column("v").unwrap());
    for i in 0..tr.len() {
        let m = tr.time[i];
        // Problem time: m in the first OP, 2 during HOLD, m − 1.5 after.
        let t = if m <= 2.0 {
            m
        } else if m <= 3.5 {
            2.0
        } else {
            m - 1.5
        };
        assert!((x[i] - 100.0 * t.cos()).abs() < 1e-6, "x({m})");
        // v = −∫ −x... : A02 = −∫ A03 = ∫ x = 100 sin t.
        assert!((v[i] - 100.0 * t.sin()).abs() < 1e-6, "v({m})");
        assert!((tr.problem_time[i] - t).abs() < 1e-9);
    }
    assert!((tr.time.last().unwrap() - 6.5).abs() < 1e-9);
    let flat = tr.time.iter().filter(|&&m| m > 2.0 && m < 3.5).count();
    assert_eq!(flat, 149, "HOLD recorded at the interval");
}

#[test]
fn an_op_segment_ends_exactly_even_off_the_step_grid() {
    // 0.2505 s of OP at dt = 1e-3: the last step is shortened, the segment ends on time.
    let mut c = compiled(OSC);
    let r = run_ok(&mut c, &with(sequence(&[("op", 0.2505), ("hold", 0.1)])));
    let tr = &r.trace;
    let x = tr.column("x").unwrap();
    let end = tr
        .time
        .iter()
        .position(|&m| (m - 0.2505).abs() < 1e-12)
        .expect("a row at the end of OP");
    assert!((x[end] - 100.0 * 0.2505f64.cos()).abs() < 1e-8);
    assert!((tr.problem_time[end] - 0.2505).abs() < 1e-12);
    assert_eq!(*x.last().unwrap(), x[end]);
    assert_eq!(r.report.steps, 251);
}

#[test]
fn ic_after_op_resets_the_problem_with_two_rows_at_the_instant() {
    let mut c = compiled(OSC);
    let r = run_ok(
        &mut c,
        &with(sequence(&[("op", 1.0), ("ic", 0.5), ("op", 1.0)])),
    );
    let tr = &r.trace;
    let x = tr.column("x").unwrap();
    let at: Vec<usize> = (0..tr.len())
        .filter(|&i| (tr.time[i] - 1.0).abs() < 1e-12)
        .collect();
    assert_eq!(
        at.len(),
        2,
        "the value before and the initial condition after"
    );
    assert!((x[at[0]] - 100.0 * 1f64.cos()).abs() < 1e-6);
    assert_eq!(x[at[1]], 100.0);
    assert_eq!(tr.problem_time[at[1]], 0.0);
    // After the reset the problem starts again: x(2.5) = 100 cos 1.
    assert!((x.last().unwrap() - 100.0 * 1f64.cos()).abs() < 1e-6);
    assert!((tr.problem_time.last().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn sources_see_problem_time_only_in_op() {
    let text = "run dt=0.01 interval=0.1\n\
        modes ic=1 op=1 hold=0.5 op=1\n\
        step S01 time=0.5 level=10\n\
        sine S02 amplitude=10 freq=0.25\n\
        integrator A01 <- S01\n\
        record s <- S01\n\
        record w <- S02\n";
    let r = run_ok(&mut compiled(text), &Request::default());
    let tr = &r.trace;
    let (s, w) = (tr.column("s").unwrap(), tr.column("w").unwrap());
    for i in 0..tr.len() {
        let p = tr.problem_time[i];
        let want_s = if p >= 0.5 - 1e-9 { 10.0 } else { 0.0 };
        assert_eq!(
            s[i], want_s,
            "step at machine {} (OP clock {p})",
            tr.time[i]
        );
        let want_w = 10.0 * (2.0 * std::f64::consts::PI * 0.25 * p).sin();
        assert!((w[i] - want_w).abs() < 1e-9);
    }
    // The step fires 0.5 s into OP: machine time 1.5 s.
    let first = (0..tr.len()).find(|&i| s[i] != 0.0).unwrap();
    assert!((tr.time[first] - 1.5).abs() < 1e-9);
}

#[test]
fn each_repetition_equals_the_single_run() {
    let mut c = compiled(OSC);
    let single = run_ok(
        &mut c,
        &Request {
            time: Some(1.5),
            ..Request::default()
        },
    );
    let reps = run_ok(
        &mut c,
        &with(Some(
            Schedule::repop(&[("op", 1.5), ("ic", 0.2), ("count", 4.0)]).unwrap(),
        )),
    );
    let n = single.trace.len();
    assert_eq!(n, 151);
    let tr = &reps.trace;
    assert_eq!(tr.len(), 4 * n);
    let x = tr.column("x").unwrap();
    for rep in 0..4 {
        for i in 0..n {
            let k = rep * n + i;
            assert_eq!(tr.rep[k], rep as u32 + 1);
            assert_eq!(tr.time[k], single.trace.time[i]);
            assert_eq!(x[k], single.trace.column("x").unwrap()[i]);
            assert!((x[k] - 100.0 * tr.time[k].cos()).abs() < 1e-6);
            assert_eq!(tr.problem_time[k], tr.time[k]);
        }
    }
    assert_eq!(reps.report.steps, 4 * single.report.steps);
    assert!((reps.config.time - 4.0 * 1.7).abs() < 1e-12);
}

fn last_number(line: &str) -> f64 {
    line.rsplit(',').next().unwrap().parse().unwrap()
}

#[test]
fn the_cli_writes_segments_and_reps_and_rejects_conflicts() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ramp.patch", RAMP);
    let csv = dir.path().join("r.csv");
    let o = analog(&["run", p.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("4.5 s machine time, 3 s problem time (time scale 1)"),
        "{out}"
    );
    assert!(
        out.contains("modes: ic 0.5 s · op 2 s · hold 1 s · op 1 s"),
        "{out}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,t_problem,segment,mode,x");
    assert_eq!(lines[1], "0,0,1,ic,10");
    assert!(lines[31].starts_with("3,2,3,hold,"), "{}", lines[31]);
    assert!((last_number(lines[31]) - 20.0).abs() < 1e-9);
    assert_eq!(lines.len(), 47);

    // --modes overrides the patch; the row at 1 s is in the second segment's OP.
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--modes",
        "op=1,hold=0.5",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let last = text.lines().last().unwrap();
    assert!(last.starts_with("1.5,1,2,hold,"), "{last}");
    assert!((last_number(last) - 15.0).abs() < 1e-9);

    // Rep-op in long format: rep first, each repetition from t = 0.
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--repop",
        "op=0.3,ic=0.1,count=3",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "rep,t,t_problem,x");
    assert_eq!(lines.len(), 1 + 3 * 4);
    assert_eq!(lines[1], "1,0,0,10");
    assert_eq!(lines[5], "2,0,0,10");
    assert!(lines[12].starts_with("3,0.3,0.3,"), "{}", lines[12]);
    assert!((last_number(lines[12]) - 11.5).abs() < 1e-9);

    for (args, want) in [
        (
            vec!["--time", "5"],
            "--time 5 conflicts with the mode schedule (ic 0.5 s · op 2 s · hold 1 s · op 1 s), which runs 4.5 s",
        ),
        (vec!["--modes", "ic=1,run=2"], "--modes ic=1,run=2: unknown mode `run`"),
        (vec!["--modes", "ic=1"], "never computes"),
        (
            vec!["--repop", "op=1,count=3"],
            "--repop op=1,count=3: rep-op needs `ic=`",
        ),
        (
            vec!["--repop", "op=1,ic=0.1"],
            "runs until stopped, and only a real-time run (--realtime) can be stopped",
        ),
        (
            vec!["--repop", "op=1,ic=0.1", "--realtime=100", "--time", "3"],
            "--time 3: the schedule (rep-op until stopped × (ic 0.1 s, op 1 s)) runs until stopped",
        ),
        (
            vec!["--repop", "op=1,ic=0.1,count=2", "--pot", "Q01=0.1,0.2"],
            "rep-op repeats one setting",
        ),
        (
            vec!["--modes", "op=0.001"],
            "the patch's dt 0.01 is longer than the run",
        ),
        (
            vec!["--modes", "op=1,hold=1,op=0.005"],
            "the patch's dt 0.01 is longer than the shortest OP segment (0.005 s)",
        ),
    ] {
        let mut all = vec!["run", p.to_str().unwrap()];
        all.extend(args.iter().copied());
        let o = analog(&all);
        assert_eq!(code(&o), 2, "{args:?}");
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--modes",
        "op=1",
        "--repop",
        "op=1,ic=1,count=1",
    ]);
    assert_eq!(code(&o), 2);
}

#[test]
fn a_bad_schedule_in_the_patch_is_located() {
    let cases = [
        (
            "modes ic=0.5 op=-2\n",
            "bad-value",
            "`op` must be a positive number of machine seconds, not -2",
            1,
            17,
        ),
        (
            "modes ic=0.5 compute=2\n",
            "unknown-setting",
            "unknown mode `compute`",
            1,
            14,
        ),
        (
            "repop op=1 count=2\n",
            "missing-setting",
            "rep-op needs `ic=`",
            1,
            1,
        ),
        (
            "repop op=1 ic=0.1 count=2.5\n",
            "bad-value",
            "`count` must be a whole number",
            1,
            25,
        ),
        (
            "modes op=1\nrepop op=1 ic=1 count=1\n",
            "duplicate",
            "a second mode schedule",
            2,
            1,
        ),
        (
            "run time=3\nmodes op=1 hold=1\n",
            "bad-value",
            "`time` = 3 conflicts with the mode schedule, which runs 2 s",
            1,
            10,
        ),
        (
            "modes op=fast\n",
            "bad-value",
            "`op` must be a number of seconds",
            1,
            10,
        ),
    ];
    for (head, code, message, line, col) in cases {
        let text = format!("{head}integrator A01 <- +REF\nrecord x <- A01\n");
        let Err(Error::Patch { diagnostics, .. }) = compile(&SourceFile::new("t", &text)) else {
            panic!("{head} compiled");
        };
        let d = &diagnostics[0];
        assert_eq!(d.code.as_str(), code, "{head}");
        assert!(d.message.contains(message), "{head}: {}", d.message);
        let before = &text[..d.span.start];
        let at_line = before.matches('\n').count() + 1;
        let at_col = d.span.start - before.rfind('\n').map_or(0, |i| i + 1) + 1;
        assert_eq!((at_line, at_col), (line, col), "{head}: {}", d.message);
    }
    // `run time=` that agrees with the schedule is fine.
    let ok = "run time=2\nmodes op=1 hold=1\nintegrator A01 <- +REF\nrecord x <- A01\n";
    assert!(compile(&SourceFile::new("t", ok)).is_ok());
}

#[test]
fn a_plain_run_is_unchanged() {
    // The committed golden trace was written by `--csv` before modes existed: byte for byte.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("o.csv");
    let o = analog(&[
        "run",
        "patches/examples/oscillator.patch",
        "--interval",
        "0.05",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // The same header, times and rows; the values to the last bits of RK4 (the folded step
    // composes the stages into one matrix, which rounds differently: 1e-15 relative).
    let got = std::fs::read_to_string(&csv).unwrap();
    let want = std::fs::read_to_string("tests/golden/oscillator.csv").unwrap();
    assert_eq!(got.lines().count(), want.lines().count());
    for (g, w) in got.lines().zip(want.lines()) {
        let (g, w): (Vec<&str>, Vec<&str>) = (g.split(',').collect(), w.split(',').collect());
        assert_eq!((g[0], g.len()), (w[0], w.len()), "times and columns");
        for (a, b) in g.iter().zip(&w).skip(1) {
            match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(a), Ok(b)) => assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}"),
                _ => assert_eq!(a, b),
            }
        }
    }
    assert!(stdout(&o).contains("· 10 s · 10000 steps"));
    assert!(!stdout(&o).contains("machine time"));
}

#[test]
fn in_ic_the_other_amplifiers_compute_from_the_initial_conditions() {
    // A summer of the integrator and the reference: −(x + 0.2·100) at every instant.
    let text = "run dt=0.01 interval=0.1\n\
        modes ic=0.3 op=1 hold=0.3\n\
        integrator A01 ic=30 <- Q01\n\
        pot Q01 0.1 <- +REF\n\
        pot Q02 0.2 <- +REF\n\
        summer A02 <- A01, Q02\n\
        record x <- A01\n\
        record s <- A02\n";
    let r = run_ok(&mut compiled(text), &Request::default());
    let (x, s) = (r.trace.column("x").unwrap(), r.trace.column("s").unwrap());
    for i in 0..r.trace.len() {
        let m = r.trace.time[i];
        // ẋ = −10 V/s in OP from 30 V.
        let want_x = 30.0 - 10.0 * (m.clamp(0.3, 1.3) - 0.3);
        assert!((x[i] - want_x).abs() < 1e-9, "x({m})");
        assert!((s[i] + want_x + 20.0).abs() < 1e-9, "s({m})");
    }
    assert_eq!(s[0], -50.0);
}
