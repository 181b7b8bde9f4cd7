//! [`Graph`] → equations over slots: each element lowers itself (see `elements`), the
//! compiler hands out slots and records which element owns each equation.

use super::graph::Graph;
use crate::elements::{self, Kind, LowerCx, Output, Signal};
use crate::ir::{Def, Slot, Term};

/// The lowered patch, still unordered.
pub struct Lowered {
    pub n_states: usize,
    pub n_slots: usize,
    pub initial: Vec<f64>,
    pub equations: Vec<Equation>,
    /// Derivative terms of each state.
    pub derivatives: Vec<Vec<Term>>,
    pub monitors: Vec<(Slot, String)>,
    pub breakpoints: Vec<f64>,
    /// Output slot of each element.
    pub outputs: Vec<Slot>,
    /// Parameter slot → pot element index.
    pub pots: Vec<usize>,
    /// Slots of `+REF` and `-REF`.
    pub references: [Slot; 2],
}

pub struct Equation {
    pub out: Slot,
    pub def: Def,
    /// The element this equation belongs to (`None` for the reference terminals).
    pub owner: Option<usize>,
}

struct Cx<'a> {
    lowered: &'a mut Lowered,
    element: usize,
    inputs: Vec<Slot>,
    states: Vec<Slot>,
    param: u32,
}

impl LowerCx for Cx<'_> {
    fn input_slot(&self, i: usize) -> Slot {
        self.inputs[i]
    }
    fn out(&self) -> Slot {
        self.lowered.outputs[self.element]
    }
    fn state(&self, i: usize) -> Slot {
        self.states[i]
    }
    fn new_slot(&mut self) -> Slot {
        self.lowered.n_slots += 1;
        (self.lowered.n_slots - 1) as Slot
    }
    fn param(&self) -> u32 {
        self.param
    }
    fn equation(&mut self, out: Slot, def: Def) {
        self.lowered.equations.push(Equation {
            out,
            def,
            owner: Some(self.element),
        });
    }
    fn derivative(&mut self, state: Slot, terms: Vec<Term>) {
        self.lowered.derivatives[state as usize] = terms;
    }
    fn initial(&mut self, state: Slot, value: f64) {
        self.lowered.initial[state as usize] = value;
    }
    fn monitor(&mut self, slot: Slot, name: String) {
        self.lowered.monitors.push((slot, name));
    }
    fn breakpoint(&mut self, t: f64) {
        self.lowered.breakpoints.push(t);
    }
}

pub fn lower(graph: &Graph) -> Lowered {
    // States first, so that slots 0..n_states are the state vector.
    let mut state_of = Vec::with_capacity(graph.elements.len());
    let mut n_states = 0;
    for el in &graph.elements {
        let n = el.kind.spec().states;
        state_of.push(
            (n_states..n_states + n)
                .map(|s| s as Slot)
                .collect::<Vec<_>>(),
        );
        n_states += n;
    }
    let mut lowered = Lowered {
        n_states,
        n_slots: n_states,
        initial: vec![0.0; n_states],
        equations: Vec::new(),
        derivatives: vec![Vec::new(); n_states],
        monitors: Vec::new(),
        breakpoints: Vec::new(),
        outputs: Vec::with_capacity(graph.elements.len()),
        pots: Vec::new(),
        references: [0, 0],
    };
    for (i, el) in graph.elements.iter().enumerate() {
        let out = match el.kind.spec().output {
            Output::State => state_of[i][0],
            Output::Signal => {
                lowered.n_slots += 1;
                (lowered.n_slots - 1) as Slot
            }
        };
        lowered.outputs.push(out);
    }
    let reference = graph.machine.reference;
    for (k, value) in [reference, -reference].into_iter().enumerate() {
        let slot = lowered.n_slots as Slot;
        lowered.n_slots += 1;
        lowered.references[k] = slot;
        lowered.equations.push(Equation {
            out: slot,
            def: Def::Const(value),
            owner: None,
        });
    }
    for (i, el) in graph.elements.iter().enumerate() {
        let inputs = el
            .inputs
            .iter()
            .map(|w| slot_of(&lowered, w.from))
            .collect();
        let param = if el.kind == Kind::Pot {
            lowered.pots.push(i);
            (lowered.pots.len() - 1) as u32
        } else {
            u32::MAX
        };
        let mut cx = Cx {
            lowered: &mut lowered,
            element: i,
            inputs,
            states: std::mem::take(&mut state_of[i]),
            param,
        };
        elements::lower(el, &mut cx);
    }
    lowered
}

pub fn slot_of(lowered: &Lowered, s: Signal) -> Slot {
    match s {
        Signal::Element(i) => lowered.outputs[i],
        Signal::Reference(1) => lowered.references[0],
        Signal::Reference(_) => lowered.references[1],
    }
}
