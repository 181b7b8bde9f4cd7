//! Orders equations so every signal is computed after what it reads, and finds the
//! algebraic loops (cycles with no integrator in them) with Tarjan's algorithm, run with an
//! explicit stack so a long chain cannot overflow the call stack.

use super::lower::Equation;
use crate::ir::Slot;
use std::collections::{HashMap, VecDeque};

/// A unit of evaluation: one equation, or a strongly connected set of them.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    Single(usize),
    Loop(Vec<usize>),
}

/// Equation indices in evaluation order. States (slots `< n_states`) are known up front, so
/// reading one creates no dependency.
pub fn order(equations: &[Equation], n_states: usize, n_slots: usize) -> Vec<Block> {
    let mut defined_by = vec![usize::MAX; n_slots];
    for (i, e) in equations.iter().enumerate() {
        defined_by[e.out as usize] = i;
    }
    let deps: Vec<Vec<usize>> = equations
        .iter()
        .map(|e| {
            e.def
                .reads()
                .filter(|&s| s as usize >= n_states)
                .map(|s| defined_by[s as usize])
                .filter(|&d| d != usize::MAX)
                .collect()
        })
        .collect();
    tarjan(&deps)
        .into_iter()
        .map(|scc| match scc.as_slice() {
            [one] if !deps[*one].contains(one) => Block::Single(*one),
            _ => Block::Loop(scc),
        })
        .collect()
}

/// Strongly connected components, each emitted after all components it depends on.
fn tarjan(deps: &[Vec<usize>]) -> Vec<Vec<usize>> {
    const UNSEEN: usize = usize::MAX;
    let n = deps.len();
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut out = Vec::new();
    let mut next = 0;
    // Call frames: (node, position in its dependency list).
    let mut frames: Vec<(usize, usize)> = Vec::new();
    for root in 0..n {
        if index[root] != UNSEEN {
            continue;
        }
        frames.push((root, 0));
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut pos)) = frames.last_mut() {
            if let Some(&w) = deps[v].get(*pos) {
                *pos += 1;
                if index[w] == UNSEEN {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    frames.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            frames.pop();
            if let Some(&(parent, _)) = frames.last() {
                low[parent] = low[parent].min(low[v]);
            }
            if low[v] == index[v] {
                let mut scc = Vec::new();
                loop {
                    let w = stack.pop().expect("v is on the stack");
                    on_stack[w] = false;
                    scc.push(w);
                    if w == v {
                        break;
                    }
                }
                scc.reverse();
                out.push(scc);
            }
        }
    }
    out
}

/// One cycle through `scc`, as equation indices, starting and ending at its first member.
/// Linear in the size of the component: membership is a hash lookup by output slot and the
/// search state is kept per member, not per equation of the whole patch.
pub fn cycle(equations: &[Equation], scc: &[usize], n_states: usize) -> Vec<usize> {
    // Output slot → position in `scc`.
    let member: HashMap<Slot, usize> = scc
        .iter()
        .enumerate()
        .map(|(k, &i)| (equations[i].out, k))
        .collect();
    let start = 0;
    // Breadth-first search over the readers' edges inside the component, back to `start`.
    let mut prev = vec![usize::MAX; scc.len()];
    let mut queue = VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        for s in equations[scc[v]]
            .def
            .reads()
            .filter(|&s| s as usize >= n_states)
        {
            let Some(&w) = member.get(&s) else { continue };
            if w == start {
                let mut path = vec![start, v];
                let mut u = v;
                while u != start {
                    u = prev[u];
                    path.push(u);
                }
                // `v` reads `start`, `prev[u]` reads `u`: the path runs with the signal.
                return path.into_iter().map(|k| scc[k]).collect();
            }
            if prev[w] == usize::MAX {
                prev[w] = v;
                queue.push_back(w);
            }
        }
    }
    vec![scc[start], scc[start]]
}

