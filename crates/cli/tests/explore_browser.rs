//! `aaslip explore` in a real browser: headless Chromium driven through chromedriver.
//!
//! `#[ignore]`d: it needs Chromium and a running chromedriver; `.ci/browser` installs both and
//! runs this (`WEBDRIVER_URL`, default `http://127.0.0.1:9515`; `CHROMIUM`, default
//! `/usr/bin/chromium`; `EXPLORE_SCREENSHOT`, where to save the screenshot, default
//! `target/explore.png`).

mod common;
mod explore_server;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use common::{run, stderr};
use explore_server::Server;
use fantoccini::actions::{InputSource, MouseActions, PointerAction, MOUSE_BUTTON_LEFT};
use fantoccini::key::Key;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{json, Value};

fn cli_json(args: &[&str]) -> Value {
    let o = run(args);
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}: {}", stderr(&o)))
}

async fn js(c: &Client, script: &str) -> Value {
    c.execute(script, vec![])
        .await
        .unwrap_or_else(|e| panic!("{script}: {e}"))
}

/// Polls `script` until it returns true (60 s at most: the machine may be loaded).
async fn wait_for(c: &Client, what: &str, script: &str) {
    let start = Instant::now();
    while js(c, script).await != json!(true) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

const UTILITY_SHOWN: &str = "const s = window.explore && window.explore.state; \
     return !!s && s.utilSeq === s.seq && document.getElementById('source').dataset.kind === 'utility';";

async fn text(c: &Client, id: &str) -> String {
    c.find(Locator::Id(id))
        .await
        .unwrap_or_else(|e| panic!("#{id}: {e}"))
        .text()
        .await
        .unwrap_or_default()
}

/// What the page shows against what `aaslip utility --json` prints for `flags`.
async fn check_against_cli(c: &Client, flags: &[&str]) {
    let mut args = vec!["utility", "--json"];
    args.extend_from_slice(flags);
    let cli = cli_json(&args);
    for model in ["aslip", "aaslip"] {
        let expected = format!("{:.6}", cli[model]["cot"].as_f64().unwrap_or(f64::NAN));
        assert_eq!(
            text(c, &format!("cot-{model}")).await,
            expected,
            "{model} CoT at {flags:?}"
        );
    }
    let u = cli["utility_percent"].as_f64().unwrap_or(f64::NAN);
    assert_eq!(text(c, "utility").await, format!("{u:.3} %"), "U at {flags:?}");
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((p / 100.0) * (sorted.len() as f64 - 1.0)).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

#[tokio::test(flavor = "current_thread")]
#[ignore = "needs chromium and a running chromedriver: run by .ci/browser"]
async fn the_page_solves_animates_and_follows_the_slider() {
    let server = Server::start();
    let webdriver = std::env::var("WEBDRIVER_URL").unwrap_or_else(|_| "http://127.0.0.1:9515".into());
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    let profile = tempfile::tempdir().expect("a fresh profile folder");
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                format!("--user-data-dir={}", profile.path().display()), "--window-size=1400,1300",
            ],
        }),
    );
    let c = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&webdriver)
        .await
        .unwrap_or_else(|e| panic!("chromedriver at {webdriver}: {e}"));
    c.goto(&server.url()).await.expect("the page loads");

    // The nominal gait, and once settled what `aaslip utility` prints for it.
    wait_for(&c, "the nominal utility", UTILITY_SHOWN).await;
    check_against_cli(&c, &[]).await;

    // Drag the apex-height slider (0.6 to 1.3) towards 0.95, then step to it with the arrow keys.
    let slider = c
        .find(Locator::Id("slider-apex_height"))
        .await
        .expect("the slider");
    let (x, y, w, h) = slider.rectangle().await.expect("its box");
    let thumb = 8.0; // half a thumb: the track runs from x + thumb to x + w - thumb
    let at = |v: f64| x + thumb + (v - 0.6) / 0.7 * (w - 2.0 * thumb);
    let mut drag = MouseActions::new("mouse".into())
        .then(PointerAction::MoveTo {
            duration: None,
            x: at(1.0),
            y: y + h / 2.0,
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        });
    for i in 1..=10 {
        let v = 1.0 - 0.05 * f64::from(i) / 10.0;
        drag = drag.then(PointerAction::MoveTo {
            duration: Some(Duration::from_millis(30)),
            x: at(v),
            y: y + h / 2.0,
        });
    }
    drag = drag.then(PointerAction::Up {
        button: MOUSE_BUTTON_LEFT,
    });
    c.perform_actions(drag).await.expect("the drag");
    let value = |s: Value| s.as_str().and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
    let read = "return document.getElementById('slider-apex_height').value;";
    let dragged = value(js(&c, read).await);
    assert!(
        (dragged - 0.95).abs() < 0.05,
        "the drag moved the slider to {dragged}"
    );
    for _ in 0..40 {
        let v = value(js(&c, read).await);
        if (v - 0.95).abs() < 1e-9 {
            break;
        }
        let key = if v > 0.95 { Key::Left } else { Key::Right };
        slider
            .send_keys(&char::from(key).to_string())
            .await
            .expect("a key");
    }
    assert_eq!(value(js(&c, read).await), 0.95);
    wait_for(&c, "the utility at 0.95", UTILITY_SHOWN).await;
    check_against_cli(&c, &["--apex-height", "0.95"]).await;

    // The animation draws: the canvas is not blank and changes between frames.
    let pixels = "const cv = document.getElementById('anim'); \
        const d = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data; \
        let h = 0, ink = 0; for (let i = 0; i < d.length; i += 4) { h = (h * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2] + d[i + 3]) >>> 0; if (d[i + 3]) ink++; } \
        return [h, ink];";
    let first = js(&c, pixels).await;
    tokio::time::sleep(Duration::from_millis(400)).await;
    let second = js(&c, pixels).await;
    assert!(
        first[1].as_u64().unwrap_or(0) > 1000,
        "the canvas has ink: {first}"
    );
    assert_ne!(first[0], second[0], "the animation moves between frames");

    // Wait for the strip, then the screenshot for the README.
    wait_for(
        &c,
        "the strip",
        "return document.getElementById('strip-status').textContent.startsWith('U against');",
    )
    .await;
    let png = c.screenshot().await.expect("a screenshot");
    let shot = std::env::var_os("EXPLORE_SCREENSHOT").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/explore.png"),
        PathBuf::from,
    );
    study::atomic::write_atomic(&shot, &[], |w| w.write_all(&png)).expect("the screenshot is saved");
    eprintln!("screenshot: {}", shot.display());

    // Latency from an input event to the first frame showing its solve, N = 30, 30 inputs.
    js(&c, "window.explore.latencies.length = 0; return true;").await;
    for i in 0..30 {
        let key = if i % 2 == 0 { Key::Right } else { Key::Left };
        slider
            .send_keys(&char::from(key).to_string())
            .await
            .expect("a key");
        tokio::time::sleep(Duration::from_millis(150)).await;
    }
    wait_for(
        &c,
        "every input shown",
        "return window.explore.state.events.length === 0;",
    )
    .await;
    let mut lat: Vec<f64> = js(&c, "return window.explore.latencies;")
        .await
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    assert_eq!(lat.len(), 30, "one latency per input");
    lat.sort_by(f64::total_cmp);
    eprintln!(
        "input to first new frame, N = 30, 30 inputs: median {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        percentile(&lat, 50.0),
        percentile(&lat, 95.0),
        lat[lat.len() - 1]
    );
    c.close().await.expect("the session ends");
}
