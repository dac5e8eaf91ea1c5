//! Files as drumdrive writes them: under a temporary name of this process, registered so
//! that a signal can remove it, and moved onto the final name only when complete — one file
//! or a whole set at once.
//!
//! - [`TempFile`]: `DIR/.NAME.<host>.<pid>.<n>.tmp` for `DIR/NAME`, a dot-file in the same
//!   directory (so the final rename is atomic), unique to this process and host, so two
//!   processes writing one directory never share one; removed when dropped. It holds an
//!   advisory lock (`flock` on Unix; NFS v4 carries it between nodes) for as long as it
//!   exists, so that another task can tell a live writer's temp from a dead one's:
//!   [`remove_dead_temps`].
//! - [`Staged`]: a complete temporary file waiting for its final name.
//! - [`commit`]: removes the files a set makes stale, then moves the set onto its names, all
//!   under the registry's lock, so that [`remove_all_then`] (the SIGINT/SIGTERM watcher of
//!   the command line) sees all of a set or none of it.
//! - [`OutputDir`]: the directories made for an output, removed again when the output fails.

use super::parquet::OutputError;
use std::convert::Infallible;
use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, OnceLock, PoisonError};

/// The temporary files of this process that exist now.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The registry, locked (a panic elsewhere does not stop the clean-up).
fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A temporary file of this process, registered while it exists; dropping it removes it.
#[derive(Debug)]
pub struct TempFile {
    path: PathBuf,
    /// Whether the file at `path` is still this one's to remove (false once moved into place).
    owned: bool,
    /// A second handle to the file that holds its exclusive advisory lock until the temp is
    /// dropped (after the writer has closed its own handle, and after the rename); `None`
    /// where the file system has no locks.
    _lock: Option<File>,
}

impl TempFile {
    /// Creates (or truncates) the temporary file of `final_path` and registers it, both under
    /// the registry's lock so that no signal can come between them.
    pub fn create(final_path: &Path) -> Result<(TempFile, File), OutputError> {
        let path = temp_path_for(final_path)?;
        let mut live = live();
        let file = File::create(&path).map_err(|source| OutputError::CreateTemp {
            temp: path.clone(),
            path: final_path.to_owned(),
            source,
        })?;
        live.push(path.clone());
        let lock = file.try_clone().ok().filter(|handle| handle.try_lock().is_ok());
        Ok((
            TempFile {
                path,
                owned: true,
                _lock: lock,
            },
            file,
        ))
    }

    /// Where the file is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Gives the file up (it has been moved into place); `live` is the locked registry.
    fn release(&mut self, live: &mut Vec<PathBuf>) {
        live.retain(|p| p != &self.path);
        self.owned = false;
    }
}

impl Drop for TempFile {
    /// Removes the file and its registration, unless it was moved into place.
    fn drop(&mut self) {
        if self.owned {
            let mut live = live();
            // Nothing to report to in a drop; a failure leaves only a dot-file behind.
            let _ = fs::remove_file(&self.path);
            self.release(&mut live);
        }
    }
}

/// `DIR/.NAME.<host>.<pid>.<n>.tmp` for `DIR/NAME`: a dot-file in the same directory, named
/// after this host and process and numbered within it.
pub fn temp_path_for(final_path: &Path) -> Result<PathBuf, OutputError> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let name = final_path.file_name().ok_or_else(|| OutputError::NotAFilePath {
        path: final_path.to_owned(),
    })?;
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let mut temp = OsString::from(".");
    temp.push(name);
    temp.push(format!(".{}.{}.{n}.tmp", host(), std::process::id()));
    Ok(final_path.with_file_name(temp))
}

/// This host's name as it goes into file names: letters, digits and `-`, others as `_`, at
/// most 64 characters; `host` when it has none.
fn host() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let name: String = hostname()
            .chars()
            .take(64)
            .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' })
            .collect();
        if name.is_empty() {
            "host".to_string()
        } else {
            name
        }
    })
}

#[cfg(unix)]
fn hostname() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: gethostname writes at most `buf.len()` bytes into `buf`, which outlives the call.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    if rc != 0 {
        return String::new();
    }
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    String::from_utf8_lossy(&buf[..end]).into_owned()
}

