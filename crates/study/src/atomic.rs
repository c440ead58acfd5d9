//! Output files written atomically, and never over an input.
//!
//! Every output (CSV, JSON, PNG, SVG, `REPORT.md`) is written to a temporary file in the folder
//! of its destination, flushed to disk and renamed over the destination, so a kill at any moment
//! leaves either the old file or the new one, never a truncated one. Before that, the destination
//! is compared with the inputs of the command ([`same_file`]: the same directory entry, or the
//! same file through a symbolic or hard link), so an output can never replace a results store.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// `true` if `a` and `b` name the same file: the same canonical path, or the same device and
/// inode (through symbolic links and hard links). A path that does not exist is the same as
/// nothing but itself.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        if ma.dev() == mb.dev() && ma.ino() == mb.ino() {
            return true;
        }
    }
    match (canonical(a), canonical(b)) {
        (Some(ca), Some(cb)) => ca == cb,
        _ => false,
    }
}

/// The canonical form of a path that may not exist yet: its folder canonicalized, then its
/// file name.
fn canonical(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Some(c);
    }
    let name = p.file_name()?;
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(parent.canonicalize().ok()?.join(name))
}

/// The files of an SQLite store at `db`: the file itself and its `-wal` and `-shm` companions,
/// none of which an output may replace.
pub fn store_files(db: &Path) -> Vec<PathBuf> {
    let mut files = vec![db.to_path_buf()];
    for suffix in ["-wal", "-shm", "-journal"] {
        let mut name = db.as_os_str().to_owned();
        name.push(suffix);
        files.push(PathBuf::from(name));
    }
    files
}

/// Refuses an output `out` that is one of `inputs` (see [`same_file`]).
pub fn check_not_input(out: &Path, inputs: &[PathBuf]) -> io::Result<()> {
    match inputs.iter().find(|i| same_file(out, i)) {
        Some(input) => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!(
                "refusing to write over the input {} (choose another output file)",
                input.display()
            ),
        )),
        None => Ok(()),
    }
}

/// A file being written: a temporary file beside the destination, which [`AtomicFile::commit`]
/// renames over it. Dropped without a commit, the temporary file is removed and the destination
/// is untouched.
#[derive(Debug)]
pub struct AtomicFile {
    dest: PathBuf,
    temp: PathBuf,
    file: Option<BufWriter<File>>,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A number drawn once per process from the clock, so that processes of the same id on
/// different machines (cluster nodes writing to one shared folder) do not share temporary names.
fn process_token() -> u32 {
    static TOKEN: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *TOKEN.get_or_init(|| {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        // Fold the 128 bits so that every one of them counts.
        let x = nanos ^ (nanos >> 64);
        (x ^ (x >> 32)) as u32
    })
}

/// A fresh temporary path in the folder of `dest`, hidden, ending in `extension` (plotters
/// chooses the image format from it).
pub fn temp_path(dest: &Path, extension: &str) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    // Bounded, so that a long destination name cannot make the temporary name too long.
    let short: String = name.chars().take(100).collect();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let temp = format!(
        ".{short}.tmp-{}-{:08x}-{n}{extension}",
        std::process::id(),
        process_token()
    );
    match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.join(temp),
        _ => PathBuf::from(temp),
    }
}

impl AtomicFile {
    /// Starts writing `dest`: checks that it is none of `inputs` and not a directory, and creates
    /// the temporary file (so that an unwritable folder is found before any work is done).
    pub fn create(dest: &Path, inputs: &[PathBuf]) -> io::Result<Self> {
        check_not_input(dest, inputs)?;
        if dest.is_dir() {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, "is a directory"));
        }
        let temp = temp_path(dest, "");
        let file = OpenOptions::new().write(true).create_new(true).open(&temp)?;
        Ok(Self {
            dest: dest.to_path_buf(),
            temp,
            file: Some(BufWriter::new(file)),
        })
    }

    /// The destination.
    pub fn path(&self) -> &Path {
        &self.dest
    }

    /// Flushes the data to disk and renames the temporary file over the destination.
    pub fn commit(mut self) -> io::Result<()> {
        let Some(w) = self.file.take() else {
            return Err(io::Error::other("already committed"));
        };
        let synced = w
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|file| file.sync_all());
        discard_on_error(&self.temp, synced)?;
        rename_into_place(&self.temp, &self.dest)
    }
}

