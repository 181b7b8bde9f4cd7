//! Machine profile files: TOML a user writes (docs/machines.md) → a validated [`Machine`].
//! Every field is checked; an error names the file, the line and column, and the field.

use super::{is_amplifier_unit, unit_key, Machine, UNITS};
use crate::elements::Unit;
use crate::source::SourceFile;
use serde::Deserialize;
use std::borrow::Cow;
use std::fmt;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

/// A profile that could not be read or is invalid: where, and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileError {
    /// The profile file, as given.
    pub file: String,
    /// 1-based line and column of the offending value, when known.
    pub at: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ProfileError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self.at {
            Some((line, col)) => write!(f, "{}:{line}:{col}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for ProfileError {}

/// The file as written: every value keeps its span for the messages.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    name: Spanned<String>,
    description: Option<Spanned<String>>,
    reference: Spanned<f64>,
    gains: Spanned<Vec<Spanned<f64>>>,
    overload: Option<Spanned<f64>>,
    time_scales: Option<Spanned<Vec<Spanned<f64>>>>,
    dfg_segments: Option<Spanned<i64>>,
    pot_digits: Option<Spanned<i64>>,
    recorder_hz: Option<Spanned<f64>>,
    capacity: Spanned<RawCapacity>,
    amplifier_pool: Option<Spanned<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCapacity {
    integrators: Option<Spanned<i64>>,
    summers: Option<Spanned<i64>>,
    inverters: Option<Spanned<i64>>,
    pots: Option<Spanned<i64>>,
    multipliers: Option<Spanned<i64>>,
    comparators: Option<Spanned<i64>>,
    switches: Option<Spanned<i64>>,
    function_generators: Option<Spanned<i64>>,
    track_holds: Option<Spanned<i64>>,
    delays: Option<Spanned<i64>>,
}

impl RawCapacity {
    /// The field of `u`, named by its `UnitInfo::key` (serde needs the fields spelled out to
    /// name the expected keys in its errors; a test checks each key reaches its field).
    fn get(&self, u: Unit) -> &Option<Spanned<i64>> {
        match u {
            Unit::Integrator => &self.integrators,
            Unit::Summer => &self.summers,
            Unit::Inverter => &self.inverters,
            Unit::Pot => &self.pots,
            Unit::Multiplier => &self.multipliers,
            Unit::Comparator => &self.comparators,
            Unit::Switch => &self.switches,
            Unit::FunctionGenerator => &self.function_generators,
            Unit::TrackHold => &self.track_holds,
            Unit::Delay => &self.delays,
        }
    }
}

/// Reads and validates the profile file at `path`.
pub fn load(path: &Path) -> Result<Machine, ProfileError> {
    let name = path.display().to_string();
    let file = SourceFile::load(path).map_err(|e| ProfileError {
        // `SourceFile::load` names the file itself.
        file: name.clone(),
        at: None,
        message: e
            .to_string()
            .strip_prefix(&format!("{name}: "))
            .map(str::to_string)
            .unwrap_or_else(|| e.to_string()),
    })?;
    parse(&file)
}

/// Validates a profile's text (`file.name` names it in errors).
pub fn parse(file: &SourceFile) -> Result<Machine, ProfileError> {
    let fail = |span: Option<Range<usize>>, message: String| ProfileError {
        file: file.name.clone(),
        at: span.map(|s| file.line_col(s.start)),
        message,
    };
    let raw: RawProfile = toml::from_str(&file.text).map_err(|e| {
        // serde names Rust types; a profile's author thinks in numbers.
        let message = e
            .message()
            .trim_end()
            .replace("expected i64", "expected a whole number")
            .replace("expected f64", "expected a number");
        let message = message.as_str();
        // Type errors do not say which field; the key on the line does.
        let key = e
            .span()
            .and_then(|s| key_at(&file.text, s.start))
            .filter(|k| !message.contains(&format!("`{k}`")))
            .map(|k| format!("`{k}`: "))
            .unwrap_or_default();
        fail(e.span(), format!("{key}{message} (see docs/machines.md)"))
    })?;
    let bad = |v: &Spanned<f64>, field: &str, want: &str| {
        fail(
            Some(v.span()),
            format!("`{field}` {want}, not {}", v.get_ref()),
        )
    };

    let name = raw.name.get_ref().trim();
    if name.is_empty() {
        return Err(fail(
            Some(raw.name.span()),
            "`name` must not be empty: it is the machine's name in summaries".into(),
        ));
    }
    let reference = *raw.reference.get_ref();
    if !(reference.is_finite() && reference > 0.0) {
        return Err(bad(
            &raw.reference,
            "reference",
            "must be a positive number of volts",
        ));
    }
    let gains = factors(&raw.gains, "gains", "input gain", &fail)?;
    let overload = match &raw.overload {
        None => reference,
        Some(o) => {
            let v = *o.get_ref();
            if !(v.is_finite() && v >= reference) {
                return Err(bad(
                    o,
                    "overload",
                    &format!("must be a number of volts at or above the reference ({reference})"),
                ));
            }
            v
        }
    };
    let time_scales = match &raw.time_scales {
        None => vec![1.0],
        Some(t) => factors(t, "time_scales", "time scale", &fail)?,
    };
    let count = |v: &Spanned<i64>, field: &str| {
        usize::try_from(*v.get_ref()).map_err(|_| {
            fail(
                Some(v.span()),
                format!(
                    "`{field}` must be a count of 0 or more, not {}",
                    v.get_ref()
                ),
            )
        })
    };
    let dfg_segments = match &raw.dfg_segments {
        None => 0,
        Some(v) => count(v, "dfg_segments")?,
    };
    let pot_digits = match &raw.pot_digits {
        None => 4,
        Some(v) => match u32::try_from(*v.get_ref()) {
            Ok(d) if (1..=super::MAX_POT_DIGITS).contains(&d) => d,
            _ => {
                return Err(fail(
                    Some(v.span()),
                    format!(
                        "`pot_digits` must be a whole number from 1 to {}, not {}",
                        super::MAX_POT_DIGITS,
                        v.get_ref()
                    ),
                ))
            }
        },
    };
    let recorder_hz = match &raw.recorder_hz {
        None => super::DEFAULT_RECORDER_HZ,
        Some(v) => match *v.get_ref() {
            hz if hz.is_finite() && hz > 0.0 => hz,
            _ => return Err(bad(v, "recorder_hz", "must be a frequency > 0 (Hz)")),
        },
    };
    let amplifier_pool = match &raw.amplifier_pool {
        None => None,
        Some(v) => match count(v, "amplifier_pool")? {
            0 => {
                return Err(fail(
                    Some(v.span()),
                    "`amplifier_pool` must be at least 1; leave it out when integrators, summers and inverters are counted separately".into(),
                ))
            }
            n => Some(n),
        },
    };
    let mut capacity = Vec::new();
    for u in UNITS {
        if let Some(v) = raw.capacity.get_ref().get(u) {
            let field = format!("capacity.{}", unit_key(u));
            let n = count(v, &field)?;
            if let Some(pool) = amplifier_pool.filter(|&p| is_amplifier_unit(u) && n > p) {
                return Err(fail(
                    Some(v.span()),
                    format!("`{field}` = {n} is more than the amplifier_pool of {pool} it is drawn from"),
                ));
            }
            capacity.push((u, n));
        }
    }
    Ok(Machine {
        name: Cow::Owned(name.to_string()),
        description: Cow::Owned(
            raw.description
                .map(|d| d.into_inner().trim().to_string())
                .unwrap_or_default(),
        ),
        reference,
        gains: Cow::Owned(gains),
        overload,
        time_scales: Cow::Owned(time_scales),
        dfg_segments,
        pot_digits,
        recorder_hz,
        capacity: Cow::Owned(capacity),
        amplifier_pool,
        file: Some(file.name.clone()),
    })
}

/// A list of positive factors that must include 1 (gains, time scales), without repeats.
fn factors(
    list: &Spanned<Vec<Spanned<f64>>>,
    field: &str,
    what: &str,
    fail: &dyn Fn(Option<Range<usize>>, String) -> ProfileError,
) -> Result<Vec<f64>, ProfileError> {
    let mut out: Vec<f64> = Vec::new();
    for v in list.get_ref() {
        let x = *v.get_ref();
        if !(x.is_finite() && x > 0.0) {
            return Err(fail(
                Some(v.span()),
                format!(
                    "`{field}`: {} {what} must be a positive number, not {x}",
                    if what.starts_with(['a', 'e', 'i', 'o', 'u']) {
                        "an"
                    } else {
                        "a"
                    }
                ),
            ));
        }
        if out.contains(&x) {
            return Err(fail(
                Some(v.span()),
                format!("`{field}`: the {what} {x} is listed twice"),
            ));
        }
        out.push(x);
    }
    if !out.contains(&1.0) {
        let why = match field {
            "gains" => "an input patched without `*gain` is a gain-1 input",
            _ => "an integrator without `k0=` runs at k0 = 1",
        };
        return Err(fail(
            Some(list.span()),
            format!("`{field}` must include 1: {why}"),
        ));
    }
    Ok(out)
}

/// The key of the `key = value` line whose value contains byte `offset`, if any.
fn key_at(text: &str, offset: usize) -> Option<&str> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let (key, _) = text[start..offset].split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')).then_some(key)
}
