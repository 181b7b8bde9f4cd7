//! The page, built into the binary: no CDN, works offline.

/// The page.
pub const INDEX: &str = include_str!("assets/index.html");
/// Its script: the stream, the scope, the pots, the modes.
pub const JS: &str = include_str!("assets/panel.js");
/// Its style.
pub const CSS: &str = include_str!("assets/panel.css");
