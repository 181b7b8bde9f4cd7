//! Parameters and expressions: precedence against Rust's own arithmetic, every error with
//! its line:col, the thesis patches' computed settings against the literals they replaced,
//! `--param` (one value, overlays, errors) and fig17's natural frequencies against √(K/M).

use crate::common::{analog, code, stderr, stdout, write};
use analog::compiler::{compile, compile_with, Compiled, Options};
use analog::diagnostic::render;
use analog::error::Error;
use analog::source::SourceFile;

fn build_with(src: &str, params: &[(&str, f64)]) -> Result<Compiled, Error> {
    // Every digit: these tests are about the arithmetic (tests/it/pots_rounding.rs rounds).
    let opts = Options {
        params: params.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        exact_pots: true,
        ..Options::default()
    };
    compile_with(&SourceFile::new("t.patch", src), &opts)
}

fn build(src: &str) -> Compiled {
    build_with(src, &[]).unwrap_or_else(|e| match e {
        Error::Patch {
            diagnostics, files, ..
        } => panic!("{}", render(&files, &diagnostics, false)),
        e => panic!("{e}"),
    })
}

fn setting(c: &Compiled, id: &str) -> f64 {
    c.pot(id).unwrap_or_else(|| panic!("no pot {id}")).setting
}

fn element(c: &Compiled, id: &str) -> Vec<f64> {
    c.graph
        .elements
        .iter()
        .find(|e| e.id == id)
        .unwrap_or_else(|| panic!("no element {id}"))
        .params
        .clone()
}

/// Every error of `src` as `line:col code: message`.
fn errors(src: &str) -> Vec<String> {
    match build_with(src, &[]) {
        Ok(_) => panic!("{src:?} compiled"),
        Err(Error::Patch {
            diagnostics, files, ..
        }) => diagnostics
            .iter()
            .filter(|d| d.is_error())
            .map(|d| {
                let (l, c) = files.line_col(d.span);
                format!("{l}:{c} {}: {}", d.code, d.message)
            })
            .collect(),
        Err(e) => panic!("{e}"),
    }
}

const PLANT: &str = "integrator A01 \"x\" ic=0 <- Q01\nrecord x <- A01\n";

#[test]
fn precedence_follows_the_usual_rules() {
    let src = format!(
        "param A = 2\nparam B = 1 + 2*3^2 \"nineteen\"\nparam C = -2^2\nparam D = 2^3^2\n\
         param E = 8/4/2 - 1\nparam F = (A + 1) * (A - 1)\nparam H = max(A, 3, -B) + min(A, B) + abs(-A)\n\
         param I = sqrt(16) + exp(0) + ln(1) + log10(1000) + sin(0) + cos(0)\n\
         pot Q01 (B - 3*A)/100 <- A01\npot Q02 -C/8 <- A01\npot Q03 D/1000 <- A01\n\
         pot Q04 F/A/10 <- A01\npot Q05 H/10 <- A01\npot Q06 I/10 <- A01\npot Q07 pi/4 <- A01\n\
         pot Q08 E <- A01\n{PLANT}"
    );
    let c = build(&src);
    let (a, b) = (2.0_f64, 1.0 + 2.0 * 9.0);
    assert_eq!(setting(&c, "Q01"), (b - 3.0 * a) / 100.0);
    assert_eq!(setting(&c, "Q02"), 4.0 / 8.0); // -2^2 is −(2²)
    assert_eq!(setting(&c, "Q03"), 512.0 / 1000.0); // 2^3^2 is 2^(3²)
    assert_eq!(setting(&c, "Q04"), 3.0 / 2.0 / 10.0);
    assert_eq!(setting(&c, "Q05"), (3.0 + 2.0 + 2.0) / 10.0);
    assert_eq!(
        setting(&c, "Q06"),
        (4.0 + 1.0 + 0.0 + 3.0 + 0.0 + 1.0) / 10.0
    );
    assert_eq!(setting(&c, "Q07"), std::f64::consts::PI / 4.0);
    assert_eq!(setting(&c, "Q08"), 0.0); // 8/4/2 is (8/4)/2
    assert_eq!(c.params.len(), 8);
    assert_eq!(c.params[1].name, "B");
    assert_eq!(c.params[1].value, 19.0);
    assert_eq!(c.params[1].meaning.as_deref(), Some("nineteen"));
}

