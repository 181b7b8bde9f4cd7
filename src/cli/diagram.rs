//! `analog diagram`: the patch drawn as a circuit diagram, written whole to a file or to
//! standard output.

use super::args::{DiagramArgs, DiagramFormat};
use crate::diagram::{self, Options};
use crate::error::Error;
use crate::output::atomic;
use crate::setup::{PotRange, Request};
use std::path::Path;

/// The format a file name asks for, if its extension names one.
fn format_of(path: &Path) -> Option<DiagramFormat> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "svg" => Some(DiagramFormat::Svg),
        "png" => Some(DiagramFormat::Png),
        "dot" | "gv" => Some(DiagramFormat::Dot),
        _ => None,
    }
}

fn format_name(f: DiagramFormat) -> &'static str {
    match f {
        DiagramFormat::Svg => "svg",
        DiagramFormat::Png => "png",
        DiagramFormat::Dot => "dot",
    }
}

/// The format to write: `--format`, else the extension, else SVG; the two must agree.
fn choose(a: &DiagramArgs, path: &Path) -> Result<DiagramFormat, Error> {
    let named = (!atomic::is_stdout(path)).then(|| format_of(path));
    match (a.format, named) {
        (Some(f), Some(Some(e))) if f != e => Err(Error::Input(format!(
            "-o {}: the extension says {} but --format is {}; give the file the format's extension",
            path.display(),
            format_name(e),
            format_name(f)
        ))),
        (Some(f), _) => Ok(f),
        (None, Some(Some(e))) => Ok(e),
        (None, Some(None)) => Err(Error::Input(format!(
            "-o {}: the diagram format comes from the extension: .svg, .png or .dot (or give --format)",
            path.display()
        ))),
        (None, None) => Ok(DiagramFormat::Svg),
    }
}

pub fn diagram(a: &DiagramArgs, env: &super::Env) -> Result<i32, Error> {
    let path = a.output.as_deref().unwrap_or(Path::new("-"));
    let format = choose(a, path)?;
    let pots = super::pots::fixed("--pot", &a.pots)?;
    let (_file, mut compiled) = super::load(&a.patch, env)?;
    let request = Request {
        pots,
        ..Request::default()
    };
    super::setup::pots(&compiled, &request, PotRange::Machine)?.apply(&mut compiled)?;
    super::outputs::guard(&a.patch, &compiled, None, &[("-o", path)], a.force)?;
    let opts = Options { expand: a.expand };
    let bytes = match format {
        DiagramFormat::Svg => diagram::svg(&compiled, opts).into_bytes(),
        DiagramFormat::Dot => diagram::dot(&compiled, opts).into_bytes(),
        DiagramFormat::Png => crate::output::diagram::png(&diagram::scene(&compiled, opts))?,
    };
    atomic::write_bytes(path, &bytes)?;
    Ok(0)
}
