//! One run at a time per output directory: `OUT/.adcs-run.lock`, held with `flock` by the
//! process that runs (either transport) and, inherited ([`Launch::lock_fd`](crate::Launch)), by
//! every node process of an ipc run, so it stays held while any process of the run still writes,
//! even after the launcher was killed.

use std::os::fd::{AsRawFd, RawFd};
use std::path::Path;

use crate::LaunchError;

/// Name of the lock file in the output directory.
pub const LOCK_FILE: &str = ".adcs-run.lock";

/// The held lock (released on drop, or when the last process holding it ends).
pub struct OutLock {
    file: std::fs::File,
}

impl OutLock {
    /// Takes the lock of `out`.
    ///
    /// # Errors
    /// [`LaunchError::OutDirBusy`] (bad input) when another run holds it; the lock file cannot
    /// be opened or locked.
    pub fn acquire(out: &Path) -> Result<Self, LaunchError> {
        let path = out.join(LOCK_FILE);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|source| LaunchError::Io {
                path: path.clone(),
                source,
            })?;
        // SAFETY: flock on a file descriptor we own; no memory effects.
        let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if r != 0 {
            let source = std::io::Error::last_os_error();
            return Err(if source.kind() == std::io::ErrorKind::WouldBlock {
                LaunchError::OutDirBusy {
                    out: out.to_path_buf(),
                    lock: path,
                }
            } else {
                LaunchError::Lock { path, source }
            });
        }
        Ok(Self { file })
    }

    /// The descriptor the ipc nodes inherit.
    pub fn raw_fd(&self) -> RawFd {
        self.file.as_raw_fd()
    }
}

/// Removes the `.metrics-<run id>.txt` files of earlier ipc runs into `out` that were killed
/// before removing them (call it with the lock held: no live run writes there).
pub fn remove_stale_metrics(out: &Path) {
    let Ok(entries) = std::fs::read_dir(out) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if name.starts_with(".metrics-") && name.ends_with(".txt") {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_of_the_same_directory_is_bad_input() {
        let dir = std::env::temp_dir().join(format!("adcs-launcher-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = OutLock::acquire(&dir).unwrap();
        let second = OutLock::acquire(&dir).err().expect("the directory is busy");
        assert!(matches!(second, LaunchError::OutDirBusy { .. }), "{second}");
        assert!(second.is_bad_input());
        assert!(
            second
                .to_string()
                .contains("another run is writing this directory")
        );
        drop(held);
        assert!(OutLock::acquire(&dir).is_ok(), "released on drop");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
