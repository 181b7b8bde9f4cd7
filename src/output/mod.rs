//! Everything that leaves the program: CSV, plots, the run summary. Each writer takes a
//! finished [`Trace`](crate::trace::Trace) and writes it whole or not at all.

pub mod atomic;
pub mod chart;
pub mod csv;
mod figure;
pub mod plot;
pub mod summary;
