//! Which signals must share one amplitude scale factor, and the factor each group takes.
//!
//! Every element's output is a node. Some nodes are tied to others outright (an inverter to its
//! input, a pot to the amplifiers it feeds, a switch to what it passes); a group is one class
//! of that union. A group is *free* (its factor follows from its peaks), *fixed* at 1 (the
//! reference, a fixed function generator, an element in another file) or *derived* from other
//! groups (a multiplier's output scale is the product of its inputs').

use crate::elements::Kind;

/// Why a group cannot take a factor of its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Constraint {
    /// Held at 1 by this element (index), for the reason given.
    Fixed(usize, Hold),
    /// The output scale of this element (a multiplier, divider, square-rooter, squarer) follows
    /// from its inputs' scales.
    Derived(usize),
}

/// Why an element holds its group at a factor of 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// Declared in another file (an included file or a subcircuit instance): its text is not
    /// the patch's to rewrite.
    Elsewhere,
    /// A fixed function generator (sin, cos, log) maps ±ref onto a fixed curve.
    Function,
    /// A comparator's output levels are fixed volts.
    ComparatorOutput,
    /// A noise source keeps its rms amplitude.
    Noise,
    /// A cord from the reference: ±REF is the machine's, scale 1.
    Reference,
}

/// Union-find over element nodes, each class carrying its constraints.
#[derive(Clone, Debug)]
pub struct Groups {
    parent: Vec<usize>,
    /// Constraints of each root (empty: free).
    pub constraints: Vec<Vec<Constraint>>,
    /// The largest factor a free root may take (a pot it feeds through cannot go beyond 1).
    pub caps: Vec<f64>,
    /// Why each root is capped, in words (`Q06 would pass 1`).
    pub capped_by: Vec<Option<String>>,
}

impl Groups {
    pub fn new(n: usize) -> Groups {
        Groups {
            parent: (0..n).collect(),
            constraints: vec![Vec::new(); n],
            caps: vec![f64::INFINITY; n],
            capped_by: vec![None; n],
        }
    }

    pub fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }

    /// Ties `a` and `b` to one factor; true if they were apart.
    pub fn union(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        let moved = std::mem::take(&mut self.constraints[rb]);
        self.constraints[ra].extend(moved);
        if self.caps[rb] < self.caps[ra] {
            self.caps[ra] = self.caps[rb];
            self.capped_by[ra] = self.capped_by[rb].take();
        }
        self.parent[rb] = ra;
        true
    }

    pub fn constrain(&mut self, i: usize, c: Constraint) {
        let r = self.find(i);
        self.constraints[r].push(c);
    }

    /// Lowers the cap of `i`'s group to `cap` (for the reason `by`); true if that lowered it.
    pub fn cap(&mut self, i: usize, cap: f64, by: String) -> bool {
        let r = self.find(i);
        let lowered = cap < self.caps[r] * (1.0 - 1e-12);
        if lowered {
            self.caps[r] = cap;
            self.capped_by[r] = Some(by);
        }
        lowered
    }

    pub fn is_free(&mut self, i: usize) -> bool {
        let r = self.find(i);
        self.constraints[r].is_empty()
    }
}

/// The "nice" factors a programmer would pick: 1, 2, 2.5, 4, 5 × 10^k.
const MANTISSAS: [f64; 5] = [1.0, 2.0, 2.5, 4.0, 5.0];

/// The factor for a group whose largest peak is `peak` volts: 1 when the peak is already within
/// `[lo, hi]` volts (or the group never moved), else the largest nice factor that keeps it at
/// or below `hi` (which lands it at or above `hi`/2.5, so within any band wider than 2.5:1).
pub fn nice_factor(peak: f64, lo: f64, hi: f64) -> f64 {
    if peak.is_nan() || peak <= hi * 1e-9 || (lo..=hi).contains(&peak) {
        return 1.0;
    }
    nice_at_most(hi / peak)
}

/// The largest nice factor at most `want` (a relative tolerance: 0.9 × 100 / 90 gives 1).
pub fn nice_at_most(want: f64) -> f64 {
    let mut k = want.log10().floor() as i32 - 1;
    let mut best = 10f64.powi(k);
    loop {
        let decade = 10f64.powi(k);
        let mut any = false;
        for m in MANTISSAS {
            let f = m * decade;
            if f <= want * (1.0 + 1e-12) {
                best = f;
                any = true;
            }
        }
        if !any || k > 30 {
            return best;
        }
        k += 1;
    }
}

/// How an element's output scale follows from its inputs' when the group is derived.
pub fn derived(kind: Kind, f: &[f64]) -> f64 {
    match kind {
        Kind::Multiplier => f[0] * f[1],
        // out = −ref·X/Y
        Kind::Divider => f[0] / f[1],
        // out = √(ref·X)
        Kind::Sqrt => f[0].sqrt(),
        // square: X²/ref
        _ => f[0] * f[0],
    }
}

#[cfg(test)]
mod tests {
    use super::nice_factor;

    #[test]
    fn nice_factors_land_in_the_band() {
        assert_eq!(nice_factor(50.0, 30.0, 90.0), 1.0);
        assert_eq!(nice_factor(0.0, 30.0, 90.0), 1.0);
        assert_eq!(nice_factor(193.25, 30.0, 90.0), 0.4);
        assert_eq!(nice_factor(157.0, 30.0, 90.0), 0.5);
        assert_eq!(nice_factor(111.62, 30.0, 90.0), 0.5);
        assert_eq!(nice_factor(3.84, 30.0, 90.0), 20.0);
        assert_eq!(nice_factor(16.0, 30.0, 90.0), 5.0);
        assert_eq!(nice_factor(427.0, 30.0, 90.0), 0.2);
        for p in [0.01, 0.7, 3.3, 12.0, 29.0, 91.0, 250.0, 1e4] {
            let f = nice_factor(p, 30.0, 90.0);
            assert!((30.0..=90.0).contains(&(p * f)), "{p} × {f}");
        }
    }
}
