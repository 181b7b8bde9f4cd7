//! Piecewise ops, one file per kind: each holds its settings and its whole behaviour — its
//! value on the current branch, its guard, its next mode and what it does when a mode it
//! follows switches. [`Piece`] is the one table of kinds; it dispatches statically (a match
//! per method, no trait objects), and adding a kind is its file plus one line in `pieces!`.

/// The slots a piecewise op reads when it is evaluated; its input `x` and its mode are read
/// once, up front.
pub struct At<'a> {
    pub slots: &'a [f64],
    pub y: u32,
    pub mode: u32,
    /// The program's dfg breakpoint tables.
    pub tables: &'a [Vec<(f64, f64)>],
    u: f64,
    m: f64,
}

impl<'a> At<'a> {
    #[inline(always)]
    pub fn new(
        slots: &'a [f64],
        x: u32,
        y: u32,
        mode: u32,
        tables: &'a [Vec<(f64, f64)>],
    ) -> At<'a> {
        At {
            slots,
            y,
            mode,
            tables,
            u: slots[x as usize],
            m: slots[mode as usize],
        }
    }

    /// The input `x`.
    #[inline(always)]
    pub fn u(&self) -> f64 {
        self.u
    }

    /// The second input `y` (a divisor, a B contact, a held value).
    #[inline(always)]
    pub fn v(&self) -> f64 {
        self.slots[self.y as usize]
    }

    /// The mode: the op's own, or that of the comparator it follows.
    #[inline(always)]
    pub fn m(&self) -> f64 {
        self.m
    }
}

/// How an input reaches the output at once, for the switched-loop analysis
/// (`compiler::order::switched`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// While the comparator the op follows is high.
    High,
    /// While it is low.
    Low,
    /// Never: the output is a held value.
    Never,
}

/// The behaviour of one piecewise kind.
pub trait Behaviour {
    /// Whether the op switches a mode of its own (it has a guard and a next mode); if not, it
    /// follows the mode slot of the comparator named by its `control=`.
    const OWN_MODE: bool;

    /// The value on the current branch. Never NaN: a branch evaluated outside its domain (a
    /// stage overshooting a guard) returns the value it is about to switch to.
    fn value(&self, at: &At) -> f64;

    /// Positive while the mode holds; its zero is the switching instant.
    fn guard(&self, _at: &At) -> f64 {
        f64::INFINITY
    }

    /// The mode at the current slots: `fresh` at the start of a run (from the inputs alone),
    /// otherwise after the guard went negative.
    fn next_mode(&self, at: &At, _fresh: bool) -> f64 {
        at.m()
    }

    /// Called after every switching round with the mode as it was before the round (`fresh`:
    /// at the start of a run, when there is no before); may write the op's held slot `y`.
    fn on_switch(
        &self,
        _before: f64,
        _slots: &mut [f64],
        _x: u32,
        _y: u32,
        _mode: u32,
        _fresh: bool,
    ) {
    }

    /// Whether `on_switch` does anything (the solver calls it only for these).
    const REACTS: bool = false;

    /// How `x` and `y` reach the output at once, if the op can sit in a switched loop.
    fn passes(&self) -> Option<[Pass; 2]> {
        None
    }
}

macro_rules! pieces {
    ($($(#[$doc:meta])* $name:ident($file:ident::$ty:ident),)*) => {
        $(mod $file; pub use $file::$ty;)*

        /// A piecewise function; its branch is `slots[mode]`.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Piece {
            $($(#[$doc])* $name($ty),)*
        }

        impl Piece {
            #[inline(always)]
            pub fn value(&self, at: &At) -> f64 {
                match self { $(Piece::$name(p) => p.value(at),)* }
            }
            #[inline]
            pub fn guard(&self, at: &At) -> f64 {
                match self { $(Piece::$name(p) => p.guard(at),)* }
            }
            #[inline]
            pub fn next_mode(&self, at: &At, fresh: bool) -> f64 {
                match self { $(Piece::$name(p) => p.next_mode(at, fresh),)* }
            }
            #[inline]
            pub fn on_switch(&self, before: f64, slots: &mut [f64], x: u32, y: u32, mode: u32, fresh: bool) {
                match self { $(Piece::$name(p) => p.on_switch(before, slots, x, y, mode, fresh),)* }
            }
            /// Whether the op has a guard of its own (see [`Behaviour::OWN_MODE`]).
            #[inline]
            pub fn own_mode(&self) -> bool {
                match self { $(Piece::$name(_) => <$ty as Behaviour>::OWN_MODE,)* }
            }
            /// Whether the op acts when the mode it follows switches.
            #[inline]
            pub fn reacts(&self) -> bool {
                match self { $(Piece::$name(_) => <$ty as Behaviour>::REACTS,)* }
            }
            pub fn passes(&self) -> Option<[Pass; 2]> {
                match self { $(Piece::$name(p) => p.passes(),)* }
            }
        }
    };
}

pieces! {
    /// Mode 1 (high) or 0 (low) of `Σ gᵢ·uᵢ`; out is the logic level.
    Comparator(comparator::Comparator),
    /// out = clamp(x, lo, hi).
    Limit(limit::Limit),
    /// out = |x|.
    Abs(abs::Abs),
    /// Piecewise-linear through a breakpoint table.
    Dfg(dfg::Dfg),
    /// out = x while the comparator is high, else y (0 if none).
    Switch(switch::Switch),
    /// out = x while the comparator is high, else the value held at the falling edge.
    TrackHold(track_hold::TrackHold),
    /// out = x as it was at the comparator's last rising edge.
    SampleHold(sample_hold::SampleHold),
    /// out = −r·x/y, latched once y ≤ 0.
    Divide(divide::Divide),
    /// out = √(r·x), latched at 0 once x < 0.
    Sqrt(sqrt::Sqrt),
}