#[cfg(not(unix))]
fn hostname() -> String {
    std::env::var("COMPUTERNAME").unwrap_or_default()
}

/// Removes the temporary files of `final_path` ([`temp_path_for`]'s names, of any host and
/// process) that no live task holds: one whose advisory lock can be taken belonged to a task
/// that died (killed, preempted, its node lost) and is removed. One whose lock is held is
/// being written by a task still alive, here or on another node of a shared file system:
/// [`OutputError::TempInUse`]. Returns the files removed.
///
/// Where the file system cannot lock, a leftover cannot be told apart from a live writer's:
/// that too is [`OutputError::TempInUse`], naming the host and process to check by hand.
pub fn remove_dead_temps(final_path: &Path) -> Result<Vec<PathBuf>, OutputError> {
    let (Some(dir), Some(name)) = (final_path.parent(), final_path.file_name()) else {
        return Err(OutputError::NotAFilePath {
            path: final_path.to_owned(),
        });
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let entries = match fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => {
            return Err(OutputError::Io {
                action: "list the directory",
                path: dir.to_owned(),
                source,
            })
        }
    };
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().into_owned();
        if !(file_name.starts_with(&prefix) && file_name.ends_with(".tmp")) {
            continue;
        }
        let temp = entry.path();
        let Ok(handle) = File::open(&temp) else {
            continue; // gone meanwhile: its task committed or removed it
        };
        if handle.try_lock().is_err() {
            return Err(OutputError::TempInUse {
                temp,
                path: final_path.to_owned(),
                writer: file_name[prefix.len()..file_name.len() - ".tmp".len()].to_string(),
            });
        }
        fs::remove_file(&temp).map_err(|source| OutputError::Io {
            action: "remove the dead task's temporary file",
            path: temp.clone(),
            source,
        })?;
        removed.push(temp);
    }
    Ok(removed)
}

/// A complete file under its temporary name, waiting for [`commit`] to give it its final
/// name; dropped uncommitted, it is removed.
#[derive(Debug)]
pub struct Staged {
    temp: TempFile,
    final_path: PathBuf,
    /// Whether an existing file at `final_path` may be replaced.
    force: bool,
}

impl Staged {
    /// `temp`, closed and synced by its writer, to become `final_path`.
    pub fn new(temp: TempFile, final_path: PathBuf, force: bool) -> Staged {
        Staged {
            temp,
            final_path,
            force,
        }
    }

    /// `bytes` written and synced under `final_path`'s temporary name, to become `final_path`
    /// (replacing a file there if `force`).
    pub fn bytes(final_path: &Path, bytes: &[u8], force: bool) -> Result<Staged, OutputError> {
        let (temp, mut file) = TempFile::create(final_path)?;
        let io = |source| OutputError::Io {
            action: "write",
            path: temp.path().to_owned(),
            source,
        };
        file.write_all(bytes).map_err(io)?;
        file.sync_all().map_err(io)?;
        drop(file);
        Ok(Staged::new(temp, final_path.to_owned(), force))
    }

    /// Where the file is until it is committed (it can be read there).
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }

    /// Where it goes.
    pub fn final_path(&self) -> &Path {
        &self.final_path
    }

    /// Fails if the final path is a directory, or exists without `force`.
    fn check(&self) -> Result<(), OutputError> {
        if self.final_path.is_dir() {
            return Err(OutputError::NotAFilePath {
                path: self.final_path.clone(),
            });
        }
        refuse_existing(&self.final_path, self.force)
    }

    /// Moves the file onto its final name. Without `force` it is hard-linked there, which
    /// fails if another process created the name meanwhile; where the file system has no
    /// hard links, it is renamed after one more check.
    fn place(&self) -> Result<(), OutputError> {
        let (temp, target) = (self.temp.path(), &self.final_path);
        if !self.force {
            match fs::hard_link(temp, target) {
                Ok(()) => {
                    // The final name is in place; a temp that cannot be removed stays a dot-file.
                    let _ = fs::remove_file(temp);
                    return Ok(());
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists => {
                    return Err(OutputError::AlreadyExists { path: target.clone() })
                }
                Err(_) => refuse_existing(target, false)?,
            }
        }
        fs::rename(temp, target).map_err(|source| OutputError::Io {
            action: "rename the temporary file onto",
            path: target.clone(),
            source,
        })
    }
}

