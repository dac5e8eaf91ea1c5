//! `drumdrive report DIR [--compare DIR2] [--format png|svg]`.

use crate::report::{report as write_report, Format};
use std::path::Path;

pub fn report(dir: &Path, compare: Option<&Path>, format: Format) -> anyhow::Result<()> {
    let figures = write_report(dir, compare, format)?;
    for f in &figures {
        println!("{}: {}", f.file, f.title);
    }
    println!(
        "wrote {} figures, {} and {}",
        figures.len(),
        dir.join("report.html").display(),
        dir.join("report.json").display()
    );
    Ok(())
}
