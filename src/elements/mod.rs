//! The closed set of computing elements: their ID form, parameters, inputs, and the linear
//! equations each one stands for. Adding an element is a new file here (its `Spec` and its
//! `lower`) plus one line in the `elements!` table. This module never sees the parser's tokens
//! or the solver's loop.

use crate::ir::{Def, Slot, Term};

/// What an element's ID must look like.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IdForm {
    /// `A` and a number: `A06`, `A22`.
    Amplifier,
    /// `P` or `Q` and a number: `Q15`, `P03`.
    Pot,
    /// Any name: `F01`, `STEP`.
    Free,
}

/// The allowed range of a numeric parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// Within ± the machine reference (volts).
    Volts,
    /// 0 to 1 (a pot setting).
    Unit,
    /// Strictly positive.
    Positive,
    /// Zero or more.
    NonNegative,
    /// Any finite number.
    Any,
    /// One of the machine's integrator time-scale factors (`Machine::time_scales`).
    TimeScale,
}

#[derive(Clone, Copy, Debug)]
/// The type of a setting's value.
pub enum ParamType {
    /// A number, with its default (`None`: required) and allowed range.
    Number {
        /// The value when the line does not set it; `None` makes the setting required.
        default: Option<f64>,
        /// The values allowed.
        range: Range,
    },
    /// The ID of a further amplifier the element occupies.
    Amplifier,
    /// One word of a fixed set (`f=sin`); the value is its index.
    Choice(&'static [&'static str]),
    /// A list of numbers (`x=[-100, 0, 100]`), kept in `Element::data.tables`.
    Table,
    /// The ID of a comparator that drives the element, kept in `Element::data.control`.
    Control,
    /// A display name (a word or quoted text), kept in `Element::data.name`.
    Name,
}

#[derive(Clone, Copy, Debug)]
/// One setting an element kind accepts.
pub struct ParamSpec {
    /// Its key (`ic`, `tau`).
    pub name: &'static str,
    /// The type of its value.
    pub ty: ParamType,
    /// One line on what it sets, for docs and hints.
    pub doc: &'static str,
}

/// What the machine tables and messages say about a unit.
#[derive(Clone, Copy, Debug)]
pub struct UnitInfo {
    /// The unit.
    pub unit: Unit,
    /// The key in a profile file's `[capacity]` table (plural, snake case).
    pub key: &'static str,
    /// Its name in messages: `1 integrator`, `6 integrators`.
    pub one: &'static str,
    /// The plural, for counts other than one.
    pub many: &'static str,
    /// Patched from the amplifier pool (integrator, summer, inverter) where the machine has one.
    pub amplifier: bool,
}

