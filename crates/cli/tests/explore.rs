//! `aaslip explore`'s HTTP API, against the server on an ephemeral port.

mod common;
mod explore_server;

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::{run, stderr};
use explore_server::{request, Server};
use serde_json::{json, Value};

fn cli_json(args: &[&str]) -> Value {
    let o = run(args);
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}: {}", stderr(&o)))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn the_page_and_its_assets_come_from_the_binary() {
    let s = Server::start();
    let page = s.request("GET", "/", None);
    assert_eq!(page.status, 200);
    assert!(page.header("content-type").unwrap_or("").starts_with("text/html"));
    assert!(page
        .header("content-security-policy")
        .unwrap_or("")
        .contains("default-src 'self'"));
    assert!(page.text().contains("<canvas id=\"anim\""));
    for (path, kind) in [("/app.js", "text/javascript"), ("/style.css", "text/css")] {
        let r = s.request("GET", path, None);
        assert_eq!(r.status, 200, "{path}");
        assert!(r.header("content-type").unwrap_or("").starts_with(kind), "{path}");
    }
    // Nothing else, and no file is served from disk.
    for path in ["/nope", "/../Cargo.toml", "/api/solve/../../etc/passwd"] {
        assert_eq!(s.request("GET", path, None).status, 404, "{path}");
    }
}

#[test]
fn parameters_carry_the_cli_defaults() {
    let s = Server::start();
    let p = s.request("GET", "/api/params", None).json();
    let sliders = p["sliders"].as_array().expect("sliders");
    let names: Vec<&str> = sliders.iter().filter_map(|s| s["name"].as_str()).collect();
    assert_eq!(
        names,
        [
            "apex_height",
            "apex_velocity",
            "alpha",
            "damping",
            "stiffness",
            "foot_length",
            "r_leg",
            "r_ankle",
            "knots"
        ]
    );
    // The CLI's own record of its defaults: the settings of a solve with no flags.
    let settings = &cli_json(&["solve", "--json", "--knots", "30"])["settings"];
    for sl in sliders {
        let name = sl["name"].as_str().unwrap_or_default();
        let expected = match name {
            "knots" => settings["transcription"]["knots"].clone(),
            "apex_height" | "apex_velocity" | "alpha" => settings["targets"][name].clone(),
            _ => settings["params"][name].clone(),
        };
        assert_eq!(sl["default"].as_f64(), expected.as_f64(), "{name}");
        assert!(sl["min"].as_f64() <= sl["default"].as_f64() && sl["default"].as_f64() <= sl["max"].as_f64());
    }
    assert_eq!(p["method"]["values"], json!(["trapezoid", "hermite-simpson"]));
}

#[test]
fn a_solve_gives_both_models_as_the_cli_does_then_warm_starts() {
    let s = Server::start();
    let r = s.post("/api/solve", &json!({"page": "t1", "seq": 1, "params": {}}));
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    for model in ["aslip", "aaslip"] {
        let cli = cli_json(&["solve", "--json", "--model", model]);
        let got = &v[model];
        assert_eq!(got["status"], "optimal", "{model}");
        assert_eq!(got["started"], "cold from the standard guess");
        let (a, b) = (
            got["cot"].as_f64().unwrap_or(f64::NAN),
            cli["cot"].as_f64().unwrap_or(f64::NAN),
        );
        assert!(close(a, b, 1e-9), "{model}: page {a}, cli {b}");
        assert_eq!(got["knots"].as_array().map(Vec::len), Some(30));
        assert!(got["words"].as_str().is_some_and(|w| w.starts_with("optimal")));
    }
    assert_eq!(v["command"], "aaslip utility");
    let r = s.post(
        "/api/solve",
        &json!({"page": "t1", "seq": 2, "params": {"apex_height": 0.97, "alpha": 0.4}}),
    );
    let v = r.json();
    for model in ["aslip", "aaslip"] {
        assert_eq!(v[model]["status"], "optimal");
        assert_eq!(v[model]["started"], "warm from the previous solve", "{model}");
    }
    assert_eq!(v["command"], "aaslip utility --apex-height 0.97 --alpha 0.4");
    // Another page starts cold.
    let v = s
        .post(
            "/api/solve",
            &json!({"page": "t2", "seq": 1, "params": {"apex_height": 0.97}}),
        )
        .json();
    assert_eq!(v["aaslip"]["started"], "cold from the standard guess");
}

