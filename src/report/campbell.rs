//! The Campbell diagram of `drumdrive modes SCENARIO --campbell FILE` (issue 16 item 4): the
//! natural frequencies of the linearised mechanics at mean mesh stiffness (MODEL.md §7, §9)
//! against motor speed `ωm` from standstill to synchronous `ωs = 2π·f/p` (MODEL.md §1), with
//! the excitation orders, frequencies proportional to `ωm`:
//!
//! - mesh orders `k = 1 … 6`: `k·f_mesh(ωm)`, `f_mesh(ωm) = zr·ωm/(2π·Km)` (MODEL.md §6,
//!   [`mesh_hz_per_rad_s`]);
//! - the motor rotation order `ωm/2π`;
//! - the sun rotation order `ωm/(2π·imp)` (the sun turns at `Θ̇s = Ks·ωc = ωm/imp`, MODEL.md §6).
//!
//! The torsional modes do not depend on speed in this model (purely torsional, constant
//! inertias, MODEL.md §3), so they are horizontal lines; the rigid-body mode (0 Hz: the motor
//! is a free inertia and the load a constant torque, MODEL.md §9) is left out. An order
//! crosses a mode of `fn` Hz at `ωm = fn / slope`; the crossings below `ωs` are marked.
//!
//! The figure is [`super::plot::WIDTH`] × [`super::plot::HEIGHT`] px. Its frequency axis is
//! log₁₀: the modes reach far above the orders (the baseline's run from 11.7 Hz to 4.8 kHz,
//! the mesh frequency at `ωs` is 37 Hz), so on a linear axis the orders and every crossing
//! would crowd into its bottom few pixels. The order lines, straight through the origin on
//! linear axes, appear as curves rising from the bottom, from a decade below the lowest
//! frequency drawn. The file is written under a temporary name and renamed onto FILE when
//! complete ([`crate::output::files`]).

use super::plot::{render, Chart, Format, Line};
use crate::model::params::Params;
use crate::output::files::{commit, Staged};
use crate::output::parquet::OutputError;
use std::f64::consts::TAU;
use std::fmt;
use std::path::{Path, PathBuf};

/// The mesh-frequency orders drawn, `k` in `k·f_mesh`.
pub const MESH_ORDERS: std::ops::RangeInclusive<u32> = 1..=6;

/// A mode at or below this fraction of the highest natural frequency is a rigid-body mode
/// (exactly 0 Hz; round-off of `ω²` of order `ε·ω²max` leaves `f ≈ √ε·fmax ≈ 1.5e-8·fmax`).
const RIGID_BODY_FRACTION: f64 = 1e-6;

/// The order lines start where they reach this fraction of the lowest frequency drawn (the
/// lowest mode, or the lowest order's frequency at `ωs`): a decade below it on the log axis.
const FLOOR_FRACTION: f64 = 0.1;

/// Points per order line, spaced geometrically in speed (evenly along the log axis).
const LINE_POINTS: usize = 200;

/// Why the diagram could not be written; every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum CampbellError {
    /// FILE's extension names no figure format.
    #[error("--campbell {}: {}; use .png or .svg", path.display(), extension_text(path))]
    Extension { path: PathBuf },
    /// plotters failed to draw the diagram.
    #[error("cannot draw {}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    /// The temporary file could not be created, written or moved onto FILE.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// What is wrong with `path`'s extension, for [`CampbellError::Extension`].
fn extension_text(path: &Path) -> String {
    match path.extension() {
        Some(e) => format!("extension .{} is not a figure format", e.to_string_lossy()),
        None => "no extension".to_owned(),
    }
}

/// The figure format of `path` from its extension, `.png` or `.svg` (either case).
pub fn format_of(path: &Path) -> Result<Format, CampbellError> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(CampbellError::Extension { path: path.to_owned() }),
    }
}

/// Mesh frequency per motor speed, Hz per rad/s: both meshes advance `Φ = zr·θc/(2π)` mesh
/// cycles and the carrier turns at `ωc = ωm/Km` (MODEL.md §6), so `f_mesh = zr·ωm/(2π·Km)`,
/// the [`crate::model::modes::mesh_frequency_hz`] of the loaded steady speed scaled to any
/// motor speed.
pub fn mesh_hz_per_rad_s(p: &Params<f64>) -> f64 {
    p.mech.zr_2pi / p.mech.km
}

