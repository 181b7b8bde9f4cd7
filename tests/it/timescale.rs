//! Time scaling: an integrator's k0 and the global time scale, against closed forms.
#![allow(clippy::needless_range_loop)] // rows are indexed across several columns

use crate::common::run;
use crate::common::*;
use analog::code::Code;
use analog::compiler::{compile, Compiled};
use analog::error::Error;
use analog::modes::Schedule;
use analog::setup::Request;
use analog::simulate::Run;
use analog::source::SourceFile;

/// ẍ = −(k0·k0)·x from x = 100: x = 100 cos(k0·t), v = 100 sin(k0·t).
fn oscillator(k0: &str, run_line: &str) -> String {
    format!(
        "{run_line}\n\
         integrator A01 ic=100 {k0} <- A02\n\
         integrator A02 {k0} <- A03\n\
         inverter A03 <- A01\n\
         record x <- A01\n\
         record v <- A02\n"
    )
}

fn compiled(text: &str) -> Compiled {
    compile(&SourceFile::new("t.patch", text)).unwrap_or_else(|e| panic!("{e}"))
}

fn run_ok(c: &mut Compiled, s: &Request) -> Run {
    run(c, s).unwrap_or_else(|e| panic!("{e}"))
}

/// Every row of x and v on 100 cos(ω t), 100 sin(ω t), t being the trace's machine time.
fn assert_on_sine(r: &Run, omega: f64) {
    let (x, v) = (r.trace.column("x").unwrap(), r.trace.column("v").unwrap());
    for i in 0..r.trace.len() {
        let t = r.trace.time[i];
        assert!((x[i] - 100.0 * (omega * t).cos()).abs() < 1e-5, "x({t})");
        assert!((v[i] - 100.0 * (omega * t).sin()).abs() < 1e-5, "v({t})");
    }
}

const RUN: &str = "run time=1 dt=1e-4 interval=1e-2";

#[test]
fn k0_ten_on_both_integrators_is_ten_times_the_frequency() {
    let r = run_ok(
        &mut compiled(&oscillator("k0=10", RUN)),
        &Request::default(),
    );
    assert_on_sine(&r, 10.0);
    // A per-integrator k0 is part of the problem as patched: no problem-time column.
    assert!(r.trace.problem_time.is_empty());
    let slow = run_ok(&mut compiled(&oscillator("", RUN)), &Request::default());
    assert_on_sine(&slow, 1.0);
}

#[test]
fn the_global_time_scale_runs_every_integrator_k_times_faster() {
    let mut c = compiled(&oscillator("", RUN));
    let r = run_ok(
        &mut c,
        &Request {
            timescale: Some(10.0),
            ..Request::default()
        },
    );
    assert_on_sine(&r, 10.0);
    for (t, p) in r.trace.time.iter().zip(&r.trace.problem_time) {
        assert!((p - 10.0 * t).abs() < 1e-9);
    }
    assert_eq!(r.trace.problem_time.len(), r.trace.len());
    assert!((r.problem_time() - 10.0).abs() < 1e-12);
    // Back to 1 on the same compiled patch: the plain run again.
    let back = run_ok(&mut c, &Request::default());
    assert_on_sine(&back, 1.0);
    assert!(back.trace.problem_time.is_empty());
    // k0 and the global scale multiply.
    let both = run_ok(
        &mut compiled(&oscillator("k0=10", "run time=0.1 dt=1e-5 interval=1e-3")),
        &Request {
            timescale: Some(10.0),
            ..Request::default()
        },
    );
    assert_on_sine(&both, 100.0);
}

#[test]
fn the_patch_time_scale_is_the_machine_as_patched() {
    let r = run_ok(
        &mut compiled(&oscillator(
            "",
            "run time=1 dt=1e-4 interval=1e-2 timescale=10",
        )),
        &Request::default(),
    );
    assert_on_sine(&r, 10.0);
    // --timescale overrides it.
    let r = run_ok(
        &mut compiled(&oscillator(
            "",
            "run time=1 dt=1e-4 interval=1e-2 timescale=10",
        )),
        &Request {
            timescale: Some(2.0),
            ..Request::default()
        },
    );
    assert_on_sine(&r, 2.0);
}

