//! The missions built into the program, and the text of a mission named by a path: the file, or the
//! built-in it names.

use std::path::Path;

use crate::files::{FileError, Source};

/// The missions shipped with the program, built into it: (name, TOML text). `Mission::load` finds them by
/// name (`ellipse`) or by their path in the repository (`missions/ellipse.toml`) where no such file exists.
pub const BUILTIN: [(&str, &str); 8] = [
    ("climb-turn", include_str!("../../missions/climb-turn.toml")),
    ("ellipse", include_str!("../../missions/ellipse.toml")),
    ("ellipse45", include_str!("../../missions/ellipse45.toml")),
    ("hover", include_str!("../../missions/hover.toml")),
    ("orbit", include_str!("../../missions/orbit.toml")),
    (
        "positioning",
        include_str!("../../missions/positioning.toml"),
    ),
    (
        "positioning-arrival",
        include_str!("../../missions/positioning-arrival.toml"),
    ),
    ("square3d", include_str!("../../missions/square3d.toml")),
];

/// The built-in mission `path` names: its bare name, or `missions/NAME.toml`.
pub fn builtin(path: &Path) -> Option<&'static (&'static str, &'static str)> {
    let s = path.to_str()?;
    let name = s
        .strip_prefix("missions/")
        .and_then(|r| r.strip_suffix(".toml"))
        .unwrap_or(s);
    BUILTIN.iter().find(|(n, _)| *n == name)
}

/// The text of the mission at `path`: the file, or where no such file exists the built-in mission it
/// names (`ellipse`, `missions/ellipse.toml`); what every reader of a mission file (the flights, the
/// window's editor) goes through.
pub fn source(path: &Path) -> Result<Source, FileError> {
    // Something is there (a file, or a link that leads nowhere or in a loop): read it, and say why not.
    if path.exists() || path.symlink_metadata().is_ok() {
        return Source::read(path);
    }
    match builtin(path) {
        Some((_, text)) => Ok(Source::from_text(path, *text)),
        None => {
            // A path whose file name is a built-in's (`/somewhere/missions/hover`) is no name of it: say how
            // it is named, rather than list it as if it had not been asked for.
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let hint = match BUILTIN.iter().find(|(n, _)| *n == stem) {
                Some((n, _)) => format!(
                    "; the built-in mission {n} is named `{n}` or `missions/{n}.toml`, not by this path"
                ),
                None => String::new(),
            };
            Err(FileError::whole(
                path,
                format!(
                    "cannot read: no such file, and not a built-in mission (built in: {}){hint}",
                    BUILTIN.map(|(n, _)| n).join(", ")
                ),
            ))
        }
    }
}