#[test]
fn invalid_input_is_400_with_the_cli_message() {
    let s = Server::start();
    let cases: &[(&str, Value, &str)] = &[
        ("apex_height", json!(-1), "-1"),
        ("apex_height", json!("abc"), "abc"),
        ("alpha", json!(1.5), "1.5"),
        ("damping", json!(-0.1), "-0.1"),
        ("knots", json!(2), "2"),
        ("method", json!("euler"), "euler"),
        ("stiffness", json!("inf"), "inf"),
    ];
    for (name, value, text) in cases {
        let flag = format!("--{}", name.replace('_', "-"));
        let cli = run(&["utility", &flag, text]);
        assert_eq!(cli.status.code(), Some(2));
        let cli_line = stderr(&cli).trim().trim_start_matches("error: ").to_string();
        let r = s.post("/api/solve", &json!({"page": "p", "params": {*name: value}}));
        assert_eq!(r.status, 400, "{name}");
        assert_eq!(
            r.json()["error"].as_str(),
            Some(cli_line.as_str()),
            "{name} = {value}"
        );
    }
    for body in [
        json!({"page": "p", "params": {"colour": 1}}),
        json!({"page": "p", "params": {"help": true}}),
        json!({"page": "p", "params": {"apex_height=2": 1}}),
        json!({"page": "p", "params": {"knots": 201}}),
        json!({"page": "p", "params": {"alpha": [0.5]}}),
        json!({"page": "p", "params": [1, 2]}),
        json!({"page": "../etc", "params": {}}),
        json!({"params": {}}),
        json!({"page": "p", "seq": -1}),
        json!({"page": "p", "file": "/etc/passwd"}),
    ] {
        let r = s.post("/api/solve", &body);
        assert_eq!(r.status, 400, "{body}: {}", r.text());
        assert!(r.json()["error"].as_str().is_some_and(|e| !e.is_empty()));
    }
    let r = s.post("/api/solve", &json!({"page": "p", "params": {"knots": 500}}));
    assert!(r.json()["error"].as_str().unwrap_or("").contains("[3, 200]"));
    let r = s.request("POST", "/api/solve", Some(b"{not json"));
    assert_eq!(r.status, 400);
    let big = format!(r#"{{"page":"p","params":{{}},"pad":"{}"}}"#, "x".repeat(100_000));
    let r = s.request("POST", "/api/solve", Some(big.as_bytes()));
    assert_eq!(r.status, 413);
    // Still serving.
    assert_eq!(
        s.post("/api/solve", &json!({"page": "p", "params": {}})).status,
        200
    );
}

#[test]
fn the_utility_is_what_aaslip_utility_prints() {
    let s = Server::start();
    let r = s.post(
        "/api/utility",
        &json!({"page": "u", "seq": 1, "params": {"apex_height": 0.95, "alpha": 0}}),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    let cli = cli_json(&["utility", "--json", "--apex-height", "0.95", "--alpha", "0"]);
    let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    assert!(
        close(f(&v["utility_percent"]), f(&cli["utility_percent"]), 1e-7),
        "{} vs {}",
        v["utility_percent"],
        cli["utility_percent"]
    );
    for model in ["aslip", "aaslip"] {
        assert!(close(f(&v[model]["cot"]), f(&cli[model]["cot"]), 1e-9), "{model}");
        assert_eq!(v[model]["family"], cli[model]["family"]);
    }
    assert_eq!(v["command"], "aaslip utility --apex-height 0.95 --alpha 0");
    // The page's solver is reused for the next settle; the result does not depend on it.
    let again = s
        .post(
            "/api/utility",
            &json!({"page": "u", "seq": 2, "params": {"apex_height": 0.95, "alpha": 0}}),
        )
        .json();
    assert!(close(
        f(&again["utility_percent"]),
        f(&cli["utility_percent"]),
        1e-7
    ));
}

#[test]
fn an_overtaken_request_is_dropped_unsolved() {
    let s = Server::start();
    let v = s
        .post("/api/solve", &json!({"page": "c", "seq": 5, "params": {}}))
        .json();
    assert!(v.get("stale").is_none() && v["aaslip"]["status"] == "optimal");
    let v = s
        .post(
            "/api/solve",
            &json!({"page": "c", "seq": 3, "params": {"apex_height": 0.9}}),
        )
        .json();
    assert_eq!(v, json!({"seq": 3, "stale": true}));
    // A burst of one page: the latest is always solved, the others solved or dropped.
    let addr = s.addr.clone();
    let handles: Vec<_> = (10..30u64)
        .map(|seq| {
            let addr = addr.clone();
            std::thread::spawn(move || {
                let body =
                    json!({"page": "c", "seq": seq, "params": {"apex_height": 0.9 + seq as f64 * 0.002}});
                let r =
                    request(&addr, "POST", "/api/solve", Some(body.to_string().as_bytes())).expect("reply");
                (seq, r.status, r.json())
            })
        })
        .collect();
    let replies: Vec<(u64, u16, Value)> = handles.into_iter().map(|h| h.join().expect("thread")).collect();
    for (seq, status, v) in &replies {
        assert_eq!(*status, 200);
        assert_eq!(v["seq"], json!(seq));
        assert!(v["stale"] == json!(true) || v["aaslip"]["status"].is_string());
    }
    let last = replies.iter().find(|r| r.0 == 29).expect("seq 29");
    assert!(
        last.2.get("stale").is_none(),
        "the latest request is solved: {}",
        last.2
    );
}

#[test]
fn the_strip_streams_u_along_apex_height() {
    let s = Server::start();
    let r = s.post(
        "/api/strip",
        &json!({"page": "s", "seq": 1, "params": {"knots": 12}}),
    );
    assert_eq!(r.status, 200);
    assert_eq!(r.header("content-type"), Some("application/x-ndjson"));
    let lines: Vec<Value> = r
        .text()
        .lines()
        .map(|l| serde_json::from_str(l).expect("each line is JSON"))
        .collect();
    assert_eq!(lines.last(), Some(&json!({"seq": 1, "done": true})));
    let points = &lines[..lines.len() - 1];
    assert_eq!(points.len(), 25);
    // Streamed: a chunk per line, not one body at the end.
    assert!(r.chunks >= points.len(), "{} chunks", r.chunks);
    for (i, p) in points.iter().enumerate() {
        assert_eq!(p["index"], json!(i));
        assert!(p.get("utility_percent").is_some(), "{p}");
    }
    let h1 = points
        .iter()
        .find(|p| p["apex_height"] == json!(1.0))
        .expect("h = 1 in the strip");
    let cli = cli_json(&["utility", "--json", "--knots", "12"]);
    let (a, b) = (
        h1["utility_percent"].as_f64().unwrap_or(f64::NAN),
        cli["utility_percent"].as_f64().unwrap_or(f64::NAN),
    );
    assert!(close(a, b, 1e-7), "strip {a}, cli {b}");
}

/// Many clients at once for 10 s: every request is answered (solved, dropped as stale, or 503
/// when too many are in flight), the server keeps answering a probe, and its memory stays
/// bounded.
#[test]
fn a_flood_leaves_the_server_responsive_and_bounded() {
    let s = Server::start();
    let addr = s.addr.clone();
    let rss_start = s.rss_kb();
    let stop = Arc::new(AtomicBool::new(false));
    let (answered, busy, failed) = (
        Arc::new(AtomicUsize::new(0)),
        Arc::new(AtomicUsize::new(0)),
        Arc::new(AtomicUsize::new(0)),
    );
    let seq = Arc::new(AtomicU64::new(1));
    let clients: Vec<_> = (0..96)
        .map(|c| {
            let (addr, stop, answered, busy, failed, seq) =
                (addr.clone(), stop.clone(), answered.clone(), busy.clone(), failed.clone(), seq.clone());
            std::thread::spawn(move || {
                let mut i = 0u64;
                while !stop.load(Ordering::Relaxed) && i < 100_000 {
                    i += 1;
                    let n = seq.fetch_add(1, Ordering::Relaxed);
                    // Many pages (more than the server keeps) and a few bad requests.
                    let (path, body) = match i % 5 {
                        0 => ("/api/solve", json!({"page": format!("f{}", n % 100), "seq": n, "params": {"apex_height": 0.9 + (n % 50) as f64 * 0.004}})),
                        1 => ("/api/solve", json!({"page": format!("g{c}"), "seq": n, "params": {"alpha": (n % 10) as f64 / 10.0}})),
                        2 => ("/api/solve", json!({"page": "x", "params": {"alpha": 7}})),
                        3 => ("/api/utility", json!({"page": format!("g{c}"), "seq": n, "params": {"knots": 10}})),
                        _ => ("/api/params", Value::Null),
                    };
                    let r = if body.is_null() {
                        request(&addr, "GET", path, None)
                    } else {
                        request(&addr, "POST", path, Some(body.to_string().as_bytes()))
                    };
                    match r.map(|r| r.status) {
                        Ok(200) | Ok(400) => answered.fetch_add(1, Ordering::Relaxed),
                        Ok(503) => busy.fetch_add(1, Ordering::Relaxed),
                        _ => failed.fetch_add(1, Ordering::Relaxed),
                    };
                }
            })
        })
        .collect();
    let start = Instant::now();
    let (mut probes, mut rss_max) = (0, 0);
    while start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(500));
        rss_max = rss_max.max(s.rss_kb().unwrap_or(0));
        // The page itself is never refused; the API answers (maybe busy) rather than hangs.
        let page = request(&addr, "GET", "/", None).expect("the page during the flood");
        assert_eq!(page.status, 200);
        probes += 1;
    }
    stop.store(true, Ordering::Relaxed);
    for c in clients {
        c.join().expect("client");
    }
    let r = s.post("/api/solve", &json!({"page": "after", "seq": 1, "params": {}}));
    assert_eq!(r.status, 200);
    assert_eq!(r.json()["aaslip"]["status"], "optimal");
    let (answered, busy, failed) = (
        answered.load(Ordering::Relaxed),
        busy.load(Ordering::Relaxed),
        failed.load(Ordering::Relaxed),
    );
    eprintln!(
        "flood: {answered} answered, {busy} busy (503), {failed} failed, {probes} probes; RSS {rss_start:?} kB at start, {rss_max} kB at most"
    );
    assert_eq!(failed, 0);
    assert!(answered > 0);
    assert!(rss_max < 512 * 1024, "RSS {rss_max} kB");
}

