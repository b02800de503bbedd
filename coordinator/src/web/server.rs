//! The live view's HTTP server (axum, HTTP/1 only): the page embedded in the binary
//! (`page/`, no CDN, no build step), `/events` (server-sent events: the plan's
//! `layout` once, then a `frame` per refresh) and `/state.json` (the latest of both,
//! for scripts and tests).
//!
//! Frames go through a `tokio::sync::watch` channel holding only the latest one: a
//! client that reads slowly skips stale frames instead of queueing them, so memory
//! per client is bounded and a slow page never slows the others or the run. The
//! server only serves what it is handed; it never touches Zenoh.

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::Arc;

use anyhow::{Context, Result};
use axum::http::header;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use futures_util::stream::{self, Stream};
use tokio::sync::watch;

const INDEX: &str = include_str!("page/index.html");
const APP: &str = include_str!("page/app.js");
const STYLE: &str = include_str!("page/style.css");

/// One published refresh: the layout (serialized once per plan) and the frame.
#[derive(Debug, Clone)]
pub struct Published {
    pub layout_version: u64,
    pub layout: Arc<str>,
    pub frame: Arc<str>,
}

/// A running server; dropping it stops serving (the event streams end).
pub struct Server {
    pub url: String,
    pub addr: SocketAddr,
    tx: watch::Sender<Arc<Published>>,
    task: tokio::task::JoinHandle<()>,
}

impl Server {
    /// Binds `addr` (port 0: chosen by the system) and serves.
    pub async fn bind(addr: SocketAddr) -> Result<Server> {
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .with_context(|| format!("binding the live view to {addr}"))?;
        let addr = listener
            .local_addr()
            .context("reading the live view's address")?;
        let empty = Arc::new(Published {
            layout_version: 0,
            layout: Arc::from("null"),
            frame: Arc::from("null"),
        });
        let (tx, rx) = watch::channel(empty);
        let app = Router::new()
            .route(
                "/",
                get(|| async { page(INDEX, "text/html; charset=utf-8") }),
            )
            .route(
                "/app.js",
                get(|| async { page(APP, "text/javascript; charset=utf-8") }),
            )
            .route(
                "/style.css",
                get(|| async { page(STYLE, "text/css; charset=utf-8") }),
            )
            .route("/events", get(events))
            .route("/state.json", get(state_json))
            .with_state(rx);
        let task = tokio::spawn(async move {
            if let Err(e) = axum::serve(listener, app).await {
                tracing::warn!("the live view's server stopped: {e}");
            }
        });
        let url = format!("http://{addr}/");
        Ok(Server {
            url,
            addr,
            tx,
            task,
        })
    }

    /// Replaces the latest refresh; every client gets it (or a newer one) next.
    pub fn publish(&self, p: Published) {
        self.tx.send_replace(Arc::new(p));
    }

    /// How many pages are connected now.
    pub fn clients(&self) -> usize {
        self.tx.receiver_count().saturating_sub(1)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.task.abort();
    }
}

fn page(body: &'static str, kind: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, kind),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

async fn state_json(
    axum::extract::State(rx): axum::extract::State<watch::Receiver<Arc<Published>>>,
) -> Response {
    let p = rx.borrow().clone();
    let body = format!("{{\"layout\":{},\"frame\":{}}}", p.layout, p.frame);
    (
        [
            (header::CONTENT_TYPE, "application/json"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

/// One page's position in the stream.
struct Client {
    rx: watch::Receiver<Arc<Published>>,
    layout_sent: u64,
    first: bool,
    pending: Option<Event>,
}

async fn events(
    axum::extract::State(rx): axum::extract::State<watch::Receiver<Arc<Published>>>,
) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    let client = Client {
        rx,
        layout_sent: 0,
        first: true,
        pending: None,
    };
    Sse::new(stream::unfold(client, next_event)).keep_alive(KeepAlive::default())
}

/// The next event for one page: the layout when it changed, then the latest frame.
/// Frames published while this page was not reading are skipped.
async fn next_event(mut c: Client) -> Option<(Result<Event, Infallible>, Client)> {
    if let Some(e) = c.pending.take() {
        return Some((Ok(e), c));
    }
    loop {
        if !c.first && c.rx.changed().await.is_err() {
            return None;
        }
        c.first = false;
        let p = c.rx.borrow_and_update().clone();
        if p.layout_version == 0 {
            continue;
        }
        let frame = Event::default().event("frame").data(&*p.frame);
        if c.layout_sent != p.layout_version {
            c.layout_sent = p.layout_version;
            c.pending = Some(frame);
            let layout = Event::default().event("layout").data(&*p.layout);
            return Some((Ok(layout), c));
        }
        return Some((Ok(frame), c));
    }
}

/// `--web`'s address: `127.0.0.1:0` unless given; anything but loopback gets a
/// warning, since the page has no authentication.
pub fn parse_addr(text: &str) -> Result<SocketAddr> {
    let addr: SocketAddr = text
        .trim()
        .parse()
        .with_context(|| format!("--web {text:?}: expected an address such as 127.0.0.1:0"))?;
    if !addr.ip().is_loopback() {
        eprintln!(
            "coordinator: warning: the live view on {addr} is reachable beyond this host \
             and has no authentication"
        );
    }
    Ok(addr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses() {
        assert_eq!(parse_addr("127.0.0.1:0").unwrap().port(), 0);
        assert!(parse_addr("localhost").is_err());
        assert!(parse_addr("").is_err());
    }

    #[tokio::test]
    async fn a_slow_client_gets_the_latest_frame_only() {
        let (tx, rx) = watch::channel(Arc::new(Published {
            layout_version: 0,
            layout: Arc::from("null"),
            frame: Arc::from("null"),
        }));
        let c = Client {
            rx,
            layout_sent: 0,
            first: true,
            pending: None,
        };
        for i in 1..=50 {
            tx.send_replace(Arc::new(Published {
                layout_version: 1,
                layout: Arc::from("{}"),
                frame: Arc::from(format!("{i}").as_str()),
            }));
        }
        // Layout first, then only the newest of the 50 frames.
        let (layout, c) = next_event(c).await.unwrap();
        let (frame, c) = next_event(c).await.unwrap();
        let text = |e: Result<Event, Infallible>| format!("{:?}", e.unwrap());
        assert!(text(layout).contains("layout"));
        assert!(text(frame).contains("50"));
        drop(tx);
        assert!(
            next_event(c).await.is_none(),
            "the stream ends with the server"
        );
    }
}