/// The table of machine units: `Unit` and [`UNIT_INFO`] are generated from it, in the order
/// reports list them.
macro_rules! units {
    ($($(#[$doc:meta])* $unit:ident => $key:literal, $one:literal, $many:literal, $amp:literal;)*) => {
        /// A unit of machine equipment an element occupies, counted against the machine's
        /// capacity.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
        pub enum Unit {
            $($(#[$doc])* $unit,)*
        }

        /// One entry per `Unit`, in the order of the enum.
        pub const UNIT_INFO: &[UnitInfo] = &[$(UnitInfo {
            unit: Unit::$unit,
            key: $key,
            one: $one,
            many: $many,
            amplifier: $amp,
        },)*];
    };
}

units! {
    /// An integrator amplifier.
    Integrator => "integrators", "integrator", "integrators", true;
    /// A summing amplifier.
    Summer => "summers", "summer", "summers", true;
    /// A sign-changing (inverting) amplifier.
    Inverter => "inverters", "inverter", "inverters", true;
    /// A coefficient potentiometer.
    Pot => "pots", "pot", "pots", false;
    /// A multiplier (also divider and square root).
    Multiplier => "multipliers", "multiplier", "multipliers", false;
    /// A comparator.
    Comparator => "comparators", "comparator", "comparators", false;
    /// An electronic switch or relay contact set driven by a comparator.
    Switch => "switches", "switch", "switches", false;
    /// A diode (variable) or fixed function generator.
    FunctionGenerator => "function_generators", "function generator", "function generators", false;
    /// A track/hold (memory) unit; the sample-and-hold is one with edge-triggered logic.
    TrackHold => "track_holds", "track/hold", "track/holds", false;
    /// A transport-delay unit.
    Delay => "delays", "delay unit", "delay units", false;
}

impl Unit {
    /// What the machine tables say about this unit.
    pub fn info(self) -> &'static UnitInfo {
        &UNIT_INFO[self as usize]
    }
}

/// The output of an element: one of its states, or a computed signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    /// An integrator's: the output is its first state.
    State,
    /// Computed from the inputs.
    Signal,
}

/// How an element lowers into equations (each family's `lower`).
pub(crate) type Lower = fn(&Element, &mut dyn LowerCx);

#[derive(Debug)]
/// Everything about an element kind: its line's shape, its settings and how it lowers.
pub struct Spec {
    /// The kind.
    pub kind: Kind,
    /// The keyword of its patch lines (`integrator`).
    pub keyword: &'static str,
    /// The form its ID takes.
    pub id: IdForm,
    /// The settings it accepts.
    pub params: &'static [ParamSpec],
    /// The parameter a bare value sets (`pot Q15 0.0231`).
    pub positional: Option<&'static str>,
    /// The fewest inputs it takes.
    pub min_inputs: usize,
    /// The most inputs it takes.
    pub max_inputs: usize,
    /// Whether inputs may carry a gain (`A22*10`); pots and inverters take the signal as is.
    pub input_gains: bool,
    /// The integrator states it has.
    pub states: usize,
    /// Whether its output is a state or a computed signal.
    pub output: Output,
    /// Whether the output is an amplifier (watched for overload).
    pub amplifier: bool,
    /// Whether the element switches a mode of its own (a piecewise op with a guard, or a
    /// comparator that others follow): its mode slot is allocated before any element lowers.
    pub mode: bool,
    /// The machine units one such element occupies (sources are external: none).
    pub uses: &'static [Unit],
    /// One line on what it is, for docs.
    pub doc: &'static str,
    pub(crate) lower: Lower,
}

/// The builder every spec starts from: a free ID, one plain input, a computed signal that is
/// no amplifier, no settings, no units; the `const fn` setters change the rest.
impl Spec {
    pub(crate) const fn new(
        kind: Kind,
        keyword: &'static str,
        doc: &'static str,
        lower: Lower,
    ) -> Spec {
        Spec {
            kind,
            keyword,
            id: IdForm::Free,
            params: &[],
            positional: None,
            min_inputs: 1,
            max_inputs: 1,
            input_gains: false,
            states: 0,
            output: Output::Signal,
            amplifier: false,
            mode: false,
            uses: &[],
            doc,
            lower,
        }
    }
    pub(crate) const fn id(mut self, id: IdForm) -> Spec {
        self.id = id;
        self
    }
    pub(crate) const fn params(mut self, params: &'static [ParamSpec]) -> Spec {
        self.params = params;
        self
    }
    pub(crate) const fn positional(mut self, name: &'static str) -> Spec {
        self.positional = Some(name);
        self
    }
    pub(crate) const fn inputs(mut self, min: usize, max: usize) -> Spec {
        self.min_inputs = min;
        self.max_inputs = max;
        self
    }
    /// Inputs may carry gains.
    pub(crate) const fn gains(mut self) -> Spec {
        self.input_gains = true;
        self
    }
    pub(crate) const fn states(mut self, n: usize, output: Output) -> Spec {
        self.states = n;
        self.output = output;
        self
    }
    /// The output is a watched amplifier.
    pub(crate) const fn amplifier(mut self) -> Spec {
        self.amplifier = true;
        self
    }
    /// The element has a mode slot of its own.
    pub(crate) const fn mode(mut self) -> Spec {
        self.mode = true;
        self
    }
    pub(crate) const fn uses(mut self, units: &'static [Unit]) -> Spec {
        self.uses = units;
        self
    }
}

/// A numeric parameter.
pub(crate) const fn num(
    name: &'static str,
    default: Option<f64>,
    range: Range,
    doc: &'static str,
) -> ParamSpec {
    ParamSpec {
        name,
        ty: ParamType::Number { default, range },
        doc,
    }
}

/// A summing amplifier (`A..`, 1–16 weighted inputs, one watched output): the summer and the
/// elements built on one — limiter, absolute value, track/hold, sample-and-hold.
pub(crate) const fn summing(
    kind: Kind,
    keyword: &'static str,
    params: &'static [ParamSpec],
    uses: &'static [Unit],
    doc: &'static str,
    lower: Lower,
) -> Spec {
    Spec::new(kind, keyword, doc, lower)
        .id(IdForm::Amplifier)
        .params(params)
        .inputs(1, 16)
        .gains()
        .amplifier()
        .uses(uses)
}

/// The table of element kinds, by the file (family) that holds each one's spec and lowering:
/// the modules, `Kind` and [`SPECS`] are generated from it, in this order.
macro_rules! elements {
    ($($file:ident { $($kind:ident => $spec:ident),* $(,)? })*) => {
        $(mod $file;)*

        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        /// An element kind: one per spec of the `elements!` table.
        pub enum Kind {
            $($(
                #[doc = concat!("The kind whose spec is `", stringify!($spec), "` in `elements/", stringify!($file), ".rs`.")]
                $kind,
            )*)*
        }

        /// Every spec, in the order of `Kind`.
        pub const SPECS: &[&Spec] = &[$($(&$file::$spec,)*)*];
    };
}

elements! {
    integrator { Integrator => SPEC }
    summer { Summer => SUMMER, Inverter => INVERTER }
    lead { Lead => SPEC }
    pot { Pot => SPEC }
    sources { Sine => SINE, Step => STEP, Ramp => RAMP }
    multiplier { Multiplier => MULTIPLIER, Divider => DIVIDER, Sqrt => SQRT }
    function { Function => FUNCTION, Dfg => DFG }
    switching { Comparator => COMPARATOR, Switch => SWITCH, TrackHold => TRACKHOLD }
    sample_hold { SampleHold => SPEC }
    limiter { Limiter => LIMITER, Abs => ABS }
    delay { Delay => SPEC }
    noise { Noise => SPEC }
}

/// The fixed functions of a `function` element, in the order of `f=`'s index.
pub use function::FUNCTIONS;

impl Kind {
    /// The table lists the specs in the order of the kinds.
    pub fn spec(self) -> &'static Spec {
        SPECS[self as usize]
    }

    /// The kind of a patch line's keyword.
    pub fn from_keyword(word: &str) -> Option<Kind> {
        SPECS.iter().find(|s| s.keyword == word).map(|s| s.kind)
    }
}

/// A resolved element, as the compiler hands it over for lowering.
#[derive(Clone, Debug)]
pub struct Element {
    /// Its kind.
    pub kind: Kind,
    /// Its ID (`A06`).
    pub id: String,
    /// Its label, if the line gives one.
    pub label: Option<String>,
    /// Numeric parameter values in the order of the spec (amplifier params hold NaN).
    pub params: Vec<f64>,
    /// IDs given to `Amplifier` parameters, in the order of the spec.
    pub aux: Vec<String>,
    /// Its input cords, in order.
    pub inputs: Vec<Wire>,
    /// Lists and comparator references (`Table` and `Control` parameters).
    pub data: Data,
}

/// The non-numeric parameter values of an element.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Data {
    /// `Table` parameters' lists, in the order of the spec.
    pub tables: Vec<Vec<f64>>,
    /// The element index of the comparator named by `control=`.
    pub control: Option<usize>,
    /// A `Name` parameter's text (a pot's `name=k_c`: what legends call it).
    pub name: Option<String>,
}

