//! The X–Y charts: frequency responses, root loci and transient measures.
//!
//! Set `ANALOG_CHART_OUT` to a directory to keep a copy of every figure written here.

use analog::analysis::linear::Eigenvalue;
use analog::analysis::roots::LocusPoint;
use analog::error::Error;
use analog::output::chart::{locus, measures, response, Axes, LocusView};
use nalgebra::{Complex, DMatrix};
use std::path::Path;

type Rows = Vec<(f64, f64, f64)>;

/// Transmissibility of a damped spring–mass: gain and phase at frequency ratio r.
fn transmissibility(r: f64, zeta: f64) -> (f64, f64) {
    let h = Complex::new(1.0, 2.0 * zeta * r) / Complex::new(1.0 - r * r, 2.0 * zeta * r);
    (h.norm(), h.arg().to_degrees())
}

fn bode(n: usize, zeta: f64, wobble: f64) -> Rows {
    (0..n)
        .map(|i| {
            let r = 10f64.powf(-1.0 + 2.0 * i as f64 / (n - 1) as f64);
            let (g, p) = transmissibility(r, zeta);
            let e = 1.0 + wobble * (i as f64 * 1.7).sin();
            (r, g * e, p * e)
        })
        .collect()
}

/// The roots of s³ + 3s² + 2s + k (unstable beyond k = 6).
fn cubic_locus(ks: impl Iterator<Item = f64>) -> Vec<LocusPoint> {
    ks.map(|k| {
        let companion =
            DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -k, -2.0, -3.0]);
        let eigenvalues = companion
            .complex_eigenvalues()
            .iter()
            .map(|&l| Eigenvalue::new(l))
            .collect();
        LocusPoint {
            setting: k,
            eigenvalues,
        }
    })
    .collect()
}

fn measure_rows() -> Vec<(f64, Option<f64>, Option<f64>)> {
    (0..=10)
        .map(|i| {
            let s = i as f64 * 0.1;
            let zeta = 0.05 + 0.5 * s;
            let overshoot = (zeta < 1.0)
                .then(|| (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp());
            let delta = (i != 4).then(|| 0.7 / zeta);
            (s, overshoot, delta)
        })
        .collect()
}

fn ihdr_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert!(bytes.ends_with(b"IEND\xaeB`\x82"), "PNG ends with IEND");
    (w, h)
}

/// Checks the PNG, keeping a copy when asked to.
fn png_size(path: &Path) -> (u32, u32) {
    keep(path);
    ihdr_size(&std::fs::read(path).unwrap())
}

/// The text elements of an SVG, trimmed.
fn labels(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            Some(
                t.split_once('>')?
                    .1
                    .split_once("</text>")?
                    .0
                    .trim()
                    .to_string(),
            )
        })
        .collect()
}

fn svg_text(path: &Path) -> String {
    keep(path);
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.starts_with("<svg"), "{}", &text[..text.len().min(80)]);
    text
}

fn keep(path: &Path) {
    if let Some(dir) = std::env::var_os("ANALOG_CHART_OUT") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(path, Path::new(&dir).join(path.file_name().unwrap())).unwrap();
    }
}

fn files_in(dir: &Path) -> usize {
    std::fs::read_dir(dir).unwrap().count()
}

fn bode_series() -> Vec<(String, Rows)> {
    vec![
        ("simulated".to_string(), bode(25, 0.2, 0.02)),
        ("exact (linear model)".to_string(), bode(400, 0.2, 0.0)),
    ]
}

