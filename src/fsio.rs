//! Files the user names, read and written safely: inputs must be regular files of a bounded
//! size (never a device, a FIFO or a folder, which could block or never end), and outputs are
//! checked before any work is done and written to a temporary file in the same folder that is
//! renamed over the target, so that an existing file is never truncated by a failed write.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The largest text input (scene, study, transfer function, NRRD header): 16 MiB.
pub const MAX_TEXT_BYTES: u64 = 16 << 20;

/// What went wrong with a file, and what to do.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("{}: cannot be read: {source}", path.display())]
    Open { path: PathBuf, source: std::io::Error },
    #[error("{}: is {kind}, not a regular file; name a file", path.display())]
    NotRegular { path: PathBuf, kind: &'static str },
    #[error("{}: is {size} bytes, more than the {limit} bytes a {what} may have", path.display())]
    TooLarge { path: PathBuf, what: &'static str, size: u64, limit: u64 },
    #[error("{}: is not UTF-8 text", path.display())]
    NotText { path: PathBuf },
    #[error("{}: cannot be read: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{}: {what} must end in {expected} (`{found}` is not supported); e.g. {example}", path.display())]
    Extension { path: PathBuf, what: &'static str, expected: &'static str, found: String, example: String },
    #[error("{}: is a folder; name a file inside it, e.g. {}", path.display(), path.join("voltex.png").display())]
    IsFolder { path: PathBuf },
    #[error("{}: the folder {} does not exist; create it or name another", path.display(), folder.display())]
    NoFolder { path: PathBuf, folder: PathBuf },
    #[error("{}: cannot be written in {} ({source}); choose a writable folder", path.display(), folder.display())]
    Unwritable { path: PathBuf, folder: PathBuf, source: std::io::Error },
    #[error("{}: cannot be written: {message}", path.display())]
    Write { path: PathBuf, message: String },
}

fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a plain file"
    }
}

/// `path` (symlinks followed) is a regular file of at most `limit` bytes; its size. Checked
/// from the metadata alone, so that a FIFO is refused without opening it (which would block).
pub fn check_input(path: &Path, what: &'static str, limit: u64) -> Result<u64, FileError> {
    let meta = std::fs::metadata(path).map_err(|source| FileError::Open { path: path.into(), source })?;
    if !meta.is_file() {
        return Err(FileError::NotRegular { path: path.into(), kind: kind_of(&meta) });
    }
    if meta.len() > limit {
        return Err(FileError::TooLarge { path: path.into(), what, size: meta.len(), limit });
    }
    Ok(meta.len())
}

/// The bytes of a regular file of at most `limit` bytes (a file that grows while it is read
/// is cut at `limit + 1` bytes and refused).
pub fn read_bounded(path: &Path, what: &'static str, limit: u64) -> Result<Vec<u8>, FileError> {
    let size = check_input(path, what, limit)?;
    let f = std::fs::File::open(path).map_err(|source| FileError::Open { path: path.into(), source })?;
    let mut out = Vec::with_capacity(size as usize);
    f.take(limit + 1).read_to_end(&mut out).map_err(|source| FileError::Read { path: path.into(), source })?;
    if out.len() as u64 > limit {
        return Err(FileError::TooLarge { path: path.into(), what, size: out.len() as u64, limit });
    }
    Ok(out)
}

/// A text input (scene, study, transfer function) of at most `MAX_TEXT_BYTES`.
pub fn read_text(path: &Path, what: &'static str) -> Result<String, FileError> {
    let bytes = read_bounded(path, what, MAX_TEXT_BYTES)?;
    String::from_utf8(bytes).map_err(|_| FileError::NotText { path: path.into() })
}

