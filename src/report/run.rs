//! The figures of a single run (the paper's): speeds, torque, mesh forces, the phase current,
//! `isd` in the synchronous frame (whole run and a 50 ms zoom at the end of the steady
//! interval) and the spectrum of the sun-shaft torque, each over the whole run and, where the scenario
//! has a pulse, around the first one. With `--compare`, a second run on the same axes.
//!
//! Windows come from the scenario in the file's metadata: the first `[[load.pulse]]` at `t`
//! of width `w` gives the shock window `[t − w/2, t + 2.5·w]`, and the steady interval
//! before it is `[t/2, t)` (the second half of the time before the pulse, past the start's
//! transient); without a pulse the steady interval is the second half of the run. The mesh
//! forces under the steady load are the last five mesh periods of the steady interval.

use super::plot::{envelope, Chart, Line, Mark};
use super::spectrum::amplitude_spectrum;
use super::{dir_label, scenario_of, unit, Contents, Figure, ReportError};
use crate::model::modes::mesh_frequency_hz;
use crate::output::parquet::{read_table, ReadTable};
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Points per curve kept by [`envelope`] (pairs per bucket).
const BUCKETS: usize = 1500;

/// The column of `isd`, the stator current's d component in the synchronous frame (A; d-q
/// motors only, MODEL.md §1b).
const ISD: &str = "stator_current_d_a";

/// The length of the `isd` zoom at the end of the steady interval, s.
const ZOOM_S: f64 = 0.05;

/// One run's timeseries with its scenario and the name it has in legends.
struct RunData {
    path: PathBuf,
    label: String,
    table: ReadTable,
    scenario: Scenario,
    t: Vec<f64>,
}

impl RunData {
    /// Reads `dir/timeseries.parquet`.
    fn read(dir: &Path) -> Result<RunData, ReportError> {
        let path = dir.join("timeseries.parquet");
        let table = read_table(&path)?;
        let scenario = scenario_of(&path, &table)?;
        let t = table.f64_column("t_s")?;
        let label = dir_label(dir);
        Ok(RunData {
            path,
            label,
            table,
            scenario,
            t,
        })
    }

    /// Whether the file has column `name`.
    fn has(&self, name: &str) -> bool {
        self.table.column_names().contains(&name)
    }

    /// Column `name` against time, inside `window` (s) if given.
    fn series(&self, name: &str, window: Option<(f64, f64)>) -> Result<Vec<(f64, f64)>, ReportError> {
        let y = self.table.f64_column(name)?;
        let inside = |t: f64| window.is_none_or(|(a, b)| t >= a && t <= b);
        Ok(self.t.iter().copied().zip(y).filter(|(t, _)| inside(*t)).collect())
    }

    /// The mesh-force columns of a mesh (`sp` or `pr`), planet 1 first.
    fn mesh_columns(&self, mesh: &str) -> Vec<String> {
        let planets = self.scenario.design().planetary.n as usize;
        (1..=planets).map(|k| format!("mesh_force_{mesh}_{k}_n")).collect()
    }