#[test]
fn the_lag_inside_a_lead_network_is_scaled_too() {
    // A 50 V step into a lead of τ = 1 s: out = −50·e^(−K·t/τ).
    let text = "run time=0.5 dt=1e-4 interval=1e-2\n\
        pot Q01 0.5 <- +REF\n\
        lead A02 tau=1 aux=A03 <- Q01\n\
        record y <- A02\n";
    for k in [1.0, 10.0] {
        let r = run_ok(
            &mut compiled(text),
            &Request {
                timescale: Some(k),
                ..Request::default()
            },
        );
        let y = r.trace.column("y").unwrap();
        for i in 0..r.trace.len() {
            let t = r.trace.time[i];
            assert!(
                (y[i] + 50.0 * (-k * t).exp()).abs() < 1e-6,
                "K = {k}, y({t})"
            );
        }
    }
}

#[test]
fn sources_keep_machine_time_under_a_time_scale() {
    // An integrator of a 1 V step at machine time 0.5: −K·(t − 0.5) after it.
    let text = "run time=1 dt=1e-3 interval=1e-2\n\
        step S01 time=0.5 level=1\n\
        integrator A01 <- S01\n\
        record x <- A01\n";
    let r = run_ok(
        &mut compiled(text),
        &Request {
            timescale: Some(10.0),
            ..Request::default()
        },
    );
    let x = r.trace.column("x").unwrap();
    for i in 0..r.trace.len() {
        let t = r.trace.time[i];
        let want = if t <= 0.5 { 0.0 } else { -10.0 * (t - 0.5) };
        assert!((x[i] - want).abs() < 1e-9, "x({t}) = {}", x[i]);
    }
}

#[test]
fn modes_under_a_time_scale_count_problem_time_in_op_only() {
    let mut c = compiled(&oscillator("", RUN));
    let r = run_ok(
        &mut c,
        &Request {
            timescale: Some(10.0),
            schedule: Some(Schedule::sequence(&[("ic", 0.1), ("op", 0.3), ("hold", 0.2)]).unwrap()),
            ..Request::default()
        },
    );
    let x = r.trace.column("x").unwrap();
    for i in 0..r.trace.len() {
        let m = r.trace.time[i];
        let p = 10.0 * (m.clamp(0.1, 0.4) - 0.1);
        assert!((r.trace.problem_time[i] - p).abs() < 1e-9, "t_problem({m})");
        assert!((x[i] - 100.0 * p.cos()).abs() < 1e-5, "x({m})");
    }
    assert!((r.problem_time() - 3.0).abs() < 1e-12);
}

#[test]
fn a_k0_the_machine_lacks_is_a_located_error() {
    let text = "integrator A01 k0=5 <- +REF\nrecord x <- A01\n";
    let Err(Error::Patch { diagnostics, .. }) = compile(&SourceFile::new("t", text)) else {
        panic!("compiled");
    };
    let d = &diagnostics[0];
    assert_eq!(d.code, Code::BadValue);
    assert_eq!(d.message, "pace231r has no time scale `k0` = 5");
    assert_eq!(&text[d.span.start..d.span.end], "5");
    assert_eq!(
        d.hint.as_deref(),
        Some("k0 values on the pace231r: 1, 10; for any other factor use `run timescale=`")
    );
    // The Analog Thing offers 100.
    let tat = "machine the-analog-thing\nintegrator A01 k0=100 <- +REF\nrecord x <- A01\n";
    assert!(compile(&SourceFile::new("t", tat)).is_ok());
    let Err(Error::Patch { diagnostics, .. }) = compile(&SourceFile::new(
        "t",
        "run timescale=0\nintegrator A01 <- +REF\n",
    )) else {
        panic!("compiled");
    };
    assert_eq!(diagnostics[0].code, Code::BadValue);
    assert!(diagnostics[0]
        .message
        .contains("`timescale` must be a positive number"));
}

#[test]
fn the_cli_states_machine_and_problem_time() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "osc.patch", &oscillator("", RUN));
    let csv = dir.path().join("o.csv");
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--timescale",
        "10",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stdout(&o).contains("1 s machine time, 10 s problem time (time scale 10)"),
        "{}",
        stdout(&o)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,t_problem,x,v"));
    for line in lines {
        let f: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        assert!((f[1] - 10.0 * f[0]).abs() < 1e-9, "{line}");
        assert!((f[2] - 100.0 * (10.0 * f[0]).cos()).abs() < 1e-5, "{line}");
    }
    for bad in ["0", "-2", "nan"] {
        let o = analog(&["run", p.to_str().unwrap(), "--timescale", bad]);
        assert_eq!(code(&o), 2, "{bad}");
        assert!(
            stderr(&o).contains("the time scale must be a positive number"),
            "{}",
            stderr(&o)
        );
    }
}
