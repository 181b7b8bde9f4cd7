//! Everything that leaves the program: CSV, plots, the run summary, standard output. Each
//! file is written whole or not at all, through [`atomic`].

pub mod atomic;
pub mod chart;
pub mod csv;
mod figure;
pub mod plot;
pub mod stdout;
pub mod summary;
