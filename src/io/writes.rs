//! Writing files so that a crash, a kill or a full disk never leaves a part of one:
//! atomic single writes and all-or-none sets.

use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// Writes `bytes` to `path` so that a crash, a kill or a full disk at any moment leaves
/// either the previous file or the new one, never a part: the bytes go to a temporary file
/// beside it (`.NAME.tmpPID-N`), which is flushed to the disk (`fsync`), renamed over
/// `path`, and the folder is flushed so the rename itself survives a power cut. On an
/// error the temporary file is removed and `path` is untouched. Creates missing parent
/// folders. Temporary files left by killed writers of the same name are removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |file| std::io::Write::write_all(file, bytes))
}

/// [`write_atomic`] with the content written into the temporary file by `write` (a
/// streaming writer, or a test injecting a full disk at the write layer).
pub(crate) fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<()> {
    let (parent, temporary, prefix) = temporary_beside(path)?;
    write_temporary(&temporary, write)?;
    if let Err(e) = std::fs::rename(&temporary, path) {
        let _ = std::fs::remove_file(&temporary);
        return Err(Error::io(path, e));
    }
    sync_dir(&parent)?;
    remove_stale_temporaries(&parent, &prefix);
    Ok(())
}

/// The folder of `path` (created when missing), a fresh temporary file name beside it
/// (`.NAME.tmpPID-N`) and the prefix of such names.
fn temporary_beside(path: &Path) -> Result<(PathBuf, PathBuf, String)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| Error::format(path, "not a file path (it has no file name)"))?;
    let prefix = format!(".{file_name}.tmp");
    let temporary = parent.join(format!(
        "{prefix}{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    Ok((parent, temporary, prefix))
}

/// Creates `temporary`, fills it with `write` and flushes it to the disk; on an error it
/// is removed and the error names it.
fn write_temporary(
    temporary: &Path,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<()> {
    let written = (|| -> std::io::Result<()> {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(temporary)?;
        write(&mut file)?;
        file.sync_all()
    })();
    written.map_err(|e| {
        let _ = std::fs::remove_file(temporary);
        Error::io(temporary, e)
    })
}

/// Writes several files so that either all of them are replaced or none is: each goes to
/// a temporary file beside it and is flushed to the disk first; only when all are written
/// are they renamed over their paths, then the folders are flushed. On an error before the
/// renames, every temporary file is removed and no file is touched.
pub fn write_atomic_all(files: &[(&Path, &[u8])]) -> Result<()> {
    // (temporary, path, folder, prefix) of each file written so far.
    let mut written: Vec<(PathBuf, &Path, PathBuf, String)> = Vec::with_capacity(files.len());
    let remove_all = |written: &[(PathBuf, &Path, PathBuf, String)]| {
        for (temporary, ..) in written {
            let _ = std::fs::remove_file(temporary);
        }
    };
    for &(path, bytes) in files {
        let prepared = temporary_beside(path).and_then(|(parent, temporary, prefix)| {
            write_temporary(&temporary, |file| std::io::Write::write_all(file, bytes))?;
            Ok((temporary, path, parent, prefix))
        });
        match prepared {
            Ok(entry) => written.push(entry),
            Err(e) => {
                remove_all(&written);
                return Err(e);
            }
        }
    }
    for (index, (temporary, path, ..)) in written.iter().enumerate() {
        if let Err(e) = std::fs::rename(temporary, path) {
            remove_all(&written[index..]);
            return Err(Error::io(*path, e));
        }
    }
    let mut folders: Vec<&PathBuf> = written.iter().map(|(_, _, parent, _)| parent).collect();
    folders.dedup();
    for folder in folders {
        sync_dir(folder)?;
    }
    for (_, _, parent, prefix) in &written {
        remove_stale_temporaries(parent, prefix);
    }
    Ok(())
}

/// Flushes a folder's entries (a rename in it) to the disk. Not every platform can open a
/// folder for that; there it is skipped.
fn sync_dir(dir: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        let folder = std::fs::File::open(dir).map_err(|e| Error::io(dir, e))?;
        folder.sync_all().map_err(|e| Error::io(dir, e))?;
    }
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// Removes `PREFIX<pid>-<n>` files in `dir` whose process is gone (Linux: no `/proc/<pid>`).
fn remove_stale_temporaries(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        let proc = Path::new("/proc");
        if pid != std::process::id() && proc.is_dir() && !proc.join(pid.to_string()).exists() {
            // Best effort: a leftover that cannot be removed does no harm.
            let _ = std::fs::remove_file(entry.path());
        }
    }
}