#[test]
fn expressions_work_in_every_kind_of_value() {
    // ICs, source levels and times, a sine's frequency, a table's breakpoints, a record
    // scale (after `<-`, right after its `=`), a run line and a check line.
    let src = "param X0 = 4\nparam W = 2*pi\nrun time=X0/2 dt=1e-3/X0\n\
               integrator A01 \"x\" ic=-X0*10 <- S01\nstep S01 time=X0/8 level=X0^2\n\
               sine F01 amplitude=X0 freq=W/(2*pi) phase=0\n\
               dfg G01 x=[-X0*25, 0, X0*25] y=[-50, 0, 2*X0] <- A01\n\
               record x <- A01 scale=1/X0 unit=in/s\nrecord g <- G01\nrecord f <- F01\n\
               check A01=-X0*10\n";
    let c = build(src);
    assert_eq!(element(&c, "A01")[0], -40.0);
    let s01 = element(&c, "S01");
    assert!(s01.contains(&0.5) && s01.contains(&16.0), "{s01:?}");
    let f01 = element(&c, "F01");
    assert!(f01.contains(&4.0) && f01.contains(&1.0), "{f01:?}");
    let g01 = c.graph.elements.iter().find(|e| e.id == "G01").unwrap();
    assert_eq!(g01.data.tables[0], vec![-100.0, 0.0, 100.0]);
    assert_eq!(g01.data.tables[1], vec![-50.0, 0.0, 8.0]);
    assert_eq!(c.graph.channels[0].scale, 0.25);
    assert_eq!(c.graph.run.time, 2.0);
    assert_eq!(c.graph.run.dt, 1e-3 / 4.0);
    assert_eq!(c.graph.checks[0].value, -40.0);
    // A unit such as in/s names no parameter and stays a unit.
    assert_eq!(c.graph.channels[0].unit, "in/s");
}

#[test]
fn subcircuit_parameters_take_expressions() {
    let src = "param K = 0.8\nsubcircuit att k <- u -> P1\n  pot P1 $k <- u\nend\n\
               att T1 P1=Q05 k=K/2 <- A01\nintegrator A01 \"x\" ic=1 <- T1\nrecord x <- A01\n";
    let c = build(src);
    assert_eq!(setting(&c, "Q05"), 0.8 / 2.0);
}

#[test]
fn every_error_is_located() {
    let e = errors(&format!(
        "param K_M = 900 \"spring\"\nparam C_M = K_X/2\nparam A = B + 1\nparam B = 2\n\
         param K_M = 3\nparam Z = 1/(K_M - 900)\nparam N = sqrt(-K_M)\nparam F = foo(2)\n\
         param M = max(1)\nparam pi = 3\nparam = 4\n\
         pot Q01 K_M/90 <- A01\npot Q02 -K_M*2 <- A01\npot Q03 K_M*K_M <- A01\n\
         record y <- A01 scale=2*K_N\n{PLANT}"
    ));
    assert_eq!(
        e,
        vec![
            "11:7 syntax: expected a value (a number, a name or \"text\"), found `=`",
            "2:13 unknown-param: no parameter `K_X`",
            "3:11 unknown-param: parameter `B` is used before it is declared",
            "5:7 duplicate: parameter `K_M` is declared twice",
            "6:11 bad-expression: division by zero: `(K_M - 900)` is 0",
            "7:11 bad-expression: `sqrt(-K_M)` is NaN, not a finite number",
            "8:11 bad-expression: no function `foo`",
            "9:11 bad-expression: `max` takes two or more arguments, not 1",
            "10:7 bad-value: `pi` is a built-in name of expressions and cannot be a parameter",
            "12:9 out-of-range: pot Q01 would be set to 10 by `K_M/90` with K_M = 900: outside 0..1",
            "13:9 out-of-range: pot Q02 would be set to -1800 by `-K_M*2` with K_M = 900: outside 0..1",
            "14:9 out-of-range: pot Q03 would be set to 810000 by `K_M*K_M` with K_M = 900: outside 0..1",
            "15:25 unknown-param: no parameter `K_N`",
        ]
    );
    // The hints: a did-you-mean, the gain change, the declaration.
    let o = analog(&[
        "check",
        "-q",
        write_tmp(
            "e.patch",
            &format!("param K_M = 900\nparam C = K_X\npot Q01 K_M/1000*2 <- A01\n{PLANT}"),
        )
        .to_str()
        .unwrap(),
    ]);
    let err = stderr(&o);
    assert!(err.contains("hint: did you mean `K_M`?"), "{err}");
    assert!(
        err.contains("hint: a pot holds 0.0000 to 1.0000: divide the expression by 10 and take Q01 into its amplifier at gain 10 (`Q01*10`)"),
        "{err}"
    );
    // A syntax error inside an expression: the whole of it, or the character it stops at.
    assert_eq!(
        errors(&format!("pot Q01 (2*K_M <- A01\n{PLANT}"))[0],
        "1:9 syntax: `(2*K_M` has no closing parenthesis"
    );
    assert_eq!(
        errors(&format!("pot Q01 2*/K <- A01\n{PLANT}"))[0],
        "1:9 syntax: `2*/K` is not an expression"
    );
    assert_eq!(
        errors(&format!("param K = 2 3\n{PLANT}"))[0],
        "1:13 syntax: the expression `2 3` cannot go on with `3`"
    );
}