impl Element {
    /// The value of the numeric setting `name` of its spec.
    pub fn param(&self, name: &str) -> f64 {
        let i = self
            .kind
            .spec()
            .params
            .iter()
            .position(|p| p.name == name)
            .expect("parameter named in the element's own spec");
        self.params[i]
    }
}

/// A patch cord: the source signal and the input gain it arrives through.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wire {
    /// Where the cord comes from.
    pub from: Signal,
    /// The input's gain.
    pub gain: f64,
}

/// Anything that can feed an input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Signal {
    /// An element's output, by its index in the graph.
    Element(usize),
    /// `+REF` (1) or `-REF` (-1).
    Reference(i8),
}

/// What an element needs while it is lowered into equations; the compiler implements it.
pub(crate) trait LowerCx {
    fn input_slot(&self, i: usize) -> Slot;
    fn out(&self) -> Slot;
    fn state(&self, i: usize) -> Slot;
    fn new_slot(&mut self) -> Slot;
    /// The parameter slot of this element (pots only).
    fn param(&self) -> u32;
    fn equation(&mut self, out: Slot, def: Def);
    fn derivative(&mut self, state: Slot, terms: Vec<Term>);
    fn initial(&mut self, state: Slot, value: f64);
    /// Watch `slot` as the output of amplifier `name` for overload.
    fn monitor(&mut self, slot: Slot, name: String);
    /// A time at which the element's output jumps: steps land on it.
    fn breakpoint(&mut self, t: f64);
    /// The machine reference (volts).
    fn reference(&self) -> f64;
    /// The overload level (volts): where saturating circuits latch.
    fn overload(&self) -> f64;
    /// A new slot written only by the solver (a held value).
    fn discrete(&mut self) -> Slot;
    /// This element's mode slot (written only by the solver; allocated up front when the
    /// spec has `mode`, here otherwise).
    fn mode(&mut self) -> Slot;
    /// The mode slot of the comparator named by this element's `control=`.
    fn control_mode(&mut self) -> Slot;
    /// Holds `state` within `[lo, hi]` (integrator feedback limiting).
    fn clamp(&mut self, state: Slot, lo: f64, hi: f64);
    /// `out` is `x` delayed by `time` seconds (written by the solver from its history).
    fn delay(&mut self, out: Slot, x: Slot, time: f64);
    /// Registers a dfg breakpoint table; returns its index.
    fn table(&mut self, points: Vec<(f64, f64)>) -> u32;
}

