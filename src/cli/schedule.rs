//! `--modes` and `--repop`: the command-line form of a mode schedule.

use crate::error::Error;
use crate::modes::Schedule;

/// Which schedule flag a value came with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flag {
    Modes,
    Repop,
}

impl Flag {
    fn flag(self) -> &'static str {
        match self {
            Flag::Modes => "--modes",
            Flag::Repop => "--repop",
        }
    }

    fn example(self) -> &'static str {
        match self {
            Flag::Modes => "ic=0.5,op=6,hold=1",
            Flag::Repop => "op=0.02,ic=0.002,count=50",
        }
    }
}

/// Parses `ic=0.5,op=6,hold=1` (`--modes`) or `op=0.02,ic=0.002,count=50` (`--repop`); the
/// rules are the patch form's (`Schedule::sequence`, `Schedule::repop`).
pub fn parse(kind: Flag, text: &str) -> Result<Schedule, Error> {
    let flag = kind.flag();
    let mut pairs = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let Some((k, v)) = part.split_once('=') else {
            return Err(Error::Input(format!(
                "{flag} {text}: write each part as NAME=SECONDS, e.g. {flag} {}",
                kind.example()
            )));
        };
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| Error::Input(format!("{flag} {text}: `{}` is not a number", v.trim())))?;
        pairs.push((k.trim(), v));
    }
    let parsed = match kind {
        Flag::Modes => Schedule::sequence(&pairs),
        Flag::Repop => Schedule::repop(&pairs),
    };
    parsed.map_err(|e| {
        let hint = e.hint.map(|h| format!(" ({h})")).unwrap_or_default();
        Error::Input(format!("{flag} {text}: {}{hint}", e.message))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cli_form_parses_like_the_patch_form() {
        assert_eq!(
            parse(Flag::Modes, "ic=0.5,op=6,hold=1").unwrap(),
            Schedule::sequence(&[("ic", 0.5), ("op", 6.0), ("hold", 1.0)]).unwrap()
        );
        let e = parse(Flag::Modes, "ic=0.5,op").unwrap_err().to_string();
        assert!(e.contains("NAME=SECONDS"), "{e}");
        let e = parse(Flag::Repop, "op=1,ic=x,count=3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`x` is not a number"), "{e}");
    }
}
