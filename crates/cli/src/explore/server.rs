//! The HTTP server of `aaslip explore`: the page (built into the binary) and its JSON API.
//!
//! | route | what |
//! |---|---|
//! | `GET /`, `/app.js`, `/style.css` | the page |
//! | `GET /api/params` | the parameters: the CLI's defaults and help, the sliders' ranges |
//! | `POST /api/solve` | both models, warm-started from the page's previous solves |
//! | `POST /api/utility` | what `aaslip utility` gives for the same flags |
//! | `POST /api/strip` | U against apex height, streamed as NDJSON, one line per point |
//!
//! Each request names its page and a sequence number; a page's solves run one at a time, and
//! one overtaken by a later request of the same page is answered `"stale": true` unsolved, so a
//! drag never queues up work. Solves run on the blocking pool, at most
//! [`Limits::solve_threads`] at once; at most [`Limits::max_requests`] API requests are in
//! flight (more get 503 at once), bodies are capped at [`Limits::max_body`] bytes, knots at
//! [`super::request::MAX_EXPLORE_KNOTS`], pages remembered at [`Limits::max_pages`].

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use axum::body::{Body, Bytes};
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use gait::{GaitError, GaitSolver, Model, SolvedGait, Transcription, UtilitySolver};
use serde_json::{json, Value};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use super::request::{self, GaitRequest};
use super::words::status_words;
use crate::gait_args::GaitArgs;
use crate::solve_cmds::{gait_json, utility_json};

/// API requests in flight at once by default (`aaslip explore --max-requests`).
pub const MAX_REQUESTS: u64 = 64;

/// The server's bounds.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Solves running at once (threads of the blocking pool in use).
    pub solve_threads: usize,
    /// API requests in flight at once; more are answered 503.
    pub max_requests: usize,
    /// Pages whose solvers and last solves are kept (the least recently used goes first).
    pub max_pages: usize,
    /// Largest request body, in bytes.
    pub max_body: usize,
    /// Wall-clock limit of one solve, in seconds.
    pub solve_seconds: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            solve_threads: std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .clamp(1, 4),
            max_requests: MAX_REQUESTS as usize,
            max_pages: 32,
            max_body: 16 * 1024,
            solve_seconds: 10.0,
        }
    }
}

/// Apex heights of the U strip: 0.6 to 1.2 in steps of 0.025.
fn strip_heights() -> impl Iterator<Item = f64> {
    (0..=24).map(|i| f64::from(600 + 25 * i) / 1000.0)
}

/// One page's live solvers and its last converged gait of each model.
#[derive(Default)]
struct Live {
    solvers: Option<(Transcription, [GaitSolver; 2])>,
    previous: [Option<SolvedGait>; 2],
}

/// One page: its latest sequence numbers and its solvers.
#[derive(Default)]
struct Page {
    latest_solve: AtomicU64,
    latest_utility: AtomicU64,
    latest_strip: AtomicU64,
    live: tokio::sync::Mutex<Live>,
    utility: tokio::sync::Mutex<Option<(Transcription, UtilitySolver)>>,
}

/// The server's state.
struct App {
    limits: Limits,
    pool: Arc<Semaphore>,
    admission: Arc<Semaphore>,
    pages: Mutex<Pages>,
}

/// The pages by id, each with when it was last used on a clock counting requests; the clock.
type Pages = (u64, HashMap<String, (u64, Arc<Page>)>);

impl App {
    /// The page `id`, made if new; the least recently used goes when there are too many.
    fn page(&self, id: &str) -> Arc<Page> {
        let mut guard = self.pages.lock().unwrap_or_else(|e| e.into_inner());
        let (clock, pages) = &mut *guard;
        *clock += 1;
        let now = *clock;
        if let Some((used, page)) = pages.get_mut(id) {
            *used = now;
            return page.clone();
        }
        while pages.len() >= self.limits.max_pages {
            let Some(oldest) = pages
                .iter()
                .min_by_key(|(_, (used, _))| *used)
                .map(|(k, _)| k.clone())
            else {
                break;
            };
            pages.remove(&oldest);
        }
        let page = Arc::new(Page::default());
        pages.insert(id.to_string(), (now, page.clone()));
        page
    }

    fn options(&self) -> nlp::Options {
        nlp::Options {
            max_wall_time: self.limits.solve_seconds,
            ..gait::default_solver_options()
        }
    }
}

