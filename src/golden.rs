//! Golden-trace comparison: a run against a committed CSV, channel by channel, as the run's
//! rows arrive (the golden file is read alongside, never held).

use crate::error::Error;
use crate::output::csv::{Reader, Table};
use crate::trace::{ChannelMeta, Record, Row, Trace};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The worst deviation of one channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Deviation {
    /// The channel's name.
    pub channel: String,
    /// Largest |run − expected|, in the channel's unit, and the time it occurs.
    pub worst: f64,
    /// When the worst deviation occurs.
    pub at: f64,
    /// Peak |expected| of the channel: the tolerance is a fraction of it.
    pub peak: f64,
    /// Whether the worst deviation is within the tolerance.
    pub passed: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
/// A run against a golden trace, channel by channel.
pub struct Comparison {
    /// Each channel's worst deviation.
    pub deviations: Vec<Deviation>,
    /// Problems that fail the comparison outright (missing channels, time ranges that differ).
    pub problems: Vec<String>,
}

impl Comparison {
    /// Whether every channel is within tolerance and nothing failed outright.
    pub fn passed(&self) -> bool {
        self.problems.is_empty() && self.deviations.iter().all(|d| d.passed)
    }
}

/// The golden rows, read from the start on each pass: a table in memory or a CSV file
/// (reopened for each pass).
enum Source<'a> {
    Table(&'a Table, usize),
    File(PathBuf, Box<Reader>),
}

impl Source<'_> {
    fn rewind(&mut self) -> Result<(), Error> {
        match self {
            Source::Table(_, i) => *i = 0,
            Source::File(path, reader) => **reader = Reader::open(path)?,
        }
        Ok(())
    }

    /// The next row's time, its values in `values`; `None` at the end.
    fn next_row(&mut self, values: &mut Vec<f64>) -> Result<Option<f64>, Error> {
        match self {
            Source::Table(table, i) => {
                let Some(&t) = table.time.get(*i) else {
                    return Ok(None);
                };
                values.clear();
                values.extend(table.columns.iter().map(|c| c[*i]));
                *i += 1;
                Ok(Some(t))
            }
            Source::File(_, reader) => reader.next_row(values),
        }
    }
}

/// A golden row: its time and channel values.
#[derive(Clone, Default)]
struct Point {
    t: f64,
    values: Vec<f64>,
}

/// Compares the rows of a run, as they arrive, with the golden rows, read alongside: for each
/// run time the golden file is read up to the first row at or after it and interpolated
/// linearly between that row and the one before (the run's times only move forward, so each
/// golden row is read once; a time that goes back starts the golden file over).
///
/// Every number and message is that of [`compare`] on the whole trace and table.
pub struct Comparator<'a> {
    source: Source<'a>,
    tol: f64,
    problems: Vec<String>,
    /// Golden time range and per-channel peak |expected| (first pass over the golden rows).
    range: Option<(f64, f64)>,
    peaks: Vec<f64>,
    /// Per run channel: its golden column.
    map: Vec<Option<usize>>,
    names: Vec<String>,
    /// Worst deviation and its time, per run channel.
    worst: Vec<(f64, f64)>,
    /// The run's first and last row times.
    first: Option<f64>,
    end: f64,
    /// The last time looked up in the golden rows.
    last: f64,
    /// The golden rows around the last run time: `cur` the first at or after it (`None` past
    /// the end), `prev` the one before (`None` before the start).
    prev: Option<Point>,
    cur: Option<Point>,
    started: bool,
    error: Option<Error>,
}

impl Comparator<'static> {
    /// Opens the golden CSV at `path` for a run of `channels` and reads it through once (for
    /// its time range and peaks): a malformed file is refused here, before the run.
    pub fn open(path: &Path, channels: &[ChannelMeta], tol: f64) -> Result<Self, Error> {
        let reader = Reader::open(path)?;
        let names = reader.names.clone();
        Comparator::new(
            Source::File(path.to_path_buf(), Box::new(reader)),
            names,
            channels,
            tol,
        )
    }
}

impl<'a> Comparator<'a> {
    fn new(
        mut source: Source<'a>,
        names: Vec<String>,
        channels: &[ChannelMeta],
        tol: f64,
    ) -> Result<Self, Error> {
        let mut problems = Vec::new();
        for name in &names {
            if !channels.iter().any(|c| c.name == *name) {
                problems.push(format!(
                    "channel `{name}` is in the golden file but not in this run"
                ));
            }
        }
        for meta in channels {
            if !names.contains(&meta.name) {
                problems.push(format!(
                    "channel `{}` is in this run but not in the golden file",
                    meta.name
                ));
            }
        }
        // First pass: the time range, its order and each channel's peak.
        let mut peaks = vec![0.0f64; names.len()];
        let mut values = Vec::new();
        let mut range: Option<(f64, f64)> = None;
        let mut ordered = true;
        while let Some(t) = source.next_row(&mut values)? {
            if range.is_some_and(|(_, last)| t < last) {
                ordered = false;
            }
            range = Some((range.map_or(t, |r| r.0), t));
            for (p, v) in peaks.iter_mut().zip(&values) {
                *p = p.max(v.abs());
            }
        }
        if range.is_none() {
            problems.push("the golden file has no rows".into());
        } else if !ordered {
            problems.push("the golden file's times are not in increasing order".into());
            range = None;
        }
        source.rewind()?;
        let map = channels
            .iter()
            .map(|c| names.iter().position(|n| *n == c.name))
            .collect();
        Ok(Comparator {
            source,
            tol,
            problems,
            range,
            peaks,
            map,
            names: channels.iter().map(|c| c.name.clone()).collect(),
            worst: vec![(0.0, 0.0); channels.len()],
            first: None,
            end: f64::NAN,
            last: f64::NEG_INFINITY,
            prev: None,
            cur: None,
            started: false,
            error: None,
        })
    }

