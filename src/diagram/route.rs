//! Coordinates and orthogonal cords. Columns of symbols alternate with vertical channels and
//! rows with horizontal channels; every cord runs in channels only, so none passes through a
//! symbol. A cord leaves its output to a vertical *trunk* in the channel right of its column
//! (one per output, shared by all its cords); a cord to the next column turns straight into
//! its input; any other — a feedback cord or a long one — runs along the horizontal channel
//! above or below its target row to a *drop* in the channel left of the target. Tracks in a
//! channel are packed left-edge first, so cords that do not overlap share one.

use super::layout::Grid;
use super::model::Model;
use super::scene::{Pt, Rect};
use super::symbols::Geometry;
use std::collections::BTreeMap;

/// Space between parallel cords.
const TRACK: i32 = 8;
/// Space between a channel's outer cords and the symbols.
const MARGIN: i32 = 12;
/// Room in a band boundary for the frames and the next group's name.
const BAND: i32 = 30;
/// Space at the top for the title.
pub const TITLE: i32 = 36;

/// A routed diagram: each node's box and each edge's polyline (edges in model order).
#[derive(Clone, Debug, PartialEq)]
pub struct Routed {
    pub boxes: Vec<Rect>,
    pub wires: Vec<Vec<Pt>>,
    /// Each group's frame (None for a group with no nodes).
    pub frames: Vec<Option<Rect>>,
    pub width: i32,
    pub height: i32,
}

/// A vertical segment in column gap `gap` (gap g lies right of column g; gap −1 left of 0)
/// over abstract rows: row r is 2r + 1, the channel above row r is 2r.
struct Vseg {
    gap: isize,
    lo: usize,
    hi: usize,
}

