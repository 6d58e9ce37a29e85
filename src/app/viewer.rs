//! Where the window's telemetry streams: a `rerun` viewer spawned from the PATH, one already running
//! (connect), or Rerun's bundled web viewer served on loopback (the `rerun` crate's `web_viewer` feature ships
//! it, so it works offline) with the flight's own gRPC server behind it.

use rerun::RecordingStream;

use crate::telemetry::{self, APP_ID, Targets};

/// Rerun's web viewer and the gRPC server it reads from, both on loopback.
pub struct WebViewer {
    /// Address of the web viewer page, already pointing at the gRPC server.
    pub url: String,
    /// The gRPC proxy the page connects to.
    pub grpc_url: String,
    /// The HTTP server (dropping it stops the page).
    _server: re_web_viewer_server::WebViewerServer,
}

/// The live stream and what the window says about it.
pub struct Live {
    /// The recording stream the flight loop logs to.
    pub stream: Option<RecordingStream>,
    /// One line for the status bar.
    pub description: String,
    /// The web viewer, when serving one.
    pub web: Option<WebViewer>,
}

fn free_port() -> Result<u16, String> {
    let l = std::net::TcpListener::bind("127.0.0.1:0")
        .map_err(|e| format!("no free port on 127.0.0.1: {e}"))?;
    l.local_addr().map(|a| a.port()).map_err(|e| e.to_string())
}

/// Serves the flight's telemetry over gRPC and Rerun's web viewer over HTTP, both on 127.0.0.1.
pub fn serve_web(name: &str) -> Result<(RecordingStream, WebViewer), String> {
    let grpc_port = free_port()?;
    let stream = rerun::RecordingStreamBuilder::new(APP_ID)
        .recording_name(name)
        .serve_grpc_opts("127.0.0.1", grpc_port, Default::default())
        .map_err(|e| format!("cannot serve gRPC on 127.0.0.1:{grpc_port}: {e}"))?;
    let grpc_url = format!("rerun+http://127.0.0.1:{grpc_port}/proxy");
    let server = rerun::serve_web_viewer(rerun::web_viewer::WebViewerConfig {
        bind_ip: "127.0.0.1".into(),
        web_port: re_web_viewer_server::WebViewerServerPort::AUTO,
        connect_to: vec![grpc_url.clone()],
        open_browser: false,
        ..Default::default()
    })
    .map_err(|e| format!("cannot serve the web viewer: {e}"))?;
    let url = format!("{}?url={}", server.server_url(), percent(&grpc_url));
    Ok((
        stream,
        WebViewer {
            url,
            grpc_url,
            _server: server,
        },
    ))
}

fn percent(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

/// Whether a `rerun` executable is on the PATH.
pub fn rerun_on_path() -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("rerun").is_file()))
}

/// The version a `rerun --version` line names (`rerun-cli 0.36.3 (...)` gives `0.36.3`).
pub fn parse_rerun_version(line: &str) -> Option<&str> {
    let mut words = line.split_whitespace();
    let first = words.next()?;
    if !first.starts_with("rerun") {
        return None;
    }
    words
        .next()
        .filter(|v| v.split('.').take(2).all(|p| p.parse::<u32>().is_ok()))
}

/// The version of the Rerun SDK this program logs with.
pub fn sdk_version() -> String {
    rerun::build_info().version.to_string()
}

/// Whether a viewer of version `v` reads what this SDK sends: the same major and minor version.
pub fn version_matches(v: &str) -> bool {
    let minor = |s: &str| s.split('.').take(2).collect::<Vec<_>>().join(".");
    minor(v) == minor(&sdk_version())
}

/// The version of the `rerun` on the PATH, if there is one that answers `--version`.
pub fn rerun_version_on_path() -> Option<String> {
    if !rerun_on_path() {
        return None;
    }
    let out = std::process::Command::new("rerun")
        .arg("--version")
        .stdin(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    parse_rerun_version(text.lines().next()?).map(str::to_owned)
}

/// Where the window's telemetry goes: `--viewer spawn|web|connect[=URL]|none`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ViewerChoice {
    /// Spawn a `rerun` viewer from the PATH (or use one running).
    Spawn,
    /// Serve Rerun's web viewer on loopback.
    Web,
    /// Stream to a viewer at this gRPC URL.
    Connect(String),
    /// No viewer.
    None,
}

