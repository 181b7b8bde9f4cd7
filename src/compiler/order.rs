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
