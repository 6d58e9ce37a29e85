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
        // The path as the user may have typed it, escaped: a name can hold a newline or a terminal's codes.
        let path = crate::text::clip(&self.path.display().to_string());
        match self.location {
            Some((line, col)) => write!(f, "{path}:{line}:{col}: {}", self.message),
            None => write!(f, "{path}: {}", self.message),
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

/// The largest text file read (a mission, gains, a profile): 4 MiB, far beyond any hand-written one.
pub const MAX_TEXT_BYTES: u64 = 4 << 20;

/// What a path that is not a regular file is, in words.
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if meta.is_dir() {
        "a directory"
    } else {
        "something other than a file"
    }
}

impl Source {
    /// Reads a file; an unreadable or non-UTF-8 file is a [`FileError`].
    pub fn read(path: &Path) -> Result<Self, FileError> {
        Self::read_at_most(path, MAX_TEXT_BYTES)
    }

    /// [`Self::read`] with another size limit, bytes (a flight log is larger than a hand-written file).
    pub fn read_at_most(path: &Path, max_bytes: u64) -> Result<Self, FileError> {
        use std::io::Read as _;
        // A FIFO or a device would block or never end: only regular files (or links to them) are read, and
        // no more of them than a text file of the user's can hold.
        let meta = std::fs::metadata(path)
            .map_err(|e| FileError::whole(path, format!("cannot read: {e}")))?;
        if !meta.is_file() {
            return Err(FileError::whole(
                path,
                format!("expected a regular file, found {}", file_kind(&meta)),
            ));
        }
        let file = std::fs::File::open(path)
            .map_err(|e| FileError::whole(path, format!("cannot read: {e}")))?;
        let mut bytes = Vec::new();
        file.take(max_bytes + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| FileError::whole(path, format!("cannot read: {e}")))?;
        if bytes.len() as u64 > max_bytes {
            return Err(FileError::whole(
                path,
                format!(
                    "{} bytes: expected a text file of at most {max_bytes} bytes",
                    meta.len()
                ),
            ));
        }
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

    /// Byte range of the `n`-th `[[name]]` array-of-tables entry: from its header to the end of its last
    /// value (spans of the `toml` crate's parse).
    fn nth_table_range(&self, name: &str, n: usize) -> Option<(usize, usize)> {
        let doc = toml::de::DeTable::parse(&self.text).ok()?;
        let entry = array_tables(doc.get_ref(), name)?.into_iter().nth(n)?;
        let first = entry.iter().map(|(k, _)| k.span().start).min()?;
        let end = entry.iter().map(|(_, v)| v.span().end).max()?;
        // The header is the last `[[name]]` before the entry's first key.
        let start = self.text[..first].rfind(&format!("[[{name}]]"))?;
        Some((start, end))
    }

    /// Location of `path` (a key, or a table and a key: `["params", "mass_kg"]`) in the document.
    pub fn locate_path(&self, path: &[&str]) -> Option<(usize, usize)> {
        let doc = toml::de::DeTable::parse(&self.text).ok()?;
        let mut table = doc.get_ref();
        let (last, tables) = path.split_last()?;
        for t in tables {
            match &find(table, t)?.1.get_ref() {
                toml::de::DeValue::Table(inner) => table = inner,
                _ => return None,
            }
        }
        let (key, _) = find(table, last)?;
        Some(line_col(&self.text, key.span().start))
    }

    /// The `n`-th `[[table]]` entry as a TOML text of its own, with the same byte offsets as the whole file
    /// (everything else, its header and its `tag_key` assignment blanked), and the string value of `tag_key`.
    pub fn isolate_array_table(
        &self,
        table: &str,
        n: usize,
        tag_key: &str,
    ) -> Option<(String, String)> {
        let (start, end) = self.nth_table_range(table, n)?;
        let doc = toml::de::DeTable::parse(&self.text).ok()?;
        let entry = array_tables(doc.get_ref(), table)?.into_iter().nth(n)?;
        let (tag, blank) = match find(entry, tag_key) {
            Some((k, v)) => {
                let tag = match v.get_ref() {
                    toml::de::DeValue::String(s) => s.to_string(),
                    _ => String::new(),
                };
                (tag, Some((k.span().start, v.span().end)))
            }
            None => (String::new(), None),
        };
        let header_end = self.text[start..]
            .find('\n')
            .map_or(self.text.len(), |i| start + i);
        // Same byte length, so that spans in `out` are spans in the file.
        let out: String = self
            .text
            .char_indices()
            .map(|(i, c)| {
                let keep =
                    i >= header_end && i < end && !blank.is_some_and(|(a, b)| i >= a && i < b);
                match c {
                    '\n' => "\n".to_owned(),
                    c if keep => c.to_string(),
                    c => " ".repeat(c.len_utf8()),
                }
            })
            .collect();
        Some((out, tag))
    }

    /// Location of `key` in the `n`-th `[[table]]` entry (or of the entry's header).
    pub fn locate_in_array_table(
        &self,
        table: &str,
        n: usize,
        key: Option<&str>,
    ) -> Option<(usize, usize)> {
        let doc = toml::de::DeTable::parse(&self.text).ok()?;
        let entry = array_tables(doc.get_ref(), table)?.into_iter().nth(n)?;
        match key.and_then(|k| find(entry, k)) {
            Some((k, _)) => Some(line_col(&self.text, k.span().start)),
            None => self
                .nth_table_range(table, n)
                .map(|(start, _)| line_col(&self.text, start)),
        }
    }

    /// Location of the `item`-th element of the array `key` inside the `n`-th `[[table]]`.
    pub fn locate_array_item(
        &self,
        table: &str,
        n: usize,
        key: &str,
        item: usize,
    ) -> Option<(usize, usize)> {
        let doc = toml::de::DeTable::parse(&self.text).ok()?;
        let entry = array_tables(doc.get_ref(), table)?.into_iter().nth(n)?;
        let (_, value) = find(entry, key)?;
        match value.get_ref() {
            toml::de::DeValue::Array(items) => items
                .get(item)
                .map(|v| line_col(&self.text, v.span().start)),
            _ => None,
        }
    }

    /// Location of `key` in the `[table]` table, or at top level when `table` is `None`.
    pub fn locate_key(&self, table: Option<&str>, key: &str) -> Option<(usize, usize)> {
        match table {
            Some(t) => self.locate_path(&[t, key]),
            None => self.locate_path(&[key]),
        }
    }
}

type Entry<'a, 'i> = (
    &'a toml::Spanned<toml::de::DeString<'i>>,
    &'a toml::Spanned<toml::de::DeValue<'i>>,
);

/// The entry of `key` in a parsed table.
fn find<'a, 'i>(table: &'a toml::de::DeTable<'i>, key: &str) -> Option<Entry<'a, 'i>> {
    table.iter().find(|(k, _)| k.get_ref().as_ref() == key)
}

/// The tables of the array of tables `name` (`[[name]]`), in order.
fn array_tables<'a, 'i>(
    doc: &'a toml::de::DeTable<'i>,
    name: &str,
) -> Option<Vec<&'a toml::de::DeTable<'i>>> {
    match find(doc, name)?.1.get_ref() {
        toml::de::DeValue::Array(items) => Some(
            items
                .iter()
                .filter_map(|v| match v.get_ref() {
                    toml::de::DeValue::Table(t) => Some(t),
                    _ => None,
                })
                .collect(),
        ),
        _ => None,
    }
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

fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

fn temp_beside(path: &Path, bytes: &[u8]) -> std::io::Result<tempfile::NamedTempFile> {
    use std::io::Write as _;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".pvtol-saving-");
    // A temporary file is private (0600); what is saved is not: a new file gets what the user's umask
    // leaves of 0666 (applied by the system at creation), a replaced one keeps its own mode.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::metadata(path).map_or(0o666, |m| m.permissions().mode() & 0o7777);
        builder.permissions(std::fs::Permissions::from_mode(mode));
    }
    let mut tmp = builder.tempfile_in(dir_of(path))?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    Ok(tmp)
}

