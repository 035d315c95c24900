//! Safe output files: a mesh never replaces an input, and a file is never left half written.
//!
//! [`OutputTarget::check`] runs before any work: it resolves the path (following a symbolic
//! link to what it names), refuses a target that is one of the run's inputs (the same path,
//! or the same file under another name: a hard link, a symbolic link; compared by device and
//! inode), a folder, a missing folder, a read-only file, and proves that the folder can be
//! written by creating and removing a temporary file there.
//!
//! [`OutputTarget::write`] then writes:
//!
//! * to a **regular file** (or a name that does not exist yet): into a temporary file in the
//!   same folder (`.NAME.delmesh-PID-N.tmp`, created exclusively), flushed and synced, then
//!   renamed onto the target. A failed write (a full disk, an error of the writer) removes the
//!   temporary file and leaves an existing target as it was; the target only ever holds a
//!   whole old file or a whole new one. An existing file's permissions are kept.
//! * to anything else (a character device such as `/dev/null` or `/dev/full`, a named pipe, a
//!   socket): directly, since a rename would replace the device node by a regular file. The
//!   device's errors (`/dev/full`: no space left) are reported, and
//!   [`Written::not_a_file`] tells the caller that no file was kept (the CLI prints a note).
//!
//! A process killed in the middle of a write (SIGKILL, power loss) can leave the temporary
//! file behind, never a half target: its name says what it is.

use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why the output cannot be written. Every variant names the path as the user gave it.
#[derive(Debug)]
pub enum OutputError {
    /// The output is one of the inputs (same path, hard link or symbolic link).
    SameAsInput {
        /// The output path as given.
        path: String,
        /// The input it would overwrite, as given.
        input: String,
    },
    /// The output's folder does not exist.
    NoFolder {
        /// The output path as given.
        path: String,
        /// Its folder.
        folder: PathBuf,
    },
    /// The output path is a folder.
    IsFolder {
        /// The output path as given.
        path: String,
    },
    /// The existing output file is read-only.
    ReadOnly {
        /// The output path as given.
        path: String,
    },
    /// The folder cannot be written, or the device cannot be opened.
    Create {
        /// The output path as given.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Writing failed (a full disk, a device error, an error of the format's writer); the
    /// target was left as it was (a regular file) or partly written (a device).
    Write {
        /// The output path as given.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The finished temporary file could not be renamed onto the target (it was removed).
    Rename {
        /// The output path as given.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutputError::SameAsInput { path, input } => write!(
                f,
                "--out {path} is the input file {input} (the same file{}): the mesh would overwrite the input; \
                 write to another path",
                if path == input { "" } else { " under another name: a link" }
            ),
            OutputError::NoFolder { path, folder } => write!(
                f,
                "--out {path}: the folder {} does not exist: create it first, or write elsewhere",
                folder.display()
            ),
            OutputError::IsFolder { path } => write!(f, "--out {path}: is a folder: give a file name"),
            OutputError::ReadOnly { path } => {
                write!(f, "--out {path}: the file exists and is read-only: make it writable, or write elsewhere")
            }
            OutputError::Create { path, source } => {
                write!(f, "--out {path}: cannot write there ({source}): choose another path")
            }
            OutputError::Write { path, source } => write!(f, "{path}: writing failed: {source}"),
            OutputError::Rename { path, source } => {
                write!(f, "{path}: the finished file could not be moved into place ({source}); nothing was changed")
            }
        }
    }
}

impl std::error::Error for OutputError {}

/// Where the output goes, checked before any work.
#[derive(Debug)]
pub struct OutputTarget {
    /// The path as given (for messages).
    given: String,
    /// The file written: the given path, or what its symbolic link names.
    resolved: PathBuf,
    /// Is it an existing file that is not a regular file (a device, a pipe)?
    device: bool,
}

/// What [`OutputTarget::write`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// Bytes written.
    pub bytes: u64,
    /// The target is not a regular file (a device such as `/dev/null`, a pipe): the data went
    /// straight to it and no file was kept.
    pub not_a_file: bool,
}

/// Identity of an existing file: (device, inode) on Unix, its canonical path elsewhere.
#[cfg(unix)]
fn identity(m: &std::fs::Metadata, _p: &Path) -> Option<(u64, u64, PathBuf)> {
    use std::os::unix::fs::MetadataExt;
    Some((m.dev(), m.ino(), PathBuf::new()))
}

