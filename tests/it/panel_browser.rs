//! `analog panel` in a real browser: headless Chromium driven through chromedriver
//! (WebDriver, fantoccini). Without chromium and chromedriver the test says so loudly and
//! passes, unless ANALOG_REQUIRE_BROWSER=1 (CI), where it fails. With ANALOG_PANEL_SHOTS=DIR
//! it writes its screenshots there (docs/panel.md shows them).

use crate::common::panel::start;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{json, Value};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// chromedriver on a free port; killed when dropped.
struct Driver {
    child: Child,
    url: String,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn found(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn driver() -> Option<Driver> {
    if !(found("chromium") && found("chromedriver")) {
        let msg = "chromium or chromedriver is missing (apt-get install chromium chromium-driver)";
        if std::env::var("ANALOG_REQUIRE_BROWSER").as_deref() == Ok("1") {
            panic!("ANALOG_REQUIRE_BROWSER=1 but {msg}");
        }
        eprintln!("\n!!!!!!!! SKIPPED panel_browser: {msg} !!!!!!!!\n");
        return None;
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let child = Command::new("chromedriver")
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromedriver starts");
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(t0.elapsed().as_secs() < 20, "chromedriver does not listen");
        std::thread::sleep(Duration::from_millis(50));
    }
    Some(Driver {
        child,
        url: format!("http://127.0.0.1:{port}"),
    })
}

async fn browser(driver: &Driver, profile: &std::path::Path) -> Client {
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": "/usr/bin/chromium",
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--no-first-run", "--window-size=1500,1300",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&driver.url)
        .await
        .expect("a browser session")
}

/// Polls `script` (JavaScript returning a value) until `ok` holds, up to `secs`.
async fn wait_js(c: &Client, script: &str, secs: f64, ok: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let v = c.execute(script, vec![]).await.unwrap_or(Value::Null);
        if ok(&v) {
            return v;
        }
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "waited {secs} s for `{script}`; last {v}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn shot(c: &Client, name: &str) {
    if let Ok(dir) = std::env::var("ANALOG_PANEL_SHOTS") {
        let png = c.screenshot().await.unwrap();
        let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(name), png).unwrap();
    }
}

/// The peak |xdd_g| of the page's last finished run, with its Q15 and A19's lamp.
const LAST: &str = "const e = window.panel.lastEnd; if (!e) return null; \
    const s = window.panel.state; const i = s.channels.findIndex(c => c.name === 'xdd_g'); \
    const q = e.pots.find(p => p[0] === 'Q15'); \
    return {run: e.run, mode: e.mode, outcome: e.outcome, q15: q ? q[1] : null, \
            peak: Math.max(Math.abs(e.stats[i][0]), Math.abs(e.stats[i][1])), \
            a19: document.getElementById('lamp-A19').classList.contains('lit'), \
            rows: window.panel.cur.t.length};";

/// A number that came through the browser and WebDriver's JSON, which may round the last
/// bit, against the library's.
fn same(v: &Value, library: f64) {
    let got = v["peak"].as_f64().unwrap();
    assert!(
        (got - library).abs() <= 1e-12 * library.abs(),
        "the page's {got}, the library's {library}"
    );
}

fn library_peak(q15: f64) -> f64 {
    let file = analog::source::SourceFile::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/patches/fig13.patch"
    )))
    .unwrap();
    let mut c = analog::compiler::compile(&file).unwrap();
    let request = analog::setup::Request {
        pots: vec![("Q15".into(), q15)],
        ..Default::default()
    };
    let run = crate::common::run(&mut c, &request).unwrap();
    run.trace
        .column("xdd_g")
        .unwrap()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_panel_in_a_browser() {
    let Some(driver) = driver() else { return };
    let s = start("fig13.patch", &[]);
    let profile = tempfile::tempdir().unwrap();
    let c = browser(&driver, profile.path()).await;
    c.goto(&s.url).await.unwrap();

    // The first run, at the patch's Q15 = 0.0231: no lamp.
    let first = wait_js(&c, LAST, 20.0, |v| v["outcome"] == "completed").await;
    assert_eq!(first["q15"], 0.0231);
    same(&first, library_peak(0.0231));
    assert_eq!(first["a19"], false);
    let title = c
        .find(Locator::Id("title"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(
        title,
        "Figure 13: mode II isolator, 1-DOF payload, 1 g step"
    );
    shot(&c, "panel-q15-0.0231.png").await;

    // Q15 typed in: 0.5. The trace changes and A19's lamp lights.
    let entry = c.find(Locator::Id("entry-Q15")).await.unwrap();
    entry.clear().await.unwrap();
    entry.send_keys("0.5\n").await.unwrap();
    let moved = wait_js(&c, LAST, 20.0, |v| {
        v["q15"] == 0.5 && v["outcome"] == "completed"
    })
    .await;
    same(&moved, library_peak(0.5));
    assert_ne!(moved["peak"], first["peak"]);
    assert_eq!(moved["a19"], true, "A19's lamp is lit");
    let live = c.find(Locator::Id("live-A19")).await.unwrap();
    assert!(
        live.text().await.unwrap().ends_with(" V"),
        "a live value at A19 in the diagram"
    );
    let dial = c
        .find(Locator::Id("dial-Q15"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(dial, "0.5000");
    shot(&c, "panel-q15-0.5.png").await;
    // The diagram is drawn again with the new setting once the pots rest.
    wait_js(
        &c,
        "const g = document.querySelector('#diagram g.symbol[data-id=\"Q15\"]'); \
         return g ? g.textContent : null",
        10.0,
        |v| v.as_str().is_some_and(|t| t.contains("0.5000")),
    )
    .await;
    c.execute(
        "document.getElementById('diagram-panel').scrollIntoView()",
        vec![],
    )
    .await
    .unwrap();
    shot(&c, "panel-diagram.png").await;
    c.execute("window.scrollTo(0, 0)", vec![]).await.unwrap();

    // The slider, as a drag: input events in quick succession, then the release; the newest
    // value wins.
    c.execute(
        "const s = document.getElementById('slider-Q15'); \
         for (const v of [0.1, 0.2, 0.3, 0.4, 0.45]) { s.value = v; s.dispatchEvent(new Event('input')); } \
         s.dispatchEvent(new Event('change'));",
        vec![],
    )
    .await
    .unwrap();
    let dragged = wait_js(&c, LAST, 20.0, |v| {
        v["q15"] == 0.45 && v["outcome"] == "completed"
    })
    .await;
    same(&dragged, library_peak(0.45));

    // IC: the integrators at their initial conditions (all zero in fig13): one row of zeros.
    c.find(Locator::Id("mode-ic"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let ic = wait_js(&c, LAST, 20.0, |v| v["mode"] == "ic").await;
    assert_eq!(ic["peak"], 0.0);
    assert_eq!(ic["rows"], 1);
    let class = c
        .find(Locator::Id("mode-ic"))
        .await
        .unwrap()
        .attr("class")
        .await
        .unwrap();
    assert_eq!(class.as_deref(), Some("active"));
    // OP: the run again.
    c.find(Locator::Id("mode-op"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let op = wait_js(&c, LAST, 20.0, |v| {
        v["mode"] == "op" && v["outcome"] == "completed" && v["run"] != ic["run"]
    })
    .await;
    same(&op, library_peak(0.45));

    // Rep-op with persistence, X–Y.
    c.find(Locator::Id("mode-repop"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    wait_js(&c, LAST, 20.0, |v| v["mode"] == "repop").await;
    // The IC time between repetitions, typed on the page, is the server's.
    c.execute(
        "const t = document.getElementById('ic-time'); t.value = '0.2'; t.dispatchEvent(new Event('change'));",
        vec![],
    )
    .await
    .unwrap();
    let t0 = Instant::now();
    while s.json("/api/state")["ic_time"] != 0.2 {
        assert!(
            t0.elapsed().as_secs_f64() < 10.0,
            "the IC time never reached the server"
        );
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    wait_js(&c, "return window.panel.persist.length", 20.0, |v| {
        v.as_u64() >= Some(3)
    })
    .await;
    shot(&c, "panel-repop.png").await;
    c.execute(
        "const v = document.getElementById('view'); v.value = 'xy'; v.dispatchEvent(new Event('change')); \
         const x = document.getElementById('xch'); x.value = '1'; x.dispatchEvent(new Event('change')); \
         const y = document.getElementById('ych'); y.value = '2'; y.dispatchEvent(new Event('change'));",
        vec![],
    )
    .await
    .unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    shot(&c, "panel-xy.png").await;
    c.find(Locator::Id("mode-hold"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    wait_js(&c, "return window.panel.state.mode", 10.0, |v| v == "hold").await;

    // The file edited: the panel reloads; broken, it shows the CLI's error.
    let good = std::fs::read_to_string(&s.patch).unwrap();
    let retitled = good.replace(
        "title \"Figure 13: mode II isolator, 1-DOF payload, 1 g step\"",
        "title \"Figure 13, edited\"",
    );
    std::fs::write(&s.patch, &retitled).unwrap();
    wait_js(
        &c,
        "return document.getElementById('title').textContent",
        10.0,
        |v| v == "Figure 13, edited",
    )
    .await;
    std::fs::write(&s.patch, retitled.replace("<- Q15*10", "<- Q15*7")).unwrap();
    let err = wait_js(
        &c,
        "const e = document.getElementById('error'); return e.hidden ? null : e.textContent",
        10.0,
        |v| v.is_string(),
    )
    .await;
    let line = 1 + retitled
        .lines()
        .position(|l| l.contains("<- Q15*10"))
        .unwrap();
    assert!(
        err.as_str()
            .unwrap()
            .contains(&format!("fig13.patch:{line}:")),
        "{err}"
    );
    shot(&c, "panel-error.png").await;
    std::fs::write(&s.patch, &retitled).unwrap();
    wait_js(
        &c,
        "return document.getElementById('error').hidden",
        10.0,
        |v| v == true,
    )
    .await;
    // The reload kept the setting made on the panel.
    let q15 = c
        .find(Locator::Id("entry-Q15"))
        .await
        .unwrap()
        .prop("value")
        .await
        .unwrap();
    assert_eq!(q15.as_deref(), Some("0.4500"));

    // Save: the file gets the panel's Q15 and nothing else changes.
    c.find(Locator::Id("save"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let msg = wait_js(
        &c,
        "return document.getElementById('message').textContent",
        10.0,
        |v| v.as_str().is_some_and(|s| s.starts_with("saved")),
    )
    .await;
    assert!(
        msg.as_str().unwrap().contains("Q15 K_C/KC → 0.4500"),
        "{msg}"
    );
    let saved = std::fs::read_to_string(&s.patch).unwrap();
    assert_eq!(
        saved,
        retitled.replace(
            r#"pot Q15 "loop gain k_c / 100" K_C/KC name=k_c factor=100 <- A20"#,
            r#"pot Q15 "loop gain k_c / 100" 0.4500 name=k_c factor=100 <- A20"#
        )
    );
    c.close().await.unwrap();
}
