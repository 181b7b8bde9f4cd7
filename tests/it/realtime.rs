//! `analog run --realtime`: paced to the wall clock, streamed, outputs still written whole.

use crate::common::*;
use std::time::Instant;

/// ẍ = −x from x = 100: x = 100 cos t, v = 100 sin t.
const OSC: &str = "run time=25 dt=1e-3 interval=1e-2\n\
    integrator A01 ic=100 <- A02\n\
    integrator A02 <- A03\n\
    inverter A03 <- A01\n\
    record x <- A01\n\
    record v <- A02\n";

#[test]
fn a_run_at_speed_50_takes_its_wall_time_and_streams_the_channels() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "osc.patch", OSC);
    let csv = dir.path().join("o.csv");
    let start = Instant::now();
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--realtime=50",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let wall = start.elapsed().as_secs_f64();
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // 25 machine seconds at 50× real time: half a second of wall time at least.
    assert!(wall >= 25.0 / 50.0 * 0.9, "took {wall} s");
    let out = stdout(&o);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("       t (s)           x           v"));
    // Display lines every 50/15 machine seconds (on the recording grid), then the last row.
    let rows: Vec<Vec<f64>> = lines
        .by_ref()
        .take_while(|l| !l.is_empty() && l.starts_with(' '))
        .map(|l| l.split_whitespace().map(|f| f.parse().unwrap()).collect())
        .collect();
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(rows.len(), 9, "{times:?}");
    for (k, r) in rows.iter().enumerate().take(8) {
        let tick = k as f64 * 50.0 / 15.0;
        assert!(
            r[0] >= tick - 1e-9 && r[0] < tick + 0.01 + 1e-9,
            "{times:?}"
        );
    }
    assert_eq!(rows[8][0], 25.0);
    for r in &rows {
        // Printed to 4 decimals.
        assert!((r[1] - 100.0 * r[0].cos()).abs() < 1e-3, "{r:?}");
        assert!((r[2] - 100.0 * r[0].sin()).abs() < 1e-3, "{r:?}");
    }
    // The summary follows and the CSV is the whole run.
    assert!(out.contains("overloads: none"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 2501);
    assert!(!stderr(&o).contains("keep up"), "{}", stderr(&o));
}

#[test]
fn a_run_that_cannot_keep_up_warns_once_with_its_speed() {
    let dir = tempfile::tempdir().unwrap();
    // A million steps asked to take a tenth of a millisecond.
    let p = write(
        dir.path(),
        "osc.patch",
        &OSC.replace(
            "time=25 dt=1e-3 interval=1e-2",
            "time=100 dt=1e-4 interval=1e-3",
        ),
    );
    let o = analog(&["run", p.to_str().unwrap(), "--realtime=1000000", "--quiet"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.matches("warning:").count(), 1, "{err}");
    let line = err.lines().find(|l| l.contains("cannot keep up")).unwrap();
    assert!(
        line.starts_with(
            "warning: --realtime=1000000: the computation cannot keep up; it runs at "
        ),
        "{line}"
    );
    let achieved: f64 = line
        .rsplit("runs at ")
        .next()
        .unwrap()
        .trim_end_matches("× real time")
        .parse()
        .unwrap();
    assert!(achieved > 0.0 && achieved < 1e6, "{line}");
    // --quiet streams nothing.
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
}

#[test]
fn realtime_paces_held_segments_and_repetitions() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "osc.patch", OSC);
    let start = Instant::now();
    // 5 × (0.2 s IC + 1 s OP) = 6 machine seconds at 20×: 0.3 s.
    let o = analog(&[
        "run",
        p.to_str().unwrap(),
        "--repop",
        "op=1,ic=0.2,count=5",
        "--realtime=20",
    ]);
    let wall = start.elapsed().as_secs_f64();
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(wall >= 6.0 / 20.0 * 0.9, "took {wall} s");
    // The stream is in machine time over the whole run: the last line is at 6 s.
    let last = stdout(&o)
        .lines()
        .take_while(|l| !l.starts_with('/'))
        .last()
        .unwrap()
        .to_string();
    let t: f64 = last.split_whitespace().next().unwrap().parse().unwrap();
    assert!((t - 6.0).abs() < 1e-9, "{last}");
}

#[test]
fn a_bad_speed_is_refused() {
    for bad in ["0", "-1", "inf"] {
        let o = analog(&[
            "run",
            "patches/examples/oscillator.patch",
            &format!("--realtime={bad}"),
        ]);
        assert_eq!(code(&o), 2, "{bad}");
        assert!(
            stderr(&o).contains("the speed must be a positive number"),
            "{}",
            stderr(&o)
        );
    }
}
