//! `fmuResourceLocation` (a `file:` URI) to a directory path, for Unix and for Windows.
//!
//! Both mappings are plain functions of the text so that each platform's is unit tested on any
//! platform; `resource_path` picks the one of the platform it was built for.

use std::path::PathBuf;

/// Which operating system's path syntax a URI is mapped to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathSyntax {
    Unix,
    Windows,
}

impl PathSyntax {
    pub const NATIVE: PathSyntax = if cfg!(windows) {
        PathSyntax::Windows
    } else {
        PathSyntax::Unix
    };
}

/// The directory `uri` names, as the platform's path.
pub fn resource_path(uri: &str) -> Result<PathBuf, String> {
    let bytes = map_file_uri(uri, PathSyntax::NATIVE)?;
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        Ok(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
    }
    #[cfg(not(unix))]
    {
        String::from_utf8(bytes)
            .map(PathBuf::from)
            .map_err(|_| format!("fmuResourceLocation \"{uri}\" is not UTF-8 once %-decoded"))
    }
}

/// The bytes of the path a `file:` URI names in the given syntax.
///
/// Unix: `file:///p`, `file:/p`, `file://localhost/p` give `/p`; another host is refused.
/// Windows: `file:///C:/d`, `file:/C:/d`, `file://localhost/C:/d` (also `C|`) give `C:\d`;
/// `file://server/share/d` and `file:////server/share/d` give the UNC path `\\server\share\d`.
/// Percent escapes are decoded in both.
pub fn map_file_uri(uri: &str, syntax: PathSyntax) -> Result<Vec<u8>, String> {
    let not_local = || format!("fmuResourceLocation \"{uri}\" is not a local file: URI");
    // `get`, not indexing: a multi-byte character in the first five bytes is no scheme, not a panic.
    let after_scheme = match (uri.get(..5), uri.get(5..)) {
        (Some(scheme), Some(rest)) if scheme.eq_ignore_ascii_case("file:") => rest,
        _ => return Err(not_local()),
    };
    // (host, path): the path keeps its leading '/'.
    let (host, path) = if let Some(rest) = after_scheme.strip_prefix("//") {
        match rest.find('/') {
            Some(slash) => (&rest[..slash], &rest[slash..]),
            None => (rest, ""),
        }
    } else if after_scheme.starts_with('/') {
        ("", after_scheme)
    } else {
        return Err(not_local());
    };
    let host = if host.eq_ignore_ascii_case("localhost") {
        ""
    } else {
        host
    };
    let decoded = percent_decode(path)
        .ok_or_else(|| format!("fmuResourceLocation \"{uri}\" has a bad %-escape"))?;
    match syntax {
        PathSyntax::Unix => {
            if !host.is_empty() || decoded.first() != Some(&b'/') {
                return Err(not_local());
            }
            Ok(decoded)
        }
        PathSyntax::Windows => windows_path(host, &decoded).ok_or_else(not_local),
    }
}

fn windows_path(host: &str, path: &[u8]) -> Option<Vec<u8>> {
    let backslashes = |p: &[u8]| -> Vec<u8> {
        p.iter()
            .map(|&b| if b == b'/' { b'\\' } else { b })
            .collect()
    };
    if !host.is_empty() {
        // file://server/share/dir
        let mut out = b"\\\\".to_vec();
        out.extend_from_slice(host.as_bytes());
        out.extend(backslashes(path));
        return Some(out);
    }
    if let Some(unc) = path.strip_prefix(b"//") {
        // file:////server/share/dir, the form some tools write for UNC paths.
        if unc.is_empty() || unc[0] == b'/' {
            return None;
        }
        let mut out = b"\\\\".to_vec();
        out.extend(backslashes(unc));
        return Some(out);
    }
    // "/C:/dir" or "/C|/dir": a drive letter after the leading slash.
    match path {
        [b'/', drive, b':' | b'|', rest @ ..]
            if drive.is_ascii_alphabetic() && (rest.is_empty() || rest[0] == b'/') =>
        {
            let mut out = vec![*drive, b':'];
            if rest.is_empty() {
                out.push(b'\\');
            } else {
                out.extend(backslashes(rest));
            }
            Some(out)
        }
        _ => None,
    }
}

/// `%XX` escapes decoded, any other byte kept; `None` for a malformed escape.
pub fn percent_decode(text: &str) -> Option<Vec<u8>> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::PathSyntax::{Unix, Windows};
    use super::*;

    fn map(uri: &str, syntax: PathSyntax) -> Result<String, String> {
        map_file_uri(uri, syntax).map(|b| String::from_utf8(b).expect("UTF-8"))
    }

    #[test]
    fn unix_paths() {
        assert_eq!(map("file:///a/b%20c", Unix).unwrap(), "/a/b c");
        assert_eq!(map("file:/a/b", Unix).unwrap(), "/a/b");
        assert_eq!(map("file://localhost/a", Unix).unwrap(), "/a");
        assert_eq!(map("FILE:///a", Unix).unwrap(), "/a");
        assert_eq!(map("file:///tmp/%C3%A9t%C3%A9", Unix).unwrap(), "/tmp/été");
        assert!(map("file://server/share", Unix).is_err());
        assert!(map("http://host/a", Unix).is_err());
        assert!(map("file:relative", Unix).is_err());
        assert!(map("file:///a%zz", Unix).is_err());
        assert!(map("file:///a%2", Unix).is_err());
        assert!(map("fileé:///a", Unix).is_err());
        assert!(map("file", Unix).is_err());
    }

    #[test]
    fn windows_drive_paths() {
        assert_eq!(map("file:///C:/dir", Windows).unwrap(), r"C:\dir");
        assert_eq!(map("file:///c:/dir%20x", Windows).unwrap(), r"c:\dir x");
        assert_eq!(map("file:/C:/dir", Windows).unwrap(), r"C:\dir");
        assert_eq!(
            map("file://localhost/D:/a/b/", Windows).unwrap(),
            r"D:\a\b\"
        );
        assert_eq!(map("file:///C|/dir", Windows).unwrap(), r"C:\dir");
        assert_eq!(map("file:///C:", Windows).unwrap(), r"C:\");
        assert_eq!(
            map("file:///C:/Program%20Files/FMU/resources", Windows).unwrap(),
            r"C:\Program Files\FMU\resources"
        );
    }

    #[test]
    fn windows_unc_paths() {
        assert_eq!(
            map("file://server/share/dir", Windows).unwrap(),
            r"\\server\share\dir"
        );
        assert_eq!(
            map("file:////server/share/dir%20x", Windows).unwrap(),
            r"\\server\share\dir x"
        );
    }

    #[test]
    fn windows_refuses_what_names_no_drive_or_share() {
        for uri in [
            "file:///dir",
            "file:///1:/dir",
            "file:///CC:/dir",
            "file://///x",
            "file:C:/dir",
            "http://server/share",
        ] {
            assert!(map(uri, Windows).is_err(), "{uri}");
        }
    }

    #[test]
    fn native_mapping_builds_a_path() {
        #[cfg(unix)]
        assert_eq!(
            resource_path("file:///a/b").unwrap(),
            std::path::PathBuf::from("/a/b")
        );
        #[cfg(windows)]
        assert_eq!(
            resource_path("file:///C:/a").unwrap(),
            std::path::PathBuf::from(r"C:\a")
        );
    }
}