impl std::str::FromStr for ViewerChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "spawn" => Ok(Self::Spawn),
            "web" => Ok(Self::Web),
            "none" => Ok(Self::None),
            "connect" => Ok(Self::Connect(telemetry::DEFAULT_CONNECT_URL.to_owned())),
            c => match c.strip_prefix("connect=") {
                Some(url) if !url.is_empty() => Ok(Self::Connect(url.to_owned())),
                _ => Err(format!(
                    "expected spawn, web, connect=URL or none, got `{s}`"
                )),
            },
        }
    }
}

/// Why the chosen viewer could not be started.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ViewerError {
    /// `--viewer spawn` with a `rerun` of another version on the PATH: it cannot read this stream.
    #[error("{0}")]
    WrongVersion(String),
    /// The viewer or its servers could not be started (ports, processes).
    #[error("{0}")]
    Failed(String),
}

/// Starts the viewer chosen by `--viewer` (default: spawn when a `rerun` of the SDK's version (0.36) is on
/// the PATH, else web).
pub fn start(choice: Option<ViewerChoice>, name: &str) -> Result<Live, ViewerError> {
    let on_path = if choice.is_none() {
        rerun_version_on_path()
    } else {
        None
    };
    if let Some(v) = on_path.as_deref().filter(|v| !version_matches(v)) {
        crate::errln!(
            "the rerun on the PATH is {v}, which cannot read this program's {} stream: serving the web viewer instead",
            sdk_version()
        );
    }
    let choice = choice.unwrap_or(if on_path.as_deref().is_some_and(version_matches) {
        ViewerChoice::Spawn
    } else {
        ViewerChoice::Web
    });
    let connect = |url: String, description: String| -> Result<Live, ViewerError> {
        let stream = telemetry::open_stream(
            &Targets {
                save: None,
                connect: Some(url),
            },
            name,
        )
        .map_err(|e| ViewerError::Failed(e.to_string()))?;
        Ok(Live {
            stream: Some(stream),
            description,
            web: None,
        })
    };
    match choice {
        ViewerChoice::None => Ok(Live {
            stream: None,
            description: "none".into(),
            web: None,
        }),
        ViewerChoice::Spawn => {
            let found = on_path.or_else(rerun_version_on_path);
            if let Some(v) = found.as_deref().filter(|v| !version_matches(v)) {
                return Err(ViewerError::WrongVersion(format!(
                    "--viewer spawn: the rerun on the PATH is {v}; this program streams Rerun {} data, which it \
                     cannot read: `pip install rerun-sdk=={}`, or use --viewer web",
                    sdk_version(),
                    sdk_version()
                )));
            }
            // Wait until the viewer listens: its window is open by then, so ours opens after it and on top.
            // (eframe stops running the UI of a window that is fully covered, which is what a viewer
            // opening later over it does on a display without a window manager, e.g. Xvfb.)
            rerun::spawn(&rerun::SpawnOptions {
                wait_for_bind: true,
                ..Default::default()
            })
            .map_err(|e| ViewerError::Failed(format!("--viewer spawn: {e}")))?;
            connect(
                telemetry::DEFAULT_CONNECT_URL.to_owned(),
                format!("rerun viewer at {}", telemetry::DEFAULT_CONNECT_URL),
            )
        }
        ViewerChoice::Web => {
            let (stream, web) = serve_web(name).map_err(ViewerError::Failed)?;
            Ok(Live {
                stream: Some(stream),
                description: format!("web viewer at {}", web.url),
                web: Some(web),
            })
        }
        ViewerChoice::Connect(url) => connect(url.clone(), format!("connected to {url}")),
    }
}
