//! The one grammar of pot values, for every command and flag that sets a pot:
//! `ID=V`, a list `ID=V1,V2,…`, or a range `ID=FROM:TO:STEP` (TO included when on the grid).
//! The values are only parsed here; `setup::Pots` checks them against the patch.

use crate::compiler::Compiled;
use crate::error::Error;
use crate::number::g;

/// The most settings a range may expand to.
const MAX_SETTINGS: usize = 1_000_000;

/// Parses one pot argument of `flag` into its ID and its values (one or more).
pub fn parse(flag: &str, s: &str) -> Result<(String, Vec<f64>), Error> {
    let Some((id, values)) = s.split_once('=') else {
        return Err(Error::Input(format!(
            "{flag} {s}: write it as ID=VALUE, e.g. {flag} Q15=0.231"
        )));
    };
    let values = if values.contains(':') {
        range(flag, s, values)?
    } else {
        list(flag, s, values)?
    };
    Ok((id.trim().to_string(), values))
}

/// `V1[,V2...]`.
fn list(flag: &str, s: &str, values: &str) -> Result<Vec<f64>, Error> {
    values
        .split(',')
        .map(|value| {
            let v: f64 = value.trim().parse().map_err(|_| {
                Error::Input(format!(
                    "{flag} {s}: `{value}` is not a number; a pot setting is 0.0000 to 1.0000"
                ))
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(Error::Input(format!(
                    "{flag} {s}: a pot setting must be a finite number from 0 to 1"
                )))
            }
        })
        .collect()
}

/// `FROM:TO:STEP`, as the settings it visits.
fn range(flag: &str, s: &str, values: &str) -> Result<Vec<f64>, Error> {
    let parts: Vec<&str> = values.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        return Err(Error::Input(format!(
            "{flag} {s}: write the range as ID=FROM:TO:STEP, e.g. {flag} Q15=0:1:0.01"
        )));
    };
    let num = |x: &str| {
        x.trim()
            .parse::<f64>()
            .map_err(|_| Error::Input(format!("{flag} {s}: `{x}` is not a number")))
    };
    settings(flag, num(from)?, num(to)?, num(step)?)
}

