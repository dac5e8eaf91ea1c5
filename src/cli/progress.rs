//! Progress bars on standard error (hidden when it is not a terminal).

use indicatif::{ProgressBar, ProgressStyle};
use std::time::Instant;

/// A bar over `total` integration steps.
pub fn steps_bar(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({per_sec}, eta {eta})")
            .expect("valid template"),
    );
    bar
}

/// A bar over instances that also shows instance-steps per second.
pub fn instances_bar(total: u64, steps_per_instance: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    let start = Instant::now();
    bar.set_style(
        ProgressStyle::with_template("[{elapsed_precise}] {bar:40} {pos}/{len} instances, {msg}, eta {eta}")
            .expect("valid template"),
    );
    let rate_bar = bar.clone();
    bar.set_message("starting");
    std::thread::spawn(move || {
        while !rate_bar.is_finished() {
            let rate = rate_bar.position() as f64 * steps_per_instance as f64 / start.elapsed().as_secs_f64();
            rate_bar.set_message(format!("{:.3e} instance-steps/s", rate));
            std::thread::sleep(std::time::Duration::from_millis(500));
        }
    });
    bar
}