/// Serves the page and its API on `listener` until the listener fails. On a loopback address
/// only requests naming this machine in `Host` are answered (403 otherwise), so a web page
/// elsewhere cannot reach the server through a DNS name rebound to 127.0.0.1.
pub async fn serve(listener: tokio::net::TcpListener, limits: Limits) -> std::io::Result<()> {
    let bound = listener.local_addr()?;
    let mut app = router(limits);
    if bound.ip().is_loopback() {
        let port = bound.port();
        // `SocketAddr`'s form brackets an IPv6 address, as a Host header does.
        let own = bound.to_string();
        let own_ip = own.rsplit_once(':').map_or(own.clone(), |(ip, _)| ip.to_string());
        let hosts: Arc<[String]> = ["127.0.0.1", "localhost", "[::1]", own_ip.as_str()]
            .iter()
            .flat_map(|h| [format!("{h}:{port}"), (*h).to_string()])
            .collect::<Vec<_>>()
            .into();
        app = app.layer(axum::middleware::from_fn(
            move |req: axum::extract::Request, next: axum::middleware::Next| {
                let hosts = hosts.clone();
                async move {
                    let named = req
                        .headers()
                        .get(header::HOST)
                        .and_then(|h| h.to_str().ok())
                        .is_some_and(|h| hosts.iter().any(|a| a.eq_ignore_ascii_case(h)));
                    if named {
                        next.run(req).await
                    } else {
                        error(
                            StatusCode::FORBIDDEN,
                            "the Host header must name this machine (127.0.0.1, localhost, [::1] or the address served)",
                        )
                    }
                }
            },
        ));
    }
    axum::serve(listener, app).await
}

fn router(limits: Limits) -> Router {
    let app = Arc::new(App {
        limits,
        pool: Arc::new(Semaphore::new(limits.solve_threads)),
        admission: Arc::new(Semaphore::new(limits.max_requests)),
        pages: Mutex::new((0, HashMap::new())),
    });
    Router::new()
        .route(
            "/",
            get(|| async { asset("text/html; charset=utf-8", include_str!("assets/index.html")) }),
        )
        .route(
            "/app.js",
            get(|| async { asset("text/javascript; charset=utf-8", include_str!("assets/app.js")) }),
        )
        .route(
            "/style.css",
            get(|| async { asset("text/css; charset=utf-8", include_str!("assets/style.css")) }),
        )
        .route(
            "/api/params",
            get(|| async { json_response(StatusCode::OK, &request::parameters()) }),
        )
        .route("/api/solve", post(solve))
        .route("/api/utility", post(utility))
        .route("/api/strip", post(strip))
        .layer(DefaultBodyLimit::max(limits.max_body))
        .with_state(app)
}

fn asset(content_type: &'static str, text: &'static str) -> Response {
    let mut r = text.into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    // Everything is served from here: the page may load nothing from elsewhere.
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static("default-src 'self'; img-src 'self' blob: data:"),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}

fn json_response(status: StatusCode, v: &Value) -> Response {
    let mut r = (status, serde_json::to_string(v).unwrap_or_default()).into_response();
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static("application/json"));
    r.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}

fn error(status: StatusCode, message: &str) -> Response {
    json_response(status, &json!({ "error": message }))
}

/// Admits an API request (503 when too many are in flight) and checks its body (400 with the
/// CLI's message).
fn admit(app: &App, body: &[u8]) -> Result<(OwnedSemaphorePermit, GaitRequest), Response> {
    let permit = app.admission.clone().try_acquire_owned().map_err(|_| {
        error(
            StatusCode::SERVICE_UNAVAILABLE,
            "busy: too many requests at once, try again",
        )
    })?;
    let req = request::parse(body).map_err(|m| error(StatusCode::BAD_REQUEST, &m))?;
    Ok((permit, req))
}

/// Request `seq`'s turn at the page's `state` and a solver thread, in that order. A later
/// request of the same page that arrives meanwhile makes this one `stale` (so a drag never
/// queues solves behind each other).
async fn turn<'a, T>(
    pool: &Arc<Semaphore>,
    latest: &AtomicU64,
    seq: u64,
    state: &'a tokio::sync::Mutex<T>,
) -> Result<(tokio::sync::MutexGuard<'a, T>, OwnedSemaphorePermit), Response> {
    latest.fetch_max(seq, Ordering::SeqCst);
    let superseded = || latest.load(Ordering::SeqCst) > seq;
    let guard = state.lock().await;
    if superseded() {
        return Err(stale(seq));
    }
    let Ok(slot) = pool.clone().acquire_owned().await else {
        return Err(internal("the solver pool is closed"));
    };
    if superseded() {
        return Err(stale(seq));
    }
    Ok((guard, slot))
}

