//! Mode control: the timed sequence of IC, OP and HOLD a run goes through, and repetitive
//! operation. This file holds the schedule and its rules; `runner.rs` runs it.
//!
//! Durations are machine seconds (the mode-control timer is part of the machine, not of the
//! problem). Problem time advances only in OP: IC resets it to 0, HOLD stops it.

mod runner;

pub use runner::{run_schedule, Timing};

use crate::code::Code;
use serde::Serialize;

/// A mode of the machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Mode {
    /// Integrators held at their initial conditions; problem time reset to 0.
    Ic,
    /// Compute.
    Op,
    /// Integrators frozen where they are; problem time stops.
    Hold,
}

impl Mode {
    /// The mode's name in a `modes` line (`ic`, `op`, `hold`).
    pub fn name(self) -> &'static str {
        match self {
            Mode::Ic => "ic",
            Mode::Op => "op",
            Mode::Hold => "hold",
        }
    }

    fn from_name(s: &str) -> Option<Mode> {
        match s {
            "ic" => Some(Mode::Ic),
            "op" => Some(Mode::Op),
            "hold" => Some(Mode::Hold),
            _ => None,
        }
    }
}

/// One mode for a time, in machine seconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Segment {
    /// The mode.
    pub mode: Mode,
    /// How long, in machine seconds.
    pub duration: f64,
}

/// How a run goes through the modes. Without one, a run is a single OP for `time`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Schedule {
    /// The segments in order (`modes ic=0.5 op=6 hold=1`), recorded as one trace.
    Sequence(Vec<Segment>),
    /// Rep-op: `count` times IC for `ic` then OP for `op` (`repop op=0.02 ic=0.002 count=50`);
    /// each repetition's OP is one trace segment. `count: None` repeats until stopped (only a
    /// real-time run, which Ctrl-C can stop, may ask for that).
    RepOp {
        /// Seconds of OP per repetition.
        op: f64,
        /// Seconds of IC before each OP.
        ic: f64,
        /// Repetitions; `None` until stopped.
        count: Option<usize>,
    },
}

/// What a bad schedule argument is, for the caller to locate: the argument's index (or `None`
/// for the whole line), a diagnostic code of the patch language, and the message.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduleError {
    /// Index of the offending argument; `None` for the whole line.
    pub arg: Option<usize>,
    /// `unknown-setting` or `duplicate` (about the key), `bad-value` (about the value), or
    /// `missing-setting` (about the whole line).
    pub code: Code,
    /// What is wrong.
    pub message: String,
    /// What to do about it, if there is a suggestion.
    pub hint: Option<String>,
}

impl ScheduleError {
    fn at(arg: usize, message: String) -> Self {
        ScheduleError {
            arg: Some(arg),
            code: Code::BadValue,
            message,
            hint: None,
        }
    }

    fn line(message: &str, hint: &str) -> Self {
        ScheduleError {
            arg: None,
            code: Code::MissingSetting,
            message: message.to_string(),
            hint: Some(hint.to_string()),
        }
    }

    fn code(mut self, code: Code) -> Self {
        self.code = code;
        self
    }

    fn hint(mut self, hint: &str) -> Self {
        self.hint = Some(hint.to_string());
        self
    }
}

fn seconds(i: usize, key: &str, v: f64) -> Result<f64, ScheduleError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ScheduleError::at(
            i,
            format!(
                "`{key}` must be a positive number of machine seconds, not {}",
                crate::number::g(v)
            ),
        ))
    }
}

impl Schedule {
    /// A mode sequence from its `mode=seconds` arguments, in order.
    pub fn sequence(args: &[(&str, f64)]) -> Result<Schedule, ScheduleError> {
        if args.is_empty() {
            return Err(ScheduleError::line(
                "a mode sequence needs at least one `mode=seconds`",
                "e.g. `modes ic=0.5 op=6 hold=1`",
            ));
        }
        let mut segments = Vec::with_capacity(args.len());
        for (i, &(key, v)) in args.iter().enumerate() {
            let Some(mode) = Mode::from_name(key) else {
                return Err(ScheduleError::at(i, format!("unknown mode `{key}`"))
                    .code(Code::UnknownSetting)
                    .hint("modes: ic, op, hold"));
            };
            segments.push(Segment {
                mode,
                duration: seconds(i, key, v)?,
            });
        }
        if !segments.iter().any(|s| s.mode == Mode::Op) {
            return Err(ScheduleError::line(
                "a mode sequence without an `op` segment never computes",
                "add `op=SECONDS`, e.g. `modes ic=0.5 op=6 hold=1`",
            ));
        }
        Ok(Schedule::Sequence(segments))
    }

    /// Rep-op from `op=`, `ic=` and `count=` (any order, each once; without `count`, until
    /// stopped).
    pub fn repop(args: &[(&str, f64)]) -> Result<Schedule, ScheduleError> {
        let (mut op, mut ic, mut count) = (None, None, None);
        for (i, &(key, v)) in args.iter().enumerate() {
            let slot = match key {
                "op" => &mut op,
                "ic" => &mut ic,
                "count" => &mut count,
                _ => {
                    return Err(
                        ScheduleError::at(i, format!("unknown rep-op setting `{key}`"))
                            .code(Code::UnknownSetting)
                            .hint("rep-op settings: op, ic, count"),
                    )
                }
            };
            if slot.is_some() {
                return Err(
                    ScheduleError::at(i, format!("`{key}` is set twice")).code(Code::Duplicate)
                );
            }
            *slot = Some((i, v));
        }
        let missing = |key: &str| {
            ScheduleError::line(
                &format!("rep-op needs `{key}=`"),
                "e.g. `repop op=0.02 ic=0.002 count=50`",
            )
        };
        let (i, op) = op.ok_or_else(|| missing("op"))?;
        let op = seconds(i, "op", op)?;
        let (i, ic) = ic.ok_or_else(|| missing("ic"))?;
        let ic = seconds(i, "ic", ic)?;
        let count = match count {
            None => None,
            Some((_, n)) if n >= 1.0 && n.fract() == 0.0 && n <= 1e6 => Some(n as usize),
            Some((i, n)) => {
                return Err(ScheduleError::at(
                    i,
                    format!(
                        "`count` must be a whole number of repetitions from 1 to 1000000, not {n}"
                    ),
                ))
            }
        };
        Ok(Schedule::RepOp { op, ic, count })
    }