/// `Σ gᵢ·uᵢ · scale` of `el`'s inputs into a new slot (the summing junction ahead of a
/// nonlinear circuit).
pub(crate) fn summing_junction(el: &Element, cx: &mut dyn LowerCx, scale: f64) -> Slot {
    let terms = weighted_inputs(el, cx, scale);
    let s = cx.new_slot();
    cx.equation(s, Def::Linear(terms));
    s
}

/// The inputs of `el`, each weighted by its gain times `scale`.
pub(crate) fn weighted_inputs(el: &Element, cx: &dyn LowerCx, scale: f64) -> Vec<Term> {
    el.inputs
        .iter()
        .enumerate()
        .map(|(i, w)| Term::constant(cx.input_slot(i), w.gain * scale))
        .collect()
}

pub(crate) fn lower(el: &Element, cx: &mut dyn LowerCx) {
    (el.kind.spec().lower)(el, cx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_table_lists_each_unit_at_its_own_index() {
        for (i, info) in UNIT_INFO.iter().enumerate() {
            assert_eq!(info.unit as usize, i, "{}", info.key);
        }
    }

    #[test]
    fn the_table_lists_each_kind_at_its_own_index() {
        for (i, spec) in SPECS.iter().enumerate() {
            assert_eq!(spec.kind as usize, i, "{}", spec.keyword);
        }
    }
}
