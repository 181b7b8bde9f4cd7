//! The integration tests, as one crate: one link of the library instead of one per file
//! (the build of the tests was most of CI's time on two cores). Each module is the file of
//! the same name; `cargo test --test it cli::` runs one of them.

mod common;
mod reference;

mod analysis;
mod chart;
mod check;
mod cli;
mod cli_analysis;
mod compiler;
mod convergence;
mod diagram;
mod elements;
mod exact;
mod examples;
mod fuzz;
mod golden;
mod golden_plots;
mod library;
mod machine;
mod modes;
mod nl_kernel;
mod nonlinear;
mod overload;
mod panel_api;
mod panel_browser;
mod params;
mod parser;
mod plot;
mod plot_views;
mod pots_rounding;
mod pw_kernel;
mod realtime;
mod scale;
mod scale_assist;
mod sparse_fold;
mod subcircuit;
mod sweep;
mod switching;
mod thesis;
mod thesis_analysis;
mod timescale;
mod validation;