fn write_tmp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("analog-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write(&dir, name, text)
}

/// What the four thesis patches wrote as literals before they had parameters (main at
/// b81d9d9), each compared bit for bit with what the expressions give now.
#[test]
fn thesis_settings_from_parameters_equal_the_old_literals() {
    let pots: &[(&str, &[(&str, f64)])] = &[
        (
            "patches/fig13.patch",
            &[
                ("Q22", 0.2250),
                ("Q23", 0.0050),
                ("Q06", 0.4000),
                ("Q14", 0.1060),
                ("Q15", 0.0231),
                ("Q18", 0.1250),
                ("Q17", 0.1250),
                ("Q13", 0.2000),
                ("Q08", 0.0000),
                ("Q09", 0.5000),
            ],
        ),
        (
            "patches/fig17.patch",
            &[
                ("Q22", 0.4500),
                ("Q24", 0.4500),
                ("Q23", 0.0100),
                ("Q25", 0.0050),
                ("Q06", 0.4000),
                ("Q26", 0.2250),
                ("Q28", 0.0050),
                ("Q09", 0.4000),
                ("Q14", 0.1060),
                ("Q15", 0.0231),
                ("Q18", 0.1250),
                ("Q17", 0.1250),
                ("Q13", 0.2000),
            ],
        ),
        (
            "patches/fig12.patch",
            &[
                ("Q22", 0.2250),
                ("Q23", 0.0050),
                ("Q01", 0.0800),
                ("Q02", 0.0800),
                ("Q03", 0.0040),
                ("Q04", 0.0040),
                ("Q15", 0.0231),
                ("Q14", 0.5300),
                ("Q17", 0.5000),
                ("Q16", 0.5000),
            ],
        ),
        (
            "patches/mode1.patch",
            &[
                ("Q22", 0.2250),
                ("Q23", 0.0050),
                ("Q01", 0.0800),
                ("Q02", 0.8000),
                ("Q03", 0.0040),
                ("Q04", 0.0400),
                ("Q15", 0.0231),
                ("Q14", 0.5300),
                ("Q17", 0.1250),
            ],
        ),
    ];
    let scales: &[(&str, &[f64])] = &[
        (
            "patches/fig13.patch",
            &[0.012950348364371, -0.025900696728742, 0.4],
        ),
        (
            "patches/fig17.patch",
            &[
                -0.012950348364371,
                0.025900696728742,
                -0.025900696728742,
                0.4,
            ],
        ),
        (
            "patches/fig12.patch",
            &[0.02, -5.0, 0.25900696728742, -0.004],
        ),
        (
            "patches/mode1.patch",
            &[0.02, -5.0, 0.25900696728742, -0.01],
        ),
    ];
    let load = |path: &str| {
        let full = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
        compile(&SourceFile::load(&full).unwrap()).unwrap()
    };
    for (path, want) in pots {
        let c = load(path);
        assert!(!c.params.is_empty(), "{path} declares parameters");
        assert_eq!(c.pots.len(), want.len(), "{path}: every pot is listed");
        for (id, old) in *want {
            let now = setting(&c, id);
            assert_eq!(
                now.to_bits(),
                old.to_bits(),
                "{path} {id}: {now:?} vs {old:?}"
            );
        }
    }
    for (path, want) in scales {
        let c = load(path);
        let now: Vec<u64> = c
            .graph
            .channels
            .iter()
            .map(|ch| ch.scale.to_bits())
            .collect();
        let old: Vec<u64> = want.iter().map(|s| s.to_bits()).collect();
        assert_eq!(now, old, "{path} record scales");
    }
    // Levels, amplitudes, frequencies, times and the lead's τ, as written before.
    let sources: &[(&str, &str, &[f64])] = &[
        ("patches/fig13.patch", "S01", &[0.1, 77.218]),
        ("patches/fig17.patch", "S01", &[0.1, 77.218]),
        ("patches/fig17.patch", "F01", &[0.0, 5.0]),
        ("patches/fig12.patch", "F01", &[50.0, 4.775]),
        ("patches/mode1.patch", "F01", &[50.0, 4.775]),
        ("patches/fig13.patch", "A20", &[1.0]),
        ("patches/fig12.patch", "A20", &[1.0]),
    ];
    for (path, id, values) in sources {
        let params = element(&load(path), id);
        for v in *values {
            assert!(
                params.iter().any(|p| p.to_bits() == v.to_bits()),
                "{path} {id}: {v} not among {params:?}"
            );
        }
    }
}

