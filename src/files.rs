//! Loading the user's TOML files with errors that name the file, the line and column, and what was expected.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// An error in a file the user gave: `path:line:column: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct FileError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line and column, where known.
    pub location: Option<(usize, usize)>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some((line, col)) => {
                write!(f, "{}:{line}:{col}: {}", self.path.display(), self.message)
            }
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl FileError {
    /// An error about the file as a whole.
    pub fn whole(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_owned(),
            location: None,
            message: message.into(),
        }
    }

    /// An error at a location.
    pub fn at(path: &Path, location: Option<(usize, usize)>, message: impl Into<String>) -> Self {
        Self {
            path: path.to_owned(),
            location,
            message: message.into(),
        }
    }
}

/// A TOML source and its path, for locating keys in error messages.
#[derive(Debug, Clone)]
pub struct Source {
    /// Where it came from.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
}

impl Source {
    /// Reads a file; an unreadable or non-UTF-8 file is a [`FileError`].
    pub fn read(path: &Path) -> Result<Self, FileError> {
        let bytes =
            std::fs::read(path).map_err(|e| FileError::whole(path, format!("cannot read: {e}")))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let offset = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(&e.into_bytes()[..offset]).into_owned();
            FileError::at(path, Some(line_col(&text, offset)), "expected UTF-8 text")
        })?;
        Ok(Self {
            path: path.to_owned(),
            text,
        })
    }

    /// A source held in memory (for tests and the editor), named `path`.
    pub fn from_text(path: impl Into<PathBuf>, text: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            text: text.into(),
        }
    }

    /// Deserialises the whole text; a syntax or type error names its line and column.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, FileError> {
        toml::from_str(&self.text).map_err(|e| {
            let location = e.span().map(|s| line_col(&self.text, s.start));
            FileError::at(&self.path, location, e.message().trim().to_owned())
        })
    }

    /// An error at a location (see the `locate_*` helpers).
    pub fn error(&self, location: Option<(usize, usize)>, message: impl Into<String>) -> FileError {
        FileError::at(&self.path, location, message)
    }

    /// Byte ranges of the `n`-th `[[name]]` array-of-tables entry (up to the next table header).
    fn nth_table_range(&self, name: &str, n: usize) -> Option<(usize, usize)> {
        let header = format!("[[{name}]]");
        let mut starts = Vec::new();
        let mut offset = 0;
        let mut all_headers = Vec::new();
        for line in self.text.split_inclusive('\n') {
            let t = line.trim_start();
            if t.starts_with('[') {
                all_headers.push(offset);
                if t.trim_end().starts_with(&header) {
                    starts.push(offset);
                }
            }
            offset += line.len();
        }
        let start = *starts.get(n)?;
        let end = all_headers
            .iter()
            .copied()
            .find(|&h| h > start)
            .unwrap_or(self.text.len());
        Some((start, end))
    }

    /// Byte range of the `[name]` table.
    fn table_range(&self, name: &str) -> Option<(usize, usize)> {
        let header = format!("[{name}]");
        let mut offset = 0;
        let mut start = None;
        for line in self.text.split_inclusive('\n') {
            let t = line.trim();
            if t.starts_with('[') {
                if start.is_some() {
                    return start.map(|s| (s, offset));
                }
                if t.starts_with(&header) {
                    start = Some(offset);
                }
            }
            offset += line.len();
        }
        start.map(|s| (s, self.text.len()))
    }

    /// The first line in `range` where `key` is assigned (`key =`), or the range's start.
    fn key_in(&self, range: (usize, usize), key: &str) -> (usize, usize) {
        let slice = &self.text[range.0..range.1];
        let mut offset = range.0;
        for line in slice.split_inclusive('\n') {
            if let Some(col) = find_key(line, key) {
                return line_col(&self.text, offset + col);
            }
            offset += line.len();
        }
        line_col(&self.text, range.0)
    }

    /// The `n`-th `[[table]]` entry as a TOML text of its own, with the same byte offsets as the whole file
    /// (everything else, its header and its `tag_key` line blanked), and the string value of `tag_key`.
    pub fn isolate_array_table(
        &self,
        table: &str,
        n: usize,
        tag_key: &str,
    ) -> Option<(String, String)> {
        let (start, end) = self.nth_table_range(table, n)?;
        let mut out = String::with_capacity(self.text.len());
        let mut tag = String::new();
        let mut offset = 0;
        for line in self.text.split_inclusive('\n') {
            let inside = offset > start && offset < end;
            let is_tag = inside && find_key(line, tag_key).is_some();
            if is_tag {
                let value = line.split_once('=').map(|(_, v)| v).unwrap_or("");
                tag = value
                    .split('#')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .trim_matches('"')
                    .to_owned();
            }
            if inside && !is_tag {
                out.push_str(line);
            } else {
                // Same byte length, so that spans in `out` are spans in the file.
                for c in line.chars() {
                    if c == '\n' {
                        out.push('\n');
                    } else {
                        out.extend(std::iter::repeat_n(' ', c.len_utf8()));
                    }
                }
            }
            offset += line.len();
        }
        Some((out, tag))
    }

    /// Location of `key` in the `n`-th `[[table]]` entry (or of the entry's header).
    pub fn locate_in_array_table(
        &self,
        table: &str,
        n: usize,
        key: Option<&str>,
    ) -> Option<(usize, usize)> {
        let range = self.nth_table_range(table, n)?;
        Some(match key {
            Some(k) => self.key_in(range, k),
            None => line_col(&self.text, range.0),
        })
    }

    /// Location of the `item`-th inline table `{ ... }` of the array `key` inside the `n`-th `[[table]]`.
    pub fn locate_array_item(
        &self,
        table: &str,
        n: usize,
        key: &str,
        item: usize,
    ) -> Option<(usize, usize)> {
        let range = self.nth_table_range(table, n)?;
        let (line, _) = self.key_in(range, key);
        let key_offset = offset_of_line(&self.text, line)?;
        let rest = &self.text[key_offset..range.1];
        let pos = rest
            .match_indices('{')
            .nth(item)
            .map(|(i, _)| key_offset + i)?;
        Some(line_col(&self.text, pos))
    }

    /// Location of `key` in the `[table]` table, or at top level when `table` is `None`.
    pub fn locate_key(&self, table: Option<&str>, key: &str) -> Option<(usize, usize)> {
        let range = match table {
            Some(t) => self.table_range(t)?,
            None => {
                let end = self.text.lines().scan(0usize, |off, l| {
                    let here = *off;
                    *off += l.len() + 1;
                    Some((here, l))
                });
                let first_table = end
                    .filter(|(_, l)| l.trim_start().starts_with('['))
                    .map(|(o, _)| o)
                    .next();
                (0, first_table.unwrap_or(self.text.len()))
            }
        };
        let slice = &self.text[range.0..range.1];
        slice
            .split_inclusive('\n')
            .scan(range.0, |off, line| {
                let here = *off;
                *off += line.len();
                Some((here, line))
            })
            .find_map(|(off, line)| find_key(line, key).map(|c| line_col(&self.text, off + c)))
    }
}

