//! [`Graph`] → equations over slots: each element lowers itself (see `elements`), the
//! compiler hands out slots and records which element owns each equation.

use super::graph::Graph;
use crate::elements::{self, Kind, LowerCx, Output, Signal};
use crate::ir::{Def, Slot, Term, NO_SLOT};
use crate::program::{Clamp, DelayLine};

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
    pub clamps: Vec<Clamp>,
    pub delays: Vec<DelayLine>,
    pub tables: Vec<Vec<(f64, f64)>>,
    /// Slots only the solver writes (modes, held values).
    pub discrete: Vec<Slot>,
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
    reference: f64,
    overload: f64,
    /// Mode slot of every element (`NO_SLOT` until it has one).
    modes: &'a mut [Slot],
    control: Option<usize>,
}

impl Cx<'_> {
    /// Element `i`'s mode slot; one its spec did not ask for up front is allocated here, so
    /// that a piecewise op never reads a missing slot.
    fn mode_of(&mut self, i: usize) -> Slot {
        if self.modes[i] == NO_SLOT {
            self.modes[i] = self.discrete();
        }
        self.modes[i]
    }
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
    fn reference(&self) -> f64 {
        self.reference
    }
    fn overload(&self) -> f64 {
        self.overload
    }
    fn discrete(&mut self) -> Slot {
        let s = self.new_slot();
        self.lowered.discrete.push(s);
        s
    }
    fn mode(&mut self) -> Slot {
        self.mode_of(self.element)
    }
    fn control_mode(&mut self) -> Slot {
        self.mode_of(self.control.expect("resolve checked `control=`"))
    }
    fn clamp(&mut self, state: Slot, lo: f64, hi: f64) {
        let mode = self.discrete();
        self.lowered.clamps.push(Clamp {
            state,
            mode,
            lo,
            hi,
        });
    }
    fn delay(&mut self, out: Slot, x: Slot, time: f64) {
        self.lowered.delays.push(DelayLine { out, x, time });
    }
    fn table(&mut self, points: Vec<(f64, f64)>) -> u32 {
        self.lowered.tables.push(points);
        (self.lowered.tables.len() - 1) as u32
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
        clamps: Vec::new(),
        delays: Vec::new(),
        tables: Vec::new(),
        discrete: Vec::new(),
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
    // Mode slots up front: a switch may be lowered before the comparator that drives it.
    let mut modes: Vec<Slot> = graph
        .elements
        .iter()
        .map(|el| {
            if el.kind.spec().mode {
                let s = lowered.n_slots as Slot;
                lowered.n_slots += 1;
                lowered.discrete.push(s);
                s
            } else {
                NO_SLOT
            }
        })
        .collect();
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
            reference,
            overload: graph.machine.overload,
            modes: &mut modes,
            control: el.data.control,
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
