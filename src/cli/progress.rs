//! Progress on standard error: a bar on a terminal; elsewhere (a batch system's log, a pipe)
//! one plain line every [`LINE_PERIOD`] and one at the end; nothing with `--quiet`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Time between two plain progress lines: a Slurm or Kubernetes log shows a task is alive and
/// how far it is without filling up.
pub const LINE_PERIOD: Duration = Duration::from_secs(10);

/// What is counted: `instances` of a study, `steps` of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Work {
    /// `study shard 3/8`, `run`, `validate`: the line's first words.
    pub label: &'static str,
    /// `instances` or `steps`.
    pub unit: &'static str,
    /// Units to do.
    pub total: u64,
    /// Integration steps per unit (1 for steps): the rate is in instance-steps/s.
    pub steps_per_unit: u64,
}

/// Where progress goes.
pub enum Progress {
    Bar(ProgressBar),
    Lines(Lines),
    Quiet,
}

impl Progress {
    /// A bar when stderr is a terminal, plain lines otherwise, nothing when `quiet`; `shard`
    /// names the shard in the plain lines; the work began at `start` (elapsed time and rate
    /// count from there, also when the first count comes late).
    pub fn new(work: Work, shard: Option<String>, quiet: bool, start: Instant) -> Progress {
        if quiet {
            Progress::Quiet
        } else if std::io::stderr().is_terminal() {
            Progress::Bar(bar(work, start))
        } else {
            Progress::Lines(Lines::start(
                work,
                shard,
                start,
                LINE_PERIOD,
                Box::new(std::io::stderr()),
            ))
        }
    }

    /// `done` units are done.
    pub fn set(&self, done: u64) {
        match self {
            Progress::Bar(b) => b.set_position(done),
            Progress::Lines(l) => l.set(done),
            Progress::Quiet => {}
        }
    }

    /// The work turns out to be `total` units of `steps_per_unit` steps (for work whose size
    /// is known only once it has begun; a total of 0 is shown as `?`).
    pub fn set_work(&self, total: u64, steps_per_unit: u64) {
        match self {
            Progress::Bar(b) => b.set_length(total),
            Progress::Lines(l) => l.set_work(total, steps_per_unit),
            Progress::Quiet => {}
        }
    }

    /// Ends the progress: the bar is cleared; the plain lines end with a last one.
    pub fn finish(self) {
        match self {
            Progress::Bar(b) => b.finish_and_clear(),
            Progress::Lines(l) => l.finish(),
            Progress::Quiet => {}
        }
    }
}

/// Plain progress lines written by a thread of their own every `period` and at the end.
pub struct Lines {
    done: Arc<AtomicU64>,
    /// The work's total and steps per unit, as [`Progress::set_work`] last gave them.
    size: Arc<[AtomicU64; 2]>,
    stop: Sender<()>,
    thread: JoinHandle<()>,
}

impl Lines {
    /// Starts the thread writing to `out` for work begun at `start`.
    pub fn start(
        work: Work,
        shard: Option<String>,
        start: Instant,
        period: Duration,
        mut out: Box<dyn Write + Send>,
    ) -> Lines {
        let done = Arc::new(AtomicU64::new(0));
        let size = Arc::new([AtomicU64::new(work.total), AtomicU64::new(work.steps_per_unit)]);
        let (stop, stopped) = channel();
        let (counter, sized) = (done.clone(), size.clone());
        let thread = std::thread::spawn(move || loop {
            let last = match stopped.recv_timeout(period) {
                Err(RecvTimeoutError::Timeout) => false,
                Ok(()) | Err(RecvTimeoutError::Disconnected) => true,
            };
            let now = Work {
                total: sized[0].load(Ordering::Relaxed),
                steps_per_unit: sized[1].load(Ordering::Relaxed),
                ..work
            };
            let line = progress_line(&now, shard.as_deref(), counter.load(Ordering::Relaxed), start.elapsed());
            // Work that never began (a resumed shard found complete) ends without a line.
            if last && now.total == 0 && counter.load(Ordering::Relaxed) == 0 {
                break;
            }
            // A log that cannot be written to is no reason to stop the work.
            let _ = writeln!(out, "{line}");
            if last {
                break;
            }
        });
        Lines {
            done,
            size,
            stop,
            thread,
        }
    }

    /// `done` units are done.
    pub fn set(&self, done: u64) {
        self.done.store(done, Ordering::Relaxed);
    }

    /// See [`Progress::set_work`].
    pub fn set_work(&self, total: u64, steps_per_unit: u64) {
        self.size[0].store(total, Ordering::Relaxed);
        self.size[1].store(steps_per_unit, Ordering::Relaxed);
    }