pub fn route(m: &Model, grid: &Grid, geo: &[Geometry]) -> Routed {
    let n = m.nodes.len();
    let cols = grid.cols;
    let rows = grid.rows;
    // The symbols of a row line up on their main port (the output, else the first input),
    // so a chain of one-input symbols is one straight cord.
    let main = |v: usize| {
        geo[v]
            .outputs
            .first()
            .or(geo[v].inputs.first())
            .map_or(geo[v].h / 2, |p| p.1)
    };
    let mut col_w = vec![0i32; cols];
    let mut above = vec![0i32; rows];
    let mut below = vec![0i32; rows];
    for (v, g) in geo.iter().enumerate() {
        let (c, r) = (grid.col[v], grid.row[v]);
        col_w[c] = col_w[c].max(g.w);
        above[r] = above[r].max(main(v));
        below[r] = below[r].max(g.h - main(v));
    }
    // A port's height as (row, offset from the row's top): known before the channels are sized.
    let level = |v: usize, out: bool, k: usize| -> (usize, i32) {
        let p = if out {
            geo[v].outputs[k]
        } else {
            geo[v].inputs[k]
        };
        (grid.row[v], above[grid.row[v]] - main(v) + p.1)
    };
    // One trunk per output, in the channel right of its column.
    let gaps = cols + 1; // gap g at index g + 1
    let gap_of = |v: usize| grid.col[v] + 1;
    let mut trunks: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut owner: Vec<usize> = Vec::new(); // each trunk's source node
    let mut stub: Vec<(usize, i32)> = Vec::new(); // each trunk's output height
    let trunk_of: Vec<usize> = m
        .edges
        .iter()
        .map(|e| {
            *trunks.entry(e.from).or_insert_with(|| {
                owner.push(e.from.0);
                stub.push(level(e.from.0, true, e.from.1));
                owner.len() - 1
            })
        })
        .collect();
    // Trunk order in each channel: by row, but a trunk whose stub lies at the height of
    // another trunk's straight cord into the next column goes left of it, so the stub ends
    // before that cord begins (`order_trunks`). A straight cord whose demand cannot be met
    // (two trunks each at the other's height) takes the channel and a drop instead.
    let candidate = |e: &super::model::Edge| grid.col[e.to.0] == grid.col[e.from.0] + 1;
    let mut straight: Vec<BTreeMap<usize, Vec<(usize, i32)>>> = vec![BTreeMap::new(); gaps];
    for (e, &t) in m.edges.iter().zip(&trunk_of) {
        if candidate(e) {
            straight[gap_of(e.from.0)]
                .entry(t)
                .or_default()
                .push(level(e.to.0, false, e.to.1));
        }
    }
    let mut order: Vec<Vec<usize>> = vec![Vec::new(); gaps];
    for t in 0..owner.len() {
        order[gap_of(owner[t])].push(t);
    }
    let mut pos = vec![0usize; owner.len()];
    for (gi, list) in order.iter_mut().enumerate() {
        list.sort_by_key(|&t| (grid.row[owner[t]], t));
        let stubs: Vec<(usize, i32)> = list.iter().map(|&t| stub[t]).collect();
        *list = order_trunks(list, &straight[gi], &stubs);
        for (k, &t) in list.iter().enumerate() {
            pos[t] = k;
        }
    }
    let mut stubs_at: Vec<BTreeMap<(usize, i32), Vec<usize>>> = vec![BTreeMap::new(); gaps];
    for (t, &v) in owner.iter().enumerate() {
        stubs_at[gap_of(v)].entry(stub[t]).or_default().push(t);
    }
    let direct: Vec<bool> = m
        .edges
        .iter()
        .zip(&trunk_of)
        .map(|(e, &t)| {
            candidate(e)
                && stubs_at[gap_of(e.from.0)]
                    .get(&level(e.to.0, false, e.to.1))
                    .is_none_or(|xs| xs.iter().all(|&x| x == t || pos[x] < pos[t]))
        })
        .collect();
    // Abstract plan: vertical segments over abstract rows, horizontal ones over gaps.
    struct Plan {
        trunk: usize,
        direct: bool,
        channel: usize,
        drop: Option<usize>,
        hseg: Option<usize>,
    }
    let key_row = |r: usize| 2 * r + 1;
    let mut tsegs: Vec<(usize, Vseg)> = owner
        .iter()
        .map(|&v| {
            (
                v,
                Vseg {
                    gap: grid.col[v] as isize,
                    lo: key_row(grid.row[v]),
                    hi: key_row(grid.row[v]),
                },
            )
        })
        .collect();
    let mut dsegs: Vec<Vseg> = Vec::new();
    let mut hsegs: Vec<(usize, isize, isize)> = Vec::new(); // (channel, lo gap, hi gap)
    let mut plans = Vec::with_capacity(m.edges.len());
    for ((e, &id), &direct) in m.edges.iter().zip(&trunk_of).zip(&direct) {
        let (s, t) = (e.from.0, e.to.0);
        let (cs, ct) = (grid.col[s], grid.col[t]);
        let (rs, rt) = (grid.row[s], grid.row[t]);
        let channel = if rs <= rt { rt } else { rt + 1 };
        let reach = if direct { key_row(rt) } else { 2 * channel };
        let seg = &mut tsegs[id].1;
        seg.lo = seg.lo.min(reach);
        seg.hi = seg.hi.max(reach);
        let (drop, hseg) = if direct {
            (None, None)
        } else {
            let (a, b) = (2 * channel, key_row(rt));
            dsegs.push(Vseg {
                gap: ct as isize - 1,
                lo: a.min(b),
                hi: a.max(b),
            });
            let (g0, g1) = (cs as isize, ct as isize - 1);
            hsegs.push((channel, g0.min(g1), g0.max(g1)));
            (Some(dsegs.len() - 1), Some(hsegs.len() - 1))
        };
        plans.push(Plan {
            trunk: id,
            direct,
            channel,
            drop,
            hseg,
        });
    }
    // Tracks. Trunks, in their order, each right of every earlier one it overlaps (trunks
    // apart, in other bands, share tracks); drops packed right of the trunks.
    let mut trunk_track = vec![0usize; tsegs.len()];
    let mut trunk_count = vec![0usize; gaps];
    for (gi, list) in order.iter().enumerate() {
        let mut count = 0;
        for (k, &i) in list.iter().enumerate() {
            let s = &tsegs[i].1;
            let t = list[..k]
                .iter()
                .filter(|&&j| tsegs[j].1.lo <= s.hi && s.lo <= tsegs[j].1.hi)
                .map(|&j| trunk_track[j] + 1)
                .max()
                .unwrap_or(0);
            trunk_track[i] = t;
            count = count.max(t + 1);
        }
        trunk_count[gi] = count;
    }
    let mut drop_track = vec![0usize; dsegs.len()];
    let mut drop_count = vec![0usize; gaps];
    {
        let mut by_gap: Vec<Vec<usize>> = vec![Vec::new(); gaps];
        for (i, s) in dsegs.iter().enumerate() {
            by_gap[(s.gap + 1) as usize].push(i);
        }
        for (gi, list) in by_gap.iter().enumerate() {
            let iv: Vec<(isize, isize)> = list
                .iter()
                .map(|&i| (dsegs[i].lo as isize, dsegs[i].hi as isize))
                .collect();
            let (tracks, count) = pack(&iv);
            for (&i, t) in list.iter().zip(tracks) {
                drop_track[i] = t;
            }
            drop_count[gi] = count;
        }
    }
    let mut h_track = vec![0usize; hsegs.len()];
    let mut h_count = vec![0usize; rows + 1];
    {
        let mut by_ch: Vec<Vec<usize>> = vec![Vec::new(); rows + 1];
        for (i, s) in hsegs.iter().enumerate() {
            by_ch[s.0].push(i);
        }
        for (ch, list) in by_ch.iter().enumerate() {
            let iv: Vec<(isize, isize)> = list.iter().map(|&i| (hsegs[i].1, hsegs[i].2)).collect();
            let (tracks, count) = pack(&iv);
            for (&i, t) in list.iter().zip(tracks) {
                h_track[i] = t;
            }
            h_count[ch] = count;
        }
    }
    // Coordinates.
    let row_h: Vec<i32> = (0..rows).map(|r| above[r] + below[r]).collect();
    let width_of_gap = |gi: usize| 2 * MARGIN + (trunk_count[gi] + drop_count[gi]) as i32 * TRACK;
    let mut gap_x = vec![0i32; gaps];
    let mut col_x = vec![0i32; cols];
    let mut x = 0;
    for gi in 0..gaps {
        gap_x[gi] = x;
        x += width_of_gap(gi);
        if gi < cols {
            col_x[gi] = x;
            x += col_w[gi];
        }
    }
    let width = x;
    let is_band_start = |r: usize| grid.bands.contains(&r);
    let mut ch_y = vec![0i32; rows + 1];
    let mut row_y = vec![0i32; rows];
    // Where one band's frame ends and the next one's begins.
    let mut edge_y = vec![0i32; rows + 1];
    let mut y = TITLE;
    for ch in 0..=rows {
        if is_band_start(ch) {
            if ch > 0 {
                y += MARGIN;
            }
            edge_y[ch] = y;
            if ch == rows {
                // Below the last row: no cord comes from further down.
                break;
            }
            y += BAND;
        }
        ch_y[ch] = y + MARGIN;
        y += 2 * MARGIN + h_count[ch] as i32 * TRACK;
        if ch < rows {
            row_y[ch] = y;
            y += row_h[ch];
        }
    }
    let height = y;
    let boxes: Vec<Rect> = (0..n)
        .map(|v| Rect {
            x: col_x[grid.col[v]],
            y: row_y[grid.row[v]] + above[grid.row[v]] - main(v),
            w: geo[v].w,
            h: geo[v].h,
        })
        .collect();
    let port = |v: usize, out: bool, k: usize| -> Pt {
        let p = if out {
            geo[v].outputs[k]
        } else {
            geo[v].inputs[k]
        };
        (boxes[v].x + p.0, boxes[v].y + p.1)
    };
    let trunk_x = |i: usize| {
        let gi = (tsegs[i].1.gap + 1) as usize;
        gap_x[gi] + MARGIN + trunk_track[i] as i32 * TRACK
    };
    let wires = m
        .edges
        .iter()
        .zip(&plans)
        .map(|(e, p)| {
            let a = port(e.from.0, true, e.from.1);
            let b = port(e.to.0, false, e.to.1);
            let tx = trunk_x(p.trunk);
            let mut pts = vec![a, (tx, a.1)];
            if p.direct {
                pts.extend([(tx, b.1), b]);
            } else {
                let d = p.drop.expect("an indirect cord has a drop");
                let gi = (dsegs[d].gap + 1) as usize;
                let dx = gap_x[gi] + MARGIN + (trunk_count[gi] + drop_track[d]) as i32 * TRACK;
                let h = p.hseg.expect("an indirect cord has a channel");
                let cy = ch_y[p.channel] + h_track[h] as i32 * TRACK;
                pts.extend([(tx, cy), (dx, cy), (dx, b.1), b]);
            }
            simplify(pts)
        })
        .collect();
    let frames = (0..m.groups.len())
        .map(|g| {
            let (r0, r1) = (grid.bands[g], grid.bands[g + 1]);
            (r1 > r0).then(|| Rect {
                x: 4,
                y: edge_y[r0] + 4,
                w: width - 8,
                h: edge_y[r1] - edge_y[r0] - 8,
            })
        })
        .collect();
    Routed {
        boxes,
        wires,
        frames,
        width,
        height: height + MARGIN,
    }
}

