//! `analog diagram`: every id drawn, deterministic, well-formed SVG, symbols apart, every cord
//! orthogonal from an output port to an input port through no symbol and over no other net,
//! a small golden SVG (compared number by number with a tolerance, never rewritten), and the
//! command's formats and errors through the real binary.

use crate::common::{analog, code, stderr, stdout};
use analog::compiler::{compile, Compiled};
use analog::diagram::{self, Options};
use analog::elements::Signal;
use analog::source::SourceFile;
use std::collections::BTreeSet;
use std::path::Path;

const PATCHES: [&str; 7] = [
    "patches/fig12.patch",
    "patches/fig13.patch",
    "patches/fig17.patch",
    "patches/mode1.patch",
    "patches/examples/bouncing_ball.patch",
    "patches/examples/vanderpol.patch",
    "tests/patches/diagram-parts.patch",
];

fn compiled(path: &str) -> Compiled {
    let file =
        SourceFile::load(Path::new(env!("CARGO_MANIFEST_DIR")).join(path).as_path()).unwrap();
    compile(&file).unwrap_or_else(|e| panic!("{path}: {e}"))
}

type Pt = (i32, i32);

#[derive(Debug)]
struct Symbol {
    id: String,
    class: String,
    bbox: (i32, i32, i32, i32),
    ports: Vec<(i32, i32)>,
    texts: Vec<String>,
}

#[derive(Debug)]
struct Wire {
    from: String,
    to: String,
    pts: Vec<(i32, i32)>,
}

