//! `analog freq` (being written).

use super::args::FreqArgs;
use crate::error::Error;

pub fn freq(_a: &FreqArgs) -> Result<i32, Error> {
    Err(Error::Input("analog freq is not available yet".into()))
}