#[cfg(not(unix))]
fn identity(_m: &std::fs::Metadata, p: &Path) -> Option<(u64, u64, PathBuf)> {
    std::fs::canonicalize(p).ok().map(|c| (0, 0, c))
}

/// The path a symbolic link `p` finally names (relative links are taken from the link's
/// folder); `p` itself when it is no link. A dangling link gives the path it names.
fn resolve(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    let mut cur = p.to_path_buf();
    for _ in 0..40 {
        match std::fs::read_link(&cur) {
            Ok(t) => {
                cur = if t.is_absolute() {
                    t
                } else {
                    cur.parent().unwrap_or(Path::new(".")).join(t)
                };
            }
            Err(_) => break,
        }
    }
    cur
}

fn folder_of(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

static TEMP_COUNTER: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// A fresh temporary file next to `target`, created exclusively.
fn create_temp(target: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    let dir = folder_of(target);
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let mut last = None;
    for _ in 0..100 {
        let n = TEMP_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.delmesh-{}-{n}.tmp", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary name")))
}

/// Removes a temporary file when dropped, unless disarmed.
struct TempGuard(Option<PathBuf>);

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.0.take() {
            let _ = std::fs::remove_file(p);
        }
    }
}

impl OutputTarget {
    /// Checks the output path `path` against the run's input files `inputs` (paths as given)
    /// before any work.
    ///
    /// # Errors
    /// [`OutputError::SameAsInput`] when it is one of the inputs (same path, same device and
    /// inode: a hard or symbolic link), [`OutputError::NoFolder`], [`OutputError::IsFolder`],
    /// [`OutputError::ReadOnly`], [`OutputError::Create`] when the folder cannot be written
    /// (or a device cannot be opened for writing).
    pub fn check(path: &str, inputs: &[&str]) -> Result<OutputTarget, OutputError> {
        let given = path.to_string();
        let p = Path::new(path);
        let resolved = resolve(p);
        let meta = std::fs::metadata(&resolved).ok();
        if let Some(m) = &meta {
            if m.is_dir() {
                return Err(OutputError::IsFolder { path: given });
            }
            // The same file as an input: by identity (device and inode).
            if let Some(id) = identity(m, &resolved) {
                for &input in inputs {
                    let ip = Path::new(input);
                    let same = std::fs::metadata(ip)
                        .ok()
                        .and_then(|im| identity(&im, ip))
                        .is_some_and(|iid| iid == id);
                    if same && (m.is_file() || input == path) {
                        return Err(OutputError::SameAsInput {
                            path: given,
                            input: input.to_string(),
                        });
                    }
                }
            }
        }
        // The same path as an input even where the file cannot be inspected.
        if let Some(&input) = inputs.iter().find(|&&i| i == path) {
            return Err(OutputError::SameAsInput {
                path: given,
                input: input.to_string(),
            });
        }
        let device = meta.as_ref().is_some_and(|m| !m.is_file());
        if device {
            // Opened (not created, not truncated) now so that a device that cannot be
            // written fails before the work.
            std::fs::OpenOptions::new()
                .write(true)
                .open(&resolved)
                .map_err(|e| OutputError::Create {
                    path: given.clone(),
                    source: e,
                })?;
            return Ok(OutputTarget {
                given,
                resolved,
                device: true,
            });
        }
        let dir = folder_of(&resolved);
        if !dir.is_dir() {
            return Err(OutputError::NoFolder {
                path: given,
                folder: folder_of(p),
            });
        }
        if meta.as_ref().is_some_and(|m| m.permissions().readonly()) {
            return Err(OutputError::ReadOnly { path: given });
        }
        // The folder must take the temporary file: tried now, removed at once.
        let (tmp, f) = create_temp(&resolved).map_err(|e| OutputError::Create {
            path: given.clone(),
            source: e,
        })?;
        drop(f);
        let _ = std::fs::remove_file(tmp);
        Ok(OutputTarget {
            given,
            resolved,
            device: false,
        })
    }

    /// The path as given.
    pub fn path(&self) -> &str {
        &self.given
    }

    /// Is the target an existing file that is not a regular file (a device, a pipe)?
    pub fn is_device(&self) -> bool {
        self.device
    }