fn pts(s: &str) -> Vec<(i32, i32)> {
    s.split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').expect("x,y");
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// Parses the SVG (failing on malformed XML) into its symbols and wires, and checks that
/// everything drawn lies inside the canvas.
fn parse(svg: &str) -> (Vec<Symbol>, Vec<Wire>) {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    let w: i32 = root.attribute("width").unwrap().parse().unwrap();
    let h: i32 = root.attribute("height").unwrap().parse().unwrap();
    assert_eq!(
        root.attribute("viewBox"),
        Some(format!("0 0 {w} {h}").as_str())
    );
    let mut symbols = Vec::new();
    let mut wires = Vec::new();
    for n in root.descendants().filter(|n| n.is_element()) {
        for a in ["points"] {
            if let Some(p) = n.attribute(a) {
                for (x, y) in pts(p) {
                    assert!(
                        (0..=w).contains(&x) && (0..=h).contains(&y),
                        "({x}, {y}) outside {w}×{h}"
                    );
                }
            }
        }
        if let Some(id) = n.attribute("data-id") {
            let b: Vec<i32> = n
                .attribute("data-bbox")
                .unwrap()
                .split(' ')
                .map(|v| v.parse().unwrap())
                .collect();
            let texts = n
                .descendants()
                .filter(|t| t.tag_name().name() == "text")
                .filter_map(|t| t.text())
                .map(str::to_string)
                .collect();
            symbols.push(Symbol {
                id: id.to_string(),
                class: n.attribute("class").unwrap().to_string(),
                bbox: (b[0], b[1], b[2], b[3]),
                ports: pts(n.attribute("data-ports").unwrap()),
                texts,
            });
        }
        if n.attribute("class") == Some("wire") {
            wires.push(Wire {
                from: n.attribute("data-from").unwrap().to_string(),
                to: n.attribute("data-to").unwrap().to_string(),
                pts: pts(n.attribute("points").unwrap()),
            });
        }
    }
    (symbols, wires)
}

/// The ids a diagram must show: every element of the compiled graph and every channel.
fn ids(c: &Compiled) -> Vec<String> {
    let g = &c.graph;
    g.elements
        .iter()
        .map(|e| e.id.clone())
        .chain(g.channels.iter().map(|c| c.name.clone()))
        .collect()
}

#[test]
fn every_amplifier_pot_source_and_channel_is_drawn_with_its_id() {
    for path in PATCHES {
        let c = compiled(path);
        let (symbols, _) = parse(&diagram::svg(&c, Options { expand: true }));
        for id in ids(&c) {
            let s = symbols
                .iter()
                .find(|s| s.id == id)
                .unwrap_or_else(|| panic!("{path}: no symbol {id}"));
            assert!(
                s.texts.iter().any(|t| t == &id),
                "{path}: {id} is not written in its symbol: {:?}",
                s.texts
            );
            // Every kind has its own mark: none is drawn as an unknown box.
            assert!(
                !s.texts.iter().any(|t| t == "?"),
                "{path}: {id} has no symbol of its own"
            );
        }
        // Collapsed, an instance's panel ids are written in its box.
        let (symbols, _) = parse(&diagram::svg(&c, Options::default()));
        let text: String = symbols
            .iter()
            .flat_map(|s| s.texts.iter().map(|t| format!("{t} ")))
            .collect();
        for id in ids(&c) {
            assert!(
                text.split([' ', ':']).any(|w| w == id),
                "{path}: {id} missing when collapsed"
            );
        }
    }
}

#[test]
fn each_pot_shows_its_setting_and_each_input_its_gain() {
    let c = compiled("patches/fig13.patch");
    let (symbols, _) = parse(&diagram::svg(&c, Options::default()));
    let q15 = symbols.iter().find(|s| s.id == "Q15").unwrap();
    assert!(q15.class.contains("pot"));
    assert!(q15.texts.contains(&"0.0231".to_string()), "{:?}", q15.texts);
    // A06 <- A22*10, A22*10, A08*10, S01*10, A16*10, A16*10, Q06*10: seven inputs of gain 10.
    let a06 = symbols.iter().find(|s| s.id == "A06").unwrap();
    assert!(a06.class.contains("integrator"));
    assert_eq!(a06.texts.iter().filter(|t| *t == "10").count(), 7);
    assert!(a06.texts.contains(&"IC 0".to_string()));
    // A22 <- Q22*10, Q23, Q09.
    let a22 = symbols.iter().find(|s| s.id == "A22").unwrap();
    assert_eq!(a22.texts.iter().filter(|t| *t == "1").count(), 2);
    assert_eq!(a22.texts.iter().filter(|t| *t == "10").count(), 1);
    // The recorder terminal names its scale and unit: `record y_in ... scale=0.4 unit=in`.
    let y = symbols.iter().find(|s| s.id == "y_in").unwrap();
    assert!(
        y.texts.contains(&"0.4 in per V".to_string()),
        "{:?}",
        y.texts
    );
}

#[test]
fn the_same_patch_gives_the_same_bytes() {
    for path in PATCHES {
        let a = diagram::svg(&compiled(path), Options::default());
        let b = diagram::svg(&compiled(path), Options::default());
        assert_eq!(a, b, "{path}");
        let a = diagram::dot(&compiled(path), Options { expand: true });
        assert_eq!(
            a,
            diagram::dot(&compiled(path), Options { expand: true }),
            "{path}"
        );
    }
    let one = analog(&["diagram", "patches/fig17.patch"]);
    let two = analog(&["diagram", "patches/fig17.patch"]);
    assert_eq!(code(&one), 0, "{}", stderr(&one));
    assert_eq!(one.stdout, two.stdout);
    let png1 = analog(&["diagram", "patches/fig17.patch", "--format", "png"]);
    let png2 = analog(&["diagram", "patches/fig17.patch", "--format", "png"]);
    assert_eq!(png1.stdout, png2.stdout);
}

fn overlap(a: (i32, i32, i32, i32), b: (i32, i32, i32, i32)) -> bool {
    a.0 < b.0 + b.2 && b.0 < a.0 + a.2 && a.1 < b.1 + b.3 && b.1 < a.1 + a.3
}

/// Whether the segment p–q (horizontal or vertical) enters the inside of box b.
fn enters(p: (i32, i32), q: (i32, i32), b: (i32, i32, i32, i32)) -> bool {
    let (x0, x1) = (p.0.min(q.0), p.0.max(q.0));
    let (y0, y1) = (p.1.min(q.1), p.1.max(q.1));
    let inside_x = |x: i32| x > b.0 && x < b.0 + b.2;
    let inside_y = |y: i32| y > b.1 && y < b.1 + b.3;
    if y0 == y1 {
        inside_y(y0) && x0 < b.0 + b.2 && x1 > b.0
    } else {
        inside_x(x0) && y0 < b.1 + b.3 && y1 > b.1
    }
}

#[test]
fn symbols_never_overlap_and_cords_join_ports_through_channels_only() {
    for path in PATCHES {
        for expand in [false, true] {
            check_geometry(path, &diagram::svg(&compiled(path), Options { expand }));
        }
    }
}

/// No two symbols overlap; every port lies on its symbol's box; every cord is orthogonal,
/// starts on an output port and ends on an input port, enters no symbol, and runs on top
/// of no cord of another output.
fn check_geometry(path: &str, svg: &str) {
    let (symbols, wires) = parse(svg);
    for (i, a) in symbols.iter().enumerate() {
        for b in &symbols[..i] {
            assert!(
                !overlap(a.bbox, b.bbox),
                "{path}: {} and {} overlap",
                a.id,
                b.id
            );
        }
        for &(x, y) in &a.ports {
            let (bx, by, bw, bh) = a.bbox;
            assert!(
                (x == bx || x == bx + bw) && y > by && y < by + bh,
                "{path}: port of {} off its box",
                a.id
            );
        }
    }
    let by_id = |s: &str| {
        let id = s.split('.').next().unwrap();
        // A port is named `ID.k` (an input), `ID.OUT` or `ID` (an output).
        symbols
            .iter()
            .find(|x| x.id == s || x.id == id)
            .unwrap_or_else(|| panic!("{path}: no symbol for {s}"))
    };
    for w in &wires {
        assert!(w.pts.len() >= 2);
        let (first, last) = (w.pts[0], *w.pts.last().unwrap());
        let from = by_id(&w.from);
        let to = by_id(&w.to);
        assert!(
            from.ports.contains(&first) && first.0 == from.bbox.0 + from.bbox.2,
            "{path}: {} -> {} starts off an output port",
            w.from,
            w.to
        );
        assert!(
            to.ports.contains(&last) && last.0 == to.bbox.0,
            "{path}: {} -> {} ends off an input port",
            w.from,
            w.to
        );
        for s in w.pts.windows(2) {
            assert!(
                s[0].0 == s[1].0 || s[0].1 == s[1].1,
                "{path}: {} -> {} is not orthogonal",
                w.from,
                w.to
            );
            for sym in &symbols {
                assert!(
                    !enters(s[0], s[1], sym.bbox),
                    "{path}: {} -> {} passes through {}",
                    w.from,
                    w.to,
                    sym.id
                );
            }
        }
    }
    // Cords of different outputs never run on top of each other.
    let segs: Vec<(&str, Pt, Pt)> = wires
        .iter()
        .flat_map(|w| w.pts.windows(2).map(move |s| (w.from.as_str(), s[0], s[1])))
        .collect();
    for (i, a) in segs.iter().enumerate() {
        for b in &segs[..i] {
            if a.0 == b.0 {
                continue;
            }
            let shared = if a.1 .1 == a.2 .1 && b.1 .1 == b.2 .1 && a.1 .1 == b.1 .1 {
                a.1 .0.min(a.2 .0).max(b.1 .0.min(b.2 .0))
                    < a.1 .0.max(a.2 .0).min(b.1 .0.max(b.2 .0))
            } else if a.1 .0 == a.2 .0 && b.1 .0 == b.2 .0 && a.1 .0 == b.1 .0 {
                a.1 .1.min(a.2 .1).max(b.1 .1.min(b.2 .1))
                    < a.1 .1.max(a.2 .1).min(b.1 .1.max(b.2 .1))
            } else {
                false
            };
            assert!(
                !shared,
                "{path}: cords from {} and {} overlap: {:?} {:?}",
                a.0, b.0, a, b
            );
        }
    }
}

#[test]
fn every_patch_cord_is_drawn_once() {
    // The cords the graph has (inputs, control lines, channels), counted independently.
    for path in PATCHES {
        let c = compiled(path);
        let g = &c.graph;
        let expected = g
            .elements
            .iter()
            .map(|e| e.inputs.len() + usize::from(e.data.control.is_some()))
            .sum::<usize>()
            + g.channels.len();
        let (_, wires) = parse(&diagram::svg(&c, Options { expand: true }));
        assert_eq!(wires.len(), expected, "{path}");
        let refs = g
            .elements
            .iter()
            .flat_map(|e| &e.inputs)
            .filter(|w| matches!(w.from, Signal::Reference(_)))
            .count();
        let (symbols, _) = parse(&diagram::svg(&c, Options { expand: true }));
        assert_eq!(
            symbols
                .iter()
                .filter(|s| s.class.contains("reference"))
                .count(),
            refs,
            "{path}"
        );
    }
}

#[test]
fn a_subcircuit_instance_is_one_box_with_its_ports_unless_expanded() {
    let c = compiled("tests/patches/diagram-parts.patch");
    let (symbols, wires) = parse(&diagram::svg(&c, Options::default()));
    let l1 = symbols
        .iter()
        .find(|s| s.id == "L1")
        .expect("the instance's box");
    assert!(l1.class.contains("instance"));
    assert!(l1.texts.contains(&"L1: lag".to_string()), "{:?}", l1.texts);
    assert!(!symbols.iter().any(|s| s.id == "A30" || s.id == "Q30"));
    // lag L1 <- A09: one input (into its pot Q30), its output A30 to the recorder y.
    assert!(wires.iter().any(|w| w.from == "A09" && w.to == "L1.1"));
    assert!(wires.iter().any(|w| w.from == "L1.A30" && w.to == "y.1"));
    assert_eq!(wires.iter().filter(|w| w.to.starts_with("L1.")).count(), 1);
    let svg = diagram::svg(&c, Options { expand: true });
    let (symbols, wires) = parse(&svg);
    for id in ["A30", "Q30", "Q31"] {
        assert!(
            symbols.iter().any(|s| s.id == id),
            "{id} drawn when expanded"
        );
    }
    assert!(!symbols.iter().any(|s| s.id == "L1"));
    assert!(wires.iter().any(|w| w.from == "A09" && w.to == "Q30.1"));
    assert!(
        svg.contains(">L1 (lag)</text>"),
        "the instance's group is named"
    );
}

#[test]
fn section_comments_name_the_groups() {
    let svg = diagram::svg(&compiled("patches/fig13.patch"), Options::default());
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let frames = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("group"))
        .count();
    assert_eq!(
        frames, 5,
        "input, payload, lead network, actuator, a_s (the recorder section holds no symbol)"
    );
    for name in [
        "input",
        "payload",
        "lead network (mode II controller), eq. 12b",
        "actuator",
    ] {
        assert!(svg.contains(&format!(">{name}</text>")), "{name}");
    }
}

