//! `file:` URIs and paths, both ways (RFC 8089, the form editors send), with
//! the `url` crate.
//!
//! A program's `CELL` line names its cell relative to the program's file, so
//! the server needs the file's path; a document whose URI is not a `file:` URI
//! (an unsaved buffer) has none, and is checked without a cell.

use std::path::{Component, Path, PathBuf};
use url::Url;

/// The path of a `file:` URI, percent-decoded; `None` for any other scheme
/// or a host other than this machine's (empty or `localhost`).
pub fn to_path(uri: &str) -> Option<PathBuf> {
    let url = Url::parse(uri).ok()?;
    if url.scheme() != "file" {
        return None;
    }
    url.to_file_path().ok()
}

/// The `file:` URI of an absolute path, with `.` and `..` taken out.
pub fn from_path(path: &Path) -> String {
    let path = normalize(path);
    match Url::from_file_path(&path) {
        Ok(url) => url.to_string(),
        // A relative path (a cell named relative to an unsaved buffer's
        // empty directory): no URI can name it; say what it is.
        Err(()) => format!("file:///{}", path.display()),
    }
}

/// Takes out `.` and `..` components without touching the file system.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn file_uris_decode_to_paths() {
        assert_eq!(
            to_path("file:///home/me/my%20line/a.torpl"),
            Some(PathBuf::from("/home/me/my line/a.torpl"))
        );
        assert_eq!(
            to_path("file://localhost/tmp/%C3%BC.torpl"),
            Some(PathBuf::from("/tmp/ü.torpl"))
        );
        assert_eq!(to_path("untitled:Untitled-1"), None);
        assert_eq!(to_path("file://server/share/a.torpl"), None);
        assert_eq!(to_path("not a uri"), None);
    }

    #[test]
    fn paths_encode_to_uris_that_decode_back() {
        let p = Path::new("/home/me/my line/./x/../ü.cell.toml");
        let uri = from_path(p);
        assert_eq!(uri, "file:///home/me/my%20line/%C3%BC.cell.toml");
        assert_eq!(
            to_path(&uri),
            Some(PathBuf::from("/home/me/my line/ü.cell.toml"))
        );
    }
}
