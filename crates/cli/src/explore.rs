//! `aaslip explore`: a local web page where both models re-solve while a slider moves.
//!
//! The server ([`server`]) serves a page built into the binary and a small JSON API; the request
//! parameters are checked by the CLI's own flag parsers ([`request`]), so a bad value gets the
//! message `aaslip utility` would print.

mod request;
mod server;
mod words;

use std::net::{IpAddr, SocketAddr};

use clap::Args;

use crate::error::CliError;
use crate::output::{eprint_line, print};

/// `aaslip explore`: the live page.
#[derive(Debug, Clone, Args)]
pub struct ExploreArgs {
    /// Port to listen on (0: any free port; the address is printed)
    #[arg(long, value_name = "P", default_value_t = 8737)]
    pub port: u16,
    /// Address to listen on; only this machine can reach the default
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// Open the page in the default browser
    #[arg(long)]
    pub open: bool,
    /// API requests in flight at once; more are answered 503 (busy)
    #[arg(long, value_name = "N", default_value_t = server::MAX_REQUESTS,
          value_parser = clap::value_parser!(u64).range(1..=4096))]
    pub max_requests: u64,
}

/// Run `aaslip explore` until interrupted; returns the exit code.
pub fn run_explore(args: &ExploreArgs) -> Result<u8, CliError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(server::Limits::default().solve_threads + 4)
        .enable_all()
        .build()
        .map_err(|e| CliError::io(format!("cannot start the server's threads: {e}")))?;
    runtime.block_on(async {
        let addr = SocketAddr::new(args.host, args.port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| CliError::io(format!("cannot listen on {addr} (--host, --port): {e}")))?;
        let bound = listener
            .local_addr()
            .map_err(|e| CliError::io(format!("cannot read the listening address: {e}")))?;
        let url = format!("http://{bound}/");
        print(&format!("aaslip explore: serving {url} (Ctrl-C stops)\n"))?;
        if args.open {
            open_browser(&url);
        }
        let limits = server::Limits {
            max_requests: usize::try_from(args.max_requests).unwrap_or(usize::MAX),
            ..server::Limits::default()
        };
        server::serve(listener, limits)
            .await
            .map_err(|e| CliError::io(format!("the server stopped: {e}")))
    })?;
    Ok(crate::error::EXIT_OK)
}

/// Opens `url` in the default browser; a failure is a warning, the server runs on.
fn open_browser(url: &str) {
    let program = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(windows) {
        "explorer"
    } else {
        "xdg-open"
    };
    let spawned = std::process::Command::new(program)
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if let Err(e) = spawned {
        eprint_line(&format!(
            "warning: cannot open a browser ({program}: {e}); open {url} yourself"
        ));
    }
}