#[test]
fn signal_flows_left_to_right_and_feedback_runs_above_or_below_the_row() {
    let text = "integrator A01 ic=10 <- Q01\ninverter A02 <- A01\ninverter A03 <- A02\n\
                inverter A04 <- A03\npot Q01 0.5 <- A04\nrecord x <- A04 scale=1 unit=V\n";
    let c = compile(&SourceFile::new("loop.patch", text)).unwrap();
    let (symbols, wires) = parse(&diagram::svg(&c, Options::default()));
    let at = |id: &str| symbols.iter().find(|s| s.id == id).unwrap().bbox;
    let chain = ["A01", "A02", "A03", "A04", "Q01"];
    for w in chain.windows(2) {
        assert!(
            at(w[0]).0 + at(w[0]).2 <= at(w[1]).0,
            "{} is left of {}",
            w[0],
            w[1]
        );
    }
    // The loop closes from Q01 back to A01 along a run clear of the row's symbols.
    let back = wires
        .iter()
        .find(|w| w.from == "Q01" && w.to == "A01.1")
        .unwrap();
    let top = chain.iter().map(|id| at(id).1).min().unwrap();
    let bottom = chain.iter().map(|id| at(id).1 + at(id).3).max().unwrap();
    let run = back
        .pts
        .windows(2)
        .find(|s| s[0].1 == s[1].1 && s[1].0 < s[0].0)
        .expect("a leftward run");
    assert!(
        run[0].1 < top || run[0].1 > bottom,
        "{run:?} within {top}..{bottom}"
    );
    assert!(run[1].0 < at("A01").0, "it runs back past A01");
}

