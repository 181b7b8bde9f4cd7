//! CSV traces: header `t,<channel>,...`, values in physical units, one row per output time;
//! runs with a time scale, modes or rep-op add `t_problem`, `segment,mode` or `rep`.

use super::atomic::write_atomically;
use crate::analysis::FreqPoint;
use crate::error::Error;
use crate::trace::Trace;
use std::path::Path;

/// Time printed on the output grid, free of binary noise (0.1 not 0.10000000000000002).
pub fn format_time(t: f64) -> String {
    let rounded = (t * 1e9).round() / 1e9;
    format!("{rounded}")
}

/// The column names of `trace`: `[rep,]t[,t_problem][,segment,mode],<channel>,...`; the
/// bookkeeping columns appear only when the run has them.
fn header(trace: &Trace) -> Vec<String> {
    let mut h = Vec::new();
    if !trace.rep.is_empty() {
        h.push("rep".to_string());
    }
    h.push("t".to_string());
    if !trace.problem_time.is_empty() {
        h.push("t_problem".to_string());
    }
    if !trace.segment.is_empty() {
        h.extend(["segment".to_string(), "mode".to_string()]);
    }
    h.extend(trace.channels.iter().map(|c| c.name.clone()));
    h
}

/// Row `i` of `trace`, in the order of [`header`].
fn row(trace: &Trace, i: usize, row: &mut Vec<String>) {
    if let Some(r) = trace.rep.get(i) {
        row.push(r.to_string());
    }
    row.push(format_time(trace.time[i]));
    if let Some(&p) = trace.problem_time.get(i) {
        row.push(format_time(p));
    }
    if let Some((n, mode)) = trace.segment_of(i) {
        row.extend([n.to_string(), mode.name().to_string()]);
    }
    // `+ 0.0` turns −0 into 0: a negative scale on a zero signal is still zero.
    row.extend(trace.columns.iter().map(|c| format!("{}", c[i] + 0.0)));
}

pub fn write(path: &Path, trace: &Trace) -> Result<(), Error> {
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(header(trace))?;
        let mut r = Vec::new();
        for i in 0..trace.time.len() {
            r.clear();
            row(trace, i, &mut r);
            out.write_record(&r)?;
        }
        out.flush()
    })
}

/// Columns a trace CSV may carry besides `t` and the channels; `--expect` compares neither.
pub const BOOKKEEPING: &[&str] = &["rep", "t_problem", "segment", "mode"];

/// A CSV trace read back, for `--expect`: header names and numeric columns.
pub struct Table {
    pub names: Vec<String>,
    pub time: Vec<f64>,
    pub columns: Vec<Vec<f64>>,
}

pub fn read(path: &Path) -> Result<Table, Error> {
    let shown = path.display().to_string();
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| Error::Input(format!("{shown}: {e}")))?;
    let headers = reader
        .headers()
        .map_err(|e| Error::Input(format!("{shown}: {e}")))?
        .clone();
    let t_col = headers.iter().position(|h| h == "t");
    let Some(t_col) = t_col.filter(|&i| i == 0 || (i == 1 && &headers[0] == "rep")) else {
        return Err(Error::Input(format!(
            "{shown}:1: the first column must be `t` (a trace written by `analog run --csv`)"
        )));
    };
    // Channel columns: everything but the time and the bookkeeping columns.
    let keep: Vec<usize> = (0..headers.len())
        .filter(|&i| i != t_col && !BOOKKEEPING.contains(&&headers[i]))
        .collect();
    let names: Vec<String> = keep.iter().map(|&i| headers[i].to_string()).collect();
    let mut time = Vec::new();
    let mut columns = vec![Vec::new(); names.len()];
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.map_err(|e| Error::Input(format!("{shown}:{line}: {e}")))?;
        let number = |col: usize| -> Result<f64, Error> {
            let field = record.get(col).unwrap_or("");
            field.trim().parse().map_err(|_| {
                Error::Input(format!(
                    "{shown}:{line}:{}: `{field}` is not a number",
                    col + 1
                ))
            })
        };
        time.push(number(t_col)?);
        for (c, &col) in columns.iter_mut().zip(&keep) {
            c.push(number(col)?);
        }
    }
    Ok(Table {
        names,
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
/// `<pot>,t,<channel>,...` (with the bookkeeping columns of [`write`] after `<pot>`), the runs
/// one after another.
pub fn write_long(path: &Path, pot: &str, runs: &[(f64, &Trace)]) -> Result<(), Error> {
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        let Some((_, first)) = runs.first() else {
            return out.flush();
        };
        let mut h = vec![pot.to_string()];
        h.extend(header(first));
        out.write_record(&h)?;
        let mut r = Vec::new();
        for (setting, trace) in runs {
            for i in 0..trace.time.len() {
                r.clear();
                r.push(setting.to_string());
                row(trace, i, &mut r);
                out.write_record(&r)?;
            }
        }
        out.flush()
    })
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
