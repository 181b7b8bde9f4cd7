//! CSV traces: header `t,<channel>,...`, values in physical units, one row per output time;
//! runs with a time scale, modes or rep-op add `t_problem`, `segment,mode` or `rep`.

use super::atomic::{write_atomically, Output};
use crate::analysis::FreqPoint;
use crate::error::{Error, FileProblem};
use crate::number::format_time;
use crate::trace::{ChannelMeta, Layout, Record, Row, Trace};
use std::io::Write;
use std::path::Path;

/// A trace CSV written row by row as a run computes it, into the temporary file of its
/// target (renamed over it by [`Stream::commit`]: whole or not at all). With a pot (`long`)
/// every row starts with the setting of its run, and the runs follow one another.
///
/// The columns are `[<pot>,][rep,]t[,t_problem][,segment,mode],<channel>,...`; the bookkeeping
/// columns appear only when the run's [`Layout`] has them.
pub struct Stream<W: Write> {
    out: csv::Writer<W>,
    /// The target, for messages.
    name: String,
    channels: Vec<String>,
    pot: Option<String>,
    setting: String,
    segment_modes: Vec<crate::modes::Mode>,
    header: bool,
    cell: String,
    /// The first write error; the rest of the run is not written.
    error: Option<csv::Error>,
}

impl Stream<Output> {
    /// Opens `path` for a trace of `channels`; `pot` names the swept pot of a pot list.
    pub fn create(path: &Path, channels: &[ChannelMeta], pot: Option<&str>) -> Result<Self, Error> {
        let mut s = Stream::new(Output::create(path)?, channels, pot);
        s.name = path.display().to_string();
        Ok(s)
    }

    /// Writes the rest and renames the file into place; a failed write is reported here and
    /// leaves the target as it was (the temporary file is removed).
    pub fn commit(self) -> Result<(), Error> {
        if let Some(e) = self.error {
            return Err(Error::output(self.name, e));
        }
        let out = match self.out.into_inner() {
            Ok(out) => out,
            Err(e) => return Err(Error::output(self.name, e.into_error())),
        };
        out.commit()
    }
}

impl<W: Write> Stream<W> {
    /// A CSV stream of these channels into `out`; with `pot`, a leading column of that pot's setting.
    pub fn new(out: W, channels: &[ChannelMeta], pot: Option<&str>) -> Self {
        Stream {
            out: csv::Writer::from_writer(out),
            name: String::new(),
            channels: channels.iter().map(|c| c.name.clone()).collect(),
            pot: pot.map(str::to_string),
            setting: String::new(),
            segment_modes: Vec::new(),
            header: false,
            cell: String::new(),
            error: None,
        }
    }

    /// The setting of the swept pot for the rows that follow.
    pub fn setting(&mut self, v: f64) {
        self.setting = v.to_string();
    }

    fn field(&mut self, value: std::fmt::Arguments) -> csv::Result<()> {
        use std::fmt::Write as _;
        self.cell.clear();
        let _ = self.cell.write_fmt(value);
        self.out.write_field(&self.cell)
    }

    fn write_header(&mut self, layout: &Layout) -> csv::Result<()> {
        let mut h: Vec<&str> = Vec::new();
        h.extend(self.pot.as_deref());
        if layout.rep {
            h.push("rep");
        }
        h.push("t");
        if layout.problem_time {
            h.push("t_problem");
        }
        if !layout.segment_modes.is_empty() {
            h.extend(["segment", "mode"]);
        }
        h.extend(self.channels.iter().map(String::as_str));
        self.out.write_record(h)
    }

    fn write_row(&mut self, row: &Row) -> csv::Result<()> {
        if self.pot.is_some() {
            self.out.write_field(&self.setting)?;
        }
        if let Some(r) = row.rep {
            self.field(format_args!("{r}"))?;
        }
        self.out.write_field(format_time(row.t))?;
        if let Some(p) = row.problem_time {
            self.out.write_field(format_time(p))?;
        }
        if let Some(s) = row.segment {
            let mode = self.segment_modes.get(s as usize).map_or("", |m| m.name());
            self.field(format_args!("{}", s + 1))?;
            self.out.write_field(mode)?;
        }
        // `+ 0.0` turns −0 into 0: a negative scale on a zero signal is still zero.
        for &v in row.values {
            self.field(format_args!("{}", v + 0.0))?;
        }
        self.out.write_record(std::iter::empty::<&[u8]>())
    }
}