#[test]
fn the_dot_graph_declares_every_node_it_joins_and_shows_every_id() {
    for path in PATCHES {
        let c = compiled(path);
        let dot = diagram::dot(&c, Options { expand: true });
        assert!(dot.starts_with("digraph patch {\n  rankdir=LR;"));
        assert_eq!(
            dot.matches('{').count(),
            dot.matches('}').count(),
            "{path}: braces balance"
        );
        let declared: BTreeSet<&str> = dot
            .lines()
            .filter_map(|l| l.trim().split_once(" [label="))
            .map(|(n, _)| n)
            .collect();
        let mut edges = 0;
        for l in dot.lines().filter(|l| l.contains(" -> ")) {
            let (a, rest) = l.trim().split_once(" -> ").unwrap();
            let b = rest.split([' ', ';']).next().unwrap();
            assert!(declared.contains(a) && declared.contains(b), "{path}: {l}");
            edges += 1;
        }
        let g = &c.graph;
        let cords = g
            .elements
            .iter()
            .map(|e| e.inputs.len() + usize::from(e.data.control.is_some()))
            .sum::<usize>()
            + g.channels.len();
        assert_eq!(edges, cords, "{path}");
        for id in ids(&c) {
            assert!(dot.contains(&format!("label=\"{id}")), "{path}: {id}");
        }
    }
}

