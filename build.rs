//! Records the git commit the program is built from (where the source is a git checkout), so that every
//! recording can name it.
//!
//! Cargo reruns a build script whenever a path named in `rerun-if-changed` is missing, so only paths that
//! exist are watched: HEAD, `refs/heads` (a directory: cargo scans it, so a commit that writes a loose ref
//! is seen) and `packed-refs` where the checkout has one. Git itself says where they are (a worktree's
//! `.git` is a file, not a directory).

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_owned())
}

/// The paths whose change can move HEAD's commit, those that exist now.
fn watched() -> Vec<PathBuf> {
    let mut paths = Vec::new();
    let Some(head) = git(&["rev-parse", "--git-path", "HEAD"]) else {
        return paths;
    };
    paths.push(PathBuf::from(head));
    if let Some(packed) = git(&["rev-parse", "--git-path", "packed-refs"]) {
        paths.push(PathBuf::from(packed));
    }
    if let Some(heads) = git(&["rev-parse", "--git-path", "refs/heads"]) {
        paths.push(PathBuf::from(heads));
    }
    paths.retain(|p| Path::new(p).exists());
    paths
}

fn main() {
    // Always name build.rs itself, so that no watched path at all (not a git checkout) does not mean
    // "rerun on any change in the package".
    println!("cargo:rerun-if-changed=build.rs");
    for p in watched() {
        println!("cargo:rerun-if-changed={}", p.display());
    }
    let commit = git(&["rev-parse", "HEAD"])
        .filter(|s| s.len() == 40 && s.bytes().all(|b| b.is_ascii_hexdigit()));
    if let Some(c) = commit {
        println!("cargo:rustc-env=PVTOL_GIT_COMMIT={c}");
    }
}
