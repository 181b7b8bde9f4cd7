//! Strip-chart figures: one panel per recorder channel, stacked over a shared time axis, the
//! way the pen recorder drew them. PNG or SVG, rendered in memory and then written whole.
//!
//! The look, the font and the rendering are shared with the X–Y charts (see `figure`).

use super::figure::{
    self, stretches, tight, Format, Layer, Legend, Panel, Panels, Scale, Swatch, LAMP,
};
use crate::error::Error;
use crate::trace::{ChannelMeta, Layout, Record, Row, Trace};
use std::path::Path;

/// One run to draw: several are overlaid in every panel (e.g. one per pot setting), each
/// with its legend text.
pub struct Overlay<'a> {
    /// Legend text of the run.
    pub legend: String,
    /// Its recorded trace.
    pub trace: &'a Trace,
}

/// Writes a PNG or SVG (chosen by the extension, case-insensitive) with one panel per channel
/// of the first run, stacked vertically over a shared time axis, each panel's y axis labelled
/// `"<channel name> (<unit>)"` and the figure titled `title`. With several runs every panel
/// overlays the same channel of each run in distinct colours, with a legend. The figure is
/// rendered in memory and written atomically: a failure never leaves a partial file.
pub fn write(path: &Path, title: &str, runs: &[Overlay]) -> Result<(), Error> {
    let strips: Vec<Strips> = runs.iter().map(|r| Strips::of(r.trace)).collect();
    let runs: Vec<(String, &Strips)> = runs
        .iter()
        .zip(&strips)
        .map(|(r, s)| (r.legend.clone(), s))
        .collect();
    write_strips(path, title, &runs)
}

/// As [`write()`], from runs recorded as [`Strips`] (legend, strips).
pub fn write_strips(path: &Path, title: &str, runs: &[(String, &Strips)]) -> Result<(), Error> {
    let format = Format::of(path)?;
    let figure =
        prepare(title, runs).map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
    figure::render(path, format, &figure)
}

/// Buckets per channel beyond which [`Strips`] merges neighbours: a few per pixel column of
/// the 1000-pixel-wide figure, so the drawn envelope is that of every sample.
const BUCKETS: usize = 4096;

/// The pen lines of one run, recorded as the rows arrive in bounded memory: each channel's
/// samples are grouped into buckets of consecutive rows, and a bucket keeps its first, lowest,
/// highest and last sample, in order, so peaks survive. When a channel holds more than
/// `BUCKETS` buckets the bucket width doubles and neighbours merge. Up to that many rows
/// every sample is kept. A non-finite sample or a new rep-op repetition breaks the line (kept
/// as a break unless the breaks alone would exceed the bound; then gaps narrower than a
/// bucket are bridged).
#[derive(Clone, Debug, Default)]
pub struct Strips {
    channels: Vec<ChannelMeta>,
    lanes: Vec<Lane>,
    /// Rows per bucket, a power of two.
    width: u64,
    rows: u64,
    rep: Option<u32>,
    /// Finite extent of the row times.
    times: Option<(f64, f64)>,
    layout: Layout,
    /// The overload lamps, one per amplifier, when asked for ([`Strips::with_lamps`]).
    lamps: Vec<Lamp>,
    /// Time of the last row with a finite time.
    last_t: Option<f64>,
    /// Why the run stopped early (`halted`, `diverged`), marked at its last row.
    stop: Option<String>,
}

/// One amplifier's lamp: the stretches of consecutive recorded rows at which it was beyond
/// the reference, each as (time of its first row, time of its last).
#[derive(Clone, Debug, Default)]
struct Lamp {
    id: String,
    spans: Vec<(f64, f64)>,
    lit: bool,
}

impl Lamp {
    fn take(&mut self, t: f64, over: bool) {
        match (over, self.lit, self.spans.last_mut()) {
            (true, true, Some(s)) => s.1 = t,
            (true, _, _) => self.spans.push((t, t)),
            (false, _, _) => {}
        }
        self.lit = over;
        // Bounded like the lines: beyond the bound, neighbouring stretches are joined.
        if self.spans.len() > BUCKETS {
            let joined = self.spans.chunks(2).map(|c| (c[0].0, c[c.len() - 1].1));
            self.spans = joined.collect();
        }
    }
}

