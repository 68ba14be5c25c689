//! `file:` URIs (RFC 8089), as FMI 2.0 masters pass for `fmuResourceLocation`, to paths.
//!
//! [`file_uri_to_path`] is one pure function of the URI and a [`PathStyle`]: the same logic
//! runs on every platform and only the style (chosen by the target in [`PathStyle::HOST`])
//! decides the separators and what a host name or drive letter means, so the Windows rules are
//! tested on Linux too.

/// How the decoded path is spelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathStyle {
    /// `/`-separated, absolute from `/`; no host other than the local one.
    Posix,
    /// `\`-separated; `/C:/x` is the drive path `C:\x`, a host is a UNC server
    /// (`\\server\share\x`).
    Windows,
}

impl PathStyle {
    /// The style of the platform this library was built for.
    pub const HOST: PathStyle = if cfg!(windows) {
        PathStyle::Windows
    } else {
        PathStyle::Posix
    };
}

/// The path a `file:` URI names, in `style`, or why it names none. Accepted forms:
/// `file:///abs`, `file://localhost/abs`, `file:/abs` (all the local `/abs`), `file://host/abs`
/// (Windows: the UNC path `\\host\abs`; POSIX: refused, no remote host), and on Windows the
/// drive forms `file:///C:/x`, `file:/C:/x`, `file://C:/x`, `file:C:/x` and `|` for `:`.
/// Percent-escapes (`%20`, any byte) are decoded after the URI is split, and the result must be
/// UTF-8. `?` and `#` are kept as part of the path: a master that does not escape them still
/// names the folder it means.
pub fn file_uri_to_path(uri: &str, style: PathStyle) -> Result<String, String> {
    let Some(scheme_end) = uri.find(':') else {
        return Err(format!("{uri:?} is not a URI (no scheme)"));
    };
    if !uri[..scheme_end].eq_ignore_ascii_case("file") {
        return Err(format!(
            "{uri:?} has scheme {:?}; only file: URIs name a folder this FMU can read",
            &uri[..scheme_end]
        ));
    }
    let rest = &uri[scheme_end + 1..];
    // Split off the authority of `file://authority/path`; `file:/path` and `file:path` have none.
    let (host, path) = match rest.strip_prefix("//") {
        Some(after) => match after.find('/') {
            Some(i) => (&after[..i], &after[i..]),
            None => (after, ""),
        },
        None => ("", rest),
    };
    let host = percent_decode(host)?;
    let mut path = percent_decode(path)?;
    let mut host = if host.eq_ignore_ascii_case("localhost") {
        String::new()
    } else {
        host
    };
    if style == PathStyle::Windows && is_drive(&host) {
        // file://C:/x: a drive written where the host goes (seen in the wild).
        path = format!("/{host}{path}");
        host = String::new();
    }
    if path.is_empty() && host.is_empty() {
        return Err(format!("{uri:?} names no path"));
    }
    match style {
        PathStyle::Posix => {
            if !host.is_empty() {
                return Err(format!(
                    "{uri:?} names host {host:?}; only local files (file:///path or file://localhost/path) can be read here"
                ));
            }
            if !path.starts_with('/') {
                path.insert(0, '/');
            }
            Ok(path)
        }
        PathStyle::Windows => {
            if !host.is_empty() {
                return Ok(format!("\\\\{host}{}", path.replace('/', "\\")));
            }
            let p = path.strip_prefix('/').unwrap_or(&path);
            if p.len() >= 2 && is_drive(&p[..2]) {
                let (drive, tail) = p.split_at(2);
                let tail = tail.replace('/', "\\");
                let letter = &drive[..1];
                return Ok(format!(
                    "{letter}:{}",
                    if tail.is_empty() { "\\".into() } else { tail }
                ));
            }
            // file:////server/share (four slashes) keeps its two leading slashes: a UNC path.
            Ok(path.replace('/', "\\"))
        }
    }
}

