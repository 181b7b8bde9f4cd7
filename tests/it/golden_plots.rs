//! Golden images: one plot of each kind, made end to end by `analog`, against a committed
//! PNG in `tests/golden/plots/`. Compared by pixels with a tolerance (a font's antialiasing
//! or a last-bit difference in a sample may move a few), never rewritten by the test.
//!
//! A deliberate change to a plot is re-blessed by hand: `scripts/bless-plots.sh` runs this
//! module with `ANALOG_BLESS_PLOTS=1`, which writes every image to `target/golden-plots/`
//! (a failing one is written there in any case) and prints the `cp` that commits them; say
//! in the commit why the images changed.

use crate::common::{analog, code, stderr};
use std::path::{Path, PathBuf};

/// A pixel differs when a channel moves by more than this (of 255).
const LEVEL: u8 = 48;
/// At most this fraction of the pixels may differ.
const SHARE: f64 = 0.005;

/// The kinds of plot, each as `analog` arguments writing `{out}`.
const KINDS: &[(&str, &[&str])] = &[
    (
        "strip",
        &[
            "run",
            "patches/examples/oscillator.patch",
            "--quiet",
            "--plot",
            "{out}",
        ],
    ),
    (
        "strip_lamps",
        &[
            "run",
            "patches/fig13.patch",
            "--pot",
            "Q15=0.5",
            "--time",
            "3",
            "--quiet",
            "--plot",
            "{out}",
        ],
    ),
    (
        "freq",
        &[
            "freq",
            "patches/fig12.patch",
            "--input",
            "zdot_in_s",
            "--output",
            "xdot_in_s",
            "--from",
            "0.95493",
            "--to",
            "19.0986",
            "--points",
            "8",
            "--log",
            "--quiet",
            "--plot",
            "{out}",
        ],
    ),
    (
        "freq_db",
        &[
            "freq",
            "patches/fig12.patch",
            "--input",
            "zdot_in_s",
            "--output",
            "xdot_in_s",
            "--from",
            "0.95493",
            "--to",
            "19.0986",
            "--points",
            "8",
            "--log",
            "--gain-axis",
            "db",
            "--omega",
            "30",
            "--quiet",
            "--plot",
            "{out}",
        ],
    ),
    (
        "linear",
        &[
            "linear",
            "patches/fig12.patch",
            "--pot",
            "Q15=0,0.0231,0.231",
            "--input",
            "zdot_in_s",
            "--output",
            "xdot_in_s",
            "--from",
            "0.95493",
            "--to",
            "19.0986",
            "--points",
            "120",
            "--log",
            "--omega",
            "30",
            "--quiet",
            "--plot",
            "{out}",
        ],
    ),
    (
        "roots",
        &[
            "roots",
            "patches/fig12.patch",
            "--pot",
            "Q15=0:2:0.02",
            "--unbounded",
            "--quiet",
            "--plot",
            "{out}",
        ],
    ),
    (
        "measures",
        &[
            "run",
            "patches/fig13.patch",
            "--pot",
            "Q15=0,0.0231,0.1155,0.231",
            "--measure",
            "--measure-channel",
            "xdd_g",
            "--reference",
            "zdd_g",
            "--quiet",
            "--measure-plot",
            "{out}",
        ],
    ),
    (
        "xy",
        &[
            "run",
            "patches/examples/vanderpol.patch",
            "--xy",
            "x,v",
            "--quiet",
            "--plot",
            "{out}",
        ],
    ),
];

fn make(kind: &str, args: &[&str], out: &Path) {
    let out = out.to_str().unwrap();
    let args: Vec<&str> = args
        .iter()
        .map(|a| if *a == "{out}" { out } else { a })
        .collect();
    let o = analog(&args);
    assert_eq!(code(&o), 0, "{kind}: {}", stderr(&o));
}

/// Width, height and RGB pixels of a PNG.
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The share of pixels of `a` and `b` that differ beyond `LEVEL` (1 for different sizes).
fn differing(a: &(u32, u32, Vec<u8>), b: &(u32, u32, Vec<u8>)) -> f64 {
    if (a.0, a.1) != (b.0, b.1) {
        return 1.0;
    }
    let off = a.2.chunks(3).zip(b.2.chunks(3));
    let n = off
        .filter(|(p, q)| p.iter().zip(*q).any(|(x, y)| x.abs_diff(*y) > LEVEL))
        .count();
    n as f64 / (a.0 as f64 * a.1 as f64)
}

fn target_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden-plots");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn every_kind_of_plot_matches_its_golden_image() {
    let bless = std::env::var_os("ANALOG_BLESS_PLOTS").is_some();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/plots");
    let dir = tempfile::tempdir().unwrap();
    let mut failed = Vec::new();
    for (kind, args) in KINDS {
        let made = dir.path().join(format!("{kind}.png"));
        make(kind, args, &made);
        let want = golden.join(format!("{kind}.png"));
        let share = if want.exists() {
            differing(&decode(&made), &decode(&want))
        } else {
            1.0
        };
        if bless || share > SHARE {
            std::fs::copy(&made, target_dir().join(format!("{kind}.png"))).unwrap();
        }
        if share > SHARE {
            failed.push(format!(
                "{kind}: {:.3} % of the pixels differ",
                100.0 * share
            ));
        }
    }
    if bless || !failed.is_empty() {
        eprintln!(
            "the new images are in target/golden-plots/; to bless them (and say why in the commit):\n  cp target/golden-plots/*.png tests/golden/plots/"
        );
    }
    if !bless {
        assert!(failed.is_empty(), "{}", failed.join("\n"));
    }
}

/// The comparison itself: a changed pixel here and there passes, a moved line does not.
#[test]
fn the_comparison_tolerates_specks_but_not_changes() {
    let blank = (100, 100, vec![255u8; 100 * 100 * 3]);
    let mut specks = blank.clone();
    for i in 0..40 {
        specks.2[i * 700] = 0;
    }
    assert!(differing(&blank, &specks) <= SHARE);
    let mut line = blank.clone();
    for x in 0..100 {
        let at = (50 * 100 + x) * 3;
        line.2[at..at + 3].copy_from_slice(&[0, 0, 0]);
    }
    assert!(differing(&blank, &line) > SHARE);
    assert_eq!(differing(&blank, &(100, 99, vec![255; 100 * 99 * 3])), 1.0);
    // Faint antialiasing differences are not counted.
    let faint = (100, 100, vec![255 - LEVEL; 100 * 100 * 3]);
    assert_eq!(differing(&blank, &faint), 0.0);
}

/// Every kind is drawn the same, byte for byte, each time (PNG and SVG).
#[test]
fn plots_are_the_same_bytes_every_time() {
    let dir = tempfile::tempdir().unwrap();
    for (kind, args) in KINDS {
        for ext in ["png", "svg"] {
            let (a, b) = (
                dir.path().join(format!("{kind}-a.{ext}")),
                dir.path().join(format!("{kind}-b.{ext}")),
            );
            make(kind, args, &a);
            make(kind, args, &b);
            assert!(
                std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
                "{kind}.{ext} differs between two runs"
            );
        }
    }
}
