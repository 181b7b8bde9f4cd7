//! The HTTP interface: the page, the state, the settings, the event stream, save, export.
//! Every error is a 4xx or 5xx with `{"error": message}`, which the page shows.

use super::assets;
use super::state::{Mode, Shared};
use axum::body::Bytes;
use axum::extract::State;
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;
use std::convert::Infallible;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use tokio_stream::wrappers::BroadcastStream;
use tokio_stream::{Stream, StreamExt};

type Shared_ = State<Arc<Shared>>;

/// The routes. On a loopback address only requests naming a loopback host are served: a
/// page of another site whose name was made to point at 127.0.0.1 (DNS rebinding) sends its
/// own host name, and is refused.
pub fn router(shared: Arc<Shared>, loopback: bool) -> Router {
    let routes = Router::new()
        .route(
            "/",
            get(|| async { page(assets::INDEX, "text/html; charset=utf-8") }),
        )
        .route(
            "/panel.js",
            get(|| async { page(assets::JS, "text/javascript; charset=utf-8") }),
        )
        .route(
            "/panel.css",
            get(|| async { page(assets::CSS, "text/css; charset=utf-8") }),
        )
        .route("/api/state", get(state))
        .route("/api/diagram.svg", get(diagram))
        .route("/api/events", get(events))
        .route("/api/pot", post(pot))
        .route("/api/mode", post(mode))
        .route("/api/save", post(save))
        .route("/api/export.csv", get(export_csv))
        .route("/api/export.png", get(export_png))
        .fallback(|| async { error(StatusCode::NOT_FOUND, "no such page".into()) })
        .with_state(shared);
    if loopback {
        routes.layer(axum::middleware::from_fn(loopback_host))
    } else {
        routes
    }
}

/// Refuses a request whose `Host` is not a loopback name (`localhost`, `127.0.0.1`, `[::1]`,
/// with any port).
async fn loopback_host(request: axum::extract::Request, next: axum::middleware::Next) -> Response {
    let host = request
        .headers()
        .get(header::HOST)
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default();
    if is_loopback_host(host) {
        next.run(request).await
    } else {
        error(
            StatusCode::MISDIRECTED_REQUEST,
            format!("this panel answers only to localhost, not to the host `{host}`"),
        )
    }
}