/// `r`, with the temporary file `temp` removed if it is an error (a failed flush or sync must
/// not leave it behind).
fn discard_on_error<T>(temp: &Path, r: io::Result<T>) -> io::Result<T> {
    if r.is_err() {
        let _ = std::fs::remove_file(temp);
    }
    r
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.file.as_mut() {
            Some(f) => f.write(buf),
            None => Err(io::Error::other("already committed")),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self.file.as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Renames `temp` over `dest` and syncs their folder (best effort: some file systems refuse to
/// sync a directory), so that the rename itself survives a crash.
pub fn rename_into_place(temp: &Path, dest: &Path) -> io::Result<()> {
    if let Err(e) = std::fs::rename(temp, dest) {
        let _ = std::fs::remove_file(temp);
        return Err(e);
    }
    let dir = match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Writes `dest` atomically with what `fill` writes, refusing it if it is one of `inputs`.
pub fn write_atomic<F>(dest: &Path, inputs: &[PathBuf], fill: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let mut f = AtomicFile::create(dest, inputs)?;
    fill(&mut f)?;
    f.commit()
}

/// A file name made of `text`: ASCII letters, digits, `-` and `_` kept, every other run of
/// characters one `-`, at most `max` characters, never empty.
pub fn file_name_part(text: &str, max: usize) -> String {
    let mut out = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            out.push(c);
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    let trimmed: String = out.trim_matches('-').chars().take(max.max(1)).collect();
    let trimmed = trimmed.trim_end_matches('-').to_string();
    if trimmed.is_empty() {
        "sweep".into()
    } else {
        trimmed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 500, failure_persistence: None, ..ProptestConfig::default() })]

        /// Any label gives a short, non-empty name of safe characters that stays in its folder.
        #[test]
        fn any_label_is_a_safe_file_name(label in "\\PC{0,500}", max in 1usize..100) {
            let n = file_name_part(&label, max);
            prop_assert!(!n.is_empty() && n.chars().count() <= max.max(5));
            prop_assert!(n.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_'), "{}", n);
            prop_assert!(!n.starts_with('-') && !n.ends_with('-'));
            prop_assert_eq!(Path::new(&n).file_name().map(|f| f.to_string_lossy().into_owned()), Some(n.clone()));
        }

        /// A path names the same file as itself written another way, and not another file.
        #[test]
        fn same_file_is_about_the_file(name in "[a-zA-Z0-9_.-]{1,20}", other in "[a-zA-Z0-9_-]{1,20}") {
            prop_assume!(name != "." && name != ".." && name != other);
            let dir = tempfile::tempdir().unwrap();
            let a = dir.path().join(&name);
            prop_assert!(same_file(&a, &dir.path().join(".").join(&name)));
            std::fs::write(&a, b"x").unwrap();
            prop_assert!(same_file(&a, &dir.path().join(".").join(&name)));
            prop_assert!(!same_file(&a, &dir.path().join(&other)));
            prop_assert!(check_not_input(&dir.path().join(&other), &store_files(&a)).is_ok());
            prop_assert!(check_not_input(&a, &store_files(&a)).is_err());
        }
    }

    #[test]
    fn same_file_sees_through_links_and_dots() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.sqlite");
        std::fs::write(&a, b"x").unwrap();
        let hard = dir.path().join("hard");
        std::fs::hard_link(&a, &hard).unwrap();
        let soft = dir.path().join("soft");
        std::os::unix::fs::symlink(&a, &soft).unwrap();
        let dotted = dir.path().join(".").join("a.sqlite");
        for p in [&a, &hard, &soft, &dotted] {
            assert!(same_file(&a, p), "{}", p.display());
        }
        assert!(!same_file(&a, &dir.path().join("b")));
        assert!(same_file(&dir.path().join("b"), &dir.path().join("./b")));
    }

    #[test]
    fn atomic_write_replaces_or_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("out.csv");
        std::fs::write(&f, b"old").unwrap();
        let failed = write_atomic(&f, &[], |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("killed"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&f).unwrap(), b"old");
        write_atomic(&f, &[], |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), b"new");
        // No temporary file is left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let input = vec![f.clone()];
        assert!(write_atomic(&f, &input, |w| w.write_all(b"x")).is_err());
        assert_eq!(std::fs::read(&f).unwrap(), b"new");
    }

    #[test]
    fn file_name_parts_are_safe_and_bounded() {
        assert_eq!(file_name_part("fig5a apex height", 64), "fig5a-apex-height");
        assert_eq!(file_name_part("../../etc/passwd", 64), "etc-passwd");
        assert_eq!(file_name_part("", 64), "sweep");
        assert_eq!(file_name_part("é€", 64), "sweep");
        assert_eq!(file_name_part(&"x".repeat(400), 64).len(), 64);
    }

    #[test]
    fn a_failed_flush_or_sync_removes_the_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let temp = dir.path().join(".out.tmp");
        std::fs::write(&temp, b"partial").unwrap();
        let kept = discard_on_error(&temp, Ok(()));
        assert!(kept.is_ok() && temp.exists());
        let failed = discard_on_error::<()>(&temp, Err(io::Error::other("disk full")));
        assert!(failed.is_err());
        assert!(!temp.exists());
    }
}
