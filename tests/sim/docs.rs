//! The commands the README and `docs/` show run as written: every line of a `sh` block is a `pvtol-station`
//! command (or `cargo run --release -- ...`), run against the built binary in a scratch directory per block,
//! and must exit 0 (or the code its comment names: `# exit 1: ...`). A `console` block needs a display, a
//! drone, a long-running server or another program; its lines must be in [`NOT_RUN`] with the reason, so no
//! command is left out unnoticed.

use crate::common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The lines of `console` blocks, and why the test does not run them.
const NOT_RUN: &[(&str, &str)] = &[
    ("cargo run --release", "opens the window: needs a display"),
    ("cargo test --all-targets", "the test suite itself"),
    ("cargo build --release", "a build, not a command of ours"),
    (
        "pvtol-station gains tune positioning-arrival --model ardrone --seeds 3 --budget 500",
        "two minutes of both cores in the release build (tests/sim/tune.rs tunes smaller)",
    ),
    (
        "target/release/pvtol-station",
        "opens the window: needs a display",
    ),
    (
        "pvtol-station fly hover --drone 192.168.1.1",
        "needs a real AR.Drone",
    ),
    (
        "pvtol-station --drone 192.168.1.1 --mission ellipse",
        "opens the window on a real AR.Drone",
    ),
    (
        "pip install rerun-sdk==0.36.3",
        "installs the viewer from PyPI",
    ),
    ("rerun flight.rrd", "the viewer: needs a display"),
    ("rerun ellipse.rrd", "the viewer: needs a display"),
    (
        "cargo run --release -- sim-drone --loss 0.1 --latency-ms 50 --seed 7",
        "a server that runs until stopped (tests/realtime/loopback.rs flies against it)",
    ),
    (
        "cargo run --release -- fly missions/ellipse.toml --drone 127.0.0.1 --save ellipse-udp.rrd",
        "needs the sim-drone above in another terminal (tests/realtime/loopback.rs does this)",
    ),
    (
        "pvtol-station replay flight.csv --loss 0.1 --json",
        "needs a flight log (the real one is not in the repository; tests/sim/real_flight.rs replays one of its shape)",
    ),
    (
        "pvtol-station replay flight.csv",
        "needs a flight log (the real one is not in the repository; tests/sim/real_flight.rs replays one of its shape)",
    ),
    (
        "pvtol-station replay flight.csv --full --loss 0.1",
        "needs a flight log (the real one is not in the repository; tests/sim/real_flight.rs replays one of its shape)",
    ),
    (
        "pvtol-station replay flight.csv --udp --speed 4",
        "needs a flight log (the real one is not in the repository; tests/sim/real_flight.rs replays one of its shape)",
    ),
    (
        "pvtol-station replay flight.csv --identify --json",
        "needs a flight log (the real one is not in the repository; tests/sim/real_flight.rs replays one of its shape)",
    ),
    (
        "rm tests/golden/hover.rrd && cargo run --release -- fly missions/hover.toml --save tests/golden/hover.rrd",
        "re-records the golden file in the repository, deliberately",
    ),
];

/// One fenced block: its file, its info string and its command lines (comments and blank lines dropped).
struct Block {
    file: PathBuf,
    kind: String,
    lines: Vec<String>,
}

fn blocks(file: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut out = Vec::new();
    let mut current: Option<Block> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if let Some(info) = trimmed.strip_prefix("```") {
            match current.take() {
                Some(b) => out.push(b),
                None => {
                    current = Some(Block {
                        file: file.to_owned(),
                        kind: info.trim().to_owned(),
                        lines: Vec::new(),
                    })
                }
            }
            continue;
        }
        if let Some(b) = current.as_mut()
            && !trimmed.is_empty()
            && !trimmed.starts_with('#')
        {
            b.lines.push(trimmed.to_owned());
        }
    }
    out
}

fn documents() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// The command of a line and the exit code its comment expects (0 unless `# exit N`).
fn command(line: &str) -> (&str, i32) {
    let (cmd, comment) = match line.find(" #") {
        Some(i) => (line[..i].trim(), line[i + 2..].trim()),
        None => (line.trim(), ""),
    };
    let code = comment
        .strip_prefix("exit ")
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    (cmd, code)
}

/// Runs one command line of ours in `dir`, killing it after `limit`.
fn run(dir: &Path, args: &[&str], limit: Duration) -> (Option<i32>, String) {
    let mut child = common::bin()
        .current_dir(dir)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            if let Some(mut e) = child.stderr.take() {
                let _ = e.read_to_string(&mut err);
            }
            return (status.code(), err);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return (None, format!("still running after {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn every_sh_command_in_the_readme_and_docs_runs_as_written() {
    let all: Vec<Block> = documents().iter().flat_map(|f| blocks(f)).collect();
    let runnable: Vec<&Block> = all.iter().filter(|b| b.kind == "sh").collect();
    assert!(
        runnable.len() >= 6,
        "{} sh blocks: the docs lost their examples?",
        runnable.len()
    );
    let failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = runnable
            .iter()
            .enumerate()
            .map(|(k, b)| {
                s.spawn(move || {
                    let dir = common::scratch(&format!("docs-{k}"));
                    let mut failed = Vec::new();
                    for line in &b.lines {
                        let (cmd, want) = command(line);
                        let args = cmd
                            .strip_prefix("pvtol-station ")
                            .or_else(|| cmd.strip_prefix("cargo run --release -- "));
                        let Some(args) = args else {
                            failed.push(format!(
                                "{}: `{cmd}` is not a pvtol-station command: put it in a console block",
                                b.file.display()
                            ));
                            continue;
                        };
                        let args: Vec<&str> = args.split_whitespace().collect();
                        let (code, err) = run(&dir, &args, Duration::from_secs(300));
                        if code != Some(want) {
                            let cut: String = err.chars().take(600).collect();
                            failed.push(format!(
                                "{}: `{cmd}` exited {code:?}, expected {want}: {cut}",
                                b.file.display()
                            ));
                        }
                    }
                    let _ = std::fs::remove_dir_all(&dir);
                    failed
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_console_command_is_listed_with_the_reason_it_is_not_run() {
    let all: Vec<Block> = documents().iter().flat_map(|f| blocks(f)).collect();
    let mut shown = Vec::new();
    for b in all.iter().filter(|b| b.kind == "console") {
        for line in &b.lines {
            let (cmd, _) = command(line);
            assert!(
                NOT_RUN.iter().any(|(c, _)| *c == cmd),
                "{}: `{cmd}` is in a console block but not in NOT_RUN (run it in a sh block, or say why not)",
                b.file.display()
            );
            shown.push(cmd.to_owned());
        }
    }
    for (cmd, why) in NOT_RUN {
        assert!(
            shown.iter().any(|s| s == cmd),
            "NOT_RUN lists `{cmd}` ({why}), which no document shows any more"
        );
    }
    // Every fenced block is one of the kinds this test knows.
    for b in &all {
        assert!(
            ["sh", "console", "toml", "text", "python", "matlab"].contains(&b.kind.as_str()),
            "{}: a ```{} block: use sh (run by this test), console (not run) or a data format",
            b.file.display(),
            b.kind
        );
    }
}