#[test]
fn response_on_log_axes_overlays_simulated_and_exact() {
    let dir = tempfile::tempdir().unwrap();
    let series = bode_series();
    let png = dir.path().join("fig8.png");
    response(
        &png,
        "Figure 8: transmissibility",
        &series,
        &Axes::new(true),
    )
    .unwrap();
    let (w, h) = png_size(&png);
    assert!((900..=1100).contains(&w), "width {w}");
    assert!((500..=800).contains(&h), "height {h}");

    let svg = dir.path().join("fig8.svg");
    response(
        &svg,
        "Figure 8: transmissibility",
        &series,
        &Axes::new(true),
    )
    .unwrap();
    let text = svg_text(&svg);
    assert!(text.contains(&format!("width=\"{w}\"")) && text.contains(&format!("height=\"{h}\"")));
    for label in [
        "Figure 8: transmissibility",
        "frequency (Hz)",
        "gain",
        "phase (deg)",
    ] {
        assert!(text.contains(label), "{label}");
    }
    // The legend names both series.
    assert!(text.contains("simulated") && text.contains("exact (linear model)"));
    // Decades on the log axes, 45° steps on the phase axis.
    // Decades along the log frequency axis, 1-2-5 on the gain axis (under three decades),
    // 30° steps on the phase axis; each log label in its shortest form.
    let shown = labels(&text);
    for tick in [
        "0.1", "1", "10", "0.05", "0.2", "0.5", "2", "-120", "-90", "-60", "-30", "0",
    ] {
        assert!(shown.iter().any(|l| l == tick), "tick {tick} in {shown:?}");
    }
    assert!(
        !shown
            .iter()
            .any(|l| l == "0.10" || l == "1.00" || l == "-100"),
        "{shown:?}"
    );
    assert_eq!(files_in(dir.path()), 2);
}

#[test]
fn response_on_linear_axes_with_one_series_has_no_legend() {
    let dir = tempfile::tempdir().unwrap();
    let mut rows = bode(40, 0.3, 0.0);
    rows.iter_mut().for_each(|r| r.0 *= 5.0);
    let series = [("only".to_string(), rows)];
    let svg = dir.path().join("lin.svg");
    response(&svg, "linear", &series, &Axes::new(false)).unwrap();
    let text = svg_text(&svg);
    assert!(!text.contains("only"));
    let shown = labels(&text);
    assert!(shown.iter().any(|l| l == "frequency (Hz)"));
    assert!(
        shown.iter().any(|l| l == "0") && shown.iter().any(|l| l == "50"),
        "{shown:?}"
    );
    let png = dir.path().join("lin.png");
    response(&png, "linear", &series, &Axes::new(false)).unwrap();
    png_size(&png);
}

#[test]
fn locus_draws_the_s_plane() {
    let dir = tempfile::tempdir().unwrap();
    let points = cubic_locus((1..=40).map(|i| i as f64 * 0.25));
    let png = dir.path().join("fig9.png");
    locus(
        &png,
        "root locus over P03",
        "P03",
        &points,
        &LocusView::default(),
    )
    .unwrap();
    let (w, h) = png_size(&png);
    assert!((900..=1100).contains(&w) && h > 500, "{w}×{h}");

    let svg = dir.path().join("fig9.svg");
    locus(
        &svg,
        "root locus over P03",
        "P03",
        &points,
        &LocusView::default(),
    )
    .unwrap();
    let text = svg_text(&svg);
    for label in [
        "root locus over P03",
        "Re s (1/s)",
        "Im s (1/s)",
        "P03 = 0.2500 … P03 = 10.0000",
    ] {
        assert!(text.contains(label), "{label}");
    }
    // One marker per eigenvalue.
    assert!(text.matches("<circle").count() >= 3 * 40);

    // A single setting, real roots only, and non-finite eigenvalues are drawn without panic.
    let mut odd = cubic_locus([0.2].into_iter());
    odd[0].eigenvalues.push(Eigenvalue {
        re: f64::NAN,
        im: f64::INFINITY,
        freq_hz: f64::NAN,
        damping: f64::NAN,
    });
    let svg = dir.path().join("one.svg");
    locus(&svg, "one", "P03", &odd, &LocusView::default()).unwrap();
    assert!(svg_text(&svg).contains("P03 = 0.2"));
}

#[test]
fn measures_against_a_pot() {
    let dir = tempfile::tempdir().unwrap();
    let rows = measure_rows();
    let png = dir.path().join("fig15.png");
    measures(&png, "Figure 15: transient measures of x1", "P01", &rows).unwrap();
    let (w, h) = png_size(&png);
    assert!((900..=1100).contains(&w) && h > 2 * 220, "{w}×{h}");

    let svg = dir.path().join("fig15.svg");
    measures(&svg, "Figure 15: transient measures of x1", "P01", &rows).unwrap();
    let text = svg_text(&svg);
    for label in [
        "Figure 15: transient measures of x1",
        "P01",
        "overshoot λ",
        "normalised damping time Δ",
    ] {
        assert!(text.contains(label), "{label}");
    }

    // Only one of the two measures: the other panel is left empty.
    let only: Vec<_> = rows.iter().map(|r| (r.0, None, r.2)).collect();
    let svg = dir.path().join("only.svg");
    measures(&svg, "t", "P01", &only).unwrap();
    assert!(svg_text(&svg).contains("no values"));
}