/// Column (byte offset in `line`) where `key` is assigned as `key =` or `key=`, ignoring comments.
fn find_key(line: &str, key: &str) -> Option<usize> {
    let code = line.split('#').next().unwrap_or("");
    let mut search = 0;
    while let Some(i) = code[search..].find(key) {
        let at = search + i;
        let before_ok = at == 0
            || !code.as_bytes()[at - 1].is_ascii_alphanumeric() && code.as_bytes()[at - 1] != b'_';
        let after = code[at + key.len()..].trim_start();
        if before_ok && after.starts_with('=') && !after.starts_with("==") {
            return Some(at);
        }
        search = at + key.len();
    }
    None
}

fn offset_of_line(text: &str, line: usize) -> Option<usize> {
    if line == 1 {
        return Some(0);
    }
    text.match_indices('\n').nth(line - 2).map(|(i, _)| i + 1)
}

/// 1-based (line, column) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let col = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, col)
}

/// Resolves `rel` against the directory of the file `base`.
pub fn relative_to(base: &Path, rel: &Path) -> PathBuf {
    if rel.is_absolute() {
        rel.to_owned()
    } else {
        base.parent().unwrap_or(Path::new(".")).join(rel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        assert_eq!(line_col("ab\ncd", 0), (1, 1));
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
    }

    #[test]
    fn keys_are_found_in_tables() {
        let s = Source::from_text(
            "m.toml",
            "name = \"a\"\n[[segment]]\nkind = \"hover\"\n\n[[segment]]\nkind = \"x\"\nduration_s = -1\n",
        );
        assert_eq!(
            s.locate_in_array_table("segment", 1, Some("duration_s")),
            Some((7, 1))
        );
        assert_eq!(s.locate_key(None, "name"), Some((1, 1)));
    }
}