#[test]
fn a_param_replaces_the_declared_value_before_its_dependents() {
    let src = format!(
        "param K = 900\nparam K2 = 2*K\npot Q01 K2/4000 <- A01\npot Q02 K/4000 <- A01\n{PLANT}"
    );
    let c = build_with(&src, &[("K", 1600.0)]).unwrap();
    assert_eq!(setting(&c, "Q01"), 3200.0 / 4000.0);
    assert_eq!(setting(&c, "Q02"), 0.4);
    assert_eq!(c.params[0].value, 1600.0);
    assert_eq!(c.params[0].declared, 900.0);
    assert_eq!(c.params[1].value, 3200.0);
    // Out of range through the override: the message names both values.
    let Err(Error::Patch { diagnostics, .. }) = build_with(&src, &[("K", 2500.0)]) else {
        panic!("compiled")
    };
    assert_eq!(
        diagnostics[0].message,
        "pot Q01 would be set to 1.25 by `K2/4000` with K2 = 5000, K = 2500 (in place of 900): outside 0..1"
    );
    // An unknown name is an error of its own, with a did-you-mean.
    let e = build_with(&src, &[("K3", 1.0)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the patch declares no parameter `K3`; did you mean `K2`?"
    );
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn the_cli_takes_params_on_every_command() {
    let o = analog(&["run", "patches/fig13.patch", "--param", "K_MM=1600"]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        stderr(&o),
        "error: --param K_MM: the patch declares no parameter `K_MM`; did you mean `K_M`?\n"
    );
    for cmd in [
        &["check", "patches/fig13.patch", "-q"][..],
        &[
            "roots",
            "patches/fig13.patch",
            "--pot",
            "Q15=0:0.2:0.1",
            "-q",
        ],
        &[
            "diagram",
            "patches/fig13.patch",
            "--format",
            "dot",
            "-o",
            "/dev/null",
        ],
        &[
            "freq",
            "patches/fig12.patch",
            "--input",
            "zdot_in_s",
            "--output",
            "xdot_in_s",
            "--from",
            "1",
            "--to",
            "2",
            "--points",
            "2",
            "--pot",
            "Q15=0.231",
            "-q",
        ],
    ] {
        let mut args = cmd.to_vec();
        args.extend(["--param", "K_M=1600"]);
        let o = analog(&args);
        assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
        // A list where the command takes one value.
        let mut args = cmd.to_vec();
        args.extend(["--param", "K_M=900,1600"]);
        let o = analog(&args);
        assert_eq!(code(&o), 2, "{args:?}");
        assert_eq!(
            stderr(&o),
            "error: --param K_M=900,1600: this command takes one value of each parameter, e.g. --param K_M=900\n",
            "{args:?}"
        );
    }
    // linear overlays a list, one model per value.
    let o = analog(&[
        "linear",
        "patches/fig17.patch",
        "--pot",
        "Q15=0",
        "--param",
        "K_M=900,1600",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("── K_M = 900 ──") && stdout(&o).contains("── K_M = 1600 ──"));
    let o = analog(&[
        "run",
        "patches/fig13.patch",
        "--param",
        "K_M=1600",
        "--param",
        "K_M=900",
    ]);
    assert_eq!(
        stderr(&o),
        "error: --param K_M=900: parameter K_M is already set by --param K_M=1600; give each parameter once\n"
    );
    let o = analog(&["run", "patches/fig13.patch", "--param", "K_M=x"]);
    assert_eq!(
        stderr(&o),
        "error: --param K_M=x: `x` is not a number; a parameter's value is a number such as 1600 or 2.5e-3\n"
    );
    let o = analog(&[
        "run",
        "patches/fig13.patch",
        "--param",
        "K_M=900,1600",
        "--pot",
        "Q15=0,0.1",
    ]);
    assert_eq!(
        stderr(&o),
        "error: --pot Q15 and --param K_M both take a list of values; only one setting can vary\n"
    );
    // Beyond 0..1 through a parameter: located, naming the value.
    let o = analog(&["run", "patches/fig17.patch", "--param", "K_M=2500"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("error[out-of-range]: pot Q22 would be set to 1.25 by `2*K_M*S_X2/(10*S_U2)` with K_M = 2500 (in place of 900), S_X2 = 0.1, S_U2 = 40: outside 0..1"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_param_list_overlays_one_run_per_value() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("k.csv");
    let o = analog(&[
        "run",
        "patches/fig13.patch",
        "--param",
        "K_M=900,1600",
        "--time",
        "0.5",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let first = out.find("── K_M = 900 ──").expect(&out);
    let second = out.find("── K_M = 1600 ──").expect(&out);
    // Q22 = K_M·S_X/(10·S_W): 0.2250 at 900, 0.4000 at 1600.
    assert!(out[first..second].contains("Q22    0.2250"), "{out}");
    assert!(out[second..].contains("Q22    0.4000"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("K_M,t,"), "{}", &text[..40]);
    // The run at K_M = 1600 is the run of the same patch with the settings K_M gives, set
    // by hand: one compile per value, nothing else changed.
    let single = dir.path().join("one.csv");
    let o = analog(&[
        "run",
        "patches/fig13.patch",
        "--pot",
        "Q22=0.4",
        "--time",
        "0.5",
        "--csv",
        single.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0);
    let by_hand = std::fs::read_to_string(&single).unwrap();
    let overlaid: Vec<String> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.strip_prefix("1600,").map(str::to_string))
        .collect();
    let by_hand: Vec<&str> = by_hand.lines().skip(1).collect();
    assert_eq!(overlaid.len(), by_hand.len());
    assert!(overlaid.iter().zip(&by_hand).all(|(a, b)| a == b));
}

#[test]
fn fig17_frequencies_scale_with_the_square_root_of_k_m() {
    let freqs = |extra: &[&str]| -> Vec<f64> {
        let mut args = vec!["linear", "patches/fig17.patch", "--pot", "Q15=0", "--json"];
        args.extend(extra);
        let o = analog(&args);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        let mut f: Vec<f64> = v["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["im"].as_f64().unwrap() > 0.0)
            .map(|e| e["re"].as_f64().unwrap().hypot(e["im"].as_f64().unwrap()))
            .collect();
        f.sort_by(f64::total_cmp);
        f
    };
    let now = freqs(&[]);
    let stiff = freqs(&["--param", "K_M=1600"]);
    assert_eq!(now.len(), 2, "two modes of the payload: {now:?}");
    assert_eq!(stiff.len(), 2);
    let ratio = 1600f64.sqrt() / 900f64.sqrt();
    for (a, b) in now.iter().zip(&stiff) {
        assert!((b / a - ratio).abs() < 1e-9, "{b} / {a} vs {ratio}");
    }
    // And today's are the thesis's coupled frequencies, 2.95 and 7.73 Hz.
    let hz: Vec<f64> = now.iter().map(|w| w / std::f64::consts::TAU).collect();
    assert!(
        (hz[0] - 2.95).abs() < 0.01 && (hz[1] - 7.73).abs() < 0.01,
        "{hz:?}"
    );
}