/// The settings `from`, `from + step`, … up to `to`.
fn settings(flag: &str, from: f64, to: f64, step: f64) -> Result<Vec<f64>, Error> {
    for (name, v) in [("FROM", from), ("TO", to), ("STEP", step)] {
        if !v.is_finite() {
            return Err(Error::Input(format!(
                "{flag} range: {name} must be a number, not {}",
                g(v)
            )));
        }
    }
    if step <= 0.0 {
        return Err(Error::Input(format!(
            "{flag} range: the step must be positive, not {} (write FROM:TO:STEP with FROM ≤ TO)",
            g(step)
        )));
    }
    if from > to {
        return Err(Error::Input(format!(
            "{flag} range: FROM {} is above TO {}",
            g(from),
            g(to)
        )));
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    if n > MAX_SETTINGS {
        return Err(Error::Input(format!(
            "{flag} range: {n} settings; use a larger step (at most {MAX_SETTINGS})"
        )));
    }
    Ok((0..n).map(|i| from + i as f64 * step).collect())
}

/// Refuses a pot set twice by `flag` (`--pot Q15=0.1 --pot Q15=0.2` would keep the last
/// silently); the message names both.
pub fn set_once(flag: &str, pots: &[String]) -> Result<(), Error> {
    let id = |s: &str| s.split_once('=').map(|(id, _)| id.trim().to_string());
    for (i, s) in pots.iter().enumerate() {
        let Some(this) = id(s) else { continue };
        if let Some(first) = pots[..i].iter().find(|p| id(p).as_ref() == Some(&this)) {
            return Err(Error::Input(format!(
                "{flag} {s}: pot {this} is already set by {flag} {first}; give each pot once"
            )));
        }
    }
    Ok(())
}

/// Pot arguments of a command that takes one value per pot (`freq`, `check`, roots' `--set`).
pub fn fixed(flag: &str, pots: &[String]) -> Result<Vec<(String, f64)>, Error> {
    let plan = plan(flag, pots)?;
    match plan.swept {
        None => Ok(plan.fixed),
        Some((id, _)) => {
            let s = pots
                .iter()
                .find(|p| p.split_once('=').map(|(i, _)| i.trim()) == Some(id.as_str()))
                .map_or(id.as_str(), String::as_str);
            Err(Error::Input(format!(
                "{flag} {s}: give one value here, e.g. {flag} {id}=0.5"
            )))
        }
    }
}

/// Pot arguments split into the pots set once and the one pot (if any) given several values.
#[derive(Debug, PartialEq)]
pub struct PotPlan {
    pub fixed: Vec<(String, f64)>,
    pub swept: Option<(String, Vec<f64>)>,
}

impl PotPlan {
    /// One entry per run: `Some(value)` of the swept pot, or `None` for the single run.
    pub fn values(&self) -> Vec<Option<f64>> {
        match &self.swept {
            Some((_, v)) => v.iter().copied().map(Some).collect(),
            None => vec![None],
        }
    }

    /// The legend of the run at `value` (`output::legend::label`: `Q15 = 0.0231`, or
    /// `k_c = 2.31` for a pot the patch names), or `single` for an unswept run.
    pub fn legend(&self, compiled: &Compiled, value: Option<f64>, single: &str) -> String {
        match (&self.swept, value) {
            (Some((id, _)), Some(v)) => crate::output::legend::pot_label(compiled, id, v),
            _ => single.to_string(),
        }
    }

    /// The settings of one run: the fixed pots and the swept one at `value`.
    pub fn at(&self, value: Option<f64>) -> Vec<(String, f64)> {
        let mut pots = self.fixed.clone();
        if let (Some((id, _)), Some(v)) = (&self.swept, value) {
            pots.push((id.clone(), v));
        }
        pots
    }
}

/// Parses the pot arguments of `flag`; only one pot may take several values, and each pot is
/// given once.
pub fn plan(flag: &str, pots: &[String]) -> Result<PotPlan, Error> {
    set_once(flag, pots)?;
    let mut fixed = Vec::new();
    let mut swept: Option<(String, Vec<f64>)> = None;
    for s in pots {
        let (id, values) = parse(flag, s)?;
        if values.len() == 1 {
            fixed.push((id, values[0]));
        } else if let Some((other, _)) = &swept {
            return Err(Error::Input(format!(
                "{flag} {s}: only one pot can take a list of values (already sweeping {other})"
            )));
        } else {
            swept = Some((id, values));
        }
    }
    Ok(PotPlan { fixed, swept })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(s: &str) -> Vec<f64> {
        parse("--pot", s).unwrap().1
    }

    #[test]
    fn one_value_a_list_and_a_range_are_one_grammar() {
        assert_eq!(
            parse("--pot", " Q15 =0.5").unwrap(),
            ("Q15".into(), vec![0.5])
        );
        assert_eq!(values("Q15=0, 0.0231,0.231"), vec![0.0, 0.0231, 0.231]);
        assert_eq!(values("Q15=0:1:0.25"), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        // TO is included when on the grid, within rounding; a lone point is one setting.
        assert_eq!(values("Q15=0:0.3:0.1").len(), 4);
        assert_eq!(values("Q15=0.5:0.5:0.1"), vec![0.5]);
        assert_eq!(
            values("Q15=0:1:0.3"),
            vec![0.0, 0.3, 0.6, 0.8999999999999999]
        );
    }

    #[test]
    fn bad_values_name_the_flag_and_the_argument() {
        let msg = |flag: &str, s: &str| parse(flag, s).unwrap_err().to_string();
        assert_eq!(
            msg("--set", "Q1"),
            "--set Q1: write it as ID=VALUE, e.g. --set Q15=0.231"
        );
        assert_eq!(
            msg("--pot", "Q1=0:1:0"),
            "--pot range: the step must be positive, not 0 (write FROM:TO:STEP with FROM ≤ TO)"
        );
        assert_eq!(
            msg("--pot", "Q1=1:0:0.1"),
            "--pot range: FROM 1 is above TO 0"
        );
        assert_eq!(
            msg("--pot", "Q1=0:nan:0.1"),
            "--pot range: TO must be a number, not NaN"
        );
        assert_eq!(
            msg("--pot", "Q1=0:1:1e-6"),
            "--pot range: 1000001 settings; use a larger step (at most 1000000)"
        );
        assert_eq!(
            msg("--pot", "Q1=0,x"),
            "--pot Q1=0,x: `x` is not a number; a pot setting is 0.0000 to 1.0000"
        );
    }

    #[test]
    fn one_pot_sweeps_and_single_value_flags_refuse_lists() {
        let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let p = plan("--pot", &args(&["Q1=0.1", "Q2=0:0.2:0.1"])).unwrap();
        assert_eq!(p.fixed, vec![("Q1".into(), 0.1)]);
        assert_eq!(
            p.at(Some(0.2)),
            vec![("Q1".into(), 0.1), ("Q2".into(), 0.2)]
        );
        assert_eq!(p.values().len(), 3);
        assert_eq!(
            fixed("--set", &args(&["Q1=0.1,0.2"]))
                .unwrap_err()
                .to_string(),
            "--set Q1=0.1,0.2: give one value here, e.g. --set Q1=0.5"
        );
        assert_eq!(
            fixed("--pot", &args(&["Q1=0.1", "Q2=0.3"])).unwrap(),
            vec![("Q1".into(), 0.1), ("Q2".into(), 0.3)]
        );
    }
}
