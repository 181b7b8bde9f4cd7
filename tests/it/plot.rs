use analog::error::Error;
use analog::output::plot::{write, Overlay};
use analog::trace::{ChannelMeta, Trace};
use std::path::Path;

fn trace(phase: f64, amplitude: f64) -> Trace {
    let channels = vec![
        ChannelMeta {
            name: "x1".into(),
            unit: "ft/s".into(),
            label: Some("payload velocity".into()),
        },
        ChannelMeta {
            name: "x2".into(),
            unit: "ft".into(),
            label: None,
        },
    ];
    let mut t = Trace::new(channels);
    for i in 0..500 {
        let time = i as f64 * 0.02;
        t.time.push(time);
        t.columns[0].push(amplitude * (time + phase).sin());
        t.columns[1].push(amplitude * 20.0 * (time + phase).cos());
    }
    t
}

fn ihdr_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

fn no_stray_files(dir: &Path, expected: usize) {
    assert_eq!(std::fs::read_dir(dir).unwrap().count(), expected);
}

#[test]
fn png_and_svg_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let t = trace(0.0, 1.0);
    let runs = [Overlay {
        legend: "k = 1".into(),
        trace: &t,
    }];

    let png = dir.path().join("fig14.png");
    write(&png, "Figure 14: payload response", &runs).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    let (w, h) = ihdr_size(&bytes);
    assert!((900..=1100).contains(&w), "width {w}");
    // About 220 px per panel plus a title and the time axis.
    assert!((2 * 220..=2 * 220 + 200).contains(&h), "height {h}");
    assert!(bytes.ends_with(b"IEND\xaeB`\x82"), "PNG ends with IEND");

    let svg = dir.path().join("fig14.SVG");
    write(&svg, "Figure 14: payload response", &runs).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    assert!(text.contains(&format!("width=\"{w}\"")));
    assert!(text.contains(&format!("height=\"{h}\"")));
    assert!(text.contains("x1 (ft/s)"));
    assert!(text.contains("x2 (ft)"));
    assert!(text.contains("Figure 14: payload response"));
    assert!(text.contains("time (s)"));
    assert!(text.contains("payload velocity"));
    // A single run has no legend.
    assert!(!text.contains("k = 1"));
    no_stray_files(dir.path(), 2);
}

#[test]
fn overlays_of_two_runs() {
    let dir = tempfile::tempdir().unwrap();
    let a = trace(0.0, 1.0);
    let b = trace(0.5, 0.6);
    let runs = [
        Overlay {
            legend: "P01 = 0.25".into(),
            trace: &a,
        },
        Overlay {
            legend: "P01 = 0.50".into(),
            trace: &b,
        },
    ];
    let svg = dir.path().join("overlay.svg");
    write(&svg, "Overlay", &runs).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("P01 = 0.25") && text.contains("P01 = 0.50"));

    let png = dir.path().join("overlay.png");
    write(&png, "Overlay", &runs).unwrap();
    let (w, h) = ihdr_size(&std::fs::read(&png).unwrap());
    assert!(w > 0 && h > 2 * 220);
}

#[test]
fn other_extensions_are_refused_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let t = trace(0.0, 1.0);
    let runs = [Overlay {
        legend: String::new(),
        trace: &t,
    }];
    for name in ["fig.jpg", "fig", "fig.png.txt"] {
        let path = dir.path().join(name);
        match write(&path, "t", &runs) {
            Err(Error::Input(msg)) => {
                assert!(msg.contains(".png") && msg.contains(".svg"), "{msg}")
            }
            other => panic!("{name}: expected Error::Input, got {other:?}"),
        }
        assert!(!path.exists());
    }
    no_stray_files(dir.path(), 0);
}

#[test]
fn empty_and_odd_traces_are_errors_or_drawn_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");

    let empty = Trace::new(trace(0.0, 1.0).channels);
    let r = write(
        &path,
        "t",
        &[Overlay {
            legend: String::new(),
            trace: &empty,
        }],
    );
    assert!(matches!(r, Err(Error::Input(_))), "{r:?}");

    let no_channels = Trace {
        time: vec![0.0, 1.0],
        ..Trace::default()
    };
    let r = write(
        &path,
        "t",
        &[Overlay {
            legend: String::new(),
            trace: &no_channels,
        }],
    );
    assert!(matches!(r, Err(Error::Input(_))), "{r:?}");

    assert!(matches!(write(&path, "t", &[]), Err(Error::Input(_))));
    assert!(!path.exists());

    // Non-finite values, a constant channel and a single sample are drawn.
    let mut odd = trace(0.0, 1.0);
    odd.columns[0][10] = f64::NAN;
    odd.columns[0][11] = f64::INFINITY;
    odd.columns[0][300] = f64::NEG_INFINITY;
    odd.columns[1].iter_mut().for_each(|v| *v = 3.0);
    write(
        &path,
        "odd",
        &[Overlay {
            legend: String::new(),
            trace: &odd,
        }],
    )
    .unwrap();
    let mut one = trace(0.0, 1.0);
    one.time.truncate(1);
    one.columns.iter_mut().for_each(|c| c.truncate(1));
    let svg = dir.path().join("one.svg");
    write(
        &svg,
        "one",
        &[Overlay {
            legend: String::new(),
            trace: &one,
        }],
    )
    .unwrap();
    let all_nan = Trace {
        channels: one.channels.clone(),
        time: vec![0.0, 1.0],
        columns: vec![vec![f64::NAN; 2], vec![f64::NAN; 2]],
        ..Trace::default()
    };
    write(
        &svg,
        "nan",
        &[Overlay {
            legend: String::new(),
            trace: &all_nan,
        }],
    )
    .unwrap();

    // A second run that lacks a channel of the first cannot be overlaid.
    let mut short = trace(0.0, 1.0);
    short.channels.pop();
    short.columns.pop();
    let full = trace(0.0, 1.0);
    let r = write(
        &dir.path().join("mix.svg"),
        "t",
        &[
            Overlay {
                legend: "a".into(),
                trace: &full,
            },
            Overlay {
                legend: "b".into(),
                trace: &short,
            },
        ],
    );
    assert!(matches!(r, Err(Error::Input(_))), "{r:?}");
}