/// Synchronous mechanical speed `ωs = 2π·f/p`, rad/s (MODEL.md §1).
pub fn synchronous_rad_s(p: &Params<f64>) -> f64 {
    TAU * p.design.motor.f / f64::from(p.design.motor.p)
}

/// An excitation order: a frequency proportional to motor speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Order {
    /// As listed and in the legend: `mesh order 2`, `motor rotation order`, `sun rotation order`.
    pub name: String,
    /// Frequency per motor speed, Hz per rad/s.
    pub hz_per_rad_s: f64,
}

/// The excitation orders of `p`: mesh orders [`MESH_ORDERS`], then the motor and sun
/// rotation orders `1/2π` and `1/(2π·imp)` Hz per rad/s (MODEL.md §4, §6).
pub fn orders(p: &Params<f64>) -> Vec<Order> {
    let mesh = mesh_hz_per_rad_s(p);
    let mesh_orders = MESH_ORDERS.map(|k| Order {
        name: format!("mesh order {k}"),
        hz_per_rad_s: f64::from(k) * mesh,
    });
    let rotation = |name: &str, hz_per_rad_s: f64| Order {
        name: name.to_owned(),
        hz_per_rad_s,
    };
    mesh_orders
        .chain([
            rotation("motor rotation order", 1.0 / TAU),
            rotation("sun rotation order", 1.0 / (TAU * p.mech.i_mp)),
        ])
        .collect()
}

/// A natural frequency of the linearised mechanics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// 1-based in ascending frequency, as the modes report numbers it (rigid-body modes
    /// counted).
    pub number: usize,
    /// Hz.
    pub hz: f64,
}

/// An order line meeting a mode line.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// [`Order::name`].
    pub order: String,
    pub mode: Mode,
    /// Motor speed where the order's frequency equals the mode's, rad/s.
    pub speed_rad_s: f64,
}

impl fmt::Display for Crossing {
    /// `crossing: mesh order 2 × mode 3 (412.7 Hz) at motor speed 123.4 rad/s (1178 rpm)`,
    /// every number to 4 significant digits.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "crossing: {} × mode {} ({} Hz) at motor speed {} rad/s ({} rpm)",
            self.order,
            self.mode.number,
            significant(self.mode.hz),
            significant(self.speed_rad_s),
            significant(rpm(self.speed_rad_s))
        )
    }
}

/// `omega` (rad/s) in rpm.
fn rpm(omega: f64) -> f64 {
    omega * 60.0 / TAU
}

/// `v` to 4 significant digits in fixed notation (all integer digits kept above 9999).
fn significant(v: f64) -> String {
    let magnitude = if v == 0.0 { 0 } else { v.abs().log10().floor() as i32 };
    let decimals = (3 - magnitude).max(0) as usize;
    format!("{v:.decimals$}")
}

/// The diagram's content: speed range, modes and orders.
#[derive(Debug, Clone, PartialEq)]
pub struct Campbell {
    /// The top of the speed axis, `ωs`, rad/s.
    pub synchronous_rad_s: f64,
    /// The modes drawn (ascending, rigid-body modes left out).
    pub modes: Vec<Mode>,
    /// The rigid-body modes left out.
    pub rigid: Vec<Mode>,
    pub orders: Vec<Order>,
}

impl Campbell {
    /// The diagram of `p` with its natural frequencies at mean stiffness `mean_hz` (Hz,
    /// ascending: [`crate::model::modes::ModeReport::mean_hz`]).
    pub fn new(p: &Params<f64>, mean_hz: &[f64]) -> Campbell {
        let f_max = mean_hz.iter().copied().fold(0.0, f64::max);
        let (rigid, modes): (Vec<Mode>, Vec<Mode>) = mean_hz
            .iter()
            .enumerate()
            .map(|(i, &hz)| Mode { number: i + 1, hz })
            .partition(|m| m.hz <= RIGID_BODY_FRACTION * f_max);
        Campbell {
            synchronous_rad_s: synchronous_rad_s(p),
            modes,
            rigid,
            orders: orders(p),
        }
    }

    /// Every crossing of an order with a mode below `ωs`, by speed (ties: orders as
    /// [`orders`] lists them, then modes ascending).
    pub fn crossings(&self) -> Vec<Crossing> {
        let mut found: Vec<Crossing> = self
            .orders
            .iter()
            .flat_map(|o| {
                self.modes.iter().map(|&mode| Crossing {
                    order: o.name.clone(),
                    mode,
                    speed_rad_s: mode.hz / o.hz_per_rad_s,
                })
            })
            .filter(|c| c.speed_rad_s < self.synchronous_rad_s)
            .collect();
        found.sort_by(|a, b| a.speed_rad_s.total_cmp(&b.speed_rad_s));
        found
    }

