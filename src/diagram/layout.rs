//! A layered (Sugiyama-style) layout: cycles broken at the cords a depth-first search from
//! the inputs finds going back, columns by longest path so the signal flows left to right,
//! nodes ordered within each column by barycentre sweeps to cut crossings, then given rows
//! that keep chains straight. Each group is a horizontal band of rows, so its frame holds
//! only its own symbols. Everything is integer or sorted with total orders: no hash order.

use super::model::{Model, Sym};

/// Each node's column and (global) row, and the first row of each group's band.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub col: Vec<usize>,
    pub row: Vec<usize>,
    pub cols: usize,
    pub rows: usize,
    /// The first row of each group's bands, and one past the last band's rows at the end.
    pub bands: Vec<usize>,
}

const SWEEPS: usize = 8;

/// Columns a band may have: a group wider than this is folded like a line of text, column c
/// going to column c mod FOLD of fold c / FOLD, each fold a band of rows under the last.
pub const FOLD: usize = 16;

pub fn grid(m: &Model) -> Grid {
    let n = m.nodes.len();
    let mut col = columns(m);
    // Bands: (group, fold), in group order.
    let mut keys: Vec<(usize, usize)> = (0..n).map(|v| (m.nodes[v].group, col[v] / FOLD)).collect();
    keys.sort_unstable();
    keys.dedup();
    let band_of: Vec<usize> = (0..n)
        .map(|v| {
            keys.binary_search(&(m.nodes[v].group, col[v] / FOLD))
                .expect("every node's band is listed")
        })
        .collect();
    for c in &mut col {
        *c %= FOLD;
    }
    let cols = col.iter().max().map_or(0, |c| c + 1);
    // Neighbours, both directions, each once.
    let mut nb: Vec<Vec<usize>> = vec![Vec::new(); n];
    for e in &m.edges {
        let (a, b) = (e.from.0, e.to.0);
        if a != b {
            nb[a].push(b);
            nb[b].push(a);
        }
    }
    for v in &mut nb {
        v.sort_unstable();
        v.dedup();
    }
    // Cells: band × column, in node order to start with.
    let mut cells: Vec<Vec<Vec<usize>>> = vec![vec![Vec::new(); cols]; keys.len()];
    for v in 0..n {
        cells[band_of[v]][col[v]].push(v);
    }
    let height =
        |cells: &Vec<Vec<Vec<usize>>>, g: usize| cells[g].iter().map(Vec::len).max().unwrap_or(0);
    let mut pos = vec![0.0f64; n];
    let place = |cells: &Vec<Vec<Vec<usize>>>, pos: &mut Vec<f64>| {
        let mut start = 0usize;
        for (g, band) in cells.iter().enumerate() {
            for cell in band {
                for (i, &v) in cell.iter().enumerate() {
                    pos[v] = (start + i) as f64;
                }
            }
            start += height(cells, g);
        }
    };
    place(&cells, &mut pos);
    for sweep in 0..SWEEPS {
        let forward = sweep % 2 == 0;
        let order: Vec<usize> = if forward {
            (0..cols).collect()
        } else {
            (0..cols).rev().collect()
        };
        for c in order {
            let side = |v: usize| -> Option<f64> {
                let near: Vec<f64> = nb[v]
                    .iter()
                    .filter(|&&u| if forward { col[u] < c } else { col[u] > c })
                    .map(|&u| pos[u])
                    .collect();
                (!near.is_empty()).then(|| near.iter().sum::<f64>() / near.len() as f64)
            };
            for band in cells.iter_mut() {
                let cell = &mut band[c];
                let mut keyed: Vec<(f64, usize)> = cell
                    .iter()
                    .map(|&v| (side(v).unwrap_or(pos[v]), v))
                    .collect();
                keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(pos[a.1].total_cmp(&pos[b.1])));
                *cell = keyed.into_iter().map(|(_, v)| v).collect();
            }
            place(&cells, &mut pos);
        }
    }
    // Rows: each band as tall as its fullest column; a node goes to the row of the median of
    // its neighbours to the left where it can (a straight chain), else keeps its order.
    let mut row = vec![usize::MAX; n];
    let mut starts = Vec::with_capacity(keys.len());
    let mut start = 0usize;
    for (g, band) in cells.iter().enumerate() {
        starts.push(start);
        let h = height(&cells, g);
        for (c, cell) in band.iter().enumerate() {
            let want: Vec<Option<usize>> = cell
                .iter()
                .map(|&v| {
                    median(
                        nb[v]
                            .iter()
                            .filter(|&&u| col[u] < c && band_of[u] == g)
                            .map(|&u| row[u] - start),
                    )
                })
                .collect();
            assign(cell, &want, h, start, &mut row);
        }
        // Nodes with nothing to their left (inputs, ±REF) line up with what they feed.
        for c in (0..band.len()).rev() {
            let cell = &band[c];
            let want: Vec<Option<usize>> = cell
                .iter()
                .map(|&v| {
                    let left = nb[v].iter().any(|&u| col[u] < c && band_of[u] == g);
                    if left {
                        Some(row[v] - start)
                    } else {
                        median(
                            nb[v]
                                .iter()
                                .filter(|&&u| col[u] > c && band_of[u] == g)
                                .map(|&u| row[u] - start),
                        )
                        .or(Some(row[v] - start))
                    }
                })
                .collect();
            assign(cell, &want, h, start, &mut row);
        }
        start += h;
    }
    // Each group's first row: that of its first band (a group without nodes has none).
    let bands = (0..=m.groups.len())
        .map(|g| {
            keys.iter()
                .position(|k| k.0 >= g)
                .map_or(start, |b| starts[b])
        })
        .collect();
    Grid {
        col,
        row,
        cols,
        rows: start,
        bands,
    }
}