#[test]
fn other_extensions_are_refused_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let series = bode_series();
    let points = cubic_locus([1.0, 2.0].into_iter());
    let rows = measure_rows();
    for name in ["fig.jpg", "fig", "fig.png.txt"] {
        let path = dir.path().join(name);
        let results = [
            response(&path, "t", &series, &Axes::new(true)),
            locus(&path, "t", "P01", &points, &LocusView::default()),
            measures(&path, "t", "P01", &rows),
        ];
        for r in results {
            match r {
                Err(Error::Input(msg)) => {
                    assert!(msg.contains(".png") && msg.contains(".svg"), "{msg}")
                }
                other => panic!("{name}: expected Error::Input, got {other:?}"),
            }
        }
        assert!(!path.exists());
    }
    assert_eq!(files_in(dir.path()), 0);
}

#[test]
fn empty_and_unusable_data_are_errors_that_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["x.png", "x.svg"] {
        let path = dir.path().join(name);
        let nan = f64::NAN;
        let input = |r: Result<(), Error>| assert!(matches!(r, Err(Error::Input(_))), "{r:?}");

        input(response(&path, "t", &[], &Axes::new(true)));
        input(response(
            &path,
            "t",
            &[("a".into(), vec![])],
            &Axes::new(false),
        ));
        input(response(
            &path,
            "t",
            &[("a".into(), vec![(nan, 1.0, 2.0), (1.0, nan, nan)])],
            &Axes::new(false),
        ));
        // On log axes nothing at or below zero can be placed.
        input(response(
            &path,
            "t",
            &[("a".into(), vec![(0.0, 1.0, 0.0), (-1.0, 1.0, 0.0)])],
            &Axes::new(true),
        ));
        input(response(
            &path,
            "t",
            &[("a".into(), vec![(1.0, 0.0, nan), (2.0, -1.0, nan)])],
            &Axes::new(true),
        ));

        input(locus(&path, "t", "P01", &[], &LocusView::default()));
        let blank = LocusPoint {
            setting: 0.5,
            eigenvalues: vec![],
        };
        input(locus(&path, "t", "P01", &[blank], &LocusView::default()));
        let lost = Eigenvalue {
            re: nan,
            im: 0.0,
            freq_hz: nan,
            damping: nan,
        };
        input(locus(
            &path,
            "t",
            "P01",
            &[LocusPoint {
                setting: 0.5,
                eigenvalues: vec![lost],
            }],
            &LocusView::default(),
        ));

        input(measures(&path, "t", "P01", &[]));
        input(measures(
            &path,
            "t",
            "P01",
            &[
                (0.1, None, None),
                (0.2, Some(nan), Some(f64::INFINITY)),
                (nan, Some(1.0), None),
            ],
        ));
        assert!(!path.exists());
    }
    assert_eq!(files_in(dir.path()), 0);
}

#[test]
fn odd_values_are_skipped_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let (nan, inf) = (f64::NAN, f64::INFINITY);
    let rows = vec![
        (0.1, 1.0, -1.0),
        (nan, 2.0, 0.0),
        (1.0, inf, -90.0),
        (10.0, 0.0, nan),
        (100.0, 0.01, -170.0),
    ];
    let path = dir.path().join("odd.png");
    response(
        &path,
        "odd",
        &[("a".into(), rows.clone())],
        &Axes::new(true),
    )
    .unwrap();
    png_size(&path);
    response(&path, "odd", &[("a".into(), rows)], &Axes::new(false)).unwrap();
    // A single point and a constant phase.
    response(
        &path,
        "one",
        &[("a".into(), vec![(1.0, 1.0, 0.0)])],
        &Axes::new(true),
    )
    .unwrap();
    measures(&path, "one", "P01", &[(0.5, Some(0.3), None)]).unwrap();
    let huge: Vec<LocusPoint> = cubic_locus([1.0, 2.0].into_iter())
        .into_iter()
        .chain([LocusPoint {
            setting: 3.0,
            eigenvalues: vec![Eigenvalue {
                re: -f64::MAX,
                im: f64::MAX,
                freq_hz: inf,
                damping: 0.7,
            }],
        }])
        .collect();
    locus(&path, "huge", "P01", &huge, &LocusView::default()).unwrap();
    png_size(&path);
}