/// `C:` or `C|` (the legacy spelling).
fn is_drive(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() == 2 && b[0].is_ascii_alphabetic() && (b[1] == b':' || b[1] == b'|')
}

fn percent_decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            match hex {
                Some(byte) => out.push(byte),
                None => {
                    return Err(format!(
                        "{s:?} has a '%' at byte {i} not followed by two hex digits"
                    ))
                }
            }
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("{s:?} decodes to bytes that are not UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::{file_uri_to_path, PathStyle::*};

    fn ok(uri: &str, style: super::PathStyle) -> String {
        file_uri_to_path(uri, style).unwrap_or_else(|e| panic!("{uri}: {e}"))
    }

    #[test]
    fn windows_drive_uri_with_escaped_space_is_the_drive_path() {
        assert_eq!(
            ok("file:///C:/Users/a%20b/res", Windows),
            r"C:\Users\a b\res"
        );
        assert_eq!(
            ok("file:///C:/Users/a%20b/res/", Windows),
            r"C:\Users\a b\res\"
        );
    }

    #[test]
    fn windows_host_uri_is_a_unc_path() {
        assert_eq!(
            ok("file://server/share/res", Windows),
            r"\\server\share\res"
        );
        assert_eq!(
            ok("file:////server/share/res", Windows),
            r"\\server\share\res"
        );
        assert_eq!(ok("file://server", Windows), r"\\server");
    }

    #[test]
    fn windows_drive_in_every_spelling() {
        for uri in [
            "file:///C:/x/y",
            "file:/C:/x/y",
            "file://C:/x/y",
            "file:C:/x/y",
            "file:///C|/x/y",
            "file://localhost/C:/x/y",
            "FILE:///C:/x/y",
        ] {
            assert_eq!(ok(uri, Windows), r"C:\x\y", "{uri}");
        }
        assert_eq!(ok("file:///Z:", Windows), r"Z:\");
        assert_eq!(ok("file:///d:/", Windows), r"d:\");
        // Without a drive: rooted on the current drive.
        assert_eq!(ok("file:///x/y", Windows), r"\x\y");
    }

    #[test]
    fn posix_local_forms_name_the_same_absolute_path() {
        for uri in [
            "file:///x/y",
            "file:/x/y",
            "file://localhost/x/y",
            "file://LOCALHOST/x/y",
            "file:x/y",
        ] {
            assert_eq!(ok(uri, Posix), "/x/y", "{uri}");
        }
        // A drive letter means nothing on POSIX: kept as a path component.
        assert_eq!(ok("file:///C:/x", Posix), "/C:/x");
    }

    #[test]
    fn percent_escapes_decode_to_any_utf8_and_reserved_characters() {
        assert_eq!(ok("file:///tmp/a%20b/%C3%A9t%C3%A9", Posix), "/tmp/a b/été");
        assert_eq!(ok("file:///tmp/%23%3F%25", Posix), "/tmp/#?%");
        assert_eq!(ok("file:///tmp/%2f", Posix), "/tmp//");
        assert_eq!(ok("file:///C:/%E6%97%A5", Windows), "C:\\日");
        // Unescaped characters stay as they are.
        assert_eq!(ok("file:///tmp/a b#c", Posix), "/tmp/a b#c");
    }

    #[test]
    fn bad_uris_are_refused_naming_what_is_wrong() {
        let err = |uri: &str, style| file_uri_to_path(uri, style).unwrap_err();
        assert!(err("http://x/y", Posix).contains("scheme \"http\""));
        assert!(err("/plain/path", Posix).contains("no scheme"));
        assert!(err("file://server/share/res", Posix).contains("host \"server\""));
        assert!(err("file:///tmp/%2", Posix).contains("'%' at byte"));
        assert!(err("file:///tmp/%zz", Posix).contains("'%' at byte"));
        assert!(err("file:///tmp/%ff", Posix).contains("not UTF-8"));
        assert!(err("file://", Posix).contains("no path"));
        assert!(err("file:", Windows).contains("no path"));
    }
}