    /// Streams `write` into the target through a buffer: a regular file through a temporary
    /// file renamed into place when complete, a device directly (see the module
    /// documentation).
    ///
    /// # Errors
    /// [`OutputError::Write`] when writing, flushing or syncing fails (the temporary file is
    /// removed; an existing target keeps its old content), [`OutputError::Create`],
    /// [`OutputError::Rename`].
    pub fn write(
        self,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<Written, OutputError> {
        let werr = |e: std::io::Error| OutputError::Write {
            path: self.given.clone(),
            source: e,
        };
        if self.device {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(&self.resolved)
                .map_err(|e| OutputError::Create {
                    path: self.given.clone(),
                    source: e,
                })?;
            let mut w = Counting {
                inner: std::io::BufWriter::with_capacity(1 << 16, f),
                bytes: 0,
            };
            write(&mut w).map_err(werr)?;
            w.inner.flush().map_err(werr)?;
            return Ok(Written {
                bytes: w.bytes,
                not_a_file: true,
            });
        }
        let (tmp, f) = create_temp(&self.resolved).map_err(|e| OutputError::Create {
            path: self.given.clone(),
            source: e,
        })?;
        let mut guard = TempGuard(Some(tmp.clone()));
        // An existing file's permissions carry over to its replacement.
        if let Ok(m) = std::fs::metadata(&self.resolved) {
            let _ = f.set_permissions(m.permissions());
        }
        let mut w = Counting {
            inner: std::io::BufWriter::with_capacity(1 << 16, f),
            bytes: 0,
        };
        write(&mut w).map_err(werr)?;
        let f = w.inner.into_inner().map_err(|e| werr(e.into_error()))?;
        f.sync_all().map_err(werr)?;
        drop(f);
        std::fs::rename(&tmp, &self.resolved).map_err(|e| OutputError::Rename {
            path: self.given.clone(),
            source: e,
        })?;
        guard.0 = None;
        Ok(Written {
            bytes: w.bytes,
            not_a_file: false,
        })
    }
}

/// A writer that counts the bytes it passes on.
struct Counting<W: Write> {
    inner: W,
    bytes: u64,
}

impl<W: Write> Write for Counting<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("delmesh-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(d: &Path) -> Vec<String> {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let d = scratch("fail");
        let out = d.join("m.mesh");
        std::fs::write(&out, b"old").unwrap();
        let o = OutputTarget::check(out.to_str().unwrap(), &[]).unwrap();
        let e = o
            .write(|w| {
                w.write_all(&[b'x'; 100_000])?;
                Err(std::io::Error::other("writer failed"))
            })
            .unwrap_err();
        assert!(matches!(e, OutputError::Write { .. }), "{e}");
        assert_eq!(std::fs::read(&out).unwrap(), b"old");
        assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
        // A successful write replaces it whole.
        let o = OutputTarget::check(out.to_str().unwrap(), &[]).unwrap();
        let w = o.write(|w| w.write_all(b"new")).unwrap();
        assert_eq!((w.bytes, w.not_a_file), (3, false));
        assert_eq!(std::fs::read(&out).unwrap(), b"new");
        assert!(leftovers(&d).is_empty());
    }

    #[cfg(unix)]
    #[test]
    fn inputs_are_refused_under_any_name() {
        let d = scratch("same");
        let input = d.join("in.off");
        std::fs::write(&input, b"OFF\n").unwrap();
        let hard = d.join("hard.off");
        std::fs::hard_link(&input, &hard).unwrap();
        let soft = d.join("soft.off");
        std::os::unix::fs::symlink(&input, &soft).unwrap();
        let i = input.to_str().unwrap();
        for out in [input.clone(), hard, soft, d.join(".").join("in.off")] {
            let e = OutputTarget::check(out.to_str().unwrap(), &[i]).unwrap_err();
            assert!(
                matches!(e, OutputError::SameAsInput { .. }),
                "{}: {e}",
                out.display()
            );
        }
        assert!(OutputTarget::check(d.join("other.mesh").to_str().unwrap(), &[i]).is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_written_directly_and_their_errors_reported() {
        if Path::new("/dev/full").exists() {
            let d = scratch("full");
            let link = d.join("full.mesh");
            std::os::unix::fs::symlink("/dev/full", &link).unwrap();
            let o = OutputTarget::check(link.to_str().unwrap(), &[]).unwrap();
            assert!(o.is_device());
            let e = o.write(|w| w.write_all(&[b'x'; 1 << 20])).unwrap_err();
            assert!(matches!(e, OutputError::Write { .. }), "{e}");
            // The link is still the link.
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
        }
        let o = OutputTarget::check("/dev/null", &[]).unwrap();
        let w = o.write(|w| w.write_all(b"abc")).unwrap();
        assert!(w.not_a_file);
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    }
}
