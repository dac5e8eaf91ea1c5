//! The figures' drawing: one chart type (lines, bars, segments, points and vertical marks on
//! linear axes, optionally a log₁₀ y axis) drawn with plotters into a PNG or an SVG of
//! [`WIDTH`] × [`HEIGHT`] px, its text in the bundled DejaVu Sans (no system fonts needed).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::sync::Once;

/// Figure width, px.
pub const WIDTH: u32 = 1200;
/// Figure height, px.
pub const HEIGHT: u32 = 800;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE`).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The series colours, in order (a second run in `--compare` takes the second).
pub const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// The file format of the figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// A polyline, in data units; `label` puts it in the legend.
#[derive(Debug, Clone)]
pub struct Line {
    pub label: Option<String>,
    /// An index into [`COLOURS`] (modulo its length).
    pub colour: usize,
    /// (x, y), x ascending.
    pub points: Vec<(f64, f64)>,
}

/// A filled rectangle from (`x0`, `y0`) to (`x1`, `y1`), in data units.
#[derive(Debug, Clone)]
pub struct Bar {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    /// An index into [`COLOURS`] (modulo its length).
    pub colour: usize,
}

/// A vertical line over the whole plot at `x`, with a label in the legend.
#[derive(Debug, Clone)]
pub struct Mark {
    pub x: f64,
    pub label: String,
    /// An index into [`COLOURS`] (modulo its length).
    pub colour: usize,
}

/// What one figure shows. With `log_y` every y (of lines, bars, segments and points) is
/// plotted as its log₁₀ and labelled as the value; values ≤ 0 are left out.
#[derive(Debug, Clone, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_y: bool,
    /// The x range shown, data units; `None`: that of the data.
    pub x_range: Option<(f64, f64)>,
    pub lines: Vec<Line>,
    pub bars: Vec<Bar>,
    /// Black line segments between two points (interval bars), data units.
    pub segments: Vec<((f64, f64), (f64, f64))>,
    /// Black dots, data units.
    pub points: Vec<(f64, f64)>,
    pub marks: Vec<Mark>,
    /// Names of the y positions 0, 1, …, n − 1 (a horizontal bar chart); empty: numbers.
    pub y_names: Vec<String>,
}

/// Where the data ended up: the plotting area's pixel columns and rows (left to right, top
/// to bottom) and the data ranges they span (y as plotted: log₁₀ with `log_y`).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub columns: (i32, i32),
    pub rows: (i32, i32),
    pub x: (f64, f64),
    pub y: (f64, f64),
}

/// Registers the bundled font as plotters' `sans-serif`, once per process.
fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            panic!("the bundled DejaVuSans.ttf is not a font");
        }
    });
}

/// Draws `chart` as a `format` file's bytes, and where the data went.
pub fn render(chart: &Chart, format: Format) -> Result<(Vec<u8>, Frame), String> {
    register();
    match format {
        Format::Png => {
            let mut rgb = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
            let frame = {
                let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
                let frame = draw(&root, chart)?;
                root.present().map_err(|e| e.to_string())?;
                frame
            };
            Ok((encode_png(&rgb)?, frame))
        }
        Format::Svg => {
            let mut text = String::new();
            let frame = {
                let root = SVGBackend::with_string(&mut text, (WIDTH, HEIGHT)).into_drawing_area();
                let frame = draw(&root, chart)?;
                root.present().map_err(|e| e.to_string())?;
                frame
            };
            Ok((text.into_bytes(), frame))
        }
    }
}

/// An 8-bit RGB buffer of [`WIDTH`] × [`HEIGHT`] as PNG bytes.
fn encode_png(rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, WIDTH, HEIGHT);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// `y` as plotted: its log₁₀ with `log_y` (`None` for y ≤ 0), else itself.
fn plotted(chart: &Chart, y: f64) -> Option<f64> {
    match chart.log_y {
        true => (y > 0.0).then(|| y.log10()),
        false => Some(y),
    }
}

/// The smallest and largest of `values` (finite ones), widened by 5 % of the span on each
/// side (or by 1 where they are equal); (0, 1) without values.
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        1.0f64.max(lo.abs() * 0.05)
    };
    (lo - pad, hi + pad)
}

/// The x and y ranges of `chart` (y as plotted).
fn ranges(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let line_points = chart.lines.iter().flat_map(|l| l.points.iter().copied());
    let bar_points = chart.bars.iter().flat_map(|b| [(b.x0, b.y0), (b.x1, b.y1)]);
    let segment_points = chart.segments.iter().flat_map(|(a, b)| [*a, *b]);
    let points: Vec<(f64, f64)> = line_points
        .chain(bar_points)
        .chain(segment_points)
        .chain(chart.points.iter().copied())
        .collect();
    let in_x = |x: f64| chart.x_range.is_none_or(|(lo, hi)| x >= lo && x <= hi);
    let x = chart
        .x_range
        .unwrap_or_else(|| padded(points.iter().map(|p| p.0).chain(chart.marks.iter().map(|m| m.x))));
    let y = padded(points.iter().filter(|p| in_x(p.0)).filter_map(|p| plotted(chart, p.1)));
    (x, y)
}

/// A tick label on an axis spanning `span`: 0 for |v| below a 10⁻⁹ of the span (rounding),
/// else 4 significant digits, in exponent form outside [1e-3, 1e6).
fn tick(v: f64, span: f64) -> String {
    let a = v.abs();
    if a <= 1e-9 * span.abs() {
        "0".to_owned()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{v:.2e}")
    } else {
        let text = format!("{v:.4}");
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

/// Draws `chart` on `root`; the frame of its plotting area.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<Frame, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let ((x0, x1), (y0, y1)) = ranges(chart);
    let mut ctx = ChartBuilder::on(root)
        .caption(&chart.title, ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(if chart.y_names.is_empty() { 110 } else { 320 })
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let y_tick = |v: &f64| match (chart.y_names.is_empty(), chart.log_y) {
        (false, _) => {
            let i = v.round();
            let named = (v - i).abs() < 1e-6 && i >= 0.0;
            named
                .then(|| chart.y_names.get(i as usize).cloned())
                .flatten()
                .unwrap_or_default()
        }
        (true, true) => format!("{:.1e}", 10f64.powf(*v)),
        (true, false) => tick(*v, y1 - y0),
    };
    let y_labels = match chart.y_names.len() {
        0 => 10,
        n => n.max(2),
    };
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .x_label_formatter(&|v| tick(*v, x1 - x0))
        .y_label_formatter(&y_tick)
        .y_labels(y_labels)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(err)?;
    let colour = |i: usize| COLOURS[i % COLOURS.len()];
    for bar in &chart.bars {
        let (Some(b0), Some(b1)) = (plotted(chart, bar.y0), plotted(chart, bar.y1)) else {
            continue;
        };
        let style = colour(bar.colour).mix(0.7).filled();
        ctx.draw_series([Rectangle::new([(bar.x0, b0), (bar.x1, b1)], style)])
            .map_err(err)?;
    }
    let mut legend = false;
    for line in &chart.lines {
        let c = colour(line.colour);
        let points = line
            .points
            .iter()
            .filter_map(|&(x, y)| plotted(chart, y).map(|y| (x, y)));
        // 1 px: plotters joins wider polylines with mitres, which spike far past the data at
        // the sharp turns of a mesh force.
        let series = ctx
            .draw_series(LineSeries::new(points, c.stroke_width(1)))
            .map_err(err)?;
        if let Some(label) = &line.label {
            legend = true;
            series
                .label(label)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(3)));
        }
    }
    for mark in &chart.marks {
        let c = colour(mark.colour);
        let series = ctx
            .draw_series([PathElement::new([(mark.x, y0), (mark.x, y1)], c.stroke_width(2))])
            .map_err(err)?;
        legend = true;
        series
            .label(&mark.label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(3)));
    }
    let segments = chart.segments.iter().filter_map(|&((ax, ay), (bx, by))| {
        let (ay, by) = (plotted(chart, ay)?, plotted(chart, by)?);
        Some(PathElement::new([(ax, ay), (bx, by)], BLACK.stroke_width(3)))
    });
    ctx.draw_series(segments).map_err(err)?;
    let points = chart
        .points
        .iter()
        .filter_map(|&(x, y)| Some(Circle::new((x, plotted(chart, y)?), 5, BLACK.filled())));
    ctx.draw_series(points).map_err(err)?;
    if legend {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 18))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    let (columns, rows) = ctx.plotting_area().get_pixel_range();
    Ok(Frame {
        columns: (columns.start, columns.end),
        rows: (rows.start, rows.end),
        x: (x0, x1),
        y: (y0, y1),
    })
}

/// At most `2·buckets` points of `(x, y)` (x ascending) that keep each bucket's smallest and
/// largest y, in order: a curve of 10⁵ samples looks the same in a figure 1200 px wide.
pub fn envelope(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets {
        return points.to_vec();
    }
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets);
    for chunk in points.chunks(size) {
        let lo = chunk
            .iter()
            .enumerate()
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .map(|(i, _)| i);
        let hi = chunk
            .iter()
            .enumerate()
            .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .map(|(i, _)| i);
        let (Some(lo), Some(hi)) = (lo, hi) else { continue };
        out.push(chunk[lo.min(hi)]);
        if lo != hi {
            out.push(chunk[lo.max(hi)]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether an RGB pixel is `c` blended with at least half of it into the white
    /// background (1 px lines are anti-aliased), within 30 of that blend.
    fn near(pixel: &[u8], c: RGBColor) -> bool {
        let RGBColor(r, g, b) = c;
        let ink: Vec<f64> = [r, g, b].iter().map(|v| 255.0 - *v as f64).collect();
        let seen: Vec<f64> = pixel.iter().map(|v| 255.0 - *v as f64).collect();
        let alpha = ink.iter().zip(&seen).map(|(i, s)| i * s).sum::<f64>() / ink.iter().map(|i| i * i).sum::<f64>();
        let off = ink
            .iter()
            .zip(&seen)
            .map(|(i, s)| (s - alpha * i).powi(2))
            .sum::<f64>()
            .sqrt();
        alpha >= 0.5 && off <= 30.0
    }

    /// The straight line y = 3x − 2 drawn by [`render`] lies, in every tenth pixel column of
    /// the plotting area, within 2 px of the row the frame's mapping gives.
    #[test]
    fn a_straight_line_is_drawn_where_the_data_says() {
        let points: Vec<(f64, f64)> = (0..=100).map(|i| i as f64 / 10.0).map(|x| (x, 3.0 * x - 2.0)).collect();
        let chart = Chart {
            title: "y = 3x − 2".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            lines: vec![Line {
                label: None,
                colour: 1,
                points,
            }],
            ..Chart::default()
        };
        let (bytes, frame) = render(&chart, Format::Png).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut rgb).unwrap();
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        let is_line = |col: i32, row: i32| {
            let at = ((row as u32 * WIDTH + col as u32) * 3) as usize;
            near(&rgb[at..at + 3], COLOURS[1])
        };
        let (c0, c1) = frame.columns;
        let (r0, r1) = frame.rows;
        let mut checked = 0;
        for col in (c0 + 5..c1 - 5).step_by(10) {
            let x = frame.x.0 + (col - c0) as f64 / (c1 - c0) as f64 * (frame.x.1 - frame.x.0);
            if !(0.0..=10.0).contains(&x) {
                continue;
            }
            let y = 3.0 * x - 2.0;
            let want = r0 as f64 + (frame.y.1 - y) / (frame.y.1 - frame.y.0) * (r1 - r0) as f64;
            let rows: Vec<i32> = (r0..r1).filter(|&row| is_line(col, row)).collect();
            assert!(!rows.is_empty(), "no line pixel in column {col}");
            let mid = (rows[0] + rows[rows.len() - 1]) as f64 / 2.0;
            assert!(
                (mid - want).abs() <= 2.0,
                "column {col}: line at row {mid}, want {want:.1}"
            );
            checked += 1;
        }
        assert!(checked > 50, "only {checked} columns checked");
    }

    /// A curve with sharp turns (a zig-zag of 2000 points between 0 and 1) stays inside the
    /// plotting area: no pixel of its colour above or below it.
    #[test]
    fn a_zig_zag_stays_inside_the_plotting_area() {
        let points = (0..2000).map(|i| (i as f64, (i % 2) as f64)).collect();
        let chart = Chart {
            lines: vec![Line {
                label: None,
                colour: 1,
                points,
            }],
            ..Chart::default()
        };
        let (bytes, frame) = render(&chart, Format::Png).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut rgb).unwrap();
        let rows: Vec<i32> = rgb
            .chunks(3)
            .enumerate()
            .filter(|(_, p)| near(p, COLOURS[1]))
            .map(|(i, _)| i as i32 / WIDTH as i32)
            .collect();
        assert!(!rows.is_empty(), "no curve drawn");
        let (top, bottom) = (rows.iter().min().unwrap(), rows.iter().max().unwrap());
        assert!(
            *top >= frame.rows.0 && *bottom <= frame.rows.1,
            "curve rows {top}..{bottom}, area {:?}",
            frame.rows
        );
    }

    #[test]
    fn ticks_round_to_zero_and_switch_to_exponents() {
        assert_eq!(tick(-2.22e-16, 2.0), "0");
        assert_eq!(tick(105000.0, 5e4), "105000");
        assert_eq!(tick(0.25, 1.0), "0.25");
        assert_eq!(tick(2.5e6, 1e6), "2.50e6");
    }

    #[test]
    fn the_envelope_keeps_each_buckets_extremes() {
        let points: Vec<(f64, f64)> = (0..1000)
            .map(|i| (i as f64, if i == 537 { 9.0 } else { 0.0 }))
            .collect();
        let e = envelope(&points, 10);
        assert!(e.len() <= 20);
        assert!(e.contains(&(537.0, 9.0)));
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
