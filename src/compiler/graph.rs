//! The resolved patch: names replaced by indices, values checked against the machine.

use crate::elements::{Element, Signal};
use crate::machine::Machine;
use crate::modes::Schedule;
use crate::solver::{Method, Overload};
use crate::span::Span;

#[derive(Clone, Debug)]
/// The resolved patch: every name looked up, every value checked against the machine.
pub struct Graph {
    /// The patch's `title`, if it has one.
    pub title: Option<String>,
    /// The machine it is patched on.
    pub machine: Machine,
    /// Its own run settings (the `run` line, else the defaults).
    pub run: RunDefaults,
    /// Every element, in patch order.
    pub elements: Vec<Element>,
    /// Where each element was declared (parallel to `elements`).
    pub spans: Vec<Span>,
    /// Every recorder channel, in patch order.
    pub channels: Vec<Channel>,
    /// The values the patch's `check` lines expect in the static check.
    pub checks: Vec<Expect>,
    /// Where the run's timing is set: the `run` line, else the `modes`/`repop` line, if any.
    pub timing_span: Option<Span>,
    /// Pot settings the machine's dials rounded: pot ID → the value asked for.
    pub asked: std::collections::HashMap<String, f64>,
}

/// One expected value of a `check` line (`check A22=-50 A06.rate=0 tol=0.01`).
#[derive(Clone, Debug, PartialEq)]
pub struct Expect {
    /// What the line checks.
    pub target: Target,
    /// The value it expects.
    pub value: f64,
    /// Largest accepted |got − value|, volts (V/s for a rate).
    pub tol: f64,
    /// The `key=value` argument.
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// What a `check` value is about.
pub enum Target {
    /// An element's output at the static check, volts (`A22=-50`).
    Output(usize),
    /// An integrator's input, the derivative of its output, V/s (`A06.rate=0`).
    Rate(usize),
    /// A recorder channel's expected peak |value| over a run, in its unit (`xdd_g.peak=2`).
    Peak(usize),
}

/// A recorder channel: a signal times a scale factor, in a physical unit.
#[derive(Clone, Debug)]
pub struct Channel {
    /// The channel's name (`xdd_g`).
    pub name: String,
    /// Its label, if the line gives one.
    pub label: Option<String>,
    /// The signal it records.
    pub source: Signal,
    /// Physical units per volt.
    pub scale: f64,
    /// Its physical unit, or empty.
    pub unit: String,
    /// Where it is declared.
    pub span: Span,
}

/// The patch's own run settings; the command line overrides them. Times are machine seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct RunDefaults {
    /// Machine seconds to run (`run time=`).
    pub time: f64,
    /// Integration step, machine seconds (`run dt=`).
    pub dt: f64,
    /// Output interval; `None` records every step.
    pub interval: Option<f64>,
    /// Integration method (`run method=`).
    pub method: Method,
    /// Global time scale: every integrator runs this many times faster (`run timescale=K`).
    pub timescale: f64,
    /// The `modes` or `repop` line, if any.
    pub schedule: Option<Schedule>,
    /// `run overload=warn|clip|halt`.
    pub overload: Overload,
}

impl Default for RunDefaults {
    fn default() -> Self {
        RunDefaults {
            time: 10.0,
            dt: 1e-3,
            interval: None,
            method: Method::Rk4,
            timescale: 1.0,
            schedule: None,
            overload: Overload::Warn,
        }
    }
}

impl Graph {
    /// The ID of a signal (`A22`, `+REF`, `-REF`).
    pub fn signal_name(&self, s: Signal) -> String {
        match s {
            Signal::Element(i) => self.elements[i].id.clone(),
            Signal::Reference(1) => "+REF".into(),
            Signal::Reference(_) => "-REF".into(),
        }
    }
}
