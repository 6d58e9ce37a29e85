//! The bundled web viewer, served on loopback with the flight's gRPC server behind it: its page and the gRPC
//! endpoint answer over plain TCP.

use crate::common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

fn http_get(host_port: &str, path: &str) -> String {
    let mut s =
        TcpStream::connect(host_port).unwrap_or_else(|e| panic!("connect {host_port}: {e}"));
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host_port}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut buf = Vec::new();
    let _ = s.read_to_end(&mut buf);
    String::from_utf8_lossy(&buf).into_owned()
}

fn host_port(url: &str) -> String {
    let rest = url.split("://").nth(1).unwrap();
    rest.split(['/', '?']).next().unwrap().to_owned()
}

#[test]
fn the_web_viewer_page_and_the_grpc_endpoint_answer_on_loopback() {
    let (stream, web) = pvtol_station::app::viewer::serve_web("web-viewer-test").unwrap();
    assert!(web.url.starts_with("http://127.0.0.1:"), "{}", web.url);
    assert!(
        web.url.contains("url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A"),
        "the page points at our gRPC server: {}",
        web.url
    );
    // The page.
    let page = http_get(&host_port(&web.url), "/");
    assert!(
        page.starts_with("HTTP/1.1 200"),
        "{}",
        &page[..page.len().min(300)]
    );
    assert!(
        page.to_lowercase().contains("<html") && page.contains("rerun"),
        "{}",
        &page[..page.len().min(600)]
    );
    // The wasm viewer itself is served too.
    let wasm = http_get(&host_port(&web.url), "/re_viewer_bg.wasm");
    assert!(
        wasm.starts_with("HTTP/1.1 200"),
        "{}",
        &wasm[..wasm.len().min(300)]
    );
    // The gRPC endpoint: an HTTP request gets an HTTP answer from the server (gRPC needs HTTP/2 or gRPC-web).
    let grpc = host_port(&web.grpc_url);
    let answer = http_get(&grpc, "/");
    assert!(answer.starts_with("HTTP/1.1 "), "{answer}");
    // And a real gRPC client (another recording stream) can connect to it and send.
    let client = rerun::RecordingStreamBuilder::new("pvtol-station")
        .connect_grpc_opts(web.grpc_url.clone())
        .unwrap();
    client.log("probe", &rerun::Scalars::single(1.0)).unwrap();
    client.flush_with_timeout(Duration::from_secs(10)).unwrap();
    stream.log("pose/x", &rerun::Scalars::single(0.5)).unwrap();
}

#[test]
fn a_rerun_on_the_path_is_spawned_only_when_its_version_reads_this_sdk_s_stream() {
    use pvtol_station::app::viewer::{parse_rerun_version, sdk_version, version_matches};
    // The SDK is the one Cargo.toml pins.
    let cargo =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap();
    assert!(
        cargo.contains(&format!("rerun = {{ version = \"={}\"", sdk_version())),
        "SDK {}",
        sdk_version()
    );
    // What `rerun --version` prints (the pip package's viewer, 0.36.3).
    let line = "rerun-cli 0.36.3 (base native_viewer web_viewer) [rustc 1.95.0, LLVM 22.1.2] x86_64-unknown-linux-gnu";
    assert_eq!(parse_rerun_version(line), Some("0.36.3"));
    assert_eq!(parse_rerun_version("rerun 0.35.1"), Some("0.35.1"));
    assert_eq!(parse_rerun_version("rerun-cli"), None);
    assert_eq!(parse_rerun_version("ripgrep 14.1.0"), None);
    assert_eq!(parse_rerun_version("rerun-cli unknown"), None);
    assert!(version_matches("0.36.0"));
    assert!(version_matches("0.36.3"));
    assert!(!version_matches("0.35.1"));
    assert!(!version_matches("0.3.6"));
    assert!(!version_matches("1.36.3"));
}

#[test]
fn spawning_a_viewer_of_another_version_is_refused_with_what_to_install() {
    // A `rerun` of another version, first on the PATH.
    let dir = common::scratch("old-rerun");
    let fake = dir.join("rerun");
    std::fs::write(
        &fake,
        "#!/bin/sh\necho 'rerun-cli 0.35.1 (native_viewer) [rustc 1.90.0]'\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = common::bin()
        .args(["--viewer", "spawn", "--screenshot-to"])
        .arg(dir.join("never.png"))
        .env("PATH", path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the rerun on the PATH is 0.35.1")
            && err.contains("pip install rerun-sdk==0.36.3"),
        "{err}"
    );
    assert!(!dir.join("never.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