    /// Total machine time of the schedule.
    pub fn total(&self) -> f64 {
        match self {
            Schedule::Sequence(s) => s.iter().map(|s| s.duration).sum(),
            Schedule::RepOp { op, ic, count } => {
                count.map_or(f64::INFINITY, |n| n as f64 * (op + ic))
            }
        }
    }

    /// Whether the schedule runs until stopped.
    pub fn endless(&self) -> bool {
        matches!(self, Schedule::RepOp { count: None, .. })
    }

    /// The segments in the order they run (a rep-op expands to IC, OP per repetition).
    pub fn segments(&self) -> Box<dyn Iterator<Item = Segment> + '_> {
        match self {
            Schedule::Sequence(s) => Box::new(s.iter().copied()),
            Schedule::RepOp { op, ic, count } => {
                let pair = [
                    Segment {
                        mode: Mode::Ic,
                        duration: *ic,
                    },
                    Segment {
                        mode: Mode::Op,
                        duration: *op,
                    },
                ];
                let reps = count.unwrap_or(usize::MAX);
                Box::new((0..reps).flat_map(move |_| pair))
            }
        }
    }

    /// The shortest OP segment: the integration step must fit in it.
    pub fn shortest_op(&self) -> f64 {
        match self {
            Schedule::Sequence(s) => s
                .iter()
                .filter(|s| s.mode == Mode::Op)
                .map(|s| s.duration)
                .fold(f64::INFINITY, f64::min),
            Schedule::RepOp { op, .. } => *op,
        }
    }

    /// Whether the problem restarts from IC after it has computed (the trace then has two rows
    /// at the instant of each reset: the value before and the initial condition after).
    pub fn resets_after_op(&self) -> bool {
        match self {
            Schedule::Sequence(s) => s
                .iter()
                .skip_while(|s| s.mode != Mode::Op)
                .any(|s| s.mode == Mode::Ic),
            Schedule::RepOp { count, .. } => count.is_none_or(|n| n > 1),
        }
    }

    /// One line for summaries: `ic 0.5 s · op 6 s · hold 1 s` or `rep-op 50 × (ic 0.002 s, op 0.02 s)`.
    pub fn describe(&self) -> String {
        match self {
            Schedule::Sequence(s) => s
                .iter()
                .map(|s| format!("{} {} s", s.mode.name(), s.duration))
                .collect::<Vec<_>>()
                .join(" · "),
            Schedule::RepOp { op, ic, count } => match count {
                Some(n) => format!("rep-op {n} × (ic {ic} s, op {op} s)"),
                None => format!("rep-op until stopped × (ic {ic} s, op {op} s)"),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequences_keep_their_order_and_total() {
        let s =
            Schedule::sequence(&[("ic", 0.5), ("op", 2.0), ("hold", 1.0), ("op", 1.0)]).unwrap();
        assert_eq!(s.total(), 4.5);
        assert_eq!(s.shortest_op(), 1.0);
        assert!(!s.resets_after_op());
        assert_eq!(s.describe(), "ic 0.5 s · op 2 s · hold 1 s · op 1 s");
        let modes: Vec<Mode> = s.segments().map(|s| s.mode).collect();
        assert_eq!(modes, [Mode::Ic, Mode::Op, Mode::Hold, Mode::Op]);
    }

    #[test]
    fn bad_sequences_name_the_argument() {
        let e = Schedule::sequence(&[("ic", 0.5), ("compute", 2.0)]).unwrap_err();
        assert_eq!(e.arg, Some(1));
        let e = Schedule::sequence(&[("op", -1.0)]).unwrap_err();
        assert_eq!(e.arg, Some(0));
        assert!(Schedule::sequence(&[("ic", 1.0), ("hold", 1.0)]).is_err());
        assert!(Schedule::sequence(&[]).is_err());
    }

    #[test]
    fn repop_needs_all_three_once() {
        let r = Schedule::repop(&[("op", 0.02), ("ic", 0.002), ("count", 50.0)]).unwrap();
        assert!((r.total() - 1.1).abs() < 1e-12);
        assert_eq!(r.segments().count(), 100);
        assert!(r.resets_after_op());
        let endless = Schedule::repop(&[("op", 0.02), ("ic", 0.002)]).unwrap();
        assert!(endless.endless() && endless.total().is_infinite());
        assert_eq!(endless.segments().take(1000).count(), 1000);
        assert!(Schedule::repop(&[("op", 0.02), ("count", 2.0)]).is_err());
        assert_eq!(
            Schedule::repop(&[("op", 0.02), ("ic", 0.002), ("count", 2.5)])
                .unwrap_err()
                .arg,
            Some(2)
        );
        assert!(Schedule::repop(&[("op", 1.0), ("op", 1.0), ("ic", 1.0), ("count", 1.0)]).is_err());
    }
}