/// A sample: row number, time, value.
type Sample = (u64, f64, f64);

#[derive(Clone, Copy, Debug)]
struct Bucket {
    slot: u64,
    first: Sample,
    lo: Sample,
    hi: Sample,
    last: Sample,
}

impl Bucket {
    fn new(slot: u64, p: Sample) -> Self {
        Bucket {
            slot,
            first: p,
            lo: p,
            hi: p,
            last: p,
        }
    }

    fn add(&mut self, p: Sample) {
        // Strictly lower/higher: the first of equal extremes stays.
        if p.2 < self.lo.2 {
            self.lo = p;
        }
        if p.2 > self.hi.2 {
            self.hi = p;
        }
        self.last = p;
    }

    fn merge(&mut self, b: &Bucket) {
        if b.lo.2 < self.lo.2 {
            self.lo = b.lo;
        }
        if b.hi.2 > self.hi.2 {
            self.hi = b.hi;
        }
        self.last = b.last;
    }

    fn points(&self, out: &mut Vec<(f64, f64)>) {
        let mut p = [self.first, self.lo, self.hi, self.last];
        p.sort_by_key(|s| s.0);
        for (i, s) in p.iter().enumerate() {
            if i == 0 || s.0 != p[i - 1].0 {
                out.push((s.1, s.2));
            }
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Item {
    Bucket(Bucket),
    Break,
}

#[derive(Clone, Debug, Default)]
struct Lane {
    items: Vec<Item>,
    /// Breaks inside a bucket are bridged (there were too many to keep).
    bridge: bool,
}

impl Lane {
    fn push(&mut self, slot: u64, p: Sample) {
        let n = self.items.len();
        match self.items.as_mut_slice() {
            [.., Item::Bucket(b)] if b.slot == slot => b.add(p),
            [.., Item::Bucket(b), Item::Break] if self.bridge && b.slot == slot => {
                b.add(p);
                self.items.truncate(n - 1);
            }
            _ => self.items.push(Item::Bucket(Bucket::new(slot, p))),
        }
    }

    fn brk(&mut self) {
        if matches!(self.items.last(), Some(Item::Bucket(_))) {
            self.items.push(Item::Break);
        }
    }

    /// Halves the slots (the bucket width has doubled) and merges buckets that now share
    /// one; with `bridge`, across the breaks between them too.
    fn compact(&mut self, bridge: bool) {
        self.bridge |= bridge;
        let bridge = self.bridge;
        let mut out: Vec<Item> = Vec::with_capacity(self.items.len() / 2 + 1);
        for item in self.items.drain(..) {
            match item {
                Item::Break => out.push(Item::Break),
                Item::Bucket(mut b) => {
                    b.slot /= 2;
                    let n = out.len();
                    let joined = match out.as_mut_slice() {
                        [.., Item::Bucket(a)] if a.slot == b.slot => {
                            a.merge(&b);
                            true
                        }
                        [.., Item::Bucket(a), Item::Break] if bridge && a.slot == b.slot => {
                            a.merge(&b);
                            out.truncate(n - 1);
                            true
                        }
                        _ => false,
                    };
                    if !joined {
                        out.push(Item::Bucket(b));
                    }
                }
            }
        }
        self.items = out;
    }

    /// The pen line's points, a break as a non-finite point.
    fn points(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for item in &self.items {
            match item {
                Item::Bucket(b) => b.points(&mut out),
                Item::Break => out.push((f64::NAN, f64::NAN)),
            }
        }
        out
    }
}

impl Strips {
    /// Empty strips for these channels.
    pub fn new(channels: &[ChannelMeta]) -> Self {
        Strips {
            channels: channels.to_vec(),
            lanes: vec![Lane::default(); channels.len()],
            width: 1,
            ..Strips::default()
        }
    }

    /// These strips with a lamp strip for the amplifiers `ids` (`Compiled::amplifiers`): the
    /// rows then carry each amplifier's "beyond the reference" flag ([`Row::lamps`]), and the
    /// chart marks, under the channels, the stretches of recorded rows where it was lit.
    pub fn with_lamps(mut self, ids: &[String]) -> Self {
        self.lamps = ids
            .iter()
            .map(|id| Lamp {
                id: id.clone(),
                ..Lamp::default()
            })
            .collect();
        self
    }

    /// Marks the run as stopped early (`why`: "halted", "diverged") at its last row.
    pub fn stopped(&mut self, why: &str) {
        self.stop = Some(why.to_string());
    }

    /// The lamps that lit, in amplifier order: each amplifier's ID and the stretches of
    /// consecutive recorded rows at which it was beyond the reference, as (first row's time,
    /// last row's time).
    pub fn overloads(&self) -> Vec<(&str, &[(f64, f64)])> {
        let lit = self.lamps.iter().filter(|l| !l.spans.is_empty());
        lit.map(|l| (l.id.as_str(), l.spans.as_slice())).collect()
    }

    /// A whole trace, every sample kept (as long as it fits the bound).
    pub fn of(trace: &Trace) -> Self {
        let mut s = Strips::new(&trace.channels);
        crate::output::csv::replay(trace, &mut s);
        s
    }

    fn compact(&mut self) {
        while self.lanes.iter().any(|l| l.items.len() > BUCKETS) {
            self.width *= 2;
            for lane in &mut self.lanes {
                // Few breaks: buckets between them merge until they fit. Many: bridge them.
                let breaks = lane
                    .items
                    .iter()
                    .filter(|i| matches!(i, Item::Break))
                    .count();
                lane.compact(breaks > BUCKETS / 4);
            }
        }
    }
}

impl Record for Strips {
    fn begin(&mut self, layout: &Layout) {
        self.layout = layout.clone();
    }

    fn row(&mut self, row: &Row) {
        let n = self.rows;
        self.rows += 1;
        if row.t.is_finite() {
            self.times = Some(match self.times {
                None => (row.t, row.t),
                Some((lo, hi)) => (lo.min(row.t), hi.max(row.t)),
            });
        }
        // Each repetition is a line of its own.
        if n > 0 && row.rep != self.rep {
            self.lanes.iter_mut().for_each(Lane::brk);
            self.lamps.iter_mut().for_each(|l| l.lit = false);
        }
        if row.t.is_finite() {
            self.last_t = Some(row.t);
            for (lamp, &over) in self.lamps.iter_mut().zip(row.lamps) {
                lamp.take(row.t, over);
            }
        }
        self.rep = row.rep;
        let slot = n / self.width;
        for (lane, &y) in self.lanes.iter_mut().zip(row.values) {
            if row.t.is_finite() && y.is_finite() {
                lane.push(slot, (n, row.t, y));
            } else {
                lane.brk();
            }
        }
        if self.lanes.iter().any(|l| l.items.len() > BUCKETS) {
            self.compact();
        }
    }

    fn lamps(&self) -> bool {
        !self.lamps.is_empty()
    }
}

const PANEL_H: u32 = 220;

/// The strip chart of `runs`: a panel per channel of the first, each overlaying that channel
/// of every run; checked before any backend exists.
fn prepare(title: &str, runs: &[(String, &Strips)]) -> Result<Panels, String> {
    let (_, first) = runs.first().ok_or("nothing to plot: no runs were given")?;
    if first.channels.is_empty() {
        return Err("nothing to plot: the trace has no recorder channels".to_string());
    }
    for (k, (_, run)) in runs.iter().enumerate() {
        if run.rows == 0 {
            return Err(format!(
                "nothing to plot: {} has no samples",
                run_name(runs, k)
            ));
        }
    }

    let times = runs
        .iter()
        .filter_map(|(_, r)| r.times)
        .flat_map(|(lo, hi)| [lo, hi]);
    let (t0, t1) = tight(times);
    let x = Scale::between(t0, t1);
    let mut panels = Vec::with_capacity(first.channels.len());
    for (i, meta) in first.channels.iter().enumerate() {
        let mut lines = Vec::with_capacity(runs.len());
        for (k, (_, run)) in runs.iter().enumerate() {
            let j = if k == 0 {
                i
            } else {
                run.channels
                    .iter()
                    .position(|c| c.name == meta.name)
                    .ok_or_else(|| {
                        format!(
                            "{} has no channel `{}`, so it cannot be overlaid on {}",
                            run_name(runs, k),
                            meta.name,
                            run_name(runs, 0)
                        )
                    })?
            };
            lines.push(run.lanes.get(j).map(Lane::points).unwrap_or_default());
        }
        // Padded around the finite samples (a break is a non-finite point).
        let y = Scale::linear(lines.iter().flatten().map(|&(_, y)| y));
        let mut layers: Vec<Layer> = lines
            .into_iter()
            .enumerate()
            .map(|(k, points)| Layer::Line {
                runs: stretches(points.into_iter(), &x, &y),
                colour: figure::colour(k),
                thinned: true,
            })
            .collect();
        layers.extend(stop_lines(runs, &y));
        let y_desc = if meta.unit.trim().is_empty() {
            meta.name.clone()
        } else {
            format!("{} ({})", meta.name, meta.unit)
        };
        let mut panel = Panel::new(PANEL_H, y, &y_desc, layers);
        panel.caption = meta.label.clone().filter(|l| !l.trim().is_empty());
        panels.push(panel);
    }

    let mut entries: Vec<(String, Swatch)> = Vec::new();
    if runs.len() > 1 {
        let named = runs.iter().enumerate();
        entries.extend(
            named.map(|(k, (legend, _))| (legend.clone(), Swatch::Line(figure::colour(k)))),
        );
    }
    if let Some((panel, lamps)) = lamp_strip(runs, &x) {
        panels.push(panel);
        entries.extend(lamps);
    }
    for (k, (_, run)) in runs.iter().enumerate() {
        if let (Some(why), Some(t)) = (&run.stop, run.last_t) {
            let who = if runs.len() > 1 {
                format!("{}: ", run_name(runs, k))
            } else {
                String::new()
            };
            let at = crate::number::format_time(t);
            entries.push((
                format!("{who}{why} at t = {at} s"),
                Swatch::Line(figure::colour(k)),
            ));
        }
    }
    let legend = if entries.is_empty() {
        Legend::none()
    } else {
        Legend::new(entries)
    };
    // Plain runs at time scale 1 have one time; otherwise the axis is the machine's.
    let machine = first.layout.problem_time || !first.layout.segment_modes.is_empty();
    let x_desc = match (machine, first.layout.rep) {
        (_, true) => "machine time from the start of each OP (s)",
        (true, false) => "machine time (s)",
        (false, false) => "time (s)",
    };
    Ok(Panels {
        title: title.to_string(),
        legend,
        x,
        x_desc: x_desc.to_string(),
        panels,
    })
}

/// A thin vertical line at the last row of each run that stopped early.
fn stop_lines(runs: &[(String, &Strips)], y: &Scale) -> Vec<Layer> {
    let stopped = runs
        .iter()
        .enumerate()
        .filter(|(_, (_, r))| r.stop.is_some());
    let at = stopped.filter_map(|(k, (_, r))| r.last_t.map(|t| (k, t)));
    at.map(|(k, t)| Layer::Thin(vec![(t, y.lo()), (t, y.hi())], figure::colour(k)))
        .collect()
}

const LAMP_ROW_H: u32 = 20;

/// The lamp strip under the channels: a row per amplifier that lit in any run (named by its
/// ID, and the run when several are overlaid), a band over each stretch of recorded rows
/// beyond the reference; with its legend entries. `None` when no lamp lit.
fn lamp_strip(runs: &[(String, &Strips)], x: &Scale) -> Option<(Panel, Vec<(String, Swatch)>)> {
    let several = runs.len() > 1;
    let mut rows = Vec::new();
    for (k, (_, run)) in runs.iter().enumerate() {
        let colour = if several { figure::colour(k) } else { LAMP };
        for (id, spans) in run.overloads() {
            let name = if several {
                format!("{id} ({})", run_name(runs, k))
            } else {
                id.to_string()
            };
            rows.push((name, spans, colour));
        }
    }
    if rows.is_empty() {
        return None;
    }
    let n = rows.len() as f64;
    // A stretch of one row is still a visible band: at least a pixel column wide.
    let min_w = (x.hi() - x.lo()) / 1000.0;
    let mut layers = Vec::with_capacity(rows.len());
    let mut names = Vec::with_capacity(rows.len());
    let mut legend = Vec::with_capacity(rows.len());
    for (r, (name, spans, colour)) in rows.into_iter().enumerate() {
        let top = n - r as f64;
        let bars = spans.iter().map(|&(a, b)| {
            let pad = (min_w - (b - a)).max(0.0) / 2.0;
            [(a - pad, top - 0.2), (b + pad, top - 0.8)]
        });
        layers.push(Layer::Bars(bars.collect(), colour));
        names.push((top - 0.5, name.clone()));
        legend.push((format!("{name} overload"), Swatch::Block(colour)));
    }
    let height = CAPTION_H_LAMPS + LAMP_ROW_H * names.len() as u32;
    let mut panel = Panel::new(height, Scale::between(0.0, n), "overload", layers);
    panel.y_names = names;
    Some((panel, legend))
}

/// Room of a lamp strip beside its rows (its caption band).
const CAPTION_H_LAMPS: u32 = 40;

fn run_name(runs: &[(String, &Strips)], k: usize) -> String {
    match runs[k].0.trim() {
        "" => format!("run {}", k + 1),
        l => format!("run {} ({l})", k + 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strips(t: &[f64], ys: &[f64], rep: &[u32]) -> Strips {
        let mut trace = Trace::new(vec![ChannelMeta {
            name: "y".into(),
            unit: String::new(),
            label: None,
        }]);
        trace.time = t.to_vec();
        trace.columns = vec![ys.to_vec()];
        trace.rep = rep.to_vec();
        Strips::of(&trace)
    }

    fn lines(s: &Strips) -> Vec<Vec<(f64, f64)>> {
        let points = s.lanes[0].points();
        let all = Scale::between(f64::MIN, f64::MAX);
        stretches(points.into_iter(), &all, &all)
    }

    #[test]
    fn non_finite_samples_split_the_line() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY];
        assert_eq!(
            lines(&strips(&t, &y, &[])),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
    }

    #[test]
    fn each_repetition_is_a_line_of_its_own() {
        let t = [0.0, 1.0, 0.0, 1.0];
        let y = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(
            lines(&strips(&t, &y, &[1, 1, 2, 2])),
            vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(0.0, 3.0), (1.0, 4.0)]]
        );
    }

    #[test]
    fn long_runs_keep_their_peaks_in_bounded_buckets() {
        // 10^6 samples of a sine with one spike: far more than the bound.
        let n = 1_000_000usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (7.0 * t).sin()).collect();
        y[654_321] = 5.0;
        y[123_456] = -3.0;
        let s = strips(&t, &y, &[]);
        let pts = s.lanes[0].points();
        assert!(
            s.lanes[0].items.len() <= BUCKETS,
            "{}",
            s.lanes[0].items.len()
        );
        assert!(pts.len() <= 4 * BUCKETS);
        // Every kept point is a sample, in time order, and the extremes and ends are there.
        assert!(pts.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(pts
            .iter()
            .all(|&(tp, yp)| y[(tp * 1e3).round() as usize] == yp));
        assert!(pts.contains(&(t[654_321], 5.0)));
        assert!(pts.contains(&(t[123_456], -3.0)));
        assert_eq!(pts[0], (0.0, 0.0));
        assert_eq!(*pts.last().unwrap(), (t[n - 1], y[n - 1]));
        // Each bucket spans at most 1/2000 of the run: finer than a pixel column.
        assert!(s.width as usize * 2000 <= n, "width {}", s.width);
    }

    #[test]
    fn breaks_beyond_the_bound_are_bridged() {
        // A sample every other row is NaN: 500 000 breaks.
        let n = 1_000_000usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 1 { f64::NAN } else { i as f64 })
            .collect();
        let s = strips(&t, &y, &[]);
        assert!(s.lanes[0].items.len() <= BUCKETS);
        let l = lines(&s);
        assert_eq!(l.first().unwrap()[0], (0.0, 0.0));
        assert_eq!(*l.last().unwrap().last().unwrap(), (t[n - 2], y[n - 2]));
    }
}