    /// The first pulse `(t, w)`, s, if the scenario has one.
    fn first_pulse(&self) -> Option<(f64, f64)> {
        let design = self.scenario.design();
        design
            .load
            .pulse
            .iter()
            .map(|p| (p.t, p.w))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// The end of the run, s.
    fn t_end(&self) -> f64 {
        self.scenario.run().t_end
    }

    /// The shock window around the first pulse, s (module documentation).
    fn shock_window(&self) -> Option<(f64, f64)> {
        self.first_pulse()
            .map(|(t, w)| ((t - 0.5 * w).max(0.0), (t + 2.5 * w).min(self.t_end())))
    }

    /// The steady interval before the first pulse, s (module documentation).
    fn steady_interval(&self) -> (f64, f64) {
        let end = self.first_pulse().map_or(self.t_end(), |(t, _)| t);
        (0.5 * end, end)
    }
}

/// The figures, metadata and (no) tables of the run in `dir`, with the run in `compare`.
pub(super) fn contents(dir: &Path, compare: Option<&Path>) -> Result<Contents, ReportError> {
    let main = RunData::read(dir)?;
    let other = match compare {
        Some(d) if !d.join("timeseries.parquet").is_file() => {
            return Err(ReportError::Compare {
                dir: d.to_owned(),
                reason: format!("{} holds no timeseries.parquet", d.display()),
            })
        }
        Some(d) => Some(RunData::read(d)?),
        None => None,
    };
    let runs: Vec<&RunData> = std::iter::once(&main).chain(other.as_ref()).collect();
    let mut figures = Vec::new();
    let shock = main.shock_window();
    let mesh_hz = mesh_frequency_hz(&main.scenario.params());
    let whole = [
        (
            "motor_speed",
            ("Motor speed", "motor speed"),
            "motor_speed_rad_s",
            "the motor speed over the whole run",
        ),
        (
            "drum_speed",
            ("Drum speed", "drum speed"),
            "drum_speed_rad_s",
            "the drum speed over the whole run",
        ),
        (
            "motor_torque",
            ("Electromagnetic torque", "torque Mm"),
            "motor_torque_nm",
            "the motor's electromagnetic torque Mm over the whole run",
        ),
        (
            "stator_current_a",
            ("Phase current isa", "isa"),
            "stator_current_a_a",
            "the instantaneous stator phase current isa (peak values) over the whole run",
        ),
    ];
    for (name, title, column, shows) in whole {
        if main.has(column) {
            figures.push(time_figure(name, title, shows, &runs, &[(column, "")], None)?);
        }
    }
    if main.has(ISD) {
        figures.push(time_figure(
            "stator_current_d",
            ("Stator current isd in the synchronous frame", "isd"),
            "the d component isd of the stator current space vector in the synchronous frame over the whole run",
            &runs,
            &[(ISD, "")],
            None,
        )?);
        let (start, end) = main.steady_interval();
        let window = ((end - ZOOM_S).max(start), end);
        let shows = format!(
            "isd over the last {} ms of the steady interval before the first pulse (all of it if shorter), {:.4}–{:.4} s",
            ZOOM_S * 1e3,
            window.0,
            window.1
        );
        figures.push(time_figure(
            "stator_current_d_zoom",
            ("Stator current isd at the end of the steady interval", "isd"),
            &shows,
            &runs,
            &[(ISD, "")],
            Some(window),
        )?);
    }
    if let Some(window) = shock {
        let shows = format!(
            "the motor speed through the first pulse, {:.4}–{:.4} s",
            window.0, window.1
        );
        figures.push(time_figure(
            "motor_speed_pulse",
            ("Motor speed around the first pulse", "motor speed"),
            &shows,
            &runs,
            &[("motor_speed_rad_s", "")],
            Some(window),
        )?);
    }
    for (mesh, what) in [("sp", "Sun–planet"), ("pr", "Planet–ring")] {
        let names = main.mesh_columns(mesh);
        let columns: Vec<(&str, String)> = names
            .iter()
            .enumerate()
            .map(|(k, c)| (c.as_str(), format!("planet {}", k + 1)))
            .collect();
        let columns: Vec<(&str, &str)> = columns.iter().map(|(c, l)| (*c, l.as_str())).collect();
        let quantity = format!("{} mesh force", what.to_lowercase());
        let title = format!("{what} mesh forces");
        let shows = format!(
            "the {} mesh forces of all planets over the whole run",
            what.to_lowercase()
        );
        figures.push(time_figure(
            &format!("mesh_force_{mesh}"),
            (&title, &quantity),
            &shows,
            &runs,
            &columns,
            None,
        )?);
        if let Some(window) = shock {
            let title = format!("{what} mesh forces through the shock");
            let shows = format!(
                "the {} mesh forces of all planets through the first pulse, {:.4}–{:.4} s",
                what.to_lowercase(),
                window.0,
                window.1
            );
            figures.push(time_figure(
                &format!("mesh_force_{mesh}_shock"),
                (&title, &quantity),
                &shows,
                &runs,
                &columns,
                Some(window),
            )?);
        }
        if let Some(f) = mesh_hz {
            let (start, end) = main.steady_interval();
            let window = ((end - 5.0 / f).max(start), end);
            let title = format!("{what} mesh forces under the steady load");
            let shows = format!("the {} mesh forces of all planets over the last five mesh periods of the steady interval before the first pulse, {:.4}–{:.4} s", what.to_lowercase(), window.0, window.1);
            figures.push(time_figure(
                &format!("mesh_force_{mesh}_steady"),
                (&title, &quantity),
                &shows,
                &runs,
                &columns,
                Some(window),
            )?);
        }
    }
    figures.push(spectrum_figure(&runs, mesh_hz)?);
    Ok(Contents {
        kind: "run",
        figures,
        metadata: main.table.metadata().clone(),
        tables: Vec::new(),
    })
}

/// A figure of `columns` (name, legend label) against time for every run, in `window` (s),
/// the y axis named `quantity` and the unit of the first column. One run: a colour per
/// column; two: a colour per run, the legend naming the runs.
fn time_figure(
    name: &str,
    (title, quantity): (&str, &str),
    shows: &str,
    runs: &[&RunData],
    columns: &[(&str, &str)],
    window: Option<(f64, f64)>,
) -> Result<Figure, ReportError> {
    let mut lines = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        for (c, (column, label)) in columns.iter().enumerate() {
            if !run.has(column) {
                if r == 0 {
                    return Err(ReportError::MissingColumn {
                        path: run.path.clone(),
                        column: column.to_string(),
                    });
                }
                continue;
            }
            let (colour, label) = match runs.len() {
                1 => (c, (columns.len() > 1).then(|| label.to_string())),
                _ => (r, (c == 0).then(|| run.label.clone())),
            };
            lines.push(Line {
                label,
                colour,
                points: envelope(&run.series(column, window)?, BUCKETS),
            });
        }
    }
    Ok(Figure {
        name: name.to_owned(),
        shows: shows.to_owned(),
        chart: Chart {
            title: title.to_owned(),
            x_label: "time, s".to_owned(),
            y_label: format!("{quantity}, {}", unit(columns[0].0)),
            x_range: window,
            lines,
            ..Chart::default()
        },
    })
}

