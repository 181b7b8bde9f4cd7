//! `analog panel` over HTTP: the real server on 127.0.0.1 (port 0) and a real client. Every
//! number is checked against a library run at the same settings and the independent physics
//! of `tests/it/reference`.

use crate::common::panel::{index, setting, start, Server};
use crate::reference;
use analog::setup::Request;
use serde_json::Value;
use std::time::Instant;

/// Peak |xdd_g| and whether A19's lamp lit, of the library's run of fig13 at `q15`.
fn library_fig13(q15: f64) -> (f64, bool) {
    let file = analog::source::SourceFile::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/patches/fig13.patch"
    )))
    .unwrap();
    let mut c = analog::compiler::compile(&file).unwrap();
    let request = Request {
        pots: vec![("Q15".into(), q15)],
        ..Request::default()
    };
    let run = crate::common::run(&mut c, &request).unwrap();
    let peak = run
        .trace
        .column("xdd_g")
        .unwrap()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let a19 = c.amplifiers.iter().position(|a| a == "A19").unwrap();
    (peak, run.report.amps[a19].first_over.is_some())
}

/// Whether two runs' peaks agree: the panel records every amplifier for its lamps, which
/// takes the solver's per-step path where the library's plain run may take the folded step —
/// the same RK4, equal to rounding (≤ 1e-12 relative), not always to the last bit.
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

/// The thesis physics' peak |xdd_g| at `q15`, on the patch's grid (6 s every 1 ms).
fn physics_peak(q15: f64) -> f64 {
    let times: Vec<f64> = (0..=6000).map(|i| i as f64 * 1e-3).collect();
    let model = reference::Fig13::step(reference::kc_mode2(q15));
    reference::simulate_fig13(&model, &times, reference::Options::default()).peak("xdd_g")
}

/// Peak |xdd_g| of an `end` event (its channel stats: min, max, last).
fn end_peak(s: &Server, end: &Value) -> f64 {
    let state = s.json("/api/state");
    let names: Vec<Value> = state["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].clone())
        .collect();
    let i = index(&Value::Array(names), "xdd_g");
    let st = &end["stats"][i];
    st[0]
        .as_f64()
        .unwrap()
        .abs()
        .max(st[1].as_f64().unwrap().abs())
}

fn lamp(s: &Server, end: &Value, amp: &str) -> bool {
    let state = s.json("/api/state");
    end["lamps"][index(&state["amplifiers"], amp)]
        .as_bool()
        .unwrap()
}

#[test]
fn the_state_names_the_patch_and_its_pots() {
    let s = start("fig13.patch", &[]);
    let state = s.json("/api/state");
    assert_eq!(
        state["title"],
        "Figure 13: mode II isolator, 1-DOF payload, 1 g step"
    );
    let q15 = state["pots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["id"] == "Q15")
        .unwrap();
    assert_eq!(q15["value"], 0.0231);
    assert_eq!(q15["label"], "loop gain k_c / 100");
    assert_eq!(state["mode"], "op");
    assert!(state["error"].is_null());
    let (status, page) = s.get("/");
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&page).contains("<canvas id=\"scope\""));
    let (status, svg) = s.get("/api/diagram.svg");
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&svg).contains(r#"data-id="A19""#));
}

#[test]
fn a_pot_change_reruns_and_the_trace_is_the_library_s() {
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    let first = ev.end_with("Q15", 0.0231);
    let (lib, lit) = library_fig13(0.0231);
    assert!(same(end_peak(&s, &first), lib));
    assert!((lib - physics_peak(0.0231)).abs() < 1e-3 * lib);
    assert!(!lit && !lamp(&s, &first, "A19"));

    s.pot("Q15", 0.5);
    let end = ev.end_with("Q15", 0.5);
    let (lib, lit) = library_fig13(0.5);
    let peak = end_peak(&s, &end);
    assert!(same(peak, lib), "the panel's run is the library's");
    assert!(
        (peak - physics_peak(0.5)).abs() < 1e-3 * peak,
        "{peak} vs the physics {}",
        physics_peak(0.5)
    );
    assert!(
        (peak - end_peak(&s, &first)).abs() > 0.01,
        "the trace changed"
    );
    assert!(lit, "the library's run lights A19 at Q15 = 0.5");
    assert!(lamp(&s, &end, "A19"), "and so does the panel's");
    assert!(end["summary"].as_str().unwrap().contains("Q15"));
}