/// Orders the trunks of one channel (given in row order) so that a trunk whose stub runs at
/// the height of another trunk's straight cord into the next column lies left of that trunk:
/// the stub then ends before the straight cord begins, and they never overlap. A cycle of
/// such demands (rare) keeps row order for what is left.
fn order_trunks(
    list: &[usize],
    straight: &BTreeMap<usize, Vec<(usize, i32)>>,
    stubs: &[(usize, i32)],
) -> Vec<usize> {
    let k = list.len();
    // before[a] lists the positions that must come after a.
    let mut after: Vec<Vec<usize>> = vec![Vec::new(); k];
    let mut indeg = vec![0usize; k];
    for a in 0..k {
        for (b, &z) in list.iter().enumerate() {
            if a != b && straight.get(&z).is_some_and(|r| r.contains(&stubs[a])) {
                after[a].push(b);
                indeg[b] += 1;
            }
        }
    }
    let mut done = vec![false; k];
    let mut out = Vec::with_capacity(k);
    while out.len() < k {
        let next = (0..k)
            .find(|&a| !done[a] && indeg[a] == 0)
            .or_else(|| (0..k).find(|&a| !done[a]))
            .expect("a trunk is left");
        done[next] = true;
        for &b in &after[next] {
            indeg[b] = indeg[b].saturating_sub(1);
        }
        out.push(list[next]);
    }
    out
}

