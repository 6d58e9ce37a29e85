//! `missions`: the missions built into the program, which `fly NAME` and the window load from any directory.

use std::path::Path;

use super::Failure;
use crate::mission::{BUILTIN, Mission};

/// Prints each built-in mission: its name, duration and what it is (the file's first comment line).
pub fn run() -> Result<(), Failure> {
    crate::outln!("built-in missions (fly NAME, or a mission file's path):");
    for (name, text) in BUILTIN {
        let m = Mission::load(Path::new(name))?;
        let what = text
            .lines()
            .find_map(|l| l.strip_prefix('#'))
            .map(str::trim)
            .unwrap_or("");
        crate::outln!("  {name:<12} {:>6.1} s  {what}", m.duration_s());
    }
    Ok(())
}