fn stale(seq: u64) -> Response {
    json_response(StatusCode::OK, &json!({ "seq": seq, "stale": true }))
}

/// A gait for the page: the JSON of `aaslip solve --json` with its status in words.
fn gait_view(g: &SolvedGait, start: &str) -> Value {
    let mut v = gait_json(g, None);
    if let Value::Object(map) = &mut v {
        map.remove("solver_stats");
        map.insert("words".into(), json!(status_words(g.status)));
        map.insert("started".into(), json!(start));
    }
    v
}

fn internal(e: impl std::fmt::Display) -> Response {
    error(
        StatusCode::INTERNAL_SERVER_ERROR,
        &format!("the solve failed: {e}"),
    )
}

/// `POST /api/solve`: both models, each warm-started from the page's previous solve of it.
async fn solve(State(app): State<Arc<App>>, body: Bytes) -> Response {
    let (_permit, req) = match admit(&app, &body) {
        Ok(r) => r,
        Err(r) => return r,
    };
    let page = app.page(&req.page);
    let seq = req.seq;
    let (mut live, slot) = match turn(&app.pool, &page.latest_solve, seq, &page.live).await {
        Ok(t) => t,
        Err(r) => return r,
    };
    let state = std::mem::take(&mut *live);
    let options = app.options();
    let gait = req.gait.clone();
    let joined = tokio::task::spawn_blocking(move || {
        let _slot = slot;
        let mut state = state;
        let r = solve_live(&mut state, &gait, options);
        (state, r)
    })
    .await;
    let (state, result) = match joined {
        Ok(x) => x,
        Err(e) => return internal(e),
    };
    *live = state;
    match result {
        Ok(([(a, a_start), (b, b_start)], ms)) => json_response(
            StatusCode::OK,
            &json!({
                "seq": seq,
                "aslip": gait_view(&a, a_start),
                "aaslip": gait_view(&b, b_start),
                "utility_percent": gait::utility_percent(a.converged_cot(), b.converged_cot()),
                "command": request::command_line("utility", &req.gait),
                "server_ms": ms,
            }),
        ),
        Err(e) => error(StatusCode::BAD_REQUEST, &e.to_string()),
    }
}