/// Left-edge interval packing: a track per interval, intervals on a track disjoint
/// (inclusive ends). Returns the tracks and their count.
fn pack(iv: &[(isize, isize)]) -> (Vec<usize>, usize) {
    let mut order: Vec<usize> = (0..iv.len()).collect();
    order.sort_by_key(|&i| (iv[i].0, iv[i].1, i));
    let mut ends: Vec<isize> = Vec::new();
    let mut track = vec![0usize; iv.len()];
    for i in order {
        let (lo, hi) = iv[i];
        match ends.iter().position(|&e| e < lo) {
            Some(t) => {
                ends[t] = hi;
                track[i] = t;
            }
            None => {
                ends.push(hi);
                track[i] = ends.len() - 1;
            }
        }
    }
    let count = ends.len();
    (track, count)
}

/// Drops repeated points and the middle of straight runs.
fn simplify(pts: Vec<Pt>) -> Vec<Pt> {
    let mut out: Vec<Pt> = Vec::with_capacity(pts.len());
    for p in pts {
        if out.last() == Some(&p) {
            continue;
        }
        if out.len() >= 2 {
            let a = out[out.len() - 2];
            let b = out[out.len() - 1];
            if (a.0 == b.0 && b.0 == p.0) || (a.1 == b.1 && b.1 == p.1) {
                out.pop();
            }
        }
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{order_trunks, pack, simplify};
    use std::collections::BTreeMap;

    #[test]
    fn packing_reuses_a_track_only_for_disjoint_intervals() {
        // [0,2] and [3,5] share a track; [2,4] overlaps both (ends are inclusive).
        let (tracks, count) = pack(&[(0, 2), (2, 4), (3, 5)]);
        assert_eq!(count, 2);
        assert_eq!(tracks[0], tracks[2]);
        assert_ne!(tracks[0], tracks[1]);
        assert_eq!(pack(&[]), (vec![], 0));
    }

    #[test]
    fn straight_runs_and_repeats_are_dropped() {
        let p = simplify(vec![(0, 0), (5, 0), (5, 0), (9, 0), (9, 4), (9, 8), (2, 8)]);
        assert_eq!(p, vec![(0, 0), (9, 0), (9, 8), (2, 8)]);
    }

    #[test]
    fn a_stub_at_the_height_of_a_straight_cord_goes_left_of_it() {
        // Trunk 7 (row order first) runs straight into (row 1, y 20), where trunk 9's stub is.
        let straight = BTreeMap::from([(7, vec![(1, 20)])]);
        assert_eq!(
            order_trunks(&[7, 9], &straight, &[(0, 20), (1, 20)]),
            vec![9, 7]
        );
        // Each at the other's height: row order stays (the router gives one cord a drop).
        let both = BTreeMap::from([(7, vec![(1, 20)]), (9, vec![(0, 20)])]);
        assert_eq!(
            order_trunks(&[7, 9], &both, &[(0, 20), (1, 20)]),
            vec![7, 9]
        );
    }
}
