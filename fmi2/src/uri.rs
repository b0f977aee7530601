//! `fmuResourceLocation` -> local directory.

use std::path::PathBuf;

/// The local directory of a `file:` URI: `file:///abs/path`, `file://localhost/abs/path`,
/// `file:/abs/path`, with `%XX` escapes decoded (an invalid escape is kept literally).
/// Returns `None` for other schemes, remote hosts, empty or relative paths. Never panics.
pub fn resource_dir(location: &str) -> Option<PathBuf> {
    let loc = location.trim();
    if loc.len() < 5 || !loc.as_bytes()[..5].eq_ignore_ascii_case(b"file:") {
        return None;
    }
    let rest = &loc[5..]; // the first 5 bytes are ASCII, so 5 is a char boundary
    let path = if let Some(r) = rest.strip_prefix("//") {
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !host.is_empty() && !host.eq_ignore_ascii_case("localhost") {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return None;
    }
    let bytes = percent_decode(path);
    #[cfg(windows)]
    let bytes = {
        // "/C:/dir" -> "C:/dir"
        let b = bytes;
        if b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
            b[1..].to_vec()
        } else {
            b
        }
    };
    Some(bytes_to_path(bytes))
}

fn percent_decode(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    out
}

#[cfg(unix)]
fn bytes_to_path(b: Vec<u8>) -> PathBuf {
    use std::os::unix::ffi::OsStringExt;
    PathBuf::from(std::ffi::OsString::from_vec(b))
}

#[cfg(not(unix))]
fn bytes_to_path(b: Vec<u8>) -> PathBuf {
    PathBuf::from(String::from_utf8_lossy(&b).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms() {
        let p = |s| resource_dir(s).map(|p| p.to_string_lossy().into_owned());
        assert_eq!(
            p("file:///tmp/a b/resources"),
            Some("/tmp/a b/resources".into())
        );
        assert_eq!(
            p("file:///tmp/a%20b/r%C3%A9s/"),
            Some("/tmp/a b/rés/".into())
        );
        assert_eq!(p("file:/tmp/x"), Some("/tmp/x".into()));
        assert_eq!(p("FILE://localhost/tmp/x"), Some("/tmp/x".into()));
        assert_eq!(p("file://server/share"), None);
        assert_eq!(p("file://"), None);
        assert_eq!(p("file:"), None);
        assert_eq!(p(""), None);
        assert_eq!(p("http://x/y"), None);
        assert_eq!(p("file:relative"), None);
        assert_eq!(p("file:///a%2"), Some("/a%2".into()));
        assert_eq!(p("file:///a%"), Some("/a%".into()));
        assert_eq!(p("file:///a%zz"), Some("/a%zz".into()));
        assert_eq!(p("fi"), None);
        assert_eq!(p("fileé:///x"), None);
    }
}