impl<W: Write> Record for Stream<W> {
    fn begin(&mut self, layout: &Layout) {
        self.segment_modes.clone_from(&layout.segment_modes);
        if !std::mem::replace(&mut self.header, true) && self.error.is_none() {
            if let Err(e) = self.write_header(layout) {
                self.error = Some(e);
            }
        }
    }

    fn row(&mut self, row: &Row) {
        if self.error.is_none() {
            if let Err(e) = self.write_row(row) {
                self.error = Some(e);
            }
        }
    }

    fn done(&self) -> bool {
        self.error.is_some()
    }
}

/// Replays `trace` into `rec`: its layout, then every row.
pub fn replay(trace: &Trace, rec: &mut impl Record) {
    rec.begin(&Layout {
        problem_time: !trace.problem_time.is_empty(),
        segment_modes: trace.segment_modes.clone(),
        rep: !trace.rep.is_empty(),
    });
    let mut values = Vec::with_capacity(trace.columns.len());
    for i in 0..trace.time.len() {
        values.clear();
        values.extend(trace.columns.iter().map(|c| c[i]));
        rec.row(&Row {
            t: trace.time[i],
            problem_time: trace.problem_time.get(i).copied(),
            segment: trace.segment.get(i).copied(),
            rep: trace.rep.get(i).copied(),
            values: &values,
            lamps: &[],
            amps: &[],
        });
    }
}

/// Writes a whole trace (the streaming [`Stream`] writes the same bytes).
pub fn write(path: &Path, trace: &Trace) -> Result<(), Error> {
    let mut out = Stream::create(path, &trace.channels, None)?;
    replay(trace, &mut out);
    out.commit()
}

/// Columns a trace CSV may carry besides `t` and the channels; `--expect` compares neither.
pub const BOOKKEEPING: &[&str] = &["rep", "t_problem", "segment", "mode"];

/// A CSV trace read back, for `--expect`: header names and numeric columns.
pub struct Table {
    /// The header's names, time first.
    pub names: Vec<String>,
    /// The time column.
    pub time: Vec<f64>,
    /// One column per channel.
    pub columns: Vec<Vec<f64>>,
}

/// A trace CSV read row by row (for `--expect`, which reads its golden file twice rather
/// than holding it): the channel names, then one time and one value per channel per row.
pub struct Reader {
    shown: String,
    records: csv::StringRecordsIntoIter<std::fs::File>,
    t_col: usize,
    keep: Vec<usize>,
    /// The channel names, from the header.
    pub names: Vec<String>,
    line: usize,
}

impl Reader {
    /// Opens a trace CSV and reads its header.
    pub fn open(path: &Path) -> Result<Reader, Error> {
        let shown = path.display().to_string();
        let mut reader =
            csv::Reader::from_path(path).map_err(|e| Error::file(&shown, None, e.into()))?;
        let headers = reader
            .headers()
            .map_err(|e| Error::file(&shown, None, e.into()))?
            .clone();
        let t_col = headers.iter().position(|h| h == "t");
        let Some(t_col) = t_col.filter(|&i| i == 0 || (i == 1 && &headers[0] == "rep")) else {
            return Err(Error::file(&shown, Some(1), FileProblem::NoTimeColumn));
        };
        // Channel columns: everything but the time and the bookkeeping columns.
        let keep: Vec<usize> = (0..headers.len())
            .filter(|&i| i != t_col && !BOOKKEEPING.contains(&&headers[i]))
            .collect();
        let names = keep.iter().map(|&i| headers[i].to_string()).collect();
        Ok(Reader {
            shown,
            records: reader.into_records(),
            t_col,
            keep,
            names,
            line: 1,
        })
    }

