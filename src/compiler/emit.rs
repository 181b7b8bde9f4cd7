//! Ordered equations → [`Program`].

use super::compiled::{describe_path, Compiled, LoopInfo, PotInfo};
use super::graph::Graph;
use super::lower::{lower, slot_of, Equation, Lowered};
use super::order::{cycle, order, switched, Block, NotSwitched};
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::elements::Kind;
use crate::ir::{Def, Term};
use crate::program::{LoopBlock, Op, Piece, Program, Source, NO_PARAM};
use std::collections::HashSet;

/// The largest algebraic loop (strongly connected set of equations with no integrator in it)
/// the compiler solves exactly. Solving needs a dense n×n matrix, n² memory and n³ time, so a
/// larger loop is an `algebraic-loop` error rather than gigabytes and minutes.
pub const MAX_LOOP_EQUATIONS: usize = 1000;

#[derive(Default)]
struct Terms {
    src: Vec<u32>,
    base: Vec<f64>,
    param_of: Vec<u32>,
}

impl Terms {
    fn push(&mut self, terms: &[Term]) -> (u32, u32) {
        let start = self.src.len() as u32;
        for t in terms {
            self.src.push(t.slot);
            self.base.push(t.coef);
            self.param_of.push(t.param.unwrap_or(NO_PARAM));
        }
        (start, self.src.len() as u32)
    }
}

/// The side tables of the ops: piecewise functions and sources.
#[derive(Default)]
struct SideTables {
    pieces: Vec<Piece>,
    sources: Vec<Source>,
}

/// The op of one equation (its terms and piecewise function appended to the program's).
fn single_op(eq: &Equation, terms: &mut Terms, side: &mut SideTables) -> Op {
    let out = eq.out;
    match &eq.def {
        Def::Linear(t) => {
            let (start, end) = terms.push(t);
            Op::Linear { out, start, end }
        }
        Def::Const(value) => Op::Const { out, value: *value },
        Def::Source(source) => Op::Source {
            out,
            source: {
                side.sources.push(*source);
                (side.sources.len() - 1) as u32
            },
        },
        Def::Func { f, x, y } => Op::Func {
            out,
            f: *f,
            x: *x,
            y: *y,
        },
        Def::Piece { f, x, y, mode } => Op::Piece {
            out,
            piece: {
                side.pieces.push(*f);
                (side.pieces.len() - 1) as u32
            },
            x: *x,
            y: *y,
            mode: *mode,
        },
    }
}