type Solved = ([(SolvedGait, &'static str); 2], f64);

/// Solves both models for `gait`, each warm from the page's previous optimum of that model
/// (same method), cold from the standard guess where there is none or the warm solve fails.
fn solve_live(live: &mut Live, gait: &GaitArgs, options: nlp::Options) -> Result<Solved, GaitError> {
    let clock = std::time::Instant::now();
    let tr = gait.transcription();
    if live.solvers.as_ref().is_some_and(|(t, _)| *t != tr) {
        live.solvers = None;
    }
    let (_, [aslip, aaslip]) = match &mut live.solvers {
        Some(s) => s,
        empty => empty.insert((
            tr,
            [
                GaitSolver::new(Model::Aslip, &tr, options.clone())?,
                GaitSolver::new(Model::Aaslip, &tr, options)?,
            ],
        )),
    };
    let [prev_aslip, prev_aaslip] = &mut live.previous;
    let a = solve_one(aslip, prev_aslip, gait)?;
    let b = solve_one(aaslip, prev_aaslip, gait)?;
    Ok(([a, b], clock.elapsed().as_secs_f64() * 1e3))
}

/// One model: warm from `previous` (same method) if that converges, cold otherwise; a converged
/// result becomes the next `previous`.
fn solve_one(
    solver: &mut GaitSolver,
    previous: &mut Option<SolvedGait>,
    gait: &GaitArgs,
) -> Result<(SolvedGait, &'static str), GaitError> {
    let (params, targets, tr) = (gait.params(), gait.targets(), gait.transcription());
    let warm = match previous.as_ref().filter(|p| p.transcription.method == tr.method) {
        Some(p) => Some(solver.solve_warm(&params, &targets, p)?),
        None => None,
    };
    let (g, start) = match warm {
        Some(g) if g.is_optimal() => (g, "warm from the previous solve"),
        _ => (solver.solve(&params, &targets)?, "cold from the standard guess"),
    };
    if g.is_optimal() {
        *previous = Some(g.clone());
    }
    Ok((g, start))
}

/// `POST /api/utility`: what `aaslip utility` gives for the same flags.
async fn utility(State(app): State<Arc<App>>, body: Bytes) -> Response {
    let (_permit, req) = match admit(&app, &body) {
        Ok(r) => r,
        Err(r) => return r,
    };
    let page = app.page(&req.page);
    let seq = req.seq;
    let (mut cached, slot) = match turn(&app.pool, &page.latest_utility, seq, &page.utility).await {
        Ok(t) => t,
        Err(r) => return r,
    };
    let state = cached.take();
    let options = app.options();
    let gait = req.gait.clone();
    let joined = tokio::task::spawn_blocking(move || {
        let _slot = slot;
        let tr = gait.transcription();
        let mut solver = match state {
            Some((t, s)) if t == tr => s,
            _ => match UtilitySolver::new(&tr, options) {
                Ok(s) => s,
                Err(e) => return (None, Err(e)),
            },
        };
        let u = solver.compute(&gait.params(), &gait.targets(), None);
        (Some((tr, solver)), u)
    })
    .await;
    let (state, result) = match joined {
        Ok(x) => x,
        Err(e) => return internal(e),
    };
    *cached = state;
    match result {
        Ok(u) => {
            let mut v = utility_json(&u);
            for (key, g) in [("aslip", &u.aslip), ("aaslip", &u.aaslip)] {
                v[key]["words"] = json!(status_words(g.status));
                if let Value::Object(m) = &mut v[key] {
                    m.remove("solver_stats");
                }
            }
            v["seq"] = json!(seq);
            v["command"] = json!(request::command_line("utility", &req.gait));
            json_response(StatusCode::OK, &v)
        }
        Err(e) => error(StatusCode::BAD_REQUEST, &e.to_string()),
    }
}

/// `POST /api/strip`: the utility at each apex height of [`strip_heights`] for the other
/// parameters of the request, one NDJSON line per point as it is computed, then
/// `{"done": true}`. A later strip request of the same page, or the client going away, stops it.
async fn strip(State(app): State<Arc<App>>, body: Bytes) -> Response {
    let (permit, req) = match admit(&app, &body) {
        Ok(r) => r,
        Err(r) => return r,
    };
    let page = app.page(&req.page);
    let seq = req.seq;
    page.latest_strip.fetch_max(seq, Ordering::SeqCst);
    let (tx, rx) = tokio::sync::mpsc::channel::<Bytes>(4);
    let options = app.options();
    let pool = app.pool.clone();
    tokio::spawn(async move {
        let _permit = permit;
        let mut solver: Option<UtilitySolver> = None;
        let count = strip_heights().count();
        for (index, h) in strip_heights().enumerate() {
            if page.latest_strip.load(Ordering::SeqCst) != seq || tx.is_closed() {
                return;
            }
            let Ok(slot) = pool.clone().acquire_owned().await else {
                return;
            };
            let gait = GaitArgs {
                apex_height: h,
                ..req.gait.clone()
            };
            let (taken, options) = (solver.take(), options.clone());
            let joined = tokio::task::spawn_blocking(move || {
                let _slot = slot;
                let mut s = match taken {
                    Some(s) => s,
                    None => UtilitySolver::new(&gait.transcription(), options)?,
                };
                let u = s.compute(&gait.params(), &gait.targets(), None)?;
                Ok::<_, GaitError>((s, u))
            })
            .await;
            let line = match joined {
                Ok(Ok((s, u))) => {
                    solver = Some(s);
                    json!({
                        "seq": seq, "index": index, "count": count, "apex_height": h,
                        "utility_percent": u.utility_percent,
                        "aslip_cot": u.aslip.converged_cot(), "aaslip_cot": u.aaslip.converged_cot(),
                        "aslip_status": u.aslip.status, "aaslip_status": u.aaslip.status,
                        "aslip_family": u.aslip.family(), "aaslip_family": u.aaslip.family(),
                    })
                }
                Ok(Err(e)) => {
                    json!({ "seq": seq, "index": index, "count": count, "apex_height": h, "error": e.to_string() })
                }
                Err(e) => {
                    json!({ "seq": seq, "index": index, "count": count, "apex_height": h, "error": e.to_string() })
                }
            };
            if tx.send(Bytes::from(line.to_string() + "\n")).await.is_err() {
                return;
            }
        }
        let _ = tx
            .send(Bytes::from(
                json!({ "seq": seq, "done": true }).to_string() + "\n",
            ))
            .await;
    });
    let stream = futures_util::stream::unfold(rx, |mut rx| async move {
        rx.recv().await.map(|b| (Ok::<_, std::io::Error>(b), rx))
    });
    let mut r = Response::new(Body::from_stream(stream));
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/x-ndjson"),
    );
    r.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}