    /// The frequency where the order lines start, Hz ([`FLOOR_FRACTION`]).
    fn floor_hz(&self) -> f64 {
        let order_tops = self.orders.iter().map(|o| o.hz_per_rad_s * self.synchronous_rad_s);
        let lowest = self
            .modes
            .iter()
            .map(|m| m.hz)
            .chain(order_tops)
            .fold(f64::INFINITY, f64::min);
        FLOOR_FRACTION * lowest
    }

    /// `order`'s line from where it reaches `floor_hz` to `ωs`, [`LINE_POINTS`] points
    /// spaced geometrically in speed.
    fn order_line(&self, order: &Order, colour: usize, floor_hz: f64) -> Line {
        let start = floor_hz / order.hz_per_rad_s;
        let ratio = self.synchronous_rad_s / start;
        let points = (0..LINE_POINTS)
            .map(|i| start * ratio.powf(i as f64 / (LINE_POINTS - 1) as f64))
            .map(|omega| (omega, order.hz_per_rad_s * omega))
            .collect();
        Line {
            label: Some(order.name.clone()),
            colour,
            points,
        }
    }

    /// The chart: modes as black horizontal segments, orders as coloured lines, crossings
    /// as black dots, on a log₁₀ frequency axis over `0 … ωs`.
    pub fn chart(&self) -> Chart {
        let ws = self.synchronous_rad_s;
        let floor_hz = self.floor_hz();
        Chart {
            title: "Campbell diagram: natural frequencies (mean mesh stiffness) and excitation orders".into(),
            x_label: format!(
                "motor speed ωm, rad/s (standstill to synchronous {} rad/s = {} rpm)",
                significant(ws),
                significant(rpm(ws))
            ),
            y_label: "frequency, Hz (log scale; black: natural frequencies)".into(),
            log_y: true,
            x_range: Some((0.0, ws)),
            lines: self
                .orders
                .iter()
                .enumerate()
                .map(|(i, o)| self.order_line(o, i, floor_hz))
                .collect(),
            segments: self.modes.iter().map(|m| ((0.0, m.hz), (ws, m.hz))).collect(),
            points: self.crossings().iter().map(|c| (c.speed_rad_s, c.mode.hz)).collect(),
            ..Chart::default()
        }
    }
}