/// An output file to be written later: check now that its extension is one of `extensions`
/// (lower case, without the dot), that it is not a folder or a device, and that its folder
/// exists and takes a new file. Nothing is created or changed.
pub fn check_output(path: &Path, what: &'static str, extensions: &'static [&'static str]) -> Result<(), FileError> {
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(FileError::IsFolder { path: path.into() });
        }
        if !meta.is_file() {
            return Err(FileError::NotRegular { path: path.into(), kind: kind_of(&meta) });
        }
    }
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if !extensions.contains(&ext.as_str()) {
        return Err(FileError::Extension {
            path: path.into(),
            what,
            expected: match extensions {
                ["png"] => ".png",
                _ => "a supported extension",
            },
            found: if ext.is_empty() { "no extension".into() } else { format!(".{ext}") },
            example: format!("{what} {}", path.with_extension(extensions.first().copied().unwrap_or("png")).display()),
        });
    }
    let folder = folder_of(path);
    match std::fs::metadata(&folder) {
        Ok(m) if m.is_dir() => {}
        _ => return Err(FileError::NoFolder { path: path.into(), folder }),
    }
    // A probe file proves the folder takes new files (permissions, read-only mounts).
    let probe = temp_name(path);
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(source) => Err(FileError::Unwritable { path: path.into(), folder, source }),
    }
}

fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// What failed in `write_atomic`: the caller's `write`, or flushing, syncing or renaming the
/// temporary file (the message of `FileError::Write`).
enum WriteFailure<E> {
    Fill(E),
    Io(std::io::Error),
}

impl<E> From<std::io::Error> for WriteFailure<E> {
    fn from(e: std::io::Error) -> Self {
        WriteFailure::Io(e)
    }
}

impl<E: std::fmt::Display> std::fmt::Display for WriteFailure<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WriteFailure::Fill(e) => e.fmt(f),
            WriteFailure::Io(e) => e.fmt(f),
        }
    }
}

fn temp_name(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU32, Ordering};
    static N: AtomicU32 = AtomicU32::new(0);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let n = N.fetch_add(1, Ordering::Relaxed);
    folder_of(path).join(format!(".{name}.voltex-{}-{n}.tmp", std::process::id()))
}

/// Write `path` whole or not at all: `write` fills a temporary file in the same folder, which
/// is synced and renamed over `path` only when every byte is written. On any failure the
/// temporary file is removed and an existing `path` is left as it was.
pub fn write_atomic<E: std::fmt::Display>(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<&std::fs::File>) -> Result<(), E>,
) -> Result<(), FileError> {
    let tmp = temp_name(path);
    let folder = folder_of(path);
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|source| FileError::Unwritable { path: path.into(), folder, source })?;
    let result = (|| -> Result<(), WriteFailure<E>> {
        let mut w = std::io::BufWriter::new(&file);
        write(&mut w).map_err(WriteFailure::Fill)?;
        w.flush()?;
        drop(w);
        file.sync_all()?;
        Ok(std::fs::rename(&tmp, path)?)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(FileError::Write { path: path.into(), message: e.to_string() });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("voltex-fsio-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn inputs_must_be_bounded_regular_files() {
        let d = dir("in");
        assert!(matches!(read_text(&d, "scene"), Err(FileError::NotRegular { kind: "a folder", .. })));
        let e = read_text(Path::new("/dev/zero"), "scene").unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let big = d.join("big.toml");
        std::fs::write(&big, vec![b' '; 100]).unwrap();
        assert!(matches!(read_bounded(&big, "scene", 99), Err(FileError::TooLarge { size: 100, .. })));
        assert_eq!(read_bounded(&big, "scene", 100).unwrap().len(), 100);
    }

    #[test]
    fn outputs_are_checked_first_and_replaced_whole() {
        let d = dir("out");
        let precious = d.join("precious.jpg");
        std::fs::write(&precious, b"keep me").unwrap();
        let e = check_output(&precious, "the image", &["png"]).unwrap_err();
        assert!(e.to_string().contains(".jpg"), "{e}");
        assert_eq!(std::fs::read(&precious).unwrap(), b"keep me");
        assert!(matches!(check_output(&d, "the image", &["png"]), Err(FileError::IsFolder { .. })));
        assert!(matches!(check_output(&d.join("no/x.png"), "the image", &["png"]), Err(FileError::NoFolder { .. })));
        let png = d.join("a.png");
        std::fs::write(&png, b"old").unwrap();
        check_output(&png, "the image", &["png"]).unwrap();
        let failed = write_atomic(&png, |w| {
            w.write_all(b"half").map_err(|e| e.to_string())?;
            Err::<(), String>("encoder failed".into())
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&png).unwrap(), b"old", "a failed write leaves the old file");
        write_atomic(&png, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&png).unwrap(), b"new");
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(left.is_empty(), "temporary files left: {left:?}");
    }
}
