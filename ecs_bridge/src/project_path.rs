//! The one gate between names read from project files and the filesystem. Scene files name
//! assets by project-relative path and projects name their scenes; [`resolve`] and
//! [`scene_file_name`] turn those into real paths and refuse anything that would reach outside
//! the project: absolute paths, `..`, backslashes, and symbolic links whose target is elsewhere.

use std::path::{Component, Path, PathBuf};

/// Why a name from a project file cannot become a path inside the project.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    #[error("an empty path names nothing in the project")]
    Empty,
    #[error("'{path}' is absolute; project files name paths relative to the project folder")]
    Absolute { path: String },
    #[error("'{path}' leaves the project folder through '..'")]
    ParentDir { path: String },
    #[error("'{path}' has a '{part}' part; paths in project files are plain names joined by '/'")]
    NotPlain { path: String, part: String },
    #[error("'{path}' leads outside the project through a symbolic link (to {target})")]
    OutsideProject { path: String, target: PathBuf },
    #[error("'{path}' cannot be resolved inside the project: {message}")]
    Unresolvable { path: String, message: String },
    #[error("'{name}' is not a scene name: {reason}")]
    SceneName { name: String, reason: &'static str },
}

/// Checks the spelling of a project-relative path (`assets/robot/robot.gltf`): `/`-separated
/// plain names, no root, no drive, no `.` or `..`, no backslash. Touches no file.
pub fn check_relative(path: &str) -> Result<(), PathError> {
    let owned = || path.to_owned();
    if path.is_empty() {
        return Err(PathError::Empty);
    }
    // Refused on every platform, so a file written on one cannot escape on another.
    let bytes = path.as_bytes();
    let windows_drive = bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':';
    if path.starts_with(['/', '\\']) || windows_drive || Path::new(path).is_absolute() {
        return Err(PathError::Absolute { path: owned() });
    }
    for part in path.split('/') {
        match part {
            ".." => return Err(PathError::ParentDir { path: owned() }),
            "" | "." => return Err(PathError::NotPlain { path: owned(), part: part.to_owned() }),
            _ if part.contains(['\\', '\0']) => {
                return Err(PathError::NotPlain { path: owned(), part: part.to_owned() });
            }
            _ => {}
        }
    }
    // The split above is the whole check on Unix; this catches a platform's own prefixes.
    if Path::new(path).components().any(|c| !matches!(c, Component::Normal(_))) {
        return Err(PathError::NotPlain { path: owned(), part: path.to_owned() });
    }
    Ok(())
}

/// The filesystem path of the project-relative `path` under `root`, for reading or writing.
/// Beyond [`check_relative`], the deepest part of it that exists is resolved (following
/// symbolic links) and must still lie inside the resolved `root`.
pub fn resolve(root: &Path, path: &str) -> Result<PathBuf, PathError> {
    check_relative(path)?;
    let joined = root.join(path);
    let unresolvable = |message: String| PathError::Unresolvable { path: path.to_owned(), message };
    let real_root = root.canonicalize().map_err(|e| unresolvable(format!("{}: {e}", root.display())))?;
    // Walk up to the deepest existing entry: a file about to be written does not exist yet.
    let mut probe = joined.as_path();
    loop {
        if probe.symlink_metadata().is_ok() {
            let real = probe.canonicalize().map_err(|e| match probe.read_link() {
                Ok(target) => unresolvable(format!("a symbolic link to {}, which does not exist", target.display())),
                Err(_) => unresolvable(e.to_string()),
            })?;
            if !real.starts_with(&real_root) {
                return Err(PathError::OutsideProject { path: path.to_owned(), target: real });
            }
            return Ok(joined);
        }
        match probe.parent() {
            Some(parent) if parent != root && parent.starts_with(root) => probe = parent,
            // Nothing below the root exists yet: what gets created will be inside it.
            _ => return Ok(joined),
        }
    }
}

/// Checks a scene name (`main`, `level 2`): one plain file name without `/`, `\`, NUL or a
/// leading `.` (which would also allow `..` and hidden files).
pub fn check_scene_name(name: &str) -> Result<(), PathError> {
    let refuse = |reason| Err(PathError::SceneName { name: name.to_owned(), reason });
    if name.is_empty() {
        return refuse("it is empty");
    }
    if name.contains(['/', '\\']) {
        return refuse("it contains a path separator");
    }
    if name.contains('\0') {
        return refuse("it contains a NUL character");
    }
    if name.starts_with('.') {
        return refuse("it starts with '.'");
    }
    Ok(())
}

/// The project-relative path of scene `name`: `scenes/NAME.scene.ron`.
pub fn scene_file_name(name: &str) -> Result<String, PathError> {
    check_scene_name(name)?;
    Ok(format!("scenes/{name}.scene.ron"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_relative_paths_pass() {
        for ok in ["assets/robot/robot.gltf", "a", "models/x y/z.obj", "assets/a:b.png"] {
            assert_eq!(check_relative(ok), Ok(()), "{ok}");
        }
    }

    #[test]
    fn every_way_out_is_refused() {
        let cases = [
            ("", "Empty"),
            ("/etc/passwd", "Absolute"),
            ("\\server\\share", "Absolute"),
            ("C:/Windows/win.ini", "Absolute"),
            ("c:evil", "Absolute"),
            ("..", "ParentDir"),
            ("assets/../../etc/passwd", "ParentDir"),
            ("assets/..", "ParentDir"),
            ("assets/./x", "NotPlain"),
            ("assets//x", "NotPlain"),
            ("assets/", "NotPlain"),
            ("assets\\..\\..\\x", "NotPlain"),
            ("a\0b", "NotPlain"),
        ];
        for (path, kind) in cases {
            let err = check_relative(path).expect_err(path);
            assert!(format!("{err:?}").starts_with(kind), "{path:?}: {err:?}");
        }
    }

    #[test]
    fn scene_names_are_single_plain_names() {
        for ok in ["main", "level 2", "Straße"] {
            assert_eq!(scene_file_name(ok), Ok(format!("scenes/{ok}.scene.ron")));
        }
        for bad in ["", "../main", "a/b", "a\\b", "..", ".", ".hidden", "a\0"] {
            let err = scene_file_name(bad).expect_err(bad);
            assert!(matches!(err, PathError::SceneName { .. }), "{bad:?}: {err:?}");
        }
    }
}