/// Draws `campbell` to `path` as `format`: written under a temporary name and moved onto
/// `path` (replacing a file there) only when complete, so a failure leaves no partial file.
pub fn write(campbell: &Campbell, path: &Path, format: Format) -> Result<(), CampbellError> {
    let (bytes, _) = render(&campbell.chart(), format).map_err(|message| CampbellError::Draw {
        path: path.to_owned(),
        message,
    })?;
    commit(vec![Staged::bytes(path, &bytes, true)?], &[])?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::modes::{mesh_frequency_hz, report};
    use crate::scenario::Scenario;

    fn paper() -> Params<f64> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper-dynamic.toml");
        Scenario::from_path(path.as_ref()).unwrap().params()
    }

    fn paper_campbell() -> Campbell {
        let p = paper();
        Campbell::new(&p, &report(&p).unwrap().mean_hz)
    }

    /// The mesh slope times the loaded steady speed is the modes report's mesh frequency,
    /// and by hand `zr/(2π·imp·(1 + zr/zs))` (MODEL.md §6).
    #[test]
    fn the_mesh_slope_scales_the_steady_mesh_frequency() {
        let p = paper();
        let steady = p.steady_motor_speed.unwrap();
        let at_steady = mesh_hz_per_rad_s(&p) * steady;
        let want = mesh_frequency_hz(&p).unwrap();
        assert!((at_steady - want).abs() <= 1e-12 * want, "{at_steady} against {want}");
        let by_hand = 68.0 / (TAU * 8.8 * (1.0 + 68.0 / 16.0));
        assert!((mesh_hz_per_rad_s(&p) - by_hand).abs() <= 1e-12 * by_hand);
        assert!((synchronous_rad_s(&p) - TAU * 50.0 / 2.0).abs() < 1e-12);
    }

    #[test]
    fn orders_are_six_mesh_orders_then_motor_and_sun() {
        let o = orders(&paper());
        let names: Vec<&str> = o.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "mesh order 1",
                "mesh order 2",
                "mesh order 3",
                "mesh order 4",
                "mesh order 5",
                "mesh order 6",
                "motor rotation order",
                "sun rotation order"
            ]
        );
        assert!((o[5].hz_per_rad_s - 6.0 * o[0].hz_per_rad_s).abs() < 1e-15);
        assert!((o[7].hz_per_rad_s * 8.8 - o[6].hz_per_rad_s).abs() < 1e-15);
    }

    /// The baseline's rigid-body mode 1 is left out and the other eight keep their numbers.
    #[test]
    fn the_rigid_body_mode_is_left_out() {
        let c = paper_campbell();
        assert_eq!(c.rigid.iter().map(|m| m.number).collect::<Vec<_>>(), [1]);
        assert_eq!(
            c.modes.iter().map(|m| m.number).collect::<Vec<_>>(),
            (2..=9).collect::<Vec<_>>()
        );
        assert!((c.modes[0].hz - 11.7).abs() < 0.05, "{:?}", c.modes[0]);
    }

    /// Baseline: every mesh order and the motor order cross the 11.7 Hz mode below
    /// `ωs` ≈ 157 rad/s; nothing else does (the sun order reaches 2.8 Hz, mesh order 6 221 Hz).
    #[test]
    fn crossings_are_below_synchronous_and_sorted() {
        let c = paper_campbell();
        let x = c.crossings();
        assert_eq!(x.len(), 7, "{x:?}");
        assert!(x
            .iter()
            .all(|x| x.mode.number == 2 && x.speed_rad_s < c.synchronous_rad_s));
        assert!(x.windows(2).all(|w| w[0].speed_rad_s <= w[1].speed_rad_s));
        assert_eq!(x[0].order, "mesh order 6");
        assert_eq!(x[6].order, "motor rotation order");
        for x in &x {
            let order = c.orders.iter().find(|o| o.name == x.order).unwrap();
            assert!((order.hz_per_rad_s * x.speed_rad_s - x.mode.hz).abs() < 1e-9);
        }
    }

    #[test]
    fn the_chart_has_a_segment_per_mode_a_line_per_order_and_a_dot_per_crossing() {
        let c = paper_campbell();
        let chart = c.chart();
        assert_eq!(chart.segments.len(), c.modes.len());
        assert_eq!(chart.lines.len(), c.orders.len());
        assert_eq!(chart.points.len(), c.crossings().len());
        assert_eq!(chart.x_range, Some((0.0, c.synchronous_rad_s)));
        let floor = c.floor_hz();
        for (line, order) in chart.lines.iter().zip(&c.orders) {
            let (first, last) = (line.points[0], line.points[LINE_POINTS - 1]);
            assert!((first.1 - floor).abs() < 1e-9 * floor, "{first:?}");
            assert!((last.0 - c.synchronous_rad_s).abs() < 1e-9);
            assert!(line
                .points
                .iter()
                .all(|&(w, f)| (f - order.hz_per_rad_s * w).abs() < 1e-9 * f));
        }
    }

    #[test]
    fn the_format_comes_from_the_extension() {
        assert_eq!(format_of(Path::new("a/b.png")).unwrap(), Format::Png);
        assert_eq!(format_of(Path::new("b.SVG")).unwrap(), Format::Svg);
        let bad = format_of(Path::new("b.jpg")).unwrap_err().to_string();
        assert!(
            bad.contains("b.jpg") && bad.contains(".jpg") && bad.contains(".png") && bad.contains(".svg"),
            "{bad}"
        );
        let none = format_of(Path::new("campbell")).unwrap_err().to_string();
        assert!(none.contains("no extension"), "{none}");
    }

    #[test]
    fn numbers_have_four_significant_digits() {
        assert_eq!(significant(412.66), "412.7");
        assert_eq!(significant(8.32249), "8.322");
        assert_eq!(significant(0.0123456), "0.01235");
        assert_eq!(significant(1178.2), "1178");
        assert_eq!(significant(48461.0), "48461");
        assert!((rpm(TAU) - 60.0).abs() < 1e-12);
    }

    /// A target that cannot be replaced (a directory) fails and leaves no temporary file.
    #[test]
    fn a_failed_write_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("c.png");
        std::fs::create_dir(&target).unwrap();
        assert!(write(&paper_campbell(), &target, Format::Png).is_err());
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, [std::ffi::OsString::from("c.png")]);
    }
}