/// With `--max-requests 1`, a strip whose stream is held open takes the one place: a solve is
/// answered 503 with a message, and once the strip's client goes away the solve is served.
#[test]
fn past_max_requests_the_answer_is_busy_until_a_place_frees() {
    use std::io::{Read, Write};
    let s = Server::start_with(&["--max-requests", "1"]);
    // At the default 30 knots the strip's 25 utilities take far longer than one request.
    let body = json!({"page": "b", "seq": 1, "params": {}}).to_string();
    let mut held = std::net::TcpStream::connect(&s.addr).expect("connects");
    let head = format!(
        "POST /api/strip HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        s.addr,
        body.len()
    );
    held.write_all(head.as_bytes()).expect("sends");
    held.write_all(body.as_bytes()).expect("sends");
    // The strip's headers come when it is admitted; it holds its place while it streams.
    let mut seen = Vec::new();
    let mut byte = [0u8; 1];
    while !seen.ends_with(b"\r\n\r\n") {
        let n = held.read(&mut byte).expect("reads the strip's head");
        assert_eq!(n, 1, "the strip's connection closed early");
        seen.push(byte[0]);
    }
    assert!(
        seen.starts_with(b"HTTP/1.1 200"),
        "{}",
        String::from_utf8_lossy(&seen)
    );
    let solve = json!({"page": "b", "seq": 1, "params": {"knots": 12}});
    let busy = s.post("/api/solve", &solve);
    assert_eq!(busy.status, 503, "{}", busy.text());
    assert!(busy.json()["error"].as_str().is_some_and(|m| m.contains("busy")));
    drop(held);
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let r = s.post("/api/solve", &solve);
        if r.status == 200 {
            assert!(r.json()["aslip"]["cot"].is_number(), "{}", r.text());
            break;
        }
        assert_eq!(r.status, 503, "{}", r.text());
        assert!(Instant::now() < deadline, "the strip's place was never freed");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// On the loopback address a request naming another host (a DNS name rebound to 127.0.0.1) is
/// refused; the names of this machine are served.
#[test]
fn a_foreign_host_header_is_refused() {
    let s = Server::start();
    let port = s.addr.rsplit(':').next().expect("a port");
    for host in [
        "attacker.example",
        &format!("attacker.example:{port}"),
        "127.0.0.2:80",
    ] {
        let r = explore_server::request_as(&s.addr, host, "GET", "/api/params", None).expect("answered");
        assert_eq!(r.status, 403, "Host {host}: {}", r.text());
        assert!(r.json()["error"].as_str().is_some_and(|m| m.contains("Host")));
    }
    for host in [
        s.addr.clone(),
        format!("localhost:{port}"),
        format!("LOCALHOST:{port}"),
    ] {
        let r = explore_server::request_as(&s.addr, &host, "GET", "/", None).expect("answered");
        assert_eq!(r.status, 200, "Host {host}");
    }
}

/// Served on another loopback address, the page answers requests naming that address.
#[test]
fn the_loopback_address_served_is_a_name_of_this_machine() {
    let s = Server::start_with(&["--host", "127.0.0.2"]);
    assert!(s.addr.starts_with("127.0.0.2:"), "{}", s.addr);
    let r = explore_server::request_as(&s.addr, &s.addr, "GET", "/", None).expect("answered");
    assert_eq!(r.status, 200);
    let r = explore_server::request_as(&s.addr, "attacker.example", "GET", "/", None).expect("answered");
    assert_eq!(r.status, 403);
}
