//! Machine profiles: the reference voltage, the input gains, the overload level and the
//! equipment the compiler and `check` measure a patch against. Two are built in; a user may
//! describe another in a TOML profile file (`profile.rs`, docs/machines.md).

mod profile;

pub use profile::{load, parse, ProfileError};

use crate::elements::{Unit, UNIT_INFO};
use serde::Serialize;
use std::borrow::Cow;
use std::path::Path;

/// A machine, owned: a built-in constant (borrowed data) or a profile read from a file (owned
/// data); `Cow` lets both be one type without copying the constants.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Machine {
    /// The name a patch's `machine` line or `--machine` uses (`pace231r`).
    pub name: Cow<'static, str>,
    /// One line on what it is.
    pub description: Cow<'static, str>,
    /// Machine unit: amplifiers overload beyond ±reference volts.
    pub reference: f64,
    /// The input resistor ratios an amplifier offers (always including 1).
    pub gains: Cow<'static, [f64]>,
    /// Overload lamps light beyond ± this many volts; `--overload clip` saturates here.
    pub overload: f64,
    /// Integrator time-scale factors (k0, the capacitor choice) the machine offers (with 1).
    pub time_scales: Cow<'static, [f64]>,
    /// Largest number of straight segments of a diode function generator.
    pub dfg_segments: usize,
    /// The digits a pot's dial holds after the point: settings are rounded to them
    /// (`compiler::Options::exact_pots` keeps every digit).
    pub pot_digits: u32,
    /// Full-scale frequency (Hz) up to which the recorder a run is drawn on follows a ±reference
    /// sine: `analog scale`'s rate limit, 2π·`recorder_hz`·reference V/s. Not in `check --json`.
    #[serde(skip)]
    pub recorder_hz: f64,
    /// How many of each unit the machine has; a unit not listed is one it lacks, except
    /// summers and inverters on a machine with an amplifier pool (they come from the pool).
    pub capacity: Cow<'static, [(Unit, usize)]>,
    /// Amplifiers shared by integrators, summers and inverters, when they form one pool
    /// (the 231R patches any amplifier as any of them); `None` when each has its own count.
    pub amplifier_pool: Option<usize>,
    /// The profile file this machine was read from (`None`: built in).
    pub file: Option<String>,
}

/// The recorder limit of a machine whose profile does not give one (`recorder_hz`), Hz: a
/// stated assumption (docs/scaling.md), not a data-sheet figure.
pub const DEFAULT_RECORDER_HZ: f64 = 10.0;

/// The EAI PACE 231R as this project models it. The reference (±100 V) and the gains (input
/// resistors of 1 and 10) are the 231R's as the thesis reconstruction states them; the time
/// scales (×1, ×10) and the equipment counts are approximate — a large 231R-V console (the
/// machine was sold in sizes; its manual lists time-scale programming, multipliers, diode
/// function generators, comparators, relays and memory units), not data-sheet figures. The
/// thesis problems use amplifiers up to A22 and pots up to Q23.
pub const PACE_231R: Machine = Machine {
    name: Cow::Borrowed("pace231r"),
    description: Cow::Borrowed("EAI PACE 231R, ±100 V reference, amplifier input gains 1 and 10"),
    reference: 100.0,
    gains: Cow::Borrowed(&[1.0, 10.0]),
    overload: 100.0,
    time_scales: Cow::Borrowed(&[1.0, 10.0]),
    dfg_segments: 10,
    // Its pots are set to four digits, 0.0000 to 1.0000 (issue 13; the summary and `check`
    // have always shown four).
    pot_digits: 4,
    // An assumption, not a data-sheet figure: a strip-chart pen of the period follows a
    // full-scale sine to about 10 Hz (the amplifiers are far faster; the pen is the limit).
    recorder_hz: DEFAULT_RECORDER_HZ,
    capacity: Cow::Borrowed(&[
        (Unit::Integrator, 20),
        (Unit::Pot, 90),
        (Unit::Multiplier, 10),
        (Unit::Comparator, 8),
        (Unit::Switch, 16),
        (Unit::FunctionGenerator, 8),
        (Unit::TrackHold, 4),
        (Unit::Delay, 2),
    ]),
    amplifier_pool: Some(60),
    file: None,
};

