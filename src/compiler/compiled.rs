//! `Compiled`, what every later stage takes: the program and the names to report it with.

use super::graph::Graph;
use crate::diagnostic::Diagnostic;
use crate::program::Program;
use crate::source::SourceMap;
use crate::span::Span;

/// A loop's cycle for a message: all of it, or for a long one its start, its end and a count.
pub(crate) fn describe_path(path: &[String]) -> String {
    const SHOWN: usize = 6;
    if path.len() <= 2 * SHOWN {
        return path.join(" -> ");
    }
    format!(
        "{} -> ... -> {} ({} elements)",
        path[..SHOWN].join(" -> "),
        path[path.len() - 1],
        path.len() - 1
    )
}

/// A pot of the patch: its ID, parameter slot and default setting.
#[derive(Clone, Debug, PartialEq)]
pub struct PotInfo {
    /// The pot's ID (`Q15`).
    pub id: String,
    /// Its label, if the patch gives one.
    pub label: Option<String>,
    /// What legends call its setting (`name=k_c`), if the patch says.
    pub name: Option<String>,
    /// The named quantity per unit of setting (`factor=100`; 1 when not given).
    pub factor: f64,
    /// Its parameter slot in the program.
    pub param: usize,
    /// The setting the patch gives it.
    pub setting: f64,
    /// Where it is declared.
    pub span: Span,
    /// The setting the patch asked for, when the machine's dial rounded it (`setting` is
    /// what the dial holds).
    pub asked: Option<f64>,
}

/// An algebraic loop the compiler solves exactly; `path` is the cycle in signal order.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopInfo {
    /// Element IDs around the loop, in signal order.
    pub path: Vec<String>,
}

/// Everything the later stages need: the program to run and the names to report it with.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The resolved patch: elements, channels, machine, run settings.
    pub graph: Graph,
    /// The flat ops the solver runs.
    pub program: Program,
    /// Every pot, in patch order.
    pub pots: Vec<PotInfo>,
    /// Amplifier ID of each overload monitor (parallel to `program.monitors`).
    pub amplifiers: Vec<String>,
    /// Every algebraic loop the program solves exactly.
    pub loops: Vec<LoopInfo>,
    /// Each source element (sine, step, ramp) and the index of its op in `program.ops`.
    pub sources: Vec<(String, usize)>,
    /// The output slot of each element (parallel to `graph.elements`); an element whose output
    /// is a state has its derivative at the same index of the derivative vector.
    pub outputs: Vec<u32>,
    /// The patch's warnings (it compiled; they may still matter).
    pub warnings: Vec<Diagnostic>,
    /// The global time scale folded into the program's derivatives (`setup::Pots::apply` sets it).
    pub(super) timescale: f64,
    /// Every file the patch read and every subcircuit instance, by the file ids of the spans.
    pub files: SourceMap,
    /// The patch's parameters and the values it was compiled with, in declaration order.
    pub params: Vec<super::params::Param>,
    /// Whether pot settings keep every digit (`Options::exact_pots`).
    pub exact_pots: bool,
}

impl Compiled {
    /// The pot of this ID.
    pub fn pot(&self, id: &str) -> Option<&PotInfo> {
        self.pots.iter().find(|p| p.id == id)
    }

    /// A pot setting as this compile's machine sets it: rounded to its dial's digits, or
    /// kept whole with `exact_pots`.
    pub fn dial(&self, v: f64) -> f64 {
        if self.exact_pots {
            v
        } else {
            self.graph.machine.dial(v)
        }
    }

    /// The global time scale in effect: every integrator runs `k` times faster.
    pub fn timescale(&self) -> f64 {
        self.timescale
    }

    /// Sets the global time scale for the next run (the program must be prepared again): every
    /// state derivative — each integrator, with its own `k0`, and the integrator inside each
    /// lead network — is multiplied by `k`, so the problem runs `k` times faster in machine
    /// time while the sources, which are external equipment, keep machine time.
    pub(crate) fn set_timescale(&mut self, k: f64) {
        if k == self.timescale {
            return;
        }
        let factor = k / self.timescale;
        let p = &mut self.program;
        for &(s, e) in &p.derivs {
            for b in &mut p.base[s as usize..e as usize] {
                *b *= factor;
            }
        }
        self.timescale = k;
    }

    /// Folds the pot settings into the program; a loop with no unique solution is an error.
    pub(crate) fn prepare(&mut self) -> Result<(), crate::setup::SetupError> {
        let r = self.program.prepare();
        r.map_err(|e| self.singular(e))
    }

    /// The prepared program with every amplifier probed after the channels, for a recorder of
    /// the lamps ([`Program::with_lamp_probes`]).
    pub(crate) fn lamp_program(&self) -> Result<Program, crate::setup::SetupError> {
        self.program
            .with_lamp_probes()
            .map_err(|e| self.singular(e))
    }

    fn singular(&self, e: crate::program::SingularLoop) -> crate::setup::SetupError {
        crate::setup::SetupError::SingularLoop {
            path: describe_path(&self.loops[e.block].path),
        }
    }
}
