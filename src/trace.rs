//! Recorded channels in memory: what CSV, plots and comparisons are made from.

use crate::solver::Sink;
use serde::Serialize;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChannelMeta {
    pub name: String,
    pub unit: String,
    pub label: Option<String>,
}

/// Time and one column per recorder channel, in physical units.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Trace {
    pub channels: Vec<ChannelMeta>,
    pub time: Vec<f64>,
    pub columns: Vec<Vec<f64>>,
}

impl Trace {
    pub fn new(channels: Vec<ChannelMeta>) -> Self {
        let columns = vec![Vec::new(); channels.len()];
        Trace {
            channels,
            time: Vec::new(),
            columns,
        }
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.channels.iter().position(|c| c.name == name)?;
        Some(&self.columns[i])
    }

    pub fn len(&self) -> usize {
        self.time.len()
    }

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
    pub min: f64,
    pub max: f64,
    pub last: f64,
}

pub fn stats(column: &[f64]) -> Option<ColumnStats> {
    let last = *column.last()?;
    let (min, max) = column
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    Some(ColumnStats { min, max, last })
}