/// Writes `text` to a new file at `path`: through a temporary file beside it, persisted without clobbering,
/// so that nothing half-written is ever left and a file that exists (even one created meanwhile) is never
/// replaced (`ErrorKind::AlreadyExists`).
pub fn write_new(path: &Path, text: &str) -> std::io::Result<()> {
    write_new_bytes(path, text.as_bytes())
}

/// [`write_new`] for bytes (an image).
pub fn write_new_bytes(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    temp_beside(path, bytes)?
        .persist_noclobber(path)
        .map(|_| ())
        .map_err(|e| e.error)
}

/// Replaces the file at `path` (or creates it) with `text` atomically: through a temporary file beside it and
/// a rename, so that a failed save leaves the file on disk as it was.
pub fn replace(path: &Path, text: &str) -> std::io::Result<()> {
    temp_beside(path, text.as_bytes())?
        .persist(path)
        .map(|_| ())
        .map_err(|e| e.error)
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

    #[test]
    fn a_hash_inside_a_string_is_not_a_comment() {
        let s = Source::from_text(
            "m.toml",
            "name = \"a # b = 1\"\n[params]\nnote = \"mass_kg = 2 # not this\" # nor this mass_kg = 3\nmass_kg = -1\n",
        );
        assert_eq!(s.locate_key(Some("params"), "mass_kg"), Some((4, 1)));
        assert_eq!(s.locate_key(None, "b"), None);
    }

    #[test]
    fn new_files_are_never_clobbered_and_replacements_are_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("g.toml");
        write_new(&p, "one").unwrap();
        let e = write_new(&p, "two").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "one");
        replace(&p, "three").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "three");
        // Nothing but the file is left in the directory.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
