//! Atomic file replacement: write a temporary file beside the target, fsync it, rename it over
//! the target, then fsync the folder so the rename itself is durable. A crash or a power cut at
//! any moment leaves the old file or the new one, never half of one and never neither.
//! Temporary files a killed process left behind are named so [`remove_stale_temporaries`] finds them.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::scene_file::FileError;

/// Marks the temporary files of [`write_atomic`]: `.NAME.tmp-PID-N` beside `NAME`.
const TEMPORARY_MARK: &str = ".tmp-";

/// Distinguishes temporaries written by two threads of one process.
static NEXT_TEMPORARY: AtomicU64 = AtomicU64::new(0);

/// The temporary file that `write_atomic` writes before renaming it to `path`.
fn temporary_path(path: &Path) -> PathBuf {
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let n = NEXT_TEMPORARY.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{file_name}{TEMPORARY_MARK}{}-{n}", std::process::id()))
}

/// Whether `name` is a temporary file of [`write_atomic`].
pub fn is_temporary_name(name: &str) -> bool {
    name.starts_with('.') && name.contains(TEMPORARY_MARK)
}

/// Writes `bytes` to a temporary file beside `path`, syncs it, renames it over `path` and syncs
/// the folder, so a crash leaves either the old file or the new one, never half of one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let io = |error| FileError::Io { path: path.to_owned(), error };
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    create_dir_all_synced(dir).map_err(io)?;
    let tmp = temporary_path(path);
    let written = write_synced(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if let Err(error) = written {
        // Best effort: the temporary may not exist, and the write's error is the one to report.
        let _ = std::fs::remove_file(&tmp);
        return Err(io(error));
    }
    sync_dir(dir).map_err(io)
}

/// Creates `path` (which must not exist), writes `bytes` and waits until they are on disk.
fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = std::fs::OpenOptions::new().write(true).create_new(true).open(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

/// `create_dir_all`, then syncs the parent of every folder it created (deepest first), so the
/// new folders' names are as durable as the files later synced inside them.
pub fn create_dir_all_synced(dir: &Path) -> std::io::Result<()> {
    let mut missing = Vec::new();
    let mut probe = Some(dir);
    while let Some(folder) = probe.filter(|f| !f.as_os_str().is_empty() && f.symlink_metadata().is_err()) {
        missing.push(folder.to_owned());
        probe = folder.parent();
    }
    std::fs::create_dir_all(dir)?;
    for folder in &missing {
        if let Some(parent) = folder.parent().filter(|p| !p.as_os_str().is_empty()) {
            sync_dir(parent)?;
        }
    }
    Ok(())
}

/// Makes the folder's entries durable: after a rename, the new name survives a power cut only
/// once the folder itself is synced (POSIX; ext4 and XFS without `auto_da_alloc` need it).
#[cfg(unix)]
pub fn sync_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::File::open(dir)?.sync_all()
}

/// Windows has no folder handles to sync; `MoveFileEx` is durable once it returns.
#[cfg(not(unix))]
pub fn sync_dir(_dir: &Path) -> std::io::Result<()> {
    Ok(())
}

/// Removes the temporaries that killed writers left in `dir` and returns how many went. Call it
/// when a project opens: nobody else writes there then (one editor per project).
pub fn remove_stale_temporaries(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && entry.file_name().to_str().is_some_and(is_temporary_name) {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => removed += 1,
                Err(e) => log::warn!("cannot remove the stale temporary {}: {e}", entry.path().display()),
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("atomic-file-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("read dir")
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn replaces_the_content_and_leaves_no_temporary() {
        let dir = temp_dir("replace");
        let path = dir.join("main.scene.ron");
        write_atomic(&path, b"old").expect("first write");
        write_atomic(&path, b"new content").expect("second write");
        assert_eq!(std::fs::read(&path).expect("read"), b"new content");
        assert_eq!(names(&dir), ["main.scene.ron"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn create_dir_all_synced_makes_every_missing_folder() {
        let dir = temp_dir("synced-folders");
        let deep = dir.join("a").join("b").join("c");
        create_dir_all_synced(&deep).expect("folders");
        assert!(deep.is_dir());
        create_dir_all_synced(&deep).expect("existing folders are fine");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn creates_missing_folders_and_syncs_them() {
        let dir = temp_dir("folders");
        let path = dir.join("a").join("b").join("file.ron");
        write_atomic(&path, b"x").expect("write");
        assert_eq!(std::fs::read(&path).expect("read"), b"x");
        sync_dir(&dir.join("a")).expect("a folder syncs");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_folder_that_cannot_be_made_is_an_error_that_names_the_file() {
        let dir = temp_dir("unwritable");
        std::fs::write(dir.join("scenes"), "a file where the folder goes").expect("blocker");
        let path = dir.join("scenes").join("main.scene.ron");
        let err = write_atomic(&path, b"new").expect_err("the folder cannot be created");
        assert!(matches!(err, FileError::Io { .. }), "{err}");
        assert!(err.to_string().contains("main.scene.ron"), "{err}");
        assert_eq!(names(&dir), ["scenes"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_folder_in_place_of_the_file_is_an_error_and_leaves_no_temporary() {
        let dir = temp_dir("is-dir");
        let path = dir.join("main.scene.ron");
        std::fs::create_dir_all(path.join("inside")).expect("a folder where the file goes");
        let err = write_atomic(&path, b"new").expect_err("cannot rename over a non-empty folder");
        assert!(matches!(err, FileError::Io { .. }), "{err}");
        assert_eq!(names(&dir), ["main.scene.ron"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn stale_temporaries_are_found_and_removed() {
        let dir = temp_dir("stale");
        std::fs::write(dir.join("main.scene.ron"), "scene").expect("scene");
        std::fs::write(dir.join(".main.scene.ron.tmp-4242-0"), "half").expect("stale");
        std::fs::write(dir.join(".hidden"), "user file").expect("user file");
        assert_eq!(remove_stale_temporaries(&dir), 1);
        assert_eq!(names(&dir), [".hidden", "main.scene.ron"]);
        assert!(is_temporary_name(&temporary_path(&dir.join("x.ron")).file_name().expect("name").to_string_lossy()));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
