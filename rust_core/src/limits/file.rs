//! Reading input files: only regular files are read (a device, FIFO, socket or directory — also
//! behind a symlink — is refused before it is opened for reading), and only up to a size cap,
//! checked on the open handle and again while reading (a file that grows is cut off and
//! refused). Output files are written whole or not at all ([`write_atomic`]).

use std::io::{Read, Write};
use std::path::Path;

use thiserror::Error;

/// Why a file was not read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FileError {
    /// Not a regular file.
    #[error("{what} '{path}' is not a regular file (it is {kind})")]
    NotRegular {
        /// What the file should hold.
        what: String,
        /// The path.
        path: String,
        /// What it is instead.
        kind: &'static str,
    },
    /// Larger than the cap.
    #[error("{what} '{path}' is larger than the limit of {limit} bytes (size {size} bytes); this limit is fixed (no legitimate {what} is that large)")]
    TooLarge {
        /// What the file should hold.
        what: String,
        /// The path.
        path: String,
        /// Its size (at least).
        size: u64,
        /// The cap.
        limit: u64,
    },
    /// An OS error.
    #[error("cannot read {what} '{path}': {message}")]
    Io {
        /// What the file should hold.
        what: String,
        /// The path.
        path: String,
        /// The OS error's kind.
        kind: std::io::ErrorKind,
        /// The OS message.
        message: String,
    },
    /// Not UTF-8 text.
    #[error("{what} '{path}' is not UTF-8 text (invalid byte at offset {offset})")]
    NotText {
        /// What the file should hold.
        what: String,
        /// The path.
        path: String,
        /// The offset of the first invalid byte.
        offset: usize,
    },
}

fn kind_of(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Reads `path` (a regular file of at most `limit` bytes); `what` names it in errors.
pub fn read_regular(path: &Path, what: &str, limit: u64) -> Result<Vec<u8>, FileError> {
    let p = path.display().to_string();
    let io = |e: std::io::Error| FileError::Io {
        what: what.into(),
        path: p.clone(),
        kind: e.kind(),
        message: e.to_string(),
    };
    let check = |m: &std::fs::Metadata| {
        if !m.file_type().is_file() {
            return Err(FileError::NotRegular {
                what: what.into(),
                path: p.clone(),
                kind: kind_of(m.file_type()),
            });
        }
        if m.len() > limit {
            return Err(FileError::TooLarge {
                what: what.into(),
                path: p.clone(),
                size: m.len(),
                limit,
            });
        }
        Ok(())
    };
    // Refused before opening: opening a FIFO for reading would block.
    check(&std::fs::metadata(path).map_err(io)?)?;
    let file = std::fs::File::open(path).map_err(io)?;
    check(&file.metadata().map_err(io)?)?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(FileError::TooLarge {
            what: what.into(),
            path: p,
            size: bytes.len() as u64,
            limit,
        });
    }
    Ok(bytes)
}

/// Reads `path` as UTF-8 text (a regular file of at most `limit` bytes).
pub fn read_regular_text(path: &Path, what: &str, limit: u64) -> Result<String, FileError> {
    let bytes = read_regular(path, what, limit)?;
    String::from_utf8(bytes).map_err(|e| FileError::NotText {
        what: what.into(),
        path: path.display().to_string(),
        offset: e.utf8_error().valid_up_to(),
    })
}

/// Writes `data` to `path` through a temporary file in the same folder, synced, then renamed.
pub fn write_atomic(path: &Path, data: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other("not a file name"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(data)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_devices_directories_and_large_files() {
        #[cfg(unix)]
        {
            let e = read_regular(Path::new("/dev/zero"), "scenario", 10).unwrap_err();
            assert!(
                matches!(
                    e,
                    FileError::NotRegular {
                        kind: "a character device",
                        ..
                    }
                ),
                "{e}"
            );
        }
        let dir = std::env::temp_dir();
        let e = read_regular(&dir, "scenario", 10).unwrap_err();
        assert!(
            matches!(
                e,
                FileError::NotRegular {
                    kind: "a directory",
                    ..
                }
            ),
            "{e}"
        );
        let f = dir.join(format!("skillweave-read-regular-{}", std::process::id()));
        std::fs::write(&f, b"0123456789abc").unwrap();
        let e = read_regular(&f, "scenario", 10).unwrap_err();
        assert!(
            matches!(
                e,
                FileError::TooLarge {
                    size: 13,
                    limit: 10,
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(read_regular(&f, "scenario", 13).unwrap(), b"0123456789abc");
        std::fs::write(&f, b"ok\xff").unwrap();
        let e = read_regular_text(&f, "scenario", 13).unwrap_err();
        assert!(matches!(e, FileError::NotText { offset: 2, .. }), "{e}");
        std::fs::remove_file(&f).unwrap();
        let e = read_regular(&f, "scenario", 13).unwrap_err();
        assert!(
            matches!(
                e,
                FileError::Io {
                    kind: std::io::ErrorKind::NotFound,
                    ..
                }
            ),
            "{e}"
        );
    }
}