#[test]
fn the_stream_delivers_every_row() {
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    let (_, run) = ev.until(20.0, |e, _| e == "run");
    let id = run["run"].clone();
    let mut t = Vec::new();
    let mut xdd = Vec::new();
    let names = run["channels"].clone();
    let x = index(&names, "xdd_g");
    let (_, end) = ev.until(20.0, |e, v| {
        if e == "rows" && v["run"] == id {
            t.extend(
                v["t"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap()),
            );
            xdd.extend(
                v["v"][x]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap()),
            );
        }
        e == "end" && v["run"] == id
    });
    // 6 s every 1 ms, both ends.
    assert_eq!(t.len(), 6001);
    assert!(t
        .iter()
        .enumerate()
        .all(|(i, &t)| (t - i as f64 * 1e-3).abs() < 1e-9));
    let peak = xdd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(same(peak, library_fig13(0.0231).0));
    assert_eq!(peak, end_peak(&s, &end));
}

#[test]
fn bad_requests_are_json_errors_and_the_file_is_untouched() {
    let s = start("fig13.patch", &[]);
    let before = std::fs::read(&s.patch).unwrap();
    let cases: &[(&str, &str, u16, &str)] = &[
        ("/api/pot", r#"{"id":"Q15""#, 400, "not the JSON"),
        (
            "/api/pot",
            r#"{"id":"Q15","value":"x"}"#,
            400,
            "not the JSON",
        ),
        (
            "/api/pot",
            r#"{"id":"Q15","value":0.5,"extra":1}"#,
            400,
            "unknown field",
        ),
        (
            "/api/pot",
            r#"{"id":"Q51","value":0.5}"#,
            422,
            "did you mean `Q15`",
        ),
        (
            "/api/pot",
            r#"{"id":"Q15","value":1.5}"#,
            422,
            "between 0.0000 and 1.0000",
        ),
        (
            "/api/pot",
            r#"{"id":"Q15","value":-0.1}"#,
            422,
            "between 0.0000 and 1.0000",
        ),
        ("/api/mode", r#"{"mode":"run"}"#, 400, "unknown variant"),
        ("/api/mode", r#"{"op_time":-1}"#, 422, "positive"),
        ("/api/nothing", "{}", 404, "no such page"),
    ];
    for (path, body, status, text) in cases {
        let (got, v) = s.post(path, body);
        assert_eq!(got, *status, "{path} {body}: {v}");
        let msg = v["error"].as_str().unwrap_or_default();
        assert!(msg.contains(text), "{path} {body}: {msg}");
    }
    // A change that does not say it is JSON (a form of another site could send one).
    let r = s
        .agent
        .post(format!("{}api/save", s.url))
        .header("content-type", "text/plain")
        .send("{}")
        .unwrap();
    assert_eq!(r.status().as_u16(), 415);
    // Nothing was taken: the pot is as the file has it, and the file is as it was.
    let state = s.json("/api/state");
    let q15 = state["pots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["id"] == "Q15")
        .unwrap()
        .clone();
    assert_eq!(q15["value"], 0.0231);
    assert_eq!(std::fs::read(&s.patch).unwrap(), before);
}

#[test]
fn two_browsers_share_the_state_and_both_get_the_stream() {
    let s = start("fig13.patch", &[]);
    let a = s.events();
    let b = s.events();
    s.pot("Q15", 0.3);
    let ea = a.end_with("Q15", 0.3);
    let eb = b.end_with("Q15", 0.3);
    assert_eq!(ea["run"], eb["run"]);
    assert_eq!(ea["stats"], eb["stats"]);
    // A browser that leaves does not disturb the other.
    drop(a);
    s.pot("Q15", 0.4);
    let eb = b.end_with("Q15", 0.4);
    assert!(same(end_peak(&s, &eb), library_fig13(0.4).0));
}

#[test]
fn save_changes_only_the_pot_values() {
    let s = start("fig13.patch", &[]);
    let before = std::fs::read_to_string(&s.patch).unwrap();
    s.pot("Q15", 0.5);
    s.pot("Q09", 0.25);
    // Set and set back: unchanged text.
    s.pot("Q22", 0.3);
    s.pot("Q22", 0.225);
    let (status, v) = s.post("/api/save", "");
    assert_eq!(status, 200, "{v}");
    let after = std::fs::read_to_string(&s.patch).unwrap();
    // Settings written as expressions of the patch's parameters become the numbers set.
    let q15 = r#"pot Q15 "loop gain k_c / 100" K_C/KC name=k_c factor=100 <- A20"#;
    let q09 = r#"pot Q09 "a_s into the accelerometer" S_X/S_Z <- A08"#;
    assert!(before.contains(q15) && before.contains(q09));
    let expected = before
        .replace(q15, &q15.replace("K_C/KC", "0.5000"))
        .replace(q09, &q09.replace("S_X/S_Z", "0.2500"));
    assert_eq!(after, expected, "comments and layout byte for byte");
    // The saved file is the patch now: its settings are the panel's, none unsaved.
    let state = s.json("/api/state");
    assert_eq!(state["unsaved"], Value::Array(vec![]));
    let q = state["pots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["id"] == "Q15")
        .unwrap()
        .clone();
    assert_eq!(q["patch"], 0.5);
    // A save with nothing changed writes nothing.
    let (status, v) = s.post("/api/save", "");
    assert_eq!(status, 200);
    assert!(
        v["saved"].as_str().unwrap().contains("nothing written"),
        "{v}"
    );
    assert_eq!(std::fs::read_to_string(&s.patch).unwrap(), expected);
}

#[test]
fn an_edit_reloads_and_a_broken_edit_keeps_the_last_good_patch() {
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    ev.end_with("Q15", 0.0231);
    let good = std::fs::read_to_string(&s.patch).unwrap();
    let retitled = good.replace(
        "title \"Figure 13: mode II isolator, 1-DOF payload, 1 g step\"",
        "title \"edited\"",
    );
    assert_ne!(retitled, good);
    std::fs::write(&s.patch, &retitled).unwrap();
    ev.until(10.0, |e, v| e == "state" && v["title"] == "edited");

    // A broken edit: the error as the CLI words it, the last good patch still running.
    let broken = retitled.replace("<- Q15*10", "<- Q15*7");
    std::fs::write(&s.patch, &broken).unwrap();
    let (_, state) = ev.until(10.0, |e, v| e == "state" && !v["error"].is_null());
    let cli = crate::common::analog(&["run", s.patch.to_str().unwrap()]);
    assert_eq!(cli.status.code(), Some(2));
    assert_eq!(
        state["error"].as_str().unwrap(),
        String::from_utf8_lossy(&cli.stderr),
        "the page shows what the CLI prints"
    );
    let line = 1 + good.lines().position(|l| l.contains("<- Q15*10")).unwrap();
    assert!(state["error"]
        .as_str()
        .unwrap()
        .contains(&format!("fig13.patch:{line}:")));
    assert_eq!(state["title"], "edited");
    s.pot("Q15", 0.1);
    let end = ev.end_with("Q15", 0.1);
    assert!(
        same(end_peak(&s, &end), library_fig13(0.1).0),
        "the last good patch runs"
    );
    // Mended: the error goes, the pot set on the panel stays.
    std::fs::write(&s.patch, &retitled).unwrap();
    let (_, state) = ev.until(10.0, |e, v| e == "state" && v["error"].is_null());
    let q = state["pots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["id"] == "Q15")
        .unwrap()
        .clone();
    assert_eq!(q["value"], 0.1);
}

#[test]
fn rep_op_repeats_at_the_op_time() {
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    let (status, v) = s.post("/api/mode", r#"{"mode":"repop","op_time":1}"#);
    assert_eq!(status, 200, "{v}");
    let mut reps = Vec::new();
    while reps.len() < 3 {
        let (_, end) = ev.until(20.0, |e, v| e == "end" && v["mode"] == "repop");
        if end["outcome"] == "completed" {
            reps.push(end);
        }
    }
    assert!(reps
        .windows(2)
        .all(|w| w[1]["rep"].as_u64() > w[0]["rep"].as_u64()));
    // Each repetition is the patch's first second from IC, the same every time.
    let file = analog::source::SourceFile::load(&s.patch).unwrap();
    let mut c = analog::compiler::compile(&file).unwrap();
    let run = crate::common::run(
        &mut c,
        &Request {
            time: Some(1.0),
            ..Request::default()
        },
    )
    .unwrap();
    let peak = run
        .trace
        .column("xdd_g")
        .unwrap()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for r in &reps {
        assert_eq!(end_peak(&s, r), peak);
    }
    let (status, _) = s.post("/api/mode", r#"{"mode":"hold"}"#);
    assert_eq!(status, 200);
}

#[test]
fn a_paced_run_takes_the_wall_clock_time() {
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    ev.end_with("Q15", 0.0231);
    // 6 s of machine time at 6 machine seconds per second: one second.
    let (status, v) = s.post("/api/mode", r#"{"realtime":true,"speed":6}"#);
    assert_eq!(status, 200, "{v}");
    let t0 = Instant::now();
    let (_, run) = ev.until(10.0, |e, _| e == "run");
    let mut chunks = 0;
    ev.until(20.0, |e, v| {
        chunks += (e == "rows" && v["run"] == run["run"]) as usize;
        e == "end" && v["run"] == run["run"]
    });
    let took = t0.elapsed().as_secs_f64();
    assert!((0.9..3.0).contains(&took), "took {took} s");
    assert!(chunks >= 5, "streamed as computed: {chunks} chunks");
}

#[test]
fn pot_changes_while_dragging_are_coalesced() {
    // Speed is measured, not asserted (the machine is shared): the rate is printed.
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    ev.end_with("Q15", 0.0231);
    let n = 40;
    let t0 = Instant::now();
    for k in 1..=n {
        let v = 0.0231 + k as f64 * 0.01;
        s.pot("Q15", v);
        ev.end_with("Q15", (v * 1e4).round() / 1e4);
    }
    let rate = n as f64 / t0.elapsed().as_secs_f64();
    eprintln!("panel: {rate:.1} pot changes per second, each rerun and streamed (fig13, 6 s)");
    // Many changes at once: only the newest is run to its end.
    for k in 1..=50 {
        s.pot("Q15", k as f64 / 100.0);
    }
    let end = ev.end_with("Q15", 0.5);
    assert_eq!(setting(&end, "Q15"), Some(0.5));
}

#[test]
fn ctrl_c_stops_the_server_cleanly() {
    let mut s = start("fig13.patch", &[]);
    let ev = s.events();
    ev.end_with("Q15", 0.0231);
    // SAFETY: a signal to the child this test started.
    unsafe { libc::kill(s.child.id() as i32, libc::SIGINT) };
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = s.child.try_wait().unwrap() {
            break st;
        }
        assert!(t0.elapsed().as_secs() < 5, "still running 5 s after Ctrl-C");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(130));
    let mut err = String::new();
    std::io::Read::read_to_string(s.child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(err, "panel stopped\n");
}

#[test]
fn the_address_is_local_unless_bound_and_a_bad_patch_is_the_cli_error() {
    let s = start("fig13.patch", &[]);
    assert!(s.url.starts_with("http://127.0.0.1:"), "{}", s.url);
    let out = crate::common::analog(&["panel", "nope.patch", "--no-open", "--port", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let run = crate::common::analog(&["run", "nope.patch"]);
    assert_eq!(out.stderr, run.stderr);
    let out = crate::common::analog(&[
        "panel",
        "patches/fig13.patch",
        "--no-open",
        "--port",
        "0",
        "--pot",
        "Q15=2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        crate::common::stderr(&out).contains("--pot Q15=2"),
        "{}",
        crate::common::stderr(&out)
    );
}

#[test]
fn exports_are_the_library_s_csv_and_a_png() {
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    ev.end_with("Q15", 0.0231);
    let (status, csv) = s.get("/api/export.csv");
    assert_eq!(status, 200);
    let out = s.dir.path().join("cli.csv");
    let cli = crate::common::analog(&[
        "run",
        s.patch.to_str().unwrap(),
        "-q",
        "--csv",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        cli.status.code(),
        Some(0),
        "{}",
        crate::common::stderr(&cli)
    );
    assert_eq!(
        csv,
        std::fs::read(&out).unwrap(),
        "the same bytes as `analog run --csv`"
    );
    let (status, png) = s.get("/api/export.png");
    assert_eq!(status, 200);
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn hold_stops_the_clock_and_op_goes_on_with_the_same_run() {
    let s = start("fig13.patch", &[]);
    let ev = s.events();
    ev.end_with("Q15", 0.0231);
    // 6 s at 4 machine seconds per second: 1.5 s of wall clock, held for a second midway.
    let (status, v) = s.post("/api/mode", r#"{"realtime":true,"speed":4}"#);
    assert_eq!(status, 200, "{v}");
    let (_, run) = ev.until(10.0, |e, _| e == "run");
    let t0 = Instant::now();
    ev.until(10.0, |e, v| e == "rows" && v["run"] == run["run"]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let (status, _) = s.post("/api/mode", r#"{"mode":"hold"}"#);
    assert_eq!(status, 200);
    // Drain what was on its way, then nothing comes while held.
    std::thread::sleep(std::time::Duration::from_millis(200));
    while ev.rx.try_recv().is_ok() {}
    let held = ev.rx.recv_timeout(std::time::Duration::from_millis(800));
    assert!(
        !matches!(&held, Ok((e, _)) if e == "rows"),
        "rows while held: {held:?}"
    );
    let (status, _) = s.post("/api/mode", r#"{"mode":"op"}"#);
    assert_eq!(status, 200);
    let (_, end) = ev.until(10.0, |e, _| e == "end");
    assert_eq!(end["run"], run["run"], "OP went on with the held run");
    assert_eq!(end["outcome"], "completed");
    let took = t0.elapsed().as_secs_f64();
    assert!(took > 1.5 + 0.8, "the hold stopped the clock: {took} s");
    assert!(same(end_peak(&s, &end), library_fig13(0.0231).0));
}

#[test]
fn a_request_naming_another_host_is_refused() {
    // DNS rebinding: a page of another site whose name now points at 127.0.0.1 sends its own
    // host name. The panel answers 421 and nothing changes; a loopback name is served.
    use std::io::{Read, Write};
    let s = start("fig13.patch", &[]);
    let before = std::fs::read(&s.patch).unwrap();
    let authority = s.url.trim_start_matches("http://").trim_end_matches('/');
    let ask = |host: &str, request: &str| {
        let mut tcp = std::net::TcpStream::connect(authority).unwrap();
        let body = r#"{"id":"Q15","value":0.5}"#;
        write!(
            tcp,
            "{request} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        )
        .unwrap();
        let mut answer = String::new();
        tcp.read_to_string(&mut answer).unwrap();
        answer
    };
    for request in ["GET /api/state", "POST /api/pot", "POST /api/save"] {
        let answer = ask("rebound.example:80", request);
        assert!(answer.starts_with("HTTP/1.1 421"), "{request}: {answer}");
        assert!(answer.contains("answers only to localhost"), "{answer}");
    }
    let state = s.json("/api/state");
    assert_eq!(state["unsaved"], Value::Array(vec![]), "no pot was set");
    assert_eq!(std::fs::read(&s.patch).unwrap(), before);
    let answer = ask(
        &format!("localhost:{}", authority.rsplit(':').next().unwrap()),
        "GET /api/state",
    );
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
}