#[test]
fn a_long_chain_is_folded_into_bands_of_sixteen_columns() {
    let mut text = String::from("pot P0 0.5 <- +REF\n");
    for i in 1..=40 {
        let prev = if i == 1 {
            "P0".to_string()
        } else {
            format!("A{}", i - 1)
        };
        text += &format!("integrator A{i} <- {prev}, Q{i}\npot Q{i} 0.5 <- A{i}\n");
    }
    let c = compile(&SourceFile::new("chain.patch", text)).unwrap();
    let svg = diagram::svg(&c, Options::default());
    check_geometry("chain", &svg);
    let (symbols, _) = parse(&svg);
    let columns: BTreeSet<i32> = symbols.iter().map(|s| s.bbox.0).collect();
    assert!(columns.len() <= 16, "{} columns", columns.len());
    // P0 and 40 integrator–pot stages span over 40 columns: three folds, one under the other.
    let at = |id: &str| symbols.iter().find(|s| s.id == id).unwrap().bbox;
    assert!(at("A20").1 > at("A10").1 + at("A10").3);
    assert!(at("A35").1 > at("A20").1 + at("A20").3);
}

/// Splits text into numbers and the text between them.
fn tokens(s: &str) -> Vec<Result<f64, String>> {
    let mut out = Vec::new();
    let mut rest = s;
    while !rest.is_empty() {
        let start = rest
            .find(|c: char| c.is_ascii_digit() || c == '-')
            .unwrap_or(rest.len());
        if start > 0 {
            out.push(Err(rest[..start].to_string()));
        }
        rest = &rest[start..];
        let len = rest
            .char_indices()
            .take_while(|&(i, c)| c.is_ascii_digit() || c == '.' || (i == 0 && c == '-'))
            .count();
        if len == 0 {
            break;
        }
        match rest[..len].parse::<f64>() {
            Ok(v) => out.push(Ok(v)),
            Err(_) => out.push(Err(rest[..len].to_string())),
        }
        rest = &rest[len..];
    }
    out
}