    /// Writes the last line and waits for the thread.
    pub fn finish(self) {
        let _ = self.stop.send(());
        let _ = self.thread.join();
    }
}

/// `study shard 3/8: 1200 of 2500 instances (48.0 %), 3.12e5 instance-steps/s, elapsed
/// 0:01:20, eta 0:01:27`; the eta is `?` before anything is done, and the total `?` (with
/// no share) before it is known.
pub fn progress_line(work: &Work, shard: Option<&str>, done: u64, elapsed: Duration) -> String {
    let secs = elapsed.as_secs_f64();
    let rate = (done * work.steps_per_unit) as f64 / secs.max(1e-9);
    let (total, share) = match work.total {
        0 => ("?".to_string(), String::new()),
        n => (n.to_string(), format!(" ({:.1} %)", 100.0 * done as f64 / n as f64)),
    };
    let eta = if done == 0 || work.total == 0 {
        "?".to_string()
    } else {
        clock(secs * (work.total.saturating_sub(done)) as f64 / done as f64)
    };
    let label = match shard {
        Some(s) => format!("{} shard {s}", work.label),
        None => work.label.to_string(),
    };
    let rate_unit = if work.unit == "steps" {
        "steps/s"
    } else {
        "instance-steps/s"
    };
    format!(
        "{label}: {done} of {total} {}{share}, {rate:.3e} {rate_unit}, elapsed {}, eta {eta}",
        work.unit,
        clock(secs)
    )
}

/// `h:mm:ss`, seconds rounded down.
fn clock(secs: f64) -> String {
    let s = secs.max(0.0) as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// The terminal bar: instances (with instance-steps/s) or steps.
fn bar(work: Work, start: Instant) -> ProgressBar {
    let bar = ProgressBar::new(work.total).with_elapsed(start.elapsed());
    let template = format!(
        "[{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} {}, {{msg}}, eta {{eta}}",
        work.unit
    );
    bar.set_style(ProgressStyle::with_template(&template).expect("valid template"));
    let rate_bar = bar.clone();
    bar.set_message("starting");
    std::thread::spawn(move || {
        while !rate_bar.is_finished() {
            let rate = rate_bar.position() as f64 * work.steps_per_unit as f64 / start.elapsed().as_secs_f64();
            let unit = if work.unit == "steps" {
                "steps/s"
            } else {
                "instance-steps/s"
            };
            rate_bar.set_message(format!("{rate:.3e} {unit}"));
            std::thread::sleep(Duration::from_millis(500));
        }
    });
    bar
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    const WORK: Work = Work {
        label: "study",
        unit: "instances",
        total: 2500,
        steps_per_unit: 400,
    };

    #[test]
    fn the_line_gives_count_rate_elapsed_and_eta() {
        let line = progress_line(&WORK, Some("3/8"), 1000, Duration::from_secs(80));
        assert_eq!(
            line,
            "study shard 3/8: 1000 of 2500 instances (40.0 %), 5.000e3 instance-steps/s, elapsed 0:01:20, eta 0:02:00"
        );
        let start = progress_line(&WORK, None, 0, Duration::from_secs(3725));
        assert_eq!(
            start,
            "study: 0 of 2500 instances (0.0 %), 0.000e0 instance-steps/s, elapsed 1:02:05, eta ?"
        );
        let unknown = Work { total: 0, ..WORK };
        assert_eq!(
            progress_line(&unknown, None, 0, Duration::from_secs(12)),
            "study: 0 of ? instances, 0.000e0 instance-steps/s, elapsed 0:00:12, eta ?"
        );
    }

    /// A `Write` whose bytes the test reads.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn lines_come_every_period_and_once_at_the_end() {
        let out = Shared::default();
        let lines = Lines::start(
            WORK,
            None,
            Instant::now(),
            Duration::from_millis(200),
            Box::new(out.clone()),
        );
        lines.set(500);
        std::thread::sleep(Duration::from_millis(1100));
        lines.set(2500);
        lines.finish();
        let text = String::from_utf8(out.0.lock().unwrap().clone()).unwrap();
        let all: Vec<&str> = text.lines().collect();
        // Five periods passed, then the last line: 6 lines, fewer where a loaded machine
        // delays the thread, never more.
        assert!((4..=6).contains(&all.len()), "{text}");
        assert!(all[0].starts_with("study: 500 of 2500 instances (20.0 %)"), "{text}");
        assert!(
            all.last()
                .unwrap()
                .starts_with("study: 2500 of 2500 instances (100.0 %)"),
            "{text}"
        );
    }
}
