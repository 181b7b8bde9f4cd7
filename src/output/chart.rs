//! X–Y charts: frequency responses, root loci, measures against a pot (being written).

use crate::analysis::roots::LocusPoint;
use crate::error::Error;
use std::path::Path;

pub fn locus(_path: &Path, _title: &str, _pot: &str, _points: &[LocusPoint]) -> Result<(), Error> {
    Err(Error::Output("locus plots are not available yet".into()))
}

pub fn measures(_path: &Path, _title: &str, _pot: &str, _points: &[(f64, Option<f64>, Option<f64>)]) -> Result<(), Error> {
    Err(Error::Output("measure plots are not available yet".into()))
}

/// Gain and phase against frequency; several series (e.g. simulated and exact) overlaid.
pub fn response(_path: &Path, _title: &str, _series: &[(String, Vec<(f64, f64, f64)>)], _log: bool) -> Result<(), Error> {
    Err(Error::Output("frequency-response plots are not available yet".into()))
}