#[test]
fn the_oscillator_matches_its_golden_svg_within_a_pixel() {
    // tests/golden/oscillator-diagram.svg was checked by eye against the 231R symbols when it
    // was made; the test only reads it.
    let golden = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/oscillator-diagram.svg"),
    )
    .unwrap();
    let svg = diagram::svg(
        &compiled("patches/examples/oscillator.patch"),
        Options::default(),
    );
    let (a, b) = (tokens(&golden), tokens(&svg));
    assert_eq!(
        a.len(),
        b.len(),
        "the golden diagram and this one differ in structure"
    );
    for (x, y) in a.iter().zip(&b) {
        match (x, y) {
            (Ok(x), Ok(y)) => assert!((x - y).abs() <= 1.0, "{x} vs {y}"),
            (Err(x), Err(y)) => assert_eq!(x, y),
            _ => panic!("{x:?} vs {y:?}"),
        }
    }
}

/// `n` oscillators of five elements and two channels each, each in its own section.
fn bank(n: usize) -> String {
    let mut s = String::from("title \"bank\"\n");
    for k in 0..n {
        let (a, q) = (3 * k + 1, 2 * k + 1);
        s.push_str(&format!(
            "# --- oscillator {k} ---\nintegrator A{a} ic=80 <- Q{q}*10\nintegrator A{} <- Q{}*10\ninverter A{} <- A{a}\npot Q{q} 0.6283 <- A{}\npot Q{} 0.6283 <- A{}\nrecord x{k} <- A{a} scale=0.01 unit=m\n",
            a + 1, q + 1, a + 2, a + 1, q + 1, a + 2
        ));
    }
    s
}

#[test]
fn a_thousand_element_patch_is_drawn_whole() {
    let c = compile(&SourceFile::new("bank.patch", bank(200))).unwrap();
    assert_eq!(c.graph.elements.len(), 1000);
    let (symbols, wires) = parse(&diagram::svg(&c, Options::default()));
    assert_eq!(symbols.len(), 1000 + 200);
    assert_eq!(wires.len(), 1000 + 200);
    let ids: BTreeSet<&str> = symbols.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(ids.len(), symbols.len(), "ids are unique");
    check_geometry("bank", &diagram::svg(&c, Options::default()));
}

#[test]
fn the_command_writes_svg_png_and_dot() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("f.svg");
    let png = dir.path().join("f.png");
    let dot = dir.path().join("f.dot");
    for (p, magic) in [
        (&svg, &b"<svg"[..]),
        (&png, &b"\x89PNG"[..]),
        (&dot, &b"digraph"[..]),
    ] {
        let o = analog(&["diagram", "patches/fig12.patch", "-o", p.to_str().unwrap()]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        assert_eq!(stderr(&o), "");
        assert!(
            std::fs::read(p).unwrap().starts_with(magic),
            "{}",
            p.display()
        );
    }
    // The PNG is the SVG's size.
    let bytes = std::fs::read(&png).unwrap();
    let (w, h) = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains(&format!("width=\"{w}\" height=\"{h}\"")),
        "{w}×{h}"
    );
    let o = analog(&[
        "diagram",
        "patches/fig12.patch",
        "--format",
        "dot",
        "--pot",
        "Q15=0.231",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("digraph patch {") && out.trim_end().ends_with('}'));
    assert!(out.contains("0.2310"), "the --pot setting is shown");
    let o = analog(&["diagram", "patches/fig12.patch", "--pot", "Q15=0.231"]);
    assert!(stdout(&o).contains(">0.2310</text>"));
}

