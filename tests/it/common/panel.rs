//! `analog panel` as a test drives it: the real binary on 127.0.0.1, port 0, its patch a
//! copy in a temporary directory; an HTTP client (ureq) and a reader of the event stream.

use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A running panel; killed when dropped.
pub struct Server {
    pub child: Child,
    pub url: String,
    pub dir: tempfile::TempDir,
    pub patch: PathBuf,
    pub agent: ureq::Agent,
}

/// Copies `patches/<name>` into a temporary directory and starts a panel on it.
pub fn start(name: &str, extra: &[&str]) -> Server {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join(name);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(root.join("patches").join(name), &patch).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_analog"))
        .arg("panel")
        .arg(&patch)
        .args(["--port", "0", "--no-open"])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no URL in {line:?}"))
        .to_string();
    let agent = ureq::Agent::new_with_config(
        ureq::config::Config::builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(30)))
            .build(),
    );
    Server {
        child,
        url,
        dir,
        patch,
        agent,
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Server {
    /// GET: status and body.
    pub fn get(&self, path: &str) -> (u16, Vec<u8>) {
        let mut r = self
            .agent
            .get(format!("{}{}", self.url, path.trim_start_matches('/')))
            .call()
            .unwrap();
        let status = r.status().as_u16();
        let mut body = Vec::new();
        r.body_mut()
            .with_config()
            .limit(100 << 20)
            .reader()
            .read_to_end(&mut body)
            .unwrap();
        (status, body)
    }

    /// GET of JSON.
    pub fn json(&self, path: &str) -> Value {
        let (status, body) = self.get(path);
        assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
        serde_json::from_slice(&body).unwrap()
    }

    /// POST of a raw body: status and JSON answer.
    pub fn post(&self, path: &str, body: &str) -> (u16, Value) {
        let mut r = self
            .agent
            .post(format!("{}{}", self.url, path.trim_start_matches('/')))
            .header("content-type", "application/json")
            .send(body)
            .unwrap();
        let status = r.status().as_u16();
        let text = r.body_mut().read_to_string().unwrap();
        let v = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
        (status, v)
    }

    /// Sets a pot; panics unless it was taken.
    pub fn pot(&self, id: &str, value: f64) {
        let (status, v) = self.post("/api/pot", &format!(r#"{{"id":"{id}","value":{value}}}"#));
        assert_eq!(status, 200, "{v}");
    }

    /// Opens the event stream.
    pub fn events(&self) -> Events {
        let (tx, rx) = mpsc::channel();
        let url = format!("{}api/events", self.url);
        let agent = ureq::Agent::new_with_config(
            ureq::config::Config::builder()
                .http_status_as_error(false)
                .build(),
        );
        std::thread::spawn(move || {
            let Ok(r) = agent.get(url).call() else { return };
            let reader = BufReader::new(r.into_body().into_with_config().limit(u64::MAX).reader());
            let mut event = String::new();
            let mut data = String::new();
            for line in reader.lines() {
                let Ok(line) = line else { return };
                if let Some(e) = line.strip_prefix("event: ") {
                    event = e.to_string();
                } else if let Some(d) = line.strip_prefix("data: ") {
                    data.push_str(d);
                } else if line.is_empty() && !event.is_empty() {
                    let v = serde_json::from_str(&data).unwrap_or(Value::Null);
                    if tx.send((std::mem::take(&mut event), v)).is_err() {
                        return;
                    }
                    data.clear();
                }
            }
        });
        Events { rx }
    }
}

/// The events of one browser's stream, as (name, data).
pub struct Events {
    pub rx: mpsc::Receiver<(String, Value)>,
}

impl Events {
    /// The next event for which `f` is true, within `secs` seconds.
    pub fn until(&self, secs: f64, mut f: impl FnMut(&str, &Value) -> bool) -> (String, Value) {
        let deadline = Instant::now() + Duration::from_secs_f64(secs);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok((e, v)) if f(&e, &v) => return (e, v),
                Ok(_) => {}
                Err(e) => panic!("no such event within {secs} s: {e}"),
            }
        }
    }

    /// The next finished run (`end`, completed) whose settings hold `id` = `value`.
    pub fn end_with(&self, id: &str, value: f64) -> Value {
        self.until(20.0, |e, v| {
            e == "end" && v["outcome"] == "completed" && setting(v, id) == Some(value)
        })
        .1
    }
}

/// A pot's setting in an `end` event.
pub fn setting(end: &Value, id: &str) -> Option<f64> {
    end["pots"]
        .as_array()?
        .iter()
        .find(|p| p[0] == id)
        .and_then(|p| p[1].as_f64())
}

/// The index of `name` in a list of strings.
pub fn index(list: &Value, name: &str) -> usize {
    list.as_array()
        .unwrap()
        .iter()
        .position(|x| x == name)
        .unwrap_or_else(|| panic!("{name} not in {list}"))
}
