//! What a command runs once per value: the one `--pot` or `--param` given a list, and the
//! legend each run is shown with.

use super::pots::PotPlan;
use crate::compiler::Compiled;
use crate::error::Error;
use crate::output::legend;

/// What a list of values sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Swept {
    /// A pot (`--pot Q15=0,0.0231`).
    Pot,
    /// A parameter of the patch (`--param K_M=900,1600`): each value is its own compile.
    Param,
}

/// The legend of a run with `name` at `value` (worded by `output::legend`): `Q15 = 0.0231`
/// (a pot, at the dial's four digits), `k_c = 2.31` (a pot the patch names), `K_M = 1600` (a
/// parameter). Every overlay, heading and curve label says it so.
pub fn legend(compiled: &Compiled, what: Swept, name: &str, value: f64) -> String {
    match what {
        Swept::Pot => legend::pot_label(compiled, name, value),
        Swept::Param => legend::param_label(name, value),
    }
}

/// The `--pot` and `--param` values of a command: at most one of them is a list.
#[derive(Debug)]
pub struct Runs {
    pub pots: PotPlan,
    pub params: PotPlan,
}

impl Runs {
    /// Refuses a list on both a pot and a parameter.
    pub fn new(pots: PotPlan, params: &PotPlan) -> Result<Runs, Error> {
        if let (Some((p, _)), Some((q, _))) = (&pots.swept, &params.swept) {
            return Err(Error::Input(format!(
                "--pot {p} and --param {q} both take a list of values; only one setting can vary"
            )));
        }
        Ok(Runs {
            pots,
            params: PotPlan {
                fixed: params.fixed.clone(),
                swept: params.swept.clone(),
            },
        })
    }

    /// What varies, and its name.
    pub fn swept(&self) -> Option<(Swept, &str)> {
        match (&self.pots.swept, &self.params.swept) {
            (Some((id, _)), _) => Some((Swept::Pot, id)),
            (_, Some((name, _))) => Some((Swept::Param, name)),
            _ => None,
        }
    }

    /// The swept name (a CSV column, a measures table's heading).
    pub fn name(&self) -> Option<&str> {
        self.swept().map(|(_, n)| n)
    }

    /// Whether each run needs its own compile (a parameter varies).
    pub fn by_param(&self) -> bool {
        self.params.swept.is_some()
    }

    /// One entry per run: the value of what varies, or `None` for the single run.
    pub fn values(&self) -> Vec<Option<f64>> {
        match (&self.pots.swept, &self.params.swept) {
            (Some((_, v)), _) | (_, Some((_, v))) => v.iter().copied().map(Some).collect(),
            _ => vec![None],
        }
    }

    /// The pots of the run at `value`.
    pub fn pots_at(&self, value: Option<f64>) -> Vec<(String, f64)> {
        self.pots.at(value.filter(|_| self.pots.swept.is_some()))
    }

    /// The parameters of the run at `value`.
    pub fn params_at(&self, value: Option<f64>) -> Vec<(String, f64)> {
        self.params
            .at(value.filter(|_| self.params.swept.is_some()))
    }

    /// The legend of the run at `value`, or `single` for an unswept run.
    pub fn legend(&self, compiled: &Compiled, value: Option<f64>, single: &str) -> String {
        match (self.swept(), value) {
            (Some((what, name)), Some(v)) => legend(compiled, what, name, v),
            _ => single.to_string(),
        }
    }
}
