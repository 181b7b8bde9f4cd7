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

/// Figure 13 at loop gain `q15`, recorded into strips with their lamps: (strips, run).
fn fig13_lamps(
    q15: f64,
) -> (
    analog::output::plot::Strips,
    analog::simulate::Run<()>,
    Vec<String>,
) {
    use analog::output::plot::Strips;
    use analog::setup::{PotRange, Request, Setup};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("patches/fig13.patch");
    let file = analog::SourceFile::load(&path).unwrap();
    let mut c = analog::compile(&file).unwrap();
    let request = Request {
        pots: vec![("Q15".into(), q15)],
        ..Request::default()
    };
    let setup = Setup::new(&c, &request, PotRange::Machine).unwrap();
    let channels = analog::simulate::channel_meta(&c);
    let mut strips = Strips::new(&channels).with_lamps(&c.amplifiers);
    let run = analog::simulate::record(&mut c, &setup, &mut strips, &mut analog::solver::Discard)
        .unwrap();
    (strips, run, c.amplifiers.clone())
}

#[test]
fn the_lamp_strip_begins_where_the_lamps_first_lit() {
    let (strips, run, ids) = fig13_lamps(0.5);
    let interval = run.config.dt * run.config.every as f64;
    assert_eq!(interval, 1e-3);
    // The lamps the solver lit (it watches every step), in amplifier order.
    let lit: Vec<(&str, analog::solver::AmpStats)> = ids
        .iter()
        .zip(&run.report.amps)
        .filter(|(_, a)| a.overloaded())
        .map(|(id, a)| (id.as_str(), *a))
        .collect();
    let shown = strips.overloads();
    assert_eq!(lit.len(), 5);
    assert_eq!(
        shown.iter().map(|s| s.0).collect::<Vec<_>>(),
        lit.iter().map(|l| l.0).collect::<Vec<_>>()
    );
    for ((id, spans), (_, amp)) in shown.iter().zip(&lit) {
        // The first recorded row beyond the reference is the first on the recording grid at
        // or after the step that lit the lamp.
        let first = amp.first_over.unwrap();
        let start = spans[0].0;
        assert!(
            start >= first - 1e-12 && start - first < interval + 1e-12,
            "{id}: strip from {start} s, lamp at {first} s"
        );
        // The stretches hold the time over to within a recording interval at each end.
        let held: f64 = spans.iter().map(|(a, b)| b - a).sum();
        let slack = 2.0 * interval * spans.len() as f64;
        assert!(
            (held - amp.time_over).abs() <= slack,
            "{id}: {held} s in {} stretches, {} s over",
            spans.len(),
            amp.time_over
        );
    }
}

#[test]
fn no_lamp_strip_when_nothing_overloads() {
    let (strips, run, _) = fig13_lamps(0.0231);
    assert!(run.report.amps.iter().all(|a| !a.overloaded()));
    assert!(strips.overloads().is_empty());
}

#[test]
fn analog_run_marks_the_overloads_and_the_halt_on_its_strip_chart() {
    use crate::common::{analog, code, stderr};
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let fig13 = concat!(env!("CARGO_MANIFEST_DIR"), "/patches/fig13.patch");
    let svg = |q: &str, extra: &[&str], name: &str| {
        let mut a = vec!["run", fig13, "--pot", q, "-q", "--plot"];
        let plot = d(name);
        a.push(&plot);
        a.extend(extra);
        let o = analog(&a);
        (
            code(&o),
            stderr(&o),
            std::fs::read_to_string(&plot).unwrap(),
        )
    };
    // The amplifier IDs of the legend's "<ID> overload" entries, in order.
    let legend = |text: &str| -> Vec<String> {
        let texts = text.split("<text").skip(1).filter_map(|t| {
            let body = t.split_once('>')?.1;
            Some(body[..body.find("</text>")?].trim().to_string())
        });
        let ids = texts.filter_map(|t| t.strip_suffix(" overload").map(str::to_string));
        ids.collect()
    };
    let (c, _, text) = svg("Q15=0.5", &[], "over.svg");
    assert_eq!(c, 0);
    assert_eq!(legend(&text), ["A19", "A14", "A17", "A15", "A13"]);
    let (c, _, text) = svg("Q15=0.0231", &[], "calm.svg");
    assert_eq!(c, 0);
    assert!(!text.contains("overload"));
    // The lamps read the amplifiers without changing the run: the CSV is the same bytes.
    let csv = |plot: bool, name: &str| {
        let out = d(name);
        let mut a = vec!["run", fig13, "--pot", "Q15=0.5", "-q", "--csv", &out];
        let p = d("x.svg");
        if plot {
            a.extend(["--plot", &p]);
        }
        assert_eq!(code(&analog(&a)), 0);
        std::fs::read(&out).unwrap()
    };
    assert!(csv(true, "a.csv") == csv(false, "b.csv"));
    // A halted run is marked where it stopped, with the lamp that stopped it.
    let (c, err, text) = svg("Q15=0.5", &["--overload", "halt"], "halt.svg");
    assert_eq!(c, 3, "{err}");
    assert_eq!(legend(&text), ["A19"]);
    assert!(text.contains("halted at t = "), "{err}");
}