/// Gives every file of `set` its final name, after removing the files of `stale` (files the
/// set makes obsolete; missing ones are fine), all while holding the registry, so that a
/// signal sees the whole set or none of it.
///
/// Every final path is checked first (none is a directory, none exists without `force`).
/// Files without `force` are placed first, as they can fail (another process wrote that
/// name meanwhile); if any placement fails, the files of the set already placed are removed
/// again (a replaced file's predecessor is gone then too), so the set is there whole or not
/// at all, and the stale files are gone either way. Returns the final paths.
pub fn commit(mut set: Vec<Staged>, stale: &[PathBuf]) -> Result<Vec<PathBuf>, OutputError> {
    let mut live = live();
    set.iter().try_for_each(Staged::check)?;
    for path in stale {
        remove_stale(path)?;
    }
    set.sort_by_key(|s| s.force);
    for (i, staged) in set.iter().enumerate() {
        if let Err(e) = staged.place() {
            for placed in &set[..i] {
                let _ = fs::remove_file(&placed.final_path);
            }
            return Err(e);
        }
    }
    let mut paths = Vec::with_capacity(set.len());
    for mut staged in set {
        staged.temp.release(&mut live);
        paths.push(staged.final_path);
    }
    Ok(paths)
}

/// The paths of `candidates` that none of `staged` is to become: what committing `staged`
/// leaves stale.
pub fn unstaged(candidates: impl IntoIterator<Item = PathBuf>, staged: &[Staged]) -> Vec<PathBuf> {
    candidates
        .into_iter()
        .filter(|p| staged.iter().all(|s| s.final_path() != p))
        .collect()
}

/// Removes `path` if it exists.
fn remove_stale(path: &Path) -> Result<(), OutputError> {
    match fs::remove_file(path) {
        Err(e) if e.kind() != ErrorKind::NotFound => Err(OutputError::Io {
            action: "remove the stale file",
            path: path.to_owned(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Fails with [`OutputError::AlreadyExists`] if `path` exists and `force` is false.
pub(super) fn refuse_existing(path: &Path, force: bool) -> Result<(), OutputError> {
    if !force && path.exists() {
        return Err(OutputError::AlreadyExists { path: path.to_owned() });
    }
    Ok(())
}

/// Removes every temporary file of this process, then, still holding the registry (so that
/// nothing is created or moved into place meanwhile), calls `end` with their number: `end`
/// ends the process (it cannot return: no value of `Infallible` exists). For the
/// SIGINT/SIGTERM watcher of the command line.
pub fn remove_all_then(end: impl FnOnce(usize) -> Infallible) -> ! {
    let live = live();
    for path in live.iter() {
        let _ = fs::remove_file(path);
    }
    match end(live.len()) {}
}

/// An output directory and the directories created for it, removed again (those that are
/// still empty) when it is dropped before [`OutputDir::keep`]: a failed command leaves no
/// empty directory behind.
#[derive(Debug)]
pub struct OutputDir {
    /// The directories this created, deepest first.
    created: Vec<PathBuf>,
}

impl OutputDir {
    /// Creates `dir` and its missing parents; the error names `dir`.
    pub fn create(dir: &Path) -> Result<OutputDir, OutputError> {
        let created = dir
            .ancestors()
            .take_while(|d| !d.as_os_str().is_empty() && !d.exists())
            .map(Path::to_path_buf)
            .collect();
        fs::create_dir_all(dir).map_err(|source| OutputError::Io {
            action: "create the directory",
            path: dir.to_owned(),
            source,
        })?;
        Ok(OutputDir { created })
    }

    /// Keeps the directories: the output is complete.
    pub fn keep(mut self) {
        self.created.clear();
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        for dir in &self.created {
            // Only empty directories go; one that holds anything stays.
            let _ = fs::remove_dir(dir);
        }
    }
}
