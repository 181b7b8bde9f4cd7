//! Everything that leaves the program: CSV, plots, the run summary, standard output. A run's
//! trace CSV and plot are recorded as the rows arrive (`csv::Stream`, `plot::Strips`) or from
//! a finished [`Trace`](crate::trace::Trace); every file is written whole or not at all,
//! through [`atomic`].

pub mod atomic;
pub mod chart;
pub mod csv;
pub mod diagram;
mod figure;
pub mod legend;
pub mod plot;
pub mod stdout;
pub mod summary;
pub mod xy;