    /// The next row into `values` (one per name); its time, or `None` at the end.
    pub fn next_row(&mut self, values: &mut Vec<f64>) -> Result<Option<f64>, Error> {
        let Some(record) = self.records.next() else {
            return Ok(None);
        };
        self.line += 1;
        let (shown, line) = (&self.shown, self.line);
        let record = record.map_err(|e| Error::file(shown, Some(line), e.into()))?;
        let number = |col: usize| -> Result<f64, Error> {
            let field = record.get(col).unwrap_or("");
            field.trim().parse().map_err(|_| Error::File {
                path: shown.clone(),
                line: Some(line),
                column: Some(col + 1),
                problem: FileProblem::NotANumber(field.to_string()),
            })
        };
        let t = number(self.t_col)?;
        values.clear();
        for &col in &self.keep {
            values.push(number(col)?);
        }
        Ok(Some(t))
    }
}

/// Reads a whole trace CSV.
pub fn read(path: &Path) -> Result<Table, Error> {
    let mut reader = Reader::open(path)?;
    let mut time = Vec::new();
    let mut columns = vec![Vec::new(); reader.names.len()];
    let mut values = Vec::new();
    while let Some(t) = reader.next_row(&mut values)? {
        time.push(t);
        for (c, &v) in columns.iter_mut().zip(&values) {
            c.push(v);
        }
    }
    Ok(Table {
        names: reader.names,
        time,
        columns,
    })
}

/// A frequency response: `freq_hz,gain,phase_deg`.
pub fn write_response(path: &Path, rows: &[FreqPoint]) -> Result<(), Error> {
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(["freq_hz", "gain", "phase_deg"])?;
        for &(f, g, p) in rows {
            out.write_record([f.to_string(), g.to_string(), p.to_string()])?;
        }
        out.flush()
    })
}

/// A root locus: `pot,re,im`, one row per eigenvalue per setting.
pub fn write_locus(path: &Path, pot: &str, rows: &[(f64, f64, f64)]) -> Result<(), Error> {
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([pot, "re", "im"])?;
        for &(s, re, im) in rows {
            out.write_record([
                s.to_string(),
                (re + 0.0).to_string(),
                (im + 0.0).to_string(),
            ])?;
        }
        out.flush()
    })
}

/// Several runs of one patch, one per setting of `pot`, in long format:
/// `<pot>,t,<channel>,...` (with the bookkeeping columns of [`write()`] after `<pot>`), the runs
/// one after another.
pub fn write_long(path: &Path, pot: &str, runs: &[(f64, &Trace)]) -> Result<(), Error> {
    let Some((_, first)) = runs.first() else {
        return write_atomically(path, |_| Ok(()));
    };
    let mut out = Stream::create(path, &first.channels, Some(pot))?;
    for (setting, trace) in runs {
        out.setting(*setting);
        replay(trace, &mut out);
    }
    out.commit()
}

/// Transient measures: `channel,<pot>,peak,steady,overshoot,half_time_s,half_extrapolated,
/// normalised_damping_time,settling_time_s`; empty cells where a measure is undefined.
pub fn write_measures(
    path: &Path,
    pot: &str,
    rows: &[(
        String,
        Option<f64>,
        crate::analysis::measure::Measures,
        Option<f64>,
    )],
) -> Result<(), Error> {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([
            "channel",
            pot,
            "peak",
            "steady",
            "overshoot",
            "half_time_s",
            "half_extrapolated",
            "normalised_damping_time",
            "settling_time_s",
        ])?;
        for (ch, v, m, delta) in rows {
            out.write_record([
                ch.clone(),
                opt(*v),
                m.peak.to_string(),
                opt(m.steady),
                opt(m.overshoot),
                opt(m.half_time),
                m.half_extrapolated.to_string(),
                opt(*delta),
                opt(m.settling_time),
            ])?;
        }
        out.flush()
    })
}

/// Frequency responses at several settings of `pot`: `<pot>,freq_hz,gain,phase_deg`.
pub fn write_response_long(
    path: &Path,
    pot: &str,
    curves: &[(f64, &[FreqPoint])],
) -> Result<(), Error> {
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([pot, "freq_hz", "gain", "phase_deg"])?;
        for (setting, rows) in curves {
            for &(f, g, p) in rows.iter() {
                out.write_record([
                    setting.to_string(),
                    f.to_string(),
                    g.to_string(),
                    p.to_string(),
                ])?;
            }
        }
        out.flush()
    })
}