#[test]
fn bad_formats_and_outputs_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let jpg = dir.path().join("f.jpg");
    let o = analog(&[
        "diagram",
        "patches/fig12.patch",
        "-o",
        jpg.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        format!("error: -o {}: the diagram format comes from the extension: .svg, .png or .dot (or give --format)\n", jpg.display())
    );
    assert!(!jpg.exists());
    let svg = dir.path().join("f.svg");
    let o = analog(&[
        "diagram",
        "patches/fig12.patch",
        "-o",
        svg.to_str().unwrap(),
        "--format",
        "png",
    ]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        format!("error: -o {}: the extension says svg but --format is png; give the file the format's extension\n", svg.display())
    );
    let o = analog(&[
        "diagram",
        "patches/fig12.patch",
        "-o",
        "patches/fig12.patch",
        "--format",
        "svg",
    ]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("refusing to overwrite the input patch"),
        "{}",
        stderr(&o)
    );
    // A read-only output is left alone unless --force (then it keeps its mode).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.path().join("ro.svg");
        std::fs::write(&ro, "old").unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).unwrap();
        let o = analog(&["diagram", "patches/fig12.patch", "-o", ro.to_str().unwrap()]);
        assert_eq!(code(&o), 4, "{}", stderr(&o));
        assert_eq!(std::fs::read_to_string(&ro).unwrap(), "old");
        let o = analog(&[
            "diagram",
            "patches/fig12.patch",
            "-o",
            ro.to_str().unwrap(),
            "--force",
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        assert!(std::fs::read_to_string(&ro).unwrap().starts_with("<svg"));
        let mode = std::fs::metadata(&ro).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o444);
    }
    let o = analog(&["diagram", "patches/fig12.patch", "--pot", "Q99=0.5"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).starts_with("error: --pot: this patch has no pot `Q99`"),
        "{}",
        stderr(&o)
    );
}

mod generated {
    use super::*;
    use proptest::prelude::*;

    /// A random patch: integrators, summers, inverters and pots wired at random (loops,
    /// self-loops and ±REF included), in random sections, with a few recorder channels.
    fn patch() -> impl Strategy<Value = String> {
        let element = (
            0..4u8,
            prop::collection::vec(0..40usize, 1..5),
            any::<bool>(),
        );
        (
            prop::collection::vec(element, 2..30),
            prop::collection::vec(0..40usize, 0..4),
        )
            .prop_map(|(elements, records)| {
                let n = elements.len();
                let id = |k: usize| {
                    if k.is_multiple_of(n) && k >= n {
                        "+REF".to_string()
                    } else {
                        match elements[k % n].0 {
                            3 => format!("Q{:02}", k % n + 1),
                            _ => format!("A{:02}", k % n + 1),
                        }
                    }
                };
                let mut s = String::new();
                for (i, (kind, inputs, section)) in elements.iter().enumerate() {
                    if *section {
                        s += &format!("# --- part {} ---\n", i / 3);
                    }
                    let name = id(i);
                    let one = id(inputs[0]);
                    let all: Vec<String> = inputs.iter().map(|&k| id(k)).collect();
                    s += &match kind {
                        0 => format!("integrator {name} <- {}\n", all.join(", ")),
                        1 => format!("summer {name} <- {}\n", all.join(", ")),
                        2 => format!("inverter {name} <- {one}\n"),
                        _ => format!("pot {name} 0.5 <- {one}\n"),
                    };
                }
                for (k, &r) in records.iter().enumerate() {
                    s += &format!("record r{k} <- {} scale=1 unit=V\n", id(r % n));
                }
                s
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

        /// Every patch that compiles is drawn with every id, its symbols apart and its cords
        /// in the channels, from output ports to input ports, never along another output's.
        #[test]
        fn random_patches_are_drawn_cleanly(text in patch()) {
            let Ok(c) = compile(&SourceFile::new("gen.patch", text.as_str())) else {
                return Ok(()); // an unsolvable algebraic loop
            };
            for expand in [false, true] {
                let svg = diagram::svg(&c, Options { expand });
                check_geometry(&text, &svg);
                let (symbols, _) = parse(&svg);
                for id in ids(&c) {
                    prop_assert!(symbols.iter().any(|s| s.id == id), "{id} missing in\n{text}");
                }
            }
        }
    }
}
