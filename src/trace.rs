//! Recorded rows: the [`Record`] trait every run writes into as it computes, a whole [`Trace`]
//! in memory (for library users and tests), and the small recorders the CLI streams through.

use crate::modes::Mode;
use crate::solver::Sink;
use serde::Serialize;

#[derive(Clone, Debug, PartialEq, Serialize)]
/// A recorder channel as the patch's `record` line declares it.
pub struct ChannelMeta {
    /// The channel's name (`xdd_g`).
    pub name: String,
    /// Its physical unit (`g`, `in`), or empty.
    pub unit: String,
    /// Its label, if the line has one.
    pub label: Option<String>,
}

/// Time and one column per recorder channel, in physical units.
///
/// `time` is machine time: from the start of the run, or for rep-op from the start of each
/// repetition's OP. The other per-row columns are empty unless the run needs them.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Trace {
    /// The recorder channels, in patch order.
    pub channels: Vec<ChannelMeta>,
    /// Machine time of each row, in seconds.
    pub time: Vec<f64>,
    /// One column per channel, in physical units.
    pub columns: Vec<Vec<f64>>,
    /// Problem time of each row, when it differs from `time` (a time scale, or modes).
    pub problem_time: Vec<f64>,
    /// Mode-sequence segment of each row (an index into `segment_modes`).
    pub segment: Vec<u32>,
    /// The mode of each segment of a mode sequence.
    pub segment_modes: Vec<Mode>,
    /// Rep-op repetition of each row, from 1.
    pub rep: Vec<u32>,
}

impl Trace {
    /// An empty trace of these channels.
    pub fn new(channels: Vec<ChannelMeta>) -> Self {
        let columns = vec![Vec::new(); channels.len()];
        Trace {
            channels,
            columns,
            ..Trace::default()
        }
    }

    /// Row `i`'s mode-sequence segment as (1-based number, mode), if the run had a sequence.
    pub fn segment_of(&self, i: usize) -> Option<(u32, Mode)> {
        let s = *self.segment.get(i)?;
        Some((s + 1, self.segment_modes[s as usize]))
    }

    /// The column of the channel of this name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.channels.iter().position(|c| c.name == name)?;
        Some(&self.columns[i])
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

impl Sink for Trace {
    fn sample(&mut self, t: f64, values: &[f64]) {
        self.time.push(t);
        for (c, &v) in self.columns.iter_mut().zip(values) {
            c.push(v);
        }
    }
}

/// Min, max and final value of a column.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ColumnStats {
    /// The smallest value.
    pub min: f64,
    /// The largest value.
    pub max: f64,
    /// The last value.
    pub last: f64,
}

/// Min, max and final value of a column; `None` for an empty one.
pub fn stats(column: &[f64]) -> Option<ColumnStats> {
    let last = *column.last()?;
    let (min, max) = column
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    Some(ColumnStats { min, max, last })
}

/// What the rows of a run carry besides time and the channels; known before the first row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layout {
    /// Rows carry their problem time (a time scale, or modes).
    pub problem_time: bool,
    /// The mode of each segment of a mode sequence (empty without one).
    pub segment_modes: Vec<Mode>,
    /// Rows carry their rep-op repetition.
    pub rep: bool,
}

/// One recorded row: machine time, the bookkeeping the [`Layout`] promises, the channels.
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    /// Machine time.
    pub t: f64,
    /// Problem time, if the `Layout` says rows carry it.
    pub problem_time: Option<f64>,
    /// Index into `Layout::segment_modes`.
    pub segment: Option<u32>,
    /// Rep-op repetition, from 1.
    pub rep: Option<u32>,
    /// The channels' values, in physical units.
    pub values: &'a [f64],
    /// Whether each monitored amplifier (in `Compiled::amplifiers` order) was beyond the
    /// reference at this row; empty unless a recorder asked for them ([`Record::lamps`]).
    pub lamps: &'a [bool],
    /// The monitored amplifiers' outputs in volts (same order as `lamps`; empty unless a
    /// recorder asked for the lamps): the panel's live values at the amplifiers.
    pub amps: &'a [f64],
}

/// Receives the rows of a run as they are computed: a [`Trace`] keeps them all; the CLI's
/// sinks (summary, CSV, plot, `--expect`) keep only what they need, so a run's memory is
/// bounded by what is asked, not by its length.
pub trait Record {
    /// Called once per run, before its first row.
    fn begin(&mut self, _layout: &Layout) {}
    /// Takes one row.
    fn row(&mut self, row: &Row);
    /// A recorder that cannot go on (a failed output) ends the run early.
    fn done(&self) -> bool {
        false
    }
    /// Whether the rows should carry the overload lamps ([`Row::lamps`]).
    fn lamps(&self) -> bool {
        false
    }
}

