//! Machine profiles: the reference voltage and the input gains the compiler checks against.

use serde::Serialize;

#[derive(Debug, PartialEq, Serialize)]
pub struct Machine {
    pub name: &'static str,
    pub description: &'static str,
    /// Machine unit: amplifiers overload beyond ±reference volts.
    pub reference: f64,
    /// The input resistor ratios an amplifier offers.
    pub gains: &'static [f64],
}

pub const PACE_231R: Machine = Machine {
    name: "pace231r",
    description: "EAI PACE 231R, ±100 V reference, amplifier input gains 1 and 10",
    reference: 100.0,
    gains: &[1.0, 10.0],
};

pub const THE_ANALOG_THING: Machine = Machine {
    name: "the-analog-thing",
    description: "anabrid The Analog Thing, ±10 V machine unit, input gains 1 and 10",
    reference: 10.0,
    gains: &[1.0, 10.0],
};

pub const MACHINES: &[&Machine] = &[&PACE_231R, &THE_ANALOG_THING];

pub fn lookup(name: &str) -> Option<&'static Machine> {
    MACHINES.iter().copied().find(|m| m.name == name)
}

impl Machine {
    pub fn offers_gain(&self, g: f64) -> bool {
        self.gains.contains(&g)
    }

    pub fn gain_list(&self) -> String {
        let g: Vec<String> = self.gains.iter().map(|g| g.to_string()).collect();
        g.join(", ")
    }
}