pub fn emit(graph: Graph, mut diagnostics: Vec<Diagnostic>) -> Result<Compiled, Vec<Diagnostic>> {
    let lowered = lower(&graph);
    let blocks = order(&lowered.equations, lowered.n_states, lowered.n_slots);
    let owner_name = |eq: usize| match lowered.equations[eq].owner {
        Some(i) => graph.elements[i].id.clone(),
        None => "REF".to_string(),
    };
    let mut terms = Terms::default();
    let mut ops = Vec::with_capacity(lowered.equations.len());
    let mut loops = Vec::new();
    let mut loop_infos = Vec::new();
    let mut sources = Vec::new();
    let mut side = SideTables::default();
    for block in &blocks {
        match block {
            Block::Single(i) => {
                let eq = &lowered.equations[*i];
                let op = single_op(eq, &mut terms, &mut side);
                if let (Some(owner), Def::Source(_)) = (eq.owner, &eq.def) {
                    sources.push((graph.elements[owner].id.clone(), ops.len()));
                }
                ops.push(op);
            }
            Block::Loop(members) if members.len() > MAX_LOOP_EQUATIONS => {
                diagnostics.push(too_large(&graph, &lowered, members, &owner_name));
            }
            Block::Loop(members) => {
                let path: Vec<String> = dedup(
                    cycle(&lowered.equations, members, lowered.n_states)
                        .into_iter()
                        .map(owner_name)
                        .collect(),
                );
                let nonlinear = members
                    .iter()
                    .any(|&m| !matches!(lowered.equations[m].def, Def::Linear(_)));
                if nonlinear {
                    let first = lowered.equations[members[0]].owner.unwrap_or(0);
                    let error = match switched(&lowered.equations, members, lowered.n_states) {
                        // Held or open somewhere in every mode: swept in a fixed order.
                        Ok(sw) => {
                            for _ in 0..sw.passes {
                                for &m in &sw.order {
                                    ops.push(single_op(
                                        &lowered.equations[m],
                                        &mut terms,
                                        &mut side,
                                    ));
                                }
                            }
                            continue;
                        }
                        Err(NotSwitched::Transparent) => Diagnostic::error(
                            Code::AlgebraicLoop,
                            graph.spans[first],
                            format!(
                                "algebraic loop through track/holds or switches that can pass their inputs at the same time: {}",
                                describe_path(&path)
                            ),
                        )
                        .with_hint(
                            "a memory pair needs comparators that are never high together: give the second the exact negative of the first one's input (`comparator C02 <- A09` with `inverter A09 <- X` when `comparator C01 <- X`)",
                        ),
                        Err(NotSwitched::Nonlinear) => Diagnostic::error(
                            Code::AlgebraicLoop,
                            graph.spans[first],
                            format!(
                                "algebraic loop through a nonlinear element: {}",
                                describe_path(&path)
                            ),
                        )
                        .with_hint("put an integrator in the loop, or break it"),
                    };
                    diagnostics.push(error);
                    continue;
                }
                let outs: Vec<u32> = members.iter().map(|&m| lowered.equations[m].out).collect();
                let out_set: HashSet<u32> = outs.iter().copied().collect();
                let mut in_set: HashSet<u32> = HashSet::new();
                let mut ins: Vec<u32> = Vec::new();
                let mut rows = Vec::new();
                for &m in members {
                    let Def::Linear(t) = &lowered.equations[m].def else {
                        unreachable!()
                    };
                    for term in t {
                        if !out_set.contains(&term.slot) && in_set.insert(term.slot) {
                            ins.push(term.slot);
                        }
                    }
                    rows.push(terms.push(t));
                }
                ops.push(Op::Loop {
                    block: loops.len() as u32,
                });
                loops.push(LoopBlock {
                    outs,
                    ins,
                    rows,
                    k: Vec::new(),
                });
                loop_infos.push(LoopInfo { path });
            }
        }
    }
    let derivs = lowered.derivatives.iter().map(|t| terms.push(t)).collect();
    let pots: Vec<PotInfo> = lowered
        .pots
        .iter()
        .enumerate()
        .map(|(param, &i)| {
            let el = &graph.elements[i];
            debug_assert_eq!(el.kind, Kind::Pot);
            PotInfo {
                id: el.id.clone(),
                label: el.label.clone(),
                name: el.data.name.clone(),
                factor: el.param("factor"),
                param,
                setting: el.param("setting"),
                span: graph.spans[i],
                asked: graph.asked.get(&el.id).copied(),
            }
        })
        .collect();
    let mut breakpoints = lowered.breakpoints.clone();
    breakpoints.sort_by(f64::total_cmp);
    breakpoints.dedup();
    let probes = graph
        .channels
        .iter()
        .map(|c| (slot_of(&lowered, c.source), c.scale))
        .collect();
    let Lowered {
        n_states,
        n_slots,
        initial,
        monitors,
        outputs,
        clamps,
        delays,
        tables,
        discrete,
        ..
    } = lowered;
    let n_terms = terms.src.len();
    let program = Program {
        n_states,
        n_slots,
        initial,
        params: pots.iter().map(|p| p.setting).collect(),
        ops,
        derivs,
        src: terms.src,
        base: terms.base,
        param_of: terms.param_of,
        coef: vec![0.0; n_terms],
        loops,
        monitors: monitors.iter().map(|m| m.0).collect(),
        probes,
        lamp_probes: 0,
        breakpoints,
        overload: graph.machine.overload,
        kernel: None,
        clamps,
        delays,
        pieces: side.pieces,
        sources: side.sources,
        tables,
        discrete,
    };
    if diagnostics.iter().any(|d| d.is_error()) {
        return Err(diagnostics);
    }
    let mut compiled = Compiled {
        amplifiers: monitors.into_iter().map(|m| m.1).collect(),
        graph,
        program,
        pots,
        loops: loop_infos,
        sources,
        outputs,
        warnings: diagnostics,
        timescale: 1.0,
        // `compile` puts in the files it read.
        files: Default::default(),
        params: Vec::new(),
        exact_pots: false,
    };
    if let Err(e) = compiled.program.prepare() {
        let path = &compiled.loops[e.block].path;
        let first = compiled
            .graph
            .elements
            .iter()
            .position(|el| el.id == path[0])
            .unwrap_or(0);
        return Err(vec![Diagnostic::error(
            Code::AlgebraicLoop,
            compiled.graph.spans[first],
            format!("algebraic loop with no unique solution: {}", describe_path(path)),
        )
        .with_hint("the loop gain is exactly 1, so the amplifiers would saturate; change a pot or add an integrator")]);
    }
    Ok(compiled)
}

/// How many elements of an oversized loop its diagnostic names.
const NAMED_MEMBERS: usize = 6;

/// The error for an algebraic loop over [`MAX_LOOP_EQUATIONS`]: solving it exactly would need
/// a dense n×n matrix. Located at the loop's first element in the patch; names a few members
/// in signal order and counts them all.
fn too_large(
    graph: &Graph,
    lowered: &Lowered,
    members: &[usize],
    owner_name: &dyn Fn(usize) -> String,
) -> Diagnostic {
    // Start the cycle at the member declared first, so the list begins where the span points.
    let first = (0..members.len())
        .min_by_key(|&k| lowered.equations[members[k]].owner.unwrap_or(usize::MAX))
        .unwrap_or(0);
    let mut rotated = members.to_vec();
    rotated.swap(0, first);
    let path = dedup(
        cycle(&lowered.equations, &rotated, lowered.n_states)
            .into_iter()
            .map(owner_name)
            .collect(),
    );
    let mut elements: Vec<usize> = members
        .iter()
        .filter_map(|&m| lowered.equations[m].owner)
        .collect();
    elements.sort_unstable();
    elements.dedup();
    let mut named: Vec<&str> = path
        .iter()
        .take(NAMED_MEMBERS)
        .map(String::as_str)
        .collect();
    if path.len() > NAMED_MEMBERS {
        named.push("...");
    }
    let owner = lowered.equations[rotated[0]].owner.unwrap_or(0);
    Diagnostic::error(
        Code::AlgebraicLoop,
        graph.spans[owner],
        format!(
            "algebraic loop of {} elements ({} equations) is too large to solve exactly \
             (the limit is {MAX_LOOP_EQUATIONS} equations): {}",
            elements.len(),
            members.len(),
            named.join(" -> ")
        ),
    )
    .with_hint("break the loop with an integrator: an algebraic loop this size is usually a wiring mistake")
}

fn dedup(mut v: Vec<String>) -> Vec<String> {
    v.dedup();
    v
}