/// The lower median of some rows.
fn median(rows: impl Iterator<Item = usize>) -> Option<usize> {
    let mut v: Vec<usize> = rows.collect();
    v.sort_unstable();
    (!v.is_empty()).then(|| v[(v.len() - 1) / 2])
}

/// Gives the nodes of one cell increasing rows in 0..h, each as near its wish as the order
/// allows.
fn assign(cell: &[usize], want: &[Option<usize>], h: usize, start: usize, row: &mut [usize]) {
    let k = cell.len();
    let mut prev: Option<usize> = None;
    for (j, (&v, w)) in cell.iter().zip(want).enumerate() {
        let lo = prev.map_or(0, |p| p + 1);
        let hi = h - (k - j);
        let r = w.unwrap_or(j).clamp(lo, hi);
        row[v] = start + r;
        prev = Some(r);
    }
}

/// Columns: longest path from the inputs over the cords of a group that do not close a loop;
/// a node without inputs sits just left of the first node it feeds.
fn columns(m: &Model) -> Vec<usize> {
    let n = m.nodes.len();
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut indeg = vec![0usize; n];
    // Each group is laid out on its own, from the left edge: cords between groups do not
    // push columns apart (they run in the channels like feedback).
    for e in m
        .edges
        .iter()
        .filter(|e| m.nodes[e.from.0].group == m.nodes[e.to.0].group)
    {
        out[e.from.0].push(e.to.0);
        indeg[e.to.0] += 1;
    }
    // Depth-first search, inputs first, marking the cords that go back to the path.
    let mut state = vec![0u8; n]; // 0 new, 1 on the path, 2 done
    let mut back = vec![Vec::new(); n];
    let starts = (0..n).filter(|&v| indeg[v] == 0).chain(0..n);
    for s in starts {
        if state[s] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(s, 0)];
        state[s] = 1;
        while let Some(&mut (v, ref mut i)) = stack.last_mut() {
            if *i < out[v].len() {
                let u = out[v][*i];
                *i += 1;
                match state[u] {
                    0 => {
                        state[u] = 1;
                        stack.push((u, 0));
                    }
                    1 => back[v].push(u),
                    _ => {}
                }
            } else {
                state[v] = 2;
                stack.pop();
            }
        }
    }
    // Longest path over the forward cords (Kahn order).
    let mut fwd: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut deg = vec![0usize; n];
    for v in 0..n {
        let mut b = back[v].clone();
        b.sort_unstable();
        for &u in &out[v] {
            if let Ok(k) = b.binary_search(&u) {
                b.remove(k);
                continue;
            }
            fwd[v].push(u);
            deg[u] += 1;
        }
    }
    let mut col = vec![0usize; n];
    let mut queue: Vec<usize> = (0..n).filter(|&v| deg[v] == 0).collect();
    let mut k = 0;
    let mut topo = Vec::with_capacity(n);
    while k < queue.len() {
        let v = queue[k];
        k += 1;
        topo.push(v);
        for &u in &fwd[v] {
            col[u] = col[u].max(col[v] + 1);
            deg[u] -= 1;
            if deg[u] == 0 {
                queue.push(u);
            }
        }
    }
    // Inputs move right, next to what they feed (latest first, so chains of them follow).
    for &v in topo.iter().rev() {
        let is_input = indeg[v] == 0 || matches!(m.nodes[v].sym, Sym::Reference(_));
        if is_input {
            if let Some(first) = out[v].iter().map(|&u| col[u]).min() {
                col[v] = first.saturating_sub(1).max(col[v]);
            }
        }
    }
    col
}