    /// Reads the golden rows up to the first at or after `x`.
    fn seek(&mut self, x: f64) -> Result<(), Error> {
        if x < self.last {
            self.source.rewind()?;
            self.started = false;
        }
        self.last = x;
        if !self.started {
            self.started = true;
            self.prev = None;
            self.cur = self.read()?;
        }
        while self.cur.as_ref().is_some_and(|c| c.t < x) {
            let next = self.read()?;
            self.prev = std::mem::replace(&mut self.cur, next);
        }
        Ok(())
    }

    fn read(&mut self) -> Result<Option<Point>, Error> {
        // Reuse the buffer of the row that falls out of the window.
        let mut p = self.prev.take().unwrap_or_default();
        Ok(self
            .source
            .next_row(&mut p.values)?
            .map(|t| Point { t, ..p }))
    }

    /// The golden column `j` interpolated at `x` (after [`Self::seek`]`(x)`), as
    /// [`interpolate`] computes it.
    fn at(&self, j: usize, x: f64) -> f64 {
        match (&self.prev, &self.cur) {
            (None, Some(c)) => c.values[j],
            (Some(p), None) => p.values[j],
            (Some(p), Some(c)) => {
                let (x0, x1) = (p.t, c.t);
                if x1 == x0 {
                    return c.values[j];
                }
                p.values[j] + (c.values[j] - p.values[j]) * (x - x0) / (x1 - x0)
            }
            (None, None) => f64::NAN,
        }
    }

    /// The comparison of the rows so far.
    pub fn finish(mut self) -> Comparison {
        let mut deviations = Vec::new();
        if let Some(e) = self.error.take() {
            self.problems.push(format!("reading the golden file: {e}"));
        }
        let Some((e0, e1)) = self.range else {
            return Comparison {
                deviations,
                problems: self.problems,
            };
        };
        let Some(r0) = self.first else {
            self.problems.push("the run recorded no samples".into());
            return Comparison {
                deviations,
                problems: self.problems,
            };
        };
        let r1 = self.end;
        let slack = slack(e0, e1);
        if (r0 - e0).abs() > slack || (r1 - e1).abs() > slack {
            self.problems.push(format!(
                "the golden file covers t = {e0}…{e1} s but the run covers {r0}…{r1} s (run for the same time)"
            ));
        }
        for ((name, j), &(worst, at)) in self.names.iter().zip(&self.map).zip(&self.worst) {
            let Some(j) = *j else { continue };
            let peak = self.peaks[j];
            let allowed = if peak > 0.0 {
                self.tol * peak
            } else {
                self.tol
            };
            deviations.push(Deviation {
                channel: name.clone(),
                worst,
                at,
                peak,
                passed: worst <= allowed,
            });
        }
        Comparison {
            deviations,
            problems: self.problems,
        }
    }
}

fn slack(e0: f64, e1: f64) -> f64 {
    1e-9 * (e1 - e0).abs().max(1.0)
}

impl Record for Comparator<'_> {
    fn row(&mut self, row: &Row) {
        let Some((e0, e1)) = self.range else { return };
        if self.error.is_some() {
            return;
        }
        let t = row.t;
        if self.first.is_none() {
            self.first = Some(t);
            for w in &mut self.worst {
                w.1 = t;
            }
        }
        self.end = t;
        let slack = slack(e0, e1);
        if t < e0 - slack || t > e1 + slack {
            return;
        }
        if let Err(e) = self.seek(t) {
            self.error = Some(e);
            return;
        }
        for (i, &v) in row.values.iter().enumerate() {
            let Some(Some(j)) = self.map.get(i).copied() else {
                continue;
            };
            let d = (v - self.at(j, t)).abs();
            // NaN on either side is the worst possible deviation.
            let w = &mut self.worst[i];
            if d.is_nan() || d > w.0 {
                *w = (if d.is_nan() { f64::INFINITY } else { d }, t);
            }
        }
    }
}

/// Compares `run` with `expected`; `tol` is a fraction of each channel's peak |expected|
/// (an absolute tolerance when the channel is identically zero).
pub fn compare(run: &Trace, expected: &Table, tol: f64) -> Comparison {
    let Ok(mut cmp) = Comparator::new(
        Source::Table(expected, 0),
        expected.names.clone(),
        &run.channels,
        tol,
    ) else {
        unreachable!("a table in memory reads without error")
    };
    crate::output::csv::replay(run, &mut cmp);
    cmp.finish()
}