/// anabrid's The Analog Thing (THAT), from its documentation: machine unit ±10 V (the OL lamp
/// lights beyond it), inputs weighted 1 and 10, five integrators, four summers, four inverters,
/// two multipliers, two comparators (each switching one electronic switch), eight coefficient
/// pots, no function generators. Its integrators run at k0 = 10³ s⁻¹, or 100 times slower with
/// SLOW patched: two time scales a factor 100 apart, listed here relative to the slow one.
pub const THE_ANALOG_THING: Machine = Machine {
    name: Cow::Borrowed("the-analog-thing"),
    description: Cow::Borrowed(
        "anabrid The Analog Thing, ±10 V machine unit, input gains 1 and 10",
    ),
    reference: 10.0,
    gains: Cow::Borrowed(&[1.0, 10.0]),
    overload: 10.0,
    time_scales: Cow::Borrowed(&[1.0, 100.0]),
    dfg_segments: 0,
    // (chosen) Its coefficient pots are ten-turn dials set while reading the panel
    // voltmeter, which shows three digits: 0.000 to 1.000.
    pot_digits: 3,
    // The same assumption: THAT's outputs are usually watched on a scope, which is faster;
    // a pen recorder is the conservative limit.
    recorder_hz: DEFAULT_RECORDER_HZ,
    capacity: Cow::Borrowed(&[
        (Unit::Integrator, 5),
        (Unit::Summer, 4),
        (Unit::Inverter, 4),
        (Unit::Multiplier, 2),
        (Unit::Comparator, 2),
        (Unit::Switch, 2),
        (Unit::Pot, 8),
    ]),
    amplifier_pool: None,
    file: None,
};

/// The most digits a profile's `pot_digits` may give (a double holds about 15).
pub const MAX_POT_DIGITS: u32 = 9;

impl Machine {
    /// `v` as this machine's dials set it: rounded to `pot_digits` after the point (half away
    /// from zero). A value of at most that many digits, as a literal, comes back as the same
    /// double.
    pub fn dial(&self, v: f64) -> f64 {
        let scale = 10f64.powi(self.pot_digits as i32);
        (v * scale).round() / scale
    }
}

/// The built-in machines.
pub const MACHINES: &[&Machine] = &[&PACE_231R, &THE_ANALOG_THING];

/// Every unit, in the order reports list them (that of the unit table).
pub const UNITS: [Unit; UNIT_INFO.len()] = {
    let mut out = [Unit::Integrator; UNIT_INFO.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = UNIT_INFO[i].unit;
        i += 1;
    }
    out
};

/// The built-in machine of this name.
pub fn lookup(name: &str) -> Option<&'static Machine> {
    MACHINES.iter().copied().find(|m| m.name == name)
}

/// Whether a `--machine` value names a profile file rather than a built-in machine.
pub fn is_file_name(value: &str) -> bool {
    value.contains('/') || value.contains('\\') || value.ends_with(".toml")
}

/// A machine chosen by name: a built-in name, or a profile file (see [`is_file_name`]). An
/// unknown built-in name's message says what there is; the caller names the value.
pub fn select(value: &str) -> Result<Machine, String> {
    if is_file_name(value) {
        return load(Path::new(value)).map_err(|e| e.to_string());
    }
    match lookup(value) {
        Some(m) => Ok(m.clone()),
        None => {
            let names: Vec<&str> = MACHINES.iter().map(|m| m.name.as_ref()).collect();
            let hint = crate::suggest::did_you_mean(value, names.iter().copied())
                .map(|h| format!(" ({h})"))
                .unwrap_or_default();
            Err(format!(
                "no such machine{hint}; the built-in machines are {}, and a profile file is a path ending in .toml",
                names.join(", ")
            ))
        }
    }
}

/// The key of a unit in a profile file's `[capacity]` table (plural, snake case).
pub fn unit_key(u: Unit) -> &'static str {
    u.info().key
}

/// A unit's name in messages: `1 integrator`, `6 integrators`.
pub fn unit_name(u: Unit, n: usize) -> String {
    let info = u.info();
    match n {
        1 => format!("1 {}", info.one),
        _ => format!("{n} {}", info.many),
    }
}

/// Whether a unit is an amplifier patched as integrator, summer or inverter (drawn from the
/// amplifier pool where the machine has one).
pub fn is_amplifier_unit(u: Unit) -> bool {
    u.info().amplifier
}

impl Machine {
    /// Whether an amplifier input of gain `g` exists on this machine.
    pub fn offers_gain(&self, g: f64) -> bool {
        self.gains.contains(&g)
    }

    /// The gains the machine offers, as a comma-separated list for messages.
    pub fn gain_list(&self) -> String {
        let g: Vec<String> = self.gains.iter().map(|g| g.to_string()).collect();
        g.join(", ")
    }

    /// How many of `unit` the machine has, when it states a count; `None` for a unit it does
    /// not list (it lacks it, or — summers and inverters on a pooled machine — only the pool
    /// limits it).
    pub fn capacity(&self, unit: Unit) -> Option<usize> {
        self.capacity
            .iter()
            .find(|(u, _)| *u == unit)
            .map(|&(_, n)| n)
    }
}