impl<R: Record + ?Sized> Record for &mut R {
    fn begin(&mut self, layout: &Layout) {
        (**self).begin(layout)
    }
    fn row(&mut self, row: &Row) {
        (**self).row(row)
    }
    fn done(&self) -> bool {
        (**self).done()
    }
    fn lamps(&self) -> bool {
        (**self).lamps()
    }
}

impl<R: Record> Record for Option<R> {
    fn begin(&mut self, layout: &Layout) {
        if let Some(r) = self {
            r.begin(layout)
        }
    }
    fn row(&mut self, row: &Row) {
        if let Some(r) = self {
            r.row(row)
        }
    }
    fn done(&self) -> bool {
        self.as_ref().is_some_and(R::done)
    }
    fn lamps(&self) -> bool {
        self.as_ref().is_some_and(R::lamps)
    }
}

impl<A: Record, B: Record> Record for (A, B) {
    fn begin(&mut self, layout: &Layout) {
        self.0.begin(layout);
        self.1.begin(layout);
    }
    fn row(&mut self, row: &Row) {
        self.0.row(row);
        self.1.row(row);
    }
    fn done(&self) -> bool {
        self.0.done() || self.1.done()
    }
    fn lamps(&self) -> bool {
        self.0.lamps() || self.1.lamps()
    }
}

/// Records nothing.
impl Record for () {
    fn row(&mut self, _row: &Row) {}
}

impl Record for Trace {
    fn begin(&mut self, layout: &Layout) {
        self.segment_modes.clone_from(&layout.segment_modes);
    }
    fn row(&mut self, row: &Row) {
        self.time.push(row.t);
        for (c, &v) in self.columns.iter_mut().zip(row.values) {
            c.push(v);
        }
        if let Some(p) = row.problem_time {
            self.problem_time.push(p);
        }
        if let Some(s) = row.segment {
            self.segment.push(s);
        }
        if let Some(r) = row.rep {
            self.rep.push(r);
        }
    }
}

/// What the summary needs of a run, kept as the rows arrive: per channel min, max and final
/// value, and the last row's time and repetition.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Rows seen.
    pub rows: usize,
    stats: Vec<ColumnStats>,
    /// Time of the last row.
    pub last_time: Option<f64>,
    /// Repetition of the last row (rep-op).
    pub last_rep: Option<u32>,
}

impl Tally {
    /// Channel `i`'s stats; `None` before the first row (as [`stats`] of an empty column).
    pub fn stats(&self, i: usize) -> Option<ColumnStats> {
        self.stats.get(i).copied()
    }
}

impl Record for Tally {
    fn row(&mut self, row: &Row) {
        if self.rows == 0 {
            self.stats = row
                .values
                .iter()
                .map(|_| ColumnStats {
                    min: f64::INFINITY,
                    max: f64::NEG_INFINITY,
                    last: 0.0,
                })
                .collect();
        }
        self.rows += 1;
        // `f64::min`/`max` skip NaN, as the fold of `stats` does.
        for (s, &v) in self.stats.iter_mut().zip(row.values) {
            s.min = s.min.min(v);
            s.max = s.max.max(v);
            s.last = v;
        }
        self.last_time = Some(row.t);
        if row.rep.is_some() {
            self.last_rep = row.rep;
        }
    }
}

/// Time and a chosen few channels in memory (what `--measure` needs), the others dropped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    /// Indices of the kept channels, in the order of `columns`.
    pub keep: Vec<usize>,
    /// Machine time of each row.
    pub time: Vec<f64>,
    /// The kept channels, one column each.
    pub columns: Vec<Vec<f64>>,
}

impl Columns {
    /// An empty recorder keeping channels `keep`.
    pub fn new(keep: Vec<usize>) -> Self {
        let columns = vec![Vec::new(); keep.len()];
        Columns {
            keep,
            columns,
            time: Vec::new(),
        }
    }

    /// The kept column of channel `i`.
    pub fn column(&self, i: usize) -> Option<&[f64]> {
        let k = self.keep.iter().position(|&j| j == i)?;
        Some(&self.columns[k])
    }
}

impl Record for Columns {
    fn row(&mut self, row: &Row) {
        self.time.push(row.t);
        for (c, &i) in self.columns.iter_mut().zip(&self.keep) {
            c.push(row.values.get(i).copied().unwrap_or(f64::NAN));
        }
    }
}