/// The amplitude spectrum of the sun-shaft torque referred to the motor (÷ `i_mp`) over each
/// run's steady interval, up to five times the mesh frequency, harmonics 1–4 marked.
fn spectrum_figure(runs: &[&RunData], mesh_hz: Option<f64>) -> Result<Figure, ReportError> {
    let mut lines = Vec::new();
    let mut nyquist = f64::INFINITY;
    for (r, run) in runs.iter().enumerate() {
        let i_mp = run.scenario.design().shafts.i_mp;
        let steady = run.steady_interval();
        let torque: Vec<f64> = run
            .series("sun_torque_nm", Some(steady))?
            .iter()
            .filter(|(t, _)| *t < steady.1)
            .map(|(_, m)| m / i_mp)
            .collect();
        let dt = run.scenario.run().dt * run.scenario.run().record_every as f64;
        nyquist = nyquist.min(0.5 / dt);
        let label = (runs.len() > 1).then(|| run.label.clone());
        lines.push(Line {
            label,
            colour: r,
            points: amplitude_spectrum(&torque, dt),
        });
    }
    let (lo, hi) = runs[0].steady_interval();
    let (x_range, marks) = match mesh_hz {
        Some(f) => {
            let marks = (1..=4)
                .map(|k| Mark {
                    x: k as f64 * f,
                    label: match k {
                        1 => format!("mesh frequency {f:.2} Hz"),
                        k => format!("{k} × mesh, {:.2} Hz", k as f64 * f),
                    },
                    colour: k + 1,
                })
                .collect();
            (Some((0.0, (5.0 * f).min(nyquist))), marks)
        }
        None => (None, Vec::new()),
    };
    let lines = lines
        .into_iter()
        .map(|l| Line {
            points: l
                .points
                .into_iter()
                .filter(|(f, _)| x_range.is_none_or(|(_, top)| *f <= top))
                .collect(),
            ..l
        })
        .collect();
    Ok(Figure {
        name: "sun_torque_spectrum".to_owned(),
        shows: format!(
            "the amplitude spectrum (Hann window) of the sun-shaft torque referred to the motor, sun_torque_nm ÷ i_mp, over the steady interval {lo:.4}–{hi:.4} s before the first pulse, with the mesh frequency and its harmonics 2–4 marked"
        ),
        chart: Chart {
            title: "Spectrum of the sun-shaft torque referred to the motor".to_owned(),
            x_label: "frequency, Hz".to_owned(),
            y_label: "amplitude, N·m".to_owned(),
            x_range,
            lines,
            marks,
            ..Chart::default()
        },
    })
}
