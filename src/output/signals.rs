//! The process's signals, set up by the command line before any command runs (Unix;
//! elsewhere nothing changes):
//!
//! - SIGINT and SIGTERM end the process with 130 and 143 after removing every temporary file
//!   it has open ([`remove_all_then`]). The handler only writes to a pipe (signal-hook's
//!   iterator); a watcher thread does the removal, holding the registry of temporary files,
//!   so that a set of files being moved into place appears whole or not at all.
//! - SIGXFSZ is ignored, so that a write past a file-size limit (`ulimit -f`) fails with an
//!   error that names the file, instead of killing the process with a core dump.

#[cfg(unix)]
use super::files::remove_all_then;

/// Installs the handling of SIGINT, SIGTERM and SIGXFSZ; a failure to watch for SIGINT and
/// SIGTERM is a warning (the command still runs, but an interrupt may leave dot-files).
#[cfg(unix)]
pub fn install() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::iterator::Signals;

    ignore_file_size_limit();
    let mut signals = match Signals::new([SIGINT, SIGTERM]) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("warning: cannot watch for SIGINT and SIGTERM ({e}); an interrupted command may leave dot-files");
            return;
        }
    };
    let watcher = std::thread::Builder::new().name("signals".into()).spawn(move || {
        if let Some(signal) = signals.forever().next() {
            remove_all_then(|removed| {
                eprintln!(
                    "drumdrive: {}: removed {removed} temporary file(s); nothing was written",
                    name(signal)
                );
                std::process::exit(128 + signal)
            })
        }
    });
    if let Err(e) = watcher {
        eprintln!("warning: cannot start the signal watcher ({e}); an interrupted command may leave dot-files");
    }
}

/// Nothing to install off Unix.
#[cfg(not(unix))]
pub fn install() {}

/// `SIGINT` or `SIGTERM`.
#[cfg(unix)]
fn name(signal: i32) -> &'static str {
    if signal == signal_hook::consts::SIGINT {
        "SIGINT"
    } else {
        "SIGTERM"
    }
}

/// Sets SIGXFSZ to be ignored: a write past the file-size limit then fails with EFBIG.
#[cfg(unix)]
fn ignore_file_size_limit() {
    // SAFETY: SIG_IGN is a valid disposition for SIGXFSZ, set before any other thread starts;
    // nothing else in the process handles SIGXFSZ.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}
