//! The fixed-step integration methods.

use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Method {
    Euler,
    Heun,
    Rk4,
}

impl Method {
    pub const NAMES: &'static [&'static str] = &["rk4", "heun", "euler"];

    pub fn from_name(name: &str) -> Option<Method> {
        match name.to_ascii_lowercase().as_str() {
            "rk4" => Some(Method::Rk4),
            "heun" => Some(Method::Heun),
            "euler" => Some(Method::Euler),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Euler => "euler",
            Method::Heun => "heun",
            Method::Rk4 => "rk4",
        }
    }

    /// Order of accuracy: the global error falls as dtᵖ.
    pub fn order(self) -> u32 {
        match self {
            Method::Euler => 1,
            Method::Heun => 2,
            Method::Rk4 => 4,
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