/// Whether a `Host` header names this machine's loopback interface.
fn is_loopback_host(host: &str) -> bool {
    let name = match host.strip_prefix('[') {
        Some(rest) => rest.split(']').next().unwrap_or_default(),
        None => host.rsplit_once(':').map_or(host, |(n, _)| n),
    };
    name.eq_ignore_ascii_case("localhost")
        || name
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

#[cfg(test)]
mod tests {
    use super::is_loopback_host;

    #[test]
    fn only_loopback_hosts_are_served() {
        for h in [
            "127.0.0.1:8231",
            "localhost:8231",
            "LOCALHOST",
            "[::1]:9",
            "127.0.0.2:1",
        ] {
            assert!(is_loopback_host(h), "{h}");
        }
        for h in [
            "evil.example:8231",
            "",
            "10.0.0.1:8231",
            "localhost.evil.example",
            "[::2]:1",
        ] {
            assert!(!is_loopback_host(h), "{h}");
        }
    }
}

fn page(body: &'static str, kind: &'static str) -> Response {
    ([(header::CONTENT_TYPE, kind)], body).into_response()
}

/// An error answer the page can show.
pub fn error(status: StatusCode, message: String) -> Response {
    (status, Json(serde_json::json!({ "error": message }))).into_response()
}

/// A change must say it is JSON: a page of another site cannot send that without the
/// browser asking this server first (which it never allows), so it cannot turn a pot or save.
#[allow(clippy::result_large_err)]
fn json_only(headers: &HeaderMap) -> Result<(), Response> {
    let kind = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default();
    match kind.split(';').next().map(str::trim) {
        Some("application/json") => Ok(()),
        _ => Err(error(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "a change is sent as Content-Type: application/json".into(),
        )),
    }
}

/// The body as JSON of `T`, or a 400 saying what is wrong with it.
#[allow(clippy::result_large_err)]
fn parse<T: for<'de> Deserialize<'de>>(headers: &HeaderMap, body: &Bytes) -> Result<T, Response> {
    json_only(headers)?;
    serde_json::from_slice(body).map_err(|e| {
        error(
            StatusCode::BAD_REQUEST,
            format!("the request is not the JSON this call takes: {e}"),
        )
    })
}

async fn state(State(s): Shared_) -> Response {
    Json(s.snapshot()).into_response()
}

async fn diagram(State(s): Shared_) -> Response {
    let s2 = s.clone();
    let svg = tokio::task::spawn_blocking(move || super::diagram(&s2)).await;
    match svg {
        Ok(Ok(svg)) => ([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response(),
        Ok(Err(e)) => error(StatusCode::UNPROCESSABLE_ENTITY, e),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
    }
}

async fn events(State(s): Shared_) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    // Subscribe first, then replay the state and the last run: nothing falls between.
    let (first, rx) = s.subscribe();
    let live = BroadcastStream::new(rx).filter_map(|m| m.ok());
    let stream = tokio_stream::iter(first)
        .chain(live)
        .take_while(|m| m.event != "bye")
        .map(|m| Ok(Event::default().event(m.event).data(m.data.as_str())));
    Sse::new(stream).keep_alive(KeepAlive::default())
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PotChange {
    id: String,
    value: f64,
}

async fn pot(State(s): Shared_, headers: HeaderMap, body: Bytes) -> Response {
    let change: PotChange = match parse(&headers, &body) {
        Ok(c) => c,
        Err(r) => return r,
    };
    match super::set_pot(&s, &change.id, change.value) {
        Ok(v) => Json(serde_json::json!({ "id": change.id, "value": v })).into_response(),
        Err(e) => error(StatusCode::UNPROCESSABLE_ENTITY, e),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModeChange {
    mode: Option<Mode>,
    op_time: Option<f64>,
    ic_time: Option<f64>,
    realtime: Option<bool>,
    speed: Option<f64>,
}

async fn mode(State(s): Shared_, headers: HeaderMap, body: Bytes) -> Response {
    let m: ModeChange = match parse(&headers, &body) {
        Ok(c) => c,
        Err(r) => return r,
    };
    for (name, v) in [
        ("op_time", m.op_time),
        ("ic_time", m.ic_time),
        ("speed", m.speed),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return error(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    format!("{name} {v}: must be a positive number of seconds"),
                );
            }
        }
    }
    {
        let mut inner = s.lock();
        if let Some(t) = m.op_time {
            inner.op_time = t;
        }
        if let Some(t) = m.ic_time {
            inner.ic_time = t;
        }
        if let Some(r) = m.realtime {
            inner.realtime = r;
        }
        if let Some(v) = m.speed {
            inner.speed = v;
        }
        if let Some(mode) = m.mode {
            let from = inner.mode;
            inner.mode = mode;
            s.holding.store(mode == Mode::Hold, Ordering::SeqCst);
            drop(inner);
            // HOLD stops the clock of the run in progress and OP goes on with it; any other
            // switch starts afresh.
            let resume = from == Mode::Hold && mode == Mode::Op;
            if mode != Mode::Hold && !resume {
                s.changed();
            } else {
                s.wake.notify_all();
            }
        } else {
            drop(inner);
            if m.op_time.is_some() || m.speed.is_some() || m.realtime.is_some() {
                s.changed();
            }
        }
    }
    s.send_state();
    Json(s.snapshot()).into_response()
}

async fn save(State(s): Shared_, headers: HeaderMap) -> Response {
    if let Err(r) = json_only(&headers) {
        return r;
    }
    let s2 = s.clone();
    match tokio::task::spawn_blocking(move || super::save(&s2)).await {
        Ok(Ok(msg)) => Json(serde_json::json!({ "saved": msg })).into_response(),
        Ok(Err(e)) => error(StatusCode::CONFLICT, e),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
    }
}

async fn export_csv(State(s): Shared_) -> Response {
    match super::export(&s, super::Export::Csv) {
        Ok(bytes) => (
            [
                (header::CONTENT_TYPE, "text/csv; charset=utf-8"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"trace.csv\"",
                ),
            ],
            bytes,
        )
            .into_response(),
        Err(e) => error(StatusCode::CONFLICT, e),
    }
}

async fn export_png(State(s): Shared_) -> Response {
    let s2 = s.clone();
    match tokio::task::spawn_blocking(move || super::export(&s2, super::Export::Png)).await {
        Ok(Ok(bytes)) => (
            [
                (header::CONTENT_TYPE, "image/png"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"trace.png\"",
                ),
            ],
            bytes,
        )
            .into_response(),
        Ok(Err(e)) => error(StatusCode::CONFLICT, e),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
    }
}
