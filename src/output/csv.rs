//! CSV traces: header `t,<channel>,...`, values in physical units, one row per output time.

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

pub fn write(path: &Path, trace: &Trace) -> Result<(), Error> {
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        let mut header = vec!["t".to_string()];
        header.extend(trace.channels.iter().map(|c| c.name.clone()));
        out.write_record(&header)?;
        let mut row = Vec::with_capacity(header.len());
        for (i, &t) in trace.time.iter().enumerate() {
            row.clear();
            row.push(format_time(t));
            // `+ 0.0` turns −0 into 0: a negative scale on a zero signal is still zero.
            row.extend(trace.columns.iter().map(|c| format!("{}", c[i] + 0.0)));
            out.write_record(&row)?;
        }
        out.flush()
    })
}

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
    if headers.get(0) != Some("t") {
        return Err(Error::Input(format!(
            "{shown}:1: the first column must be `t` (a trace written by `analog run --csv`)"
        )));
    }
    let names: Vec<String> = headers.iter().skip(1).map(str::to_string).collect();
    let mut time = Vec::new();
    let mut columns = vec![Vec::new(); names.len()];
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.map_err(|e| Error::Input(format!("{shown}:{line}: {e}")))?;
        for (col, field) in record.iter().enumerate() {
            let v: f64 = field.trim().parse().map_err(|_| {
                Error::Input(format!(
                    "{shown}:{line}:{}: `{field}` is not a number",
                    col + 1
                ))
            })?;
            if col == 0 {
                time.push(v);
            } else {
                columns[col - 1].push(v);
            }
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
/// `<pot>,t,<channel>,...`, the runs one after another.
pub fn write_long(path: &Path, pot: &str, runs: &[(f64, &Trace)]) -> Result<(), Error> {
    write_atomically(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        let Some((_, first)) = runs.first() else {
            return out.flush();
        };
        let mut header = vec![pot.to_string(), "t".to_string()];
        header.extend(first.channels.iter().map(|c| c.name.clone()));
        out.write_record(&header)?;
        for (setting, trace) in runs {
            for (i, &t) in trace.time.iter().enumerate() {
                let mut row = vec![setting.to_string(), format_time(t)];
                row.extend(trace.columns.iter().map(|c| format!("{}", c[i] + 0.0)));
                out.write_record(&row)?;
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
                m.steady.to_string(),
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