/// How a loop through track/holds and switches is evaluated: its members in an order that
/// is right whenever every track/hold holds and every switch is open, swept `passes` times
/// (each sweep fixes the signals one transparent element further along).
#[derive(Clone, Debug, PartialEq)]
pub struct Switched {
    pub order: Vec<usize>,
    pub passes: usize,
}

/// Why a loop is not one of those.
#[derive(Clone, Debug, PartialEq)]
pub enum NotSwitched {
    /// A member is neither linear nor a track/hold or switch.
    Nonlinear,
    /// Some combination of the comparators' modes makes the loop transparent all round.
    Transparent,
}

/// Comparators driving the loop's elements beyond which every combination is not tried.
const MAX_CONTROLS: usize = 12;

/// A comparator's input as (signal, coefficient bits, pot parameter) terms.
type Form = Vec<(Slot, u64, Option<u32>)>;

/// A comparator variable and whether the element passes while it is high (`true`) or low.
type Literal = (usize, bool);

/// Writer → reader inside the loop, and the literal under which it passes (`None`: always).
type Edge = (usize, usize, Option<Literal>);

/// A track/hold passes its input only while its comparator is high, a switch its first input
/// while high and its second while low. A loop through such elements is no algebraic loop
/// unless the comparators can put it in a transparent state all round: comparators whose
/// inputs are exact negatives of each other (same terms, opposite signs, through inverters
/// too, same hysteresis) are never high together — the memory pair of two track/holds.
/// Every combination of the distinct comparators' modes is tried.
pub fn switched(
    equations: &[Equation],
    members: &[usize],
    n_states: usize,
) -> Result<Switched, NotSwitched> {
    use crate::ir::Def;
    use crate::ir::NO_SLOT;
    use crate::program::piece::{Comparator, Pass, Piece};
    let member: HashMap<Slot, usize> = members
        .iter()
        .enumerate()
        .map(|(k, &i)| (equations[i].out, k))
        .collect();
    let by_out: HashMap<Slot, usize> = equations
        .iter()
        .enumerate()
        .map(|(i, e)| (e.out, i))
        .collect();
    // A comparator input as a signed sum of the signals behind unit-gain inverters.
    let form = |x: Slot| -> Option<Form> {
        let Def::Linear(terms) = &equations[*by_out.get(&x)?].def else {
            return None;
        };
        let mut out = Vec::new();
        for t in terms {
            let (mut slot, mut coef) = (t.slot, t.coef);
            for _ in 0..64 {
                let inner = by_out.get(&slot).map(|&i| &equations[i].def);
                match (t.param, inner) {
                    (None, Some(Def::Linear(u)))
                        if u.len() == 1 && u[0].param.is_none() && u[0].coef.abs() == 1.0 =>
                    {
                        coef *= u[0].coef;
                        slot = u[0].slot;
                    }
                    _ => break,
                }
            }
            out.push((slot, coef.to_bits(), t.param));
        }
        Some(out)
    };
    let negated = |f: &[(Slot, u64, Option<u32>)]| -> Form {
        f.iter()
            .map(|&(s, c, p)| (s, (-f64::from_bits(c)).to_bits(), p))
            .collect()
    };
    // Each distinct comparator (up to negation) is a variable; a mode slot is a literal.
    let mut vars: Vec<(Form, u64)> = Vec::new();
    let mut literal = |mode: Slot| -> Option<Literal> {
        let (x, h) = equations.iter().find_map(|e| match e.def {
            Def::Piece {
                f: Piece::Comparator(Comparator { hysteresis, .. }),
                x,
                mode: m,
                ..
            } if m == mode => Some((x, hysteresis.to_bits())),
            _ => None,
        })?;
        let f = form(x)?;
        if let Some(v) = vars.iter().position(|(g, gh)| *g == f && *gh == h) {
            return Some((v, true));
        }
        let neg = negated(&f);
        if let Some(v) = vars.iter().position(|(g, gh)| *g == neg && *gh == h) {
            return Some((v, false));
        }
        vars.push((f, h));
        Some((vars.len() - 1, true))
    };
    // Edges writer → reader inside the loop, each with the literal that makes it pass (or
    // none: always). An uncertain control (a comparator not found) is a fresh variable.
    let mut edges: Vec<Edge> = Vec::new();
    let mut fresh = 0usize;
    for (k, &i) in members.iter().enumerate() {
        let inside = |s: Slot| {
            (s as usize >= n_states)
                .then(|| member.get(&s).copied())
                .flatten()
        };
        match &equations[i].def {
            Def::Linear(terms) => {
                for t in terms {
                    if let Some(w) = inside(t.slot) {
                        edges.push((w, k, None));
                    }
                }
            }
            Def::Piece { f, x, y, mode } => {
                let Some(passes) = f.passes() else {
                    return Err(NotSwitched::Nonlinear);
                };
                let lit = literal(*mode).unwrap_or_else(|| {
                    fresh += 1;
                    (usize::MAX - fresh, true)
                });
                for (input, pass) in [*x, *y].into_iter().zip(passes) {
                    let Some(w) = (input != NO_SLOT).then(|| inside(input)).flatten() else {
                        continue;
                    };
                    match pass {
                        Pass::High => edges.push((w, k, Some(lit))),
                        Pass::Low => edges.push((w, k, Some((lit.0, !lit.1)))),
                        Pass::Never => {}
                    }
                }
            }
            _ => return Err(NotSwitched::Nonlinear),
        }
    }
    // Variables in use, numbered densely.
    let mut used: Vec<usize> = edges.iter().filter_map(|e| e.2.map(|l| l.0)).collect();
    used.sort_unstable();
    used.dedup();
    if used.len() > MAX_CONTROLS {
        return Err(NotSwitched::Transparent);
    }
    let n = members.len();
    // Kahn's order of the edges that pass under `on`; `None` if they hold a cycle.
    let topo = |on: &dyn Fn(&Option<Literal>) -> bool| -> Option<Vec<usize>> {
        let mut indeg = vec![0usize; n];
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (w, r, l) in &edges {
            if on(l) {
                indeg[*r] += 1;
                out[*w].push(*r);
            }
        }
        let mut ready: VecDeque<usize> = (0..n).filter(|&k| indeg[k] == 0).collect();
        let mut order = Vec::with_capacity(n);
        while let Some(v) = ready.pop_front() {
            order.push(v);
            for &r in &out[v] {
                indeg[r] -= 1;
                if indeg[r] == 0 {
                    ready.push_back(r);
                }
            }
        }
        (order.len() == n).then_some(order)
    };
    let order = topo(&|l| l.is_none()).ok_or(NotSwitched::Transparent)?;
    let mut rank = vec![0; n];
    for (p, &k) in order.iter().enumerate() {
        rank[k] = p;
    }
    let mut passes = 1;
    for bits in 0u32..(1 << used.len()) {
        let value = |v: usize| {
            used.iter()
                .position(|&u| u == v)
                .is_some_and(|j| bits >> j & 1 == 1)
        };
        let on = |l: &Option<Literal>| l.is_none_or(|(v, pol)| value(v) == pol);
        let active = topo(&on).ok_or(NotSwitched::Transparent)?;
        // Longest chain of edges running against the sweep order: one more sweep each.
        let mut back = vec![0usize; n];
        for &v in &active {
            for (w, r, l) in &edges {
                if *w == v && on(l) {
                    let step = usize::from(rank[*w] > rank[*r]);
                    back[*r] = back[*r].max(back[v] + step);
                }
            }
        }
        passes = passes.max(1 + back.into_iter().max().unwrap_or(0));
    }
    Ok(Switched {
        order: order.into_iter().map(|k| members[k]).collect(),
        passes,
    })
}
