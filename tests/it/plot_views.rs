//! The plots' views end to end through `analog`: pot meanings in legends, the frequency
//! plots' axes (dB, ω/ω_m), the root locus's view and crossing (against the characteristic
//! polynomial of `reference`), the X–Y recorder (a circle stays round), and their errors.

use crate::common::{analog, code, stderr, write};
use crate::reference::{characteristic, hurwitz_stable};
use std::path::Path;

/// The text elements of an SVG, trimmed.
fn labels(svg: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(svg).unwrap();
    assert!(text.starts_with("<svg"), "{}", &text[..text.len().min(80)]);
    text.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = t.split_once('>')?.1.split_once("</text>")?.0;
            Some(body.trim().replace("&lt;", "<").replace("&gt;", ">"))
        })
        .collect()
}

fn ok(args: &[&str]) {
    let o = analog(args);
    assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
}

#[test]
fn legends_say_what_a_named_pot_stands_for() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("s.svg");
    let svg = svg.to_str().unwrap();
    // fig13 declares k_c = 100 · Q15 (`name=k_c factor=100`).
    ok(&[
        "run",
        "patches/fig13.patch",
        "--pot",
        "Q15=0,0.0231,0.231",
        "--time",
        "0.5",
        "-q",
        "--plot",
        svg,
    ]);
    let l = labels(Path::new(svg));
    for want in ["k_c = 0", "k_c = 2.31", "k_c = 23.1"] {
        assert!(l.iter().any(|t| t == want), "{want} in {l:?}");
    }
    // Measures against the quantity: k_c from 0 to 23.1 on the axis.
    ok(&[
        "run",
        "patches/fig13.patch",
        "--pot",
        "Q15=0,0.231",
        "--measure",
        "--measure-channel",
        "xdd_g",
        "-q",
        "--measure-plot",
        svg,
    ]);
    let l = labels(Path::new(svg));
    assert!(l.iter().any(|t| t == "k_c (= 100 · Q15)"), "{l:?}");
    assert!(
        l.iter().any(|t| t == "20") && !l.iter().any(|t| t == "0.20"),
        "{l:?}"
    );
    // A pot without a meaning keeps its ID and four digits.
    let osc = "patches/examples/oscillator.patch";
    ok(&[
        "run",
        osc,
        "--pot",
        "Q01=0.3,0.6283",
        "--time",
        "1",
        "-q",
        "--plot",
        svg,
    ]);
    let l = labels(Path::new(svg));
    assert!(l.iter().any(|t| t == "Q01 = 0.6283"), "{l:?}");

    // A name must be a name.
    let bad = write(
        dir.path(),
        "bad.patch",
        "integrator A01 <- Q01\npot Q01 0.5 name=[1, 2] <- +REF\nrecord x <- A01\n",
    );
    let o = analog(&["check", bad.to_str().unwrap(), "-q"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("error[bad-value]: `name` must be a name, not a list of 2 numbers"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn frequency_plots_take_decibels_and_the_frequency_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("f.svg");
    let svg = svg.to_str().unwrap();
    // 0.2 … 4 ω_m with ω_m = 30 rad/s (4.775 Hz).
    let base = [
        "linear",
        "patches/fig12.patch",
        "--pot",
        "Q15=0,0.231",
        "--input",
        "zdot_in_s",
        "--output",
        "xdot_in_s",
        "--from",
        "0.95493",
        "--to",
        "19.0986",
        "--points",
        "50",
        "--log",
        "-q",
        "--plot",
        svg,
    ];
    ok(&[&base[..], &["--omega", "30", "--gain-axis", "db"]].concat());
    let l = labels(Path::new(svg));
    let has = |s: &str| l.iter().any(|t| t == s);
    assert!(
        has("frequency response ẋ/ż: payload velocity over vehicle velocity"),
        "{l:?}"
    );
    assert!(
        has("ω/ω_m (ω_m = 30 rad/s)") && has("gain ẋ/ż (dB)"),
        "{l:?}"
    );
    // The ratio axis runs 0.2 … 4: its decade and 1-2-5 lines, and no hertz beyond 4.
    for t in ["0.2", "0.5", "1", "2"] {
        assert!(has(t), "{t} in {l:?}");
    }
    assert!(!has("10") && !has("frequency (Hz)"), "{l:?}");
    // Without the flags: hertz and the ratio on a log axis.
    ok(&base);
    let l = labels(Path::new(svg));
    assert!(l.iter().any(|t| t == "frequency (Hz)") && l.iter().any(|t| t == "gain ẋ/ż"));

    let o = analog(&[&base[..], &["--omega", "0"]].concat());
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error: --omega 0: ω_m must be a positive number of rad/s, e.g. --omega 30\n"
    );
    let o = analog(&["linear", "patches/fig12.patch", "--gain-axis", "db"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
}

/// The lowest k_c of the reference loop with a root in the right half-plane, by bisection
/// of the Routh test, and the frequency where its roots cross: c(jω) = 0 makes the odd part
/// vanish, c1·ω − c3·ω³ = 0.
fn reference_crossing() -> (f64, f64) {
    let (mut lo, mut hi) = (1.0, 1000.0);
    assert!(
        hurwitz_stable(&characteristic(lo, None)) && !hurwitz_stable(&characteristic(hi, None))
    );
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if hurwitz_stable(&characteristic(mid, None)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let c = characteristic(lo, None);
    (lo, (c[1] / c[3]).sqrt())
}

#[test]
fn the_root_locus_frames_the_dominant_roots_and_marks_the_crossing() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("r.svg");
    let svg = svg.to_str().unwrap();
    let args = [
        "roots",
        "patches/fig12.patch",
        "--pot",
        "Q15=0:2:0.05",
        "--unbounded",
        "-q",
        "--plot",
        svg,
    ];
    ok(&args);
    let l = labels(Path::new(svg));
    let (kc, omega) = reference_crossing();
    let crossing = l
        .iter()
        .find_map(|t| t.strip_prefix("crossing: k_c = "))
        .unwrap_or_else(|| panic!("no crossing in {l:?}"));
    // "131.71, ω = 1.581 rad/s (0.2516 Hz)"
    let (k, rest) = crossing.split_once(", ω = ").unwrap();
    let (w, rest) = rest.split_once(" rad/s (").unwrap();
    let f = rest.strip_suffix(" Hz)").unwrap();
    let (k, w, f): (f64, f64, f64) = (k.parse().unwrap(), w.parse().unwrap(), f.parse().unwrap());
    assert!((k - kc).abs() < 0.01, "k_c {k} against {kc}");
    assert!((w - omega).abs() < 1e-3 * omega, "ω {w} against {omega}");
    assert!(
        (f - omega / std::f64::consts::TAU).abs() < 1e-3 * f,
        "{f} Hz"
    );
    // The far root (beyond −1500 at k_c = 200) is left out of the view, and said to be.
    let numbers: Vec<f64> = l.iter().filter_map(|t| t.parse().ok()).collect();
    assert!(numbers.iter().all(|v| *v > -50.0), "{numbers:?}");
    assert!(
        l.iter().any(|t| t.contains("roots lie outside this view")),
        "{l:?}"
    );
    for want in [
        "open-loop poles (k_c = 0)",
        "increasing k_c",
        "root locus over k_c",
    ] {
        assert!(l.iter().any(|t| t == want), "{want} in {l:?}");
    }
    assert!(l
        .iter()
        .any(|t| t.starts_with("roots at the last setting (k_c = 200)")));

    // Limits given: the axis runs there.
    ok(&[&args[..], &["--xlim", "-3,0.5", "--ylim", "-4,4"]].concat());
    let l = labels(Path::new(svg));
    assert!(
        l.iter().any(|t| t == "-3.0") && l.iter().any(|t| t == "4"),
        "{l:?}"
    );
    for bad in ["3", "1,0", "a,b", "0,inf"] {
        let o = analog(&[&args[..], &["--xlim", bad]].concat());
        assert_eq!(code(&o), 2);
        assert_eq!(
            stderr(&o),
            format!("error: --xlim {bad}: give the range as LO,HI, two numbers with LO < HI, e.g. --xlim -3,0.5\n")
        );
    }
}

/// A sine and a cosine of one amplitude and one unit.
const CIRCLE: &str = "run time=1 dt=1e-3 interval=1e-3 method=rk4
integrator A01 ic=80 <- Q01*10
integrator A02 <- Q02*10
inverter A03 <- A01
pot Q01 0.6283 <- A02
pot Q02 0.6283 <- A03
record x \"sine\" <- A01 scale=0.0125 unit=m
record y \"cosine\" <- A02 scale=0.0125 unit=m
";

/// The pixel extent (width, height) of the SVG polylines drawn in `colour`.
fn extent(svg: &str, colour: &str) -> (f64, f64) {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for line in svg.split("<polyline").skip(1) {
        let line = line.split_once("/>").unwrap().0;
        if !line.contains(&format!("stroke=\"{colour}\"")) {
            continue;
        }
        let points = line
            .split_once("points=\"")
            .unwrap()
            .1
            .split_once('"')
            .unwrap()
            .0;
        for p in points.split_whitespace() {
            let (x, y) = p.split_once(',').unwrap();
            xs.push(x.parse::<f64>().unwrap());
            ys.push(y.parse::<f64>().unwrap());
        }
    }
    assert!(!xs.is_empty(), "no {colour} line");
    let span = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    (span(&xs), span(&ys))
}

#[test]
fn the_xy_recorder_draws_one_channel_against_another_at_one_scale() {
    let dir = tempfile::tempdir().unwrap();
    let patch = write(dir.path(), "circle.patch", CIRCLE);
    let patch = patch.to_str().unwrap();
    let svg = dir.path().join("xy.svg");
    let svg_s = svg.to_str().unwrap();
    ok(&["run", patch, "--xy", "x,y", "-q", "--plot", svg_s]);
    let text = std::fs::read_to_string(&svg).unwrap();
    // One period of a circle of radius 1 m: as wide as it is tall, in pixels.
    let (w, h) = extent(&text, "#141414");
    assert!(w > 300.0 && (w - h).abs() < 0.02 * w, "{w} × {h} px");
    let l = labels(&svg);
    assert!(
        l.iter().any(|t| t == "x (m)") && l.iter().any(|t| t == "y (m)"),
        "{l:?}"
    );
    assert!(
        l.iter().any(|t| t.starts_with("cosine against sine")),
        "{l:?}"
    );

    // Overlays: one curve per pot value, with a legend; the same bytes twice.
    let args = [
        "run",
        patch,
        "--xy",
        "x,y",
        "--pot",
        "Q02=0.3,0.6283",
        "-q",
        "--plot",
        svg_s,
    ];
    ok(&args);
    let first = std::fs::read(&svg).unwrap();
    let l = labels(&svg);
    assert!(l.iter().any(|t| t == "Q02 = 0.3000") && l.iter().any(|t| t == "Q02 = 0.6283"));
    ok(&args);
    assert!(first == std::fs::read(&svg).unwrap());

    let err = |xy: &str, want: &str| {
        let o = analog(&["run", patch, "--xy", xy, "-q", "--plot", svg_s]);
        assert_eq!(code(&o), 2, "{xy}");
        assert_eq!(stderr(&o), want, "{xy}");
    };
    err(
        "x",
        "error: --xy x: give two recorder channels, X then Y, e.g. --xy x,y\n",
    );
    err(
        "x,y,x",
        "error: --xy x,y,x: give two recorder channels, X then Y, e.g. --xy x,y\n",
    );
    err(
        "y,y",
        "error: --xy y,y: X and Y are the same channel; give two different ones\n",
    );
    err(
        "x,yy",
        "error: --xy x,yy: the patch has no recorder channel `yy`; did you mean `y`? its channels are: x, y\n",
    );
    let o = analog(&["run", patch, "--xy", "x,y"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--plot <FILE>"), "{}", stderr(&o));
}
