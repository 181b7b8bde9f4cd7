//! Simulated real time: a [`Sink`] that paces the run to the wall clock and streams the
//! recorder channels to a terminal as they are computed.
//!
//! Pacing happens at the recorded rows (the output interval): the pacer sleeps until the wall
//! clock reaches the row's machine time divided by the speed, never spinning. The display
//! shows one row per display tick, not every row, so the stream stays readable.

use crate::solver::Sink;
use crate::trace::ChannelMeta;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Display lines per wall-clock second.
pub const LINES_PER_SECOND: f64 = 15.0;

/// How far behind the wall clock the run may fall before it counts as not keeping up
/// (well above the scheduler's jitter).
const SLACK: Duration = Duration::from_millis(50);

/// Paces rows to the wall clock and prints a table of them to `out` (if any).
pub struct Pacer<W: Write> {
    speed: f64,
    out: Option<W>,
    widths: Vec<usize>,
    header: String,
    start: Option<Instant>,
    /// Machine time of the next display line.
    next_line: f64,
    /// The last row, and whether it was displayed.
    last: Option<(f64, Vec<f64>, bool)>,
    /// The speed achieved when the run first fell behind.
    behind: Option<f64>,
    stop: Option<Arc<AtomicBool>>,
}

/// What the pacer saw, for the caller to report.
#[derive(Clone, Debug, PartialEq)]
pub struct Pace {
    /// Machine seconds run and wall seconds taken.
    pub machine: f64,
    pub wall: f64,
    /// Whether the run was stopped (Ctrl-C) before its end.
    pub stopped: bool,
    /// Machine seconds per wall second achieved when the run first could not keep up.
    pub behind: Option<f64>,
}

impl<W: Write> Pacer<W> {
    /// `speed` machine seconds per wall second (validated by the caller); `out` receives the
    /// table (`None`: pace silently); `stop` ends the run when set (Ctrl-C).
    pub fn new(
        speed: f64,
        channels: &[ChannelMeta],
        out: Option<W>,
        stop: Option<Arc<AtomicBool>>,
    ) -> Self {
        let mut widths = vec![12];
        widths.extend(channels.iter().map(|c| c.name.chars().count().max(11) + 1));
        let mut header = format!("{:>12}", "t (s)");
        for (c, w) in channels.iter().zip(&widths[1..]) {
            header.push_str(&format!("{:>w$}", c.name));
        }
        Pacer {
            speed,
            out,
            widths,
            header,
            start: None,
            next_line: 0.0,
            last: None,
            behind: None,
            stop,
        }
    }

    fn line(&mut self, t: f64, values: &[f64]) {
        let Some(out) = &mut self.out else { return };
        let mut s = format!("{:>12}", cell(t, self.widths[0]));
        for (v, w) in values.iter().zip(&self.widths[1..]) {
            s.push_str(&format!("{:>w$}", cell(*v, *w)));
        }
        // A closed pipe or a full disk must not stop the machine; the outputs still follow.
        let _ = writeln!(out, "{s}").and_then(|_| out.flush());
    }

    /// Notes, once, that the run is slower than asked, with the speed it achieves.
    fn behind(&mut self, achieved: f64) {
        self.behind.get_or_insert(achieved);
    }

    /// Shows the last row if the display skipped it, and returns the run's pace (with the
    /// speed achieved if it could not keep up).
    pub fn finish(mut self) -> Pace {
        let wall = self.start.map_or(0.0, |s| s.elapsed().as_secs_f64());
        let mut machine = 0.0;
        if let Some((t, values, shown)) = self.last.take() {
            if !shown {
                self.line(t, &values);
            }
            machine = t;
        }
        // A run too short to fall behind by the slack may still have been slower overall.
        if wall > 0.0 && machine / wall < 0.9 * self.speed {
            self.behind(machine / wall);
        }
        Pace {
            machine,
            wall,
            stopped: self.done(),
            behind: self.behind,
        }
    }
}

/// A number in a cell of `width`: fixed point while it fits, else scientific.
fn cell(v: f64, width: usize) -> String {
    let v = v + 0.0;
    let fixed = format!("{v:.4}");
    if fixed.len() < width && (v == 0.0 || v.abs() >= 1e-3) {
        fixed
    } else {
        format!("{v:.3e}")
    }
}

impl<W: Write> Sink for Pacer<W> {
    fn sample(&mut self, t: f64, values: &[f64]) {
        let start = *self.start.get_or_insert_with(|| {
            if let Some(out) = &mut self.out {
                let _ = writeln!(out, "{}", self.header);
            }
            Instant::now()
        });
        let due = start + Duration::from_secs_f64(t.max(0.0) / self.speed);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        } else if now - due > SLACK {
            self.behind(t / (now - start).as_secs_f64());
        }
        let show = t >= self.next_line - 1e-12;
        if show {
            self.line(t, values);
            let step = self.speed / LINES_PER_SECOND;
            self.next_line = ((t / step).floor() + 1.0) * step;
        }
        match &mut self.last {
            Some((lt, lv, shown)) => {
                *lt = t;
                lv.clear();
                lv.extend_from_slice(values);
                *shown = show;
            }
            None => self.last = Some((t, values.to_vec(), show)),
        }
    }

    fn done(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(name: &str) -> ChannelMeta {
        ChannelMeta {
            name: name.into(),
            unit: "V".into(),
            label: None,
        }
    }

    #[test]
    fn the_table_has_a_header_and_one_line_per_tick() {
        let mut out = Vec::new();
        {
            // Speed 1500: a display line every 100 machine seconds, 1 ms of wall time each.
            let mut p = Pacer::new(
                1500.0,
                &[meta("x"), meta("a_long_channel_name")],
                Some(&mut out),
                None,
            );
            for i in 0..=250 {
                let t = i as f64;
                p.sample(t, &[t, -t]);
            }
            let pace = p.finish();
            assert_eq!(pace.machine, 250.0);
            assert!(pace.wall >= 250.0 / 1500.0 * 0.9, "{}", pace.wall);
            assert_eq!(pace.behind, None);
        }
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "       t (s)           x a_long_channel_name");
        let t: Vec<f64> = lines[1..]
            .iter()
            .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
            .collect();
        // Ticks at 0, 100, 200, then the last row.
        assert_eq!(t, [0.0, 100.0, 200.0, 250.0]);
        assert_eq!(lines[4], "    250.0000    250.0000           -250.0000");
    }

    #[test]
    fn cells_fit_their_width() {
        assert_eq!(cell(1.5, 12), "1.5000");
        assert_eq!(cell(-0.0, 12), "0.0000");
        assert_eq!(cell(1e-5, 12), "1.000e-5");
        assert_eq!(cell(123456789.0, 12), "1.235e8");
    }

    #[test]
    fn a_stop_flag_ends_the_run() {
        let stop = Arc::new(AtomicBool::new(false));
        let p = Pacer::<Vec<u8>>::new(1.0, &[meta("x")], None, Some(stop.clone()));
        assert!(!p.done());
        stop.store(true, Ordering::Relaxed);
        assert!(p.done());
    }
}
