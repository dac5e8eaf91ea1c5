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

/// A heat-map cell from (`x0`, `y0`) to (`x1`, `y1`), in data units, coloured by `value` on
/// the chart's logarithmic colour scale (cells with `value ≤ 0` are left white).
#[derive(Debug, Clone)]
pub struct Cell {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    pub value: f64,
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
    /// Point series drawn as small dots in their colour, with a legend entry if labelled.
    pub scatter: Vec<Line>,
    /// Legend entries for the bars: (label, colour index).
    pub bar_legend: Vec<(String, usize)>,
    /// Heat-map cells, coloured from the smallest to the largest positive value on a log₁₀
    /// scale that a colour bar at the right explains.
    pub cells: Vec<Cell>,
    /// The colour bar's title (what a cell's value is), used with `cells`.
    pub cell_label: String,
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
    let scatter_points = chart.scatter.iter().flat_map(|l| l.points.iter().copied());
    let cell_points = chart.cells.iter().flat_map(|c| [(c.x0, c.y0), (c.x1, c.y1)]);
    let points: Vec<(f64, f64)> = line_points
        .chain(bar_points)
        .chain(segment_points)
        .chain(chart.points.iter().copied())
        .chain(scatter_points)
        .chain(cell_points)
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
        .margin_right(if chart.cells.is_empty() { 20 } else { COLOUR_BAR_MARGIN })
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
    let scale = cell_scale(&chart.cells);
    if let Some((lo, hi)) = scale {
        let cells = chart.cells.iter().filter(|c| c.value > 0.0).filter_map(|c| {
            let (b0, b1) = (plotted(chart, c.y0)?, plotted(chart, c.y1)?);
            let t = unit_interval(c.value.log10(), lo, hi);
            Some(Rectangle::new([(c.x0, b0), (c.x1, b1)], heat(t).filled()))
        });
        ctx.draw_series(cells).map_err(err)?;
    }
    for bar in &chart.bars {
        let (Some(b0), Some(b1)) = (plotted(chart, bar.y0), plotted(chart, bar.y1)) else {
            continue;
        };
        let style = colour(bar.colour).mix(0.7).filled();
        ctx.draw_series([Rectangle::new([(bar.x0, b0), (bar.x1, b1)], style)])
            .map_err(err)?;
    }
    let mut legend = false;
    for (label, i) in &chart.bar_legend {
        let c = colour(*i).mix(0.7);
        legend = true;
        ctx.draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], c.filled()));
    }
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
    for series in &chart.scatter {
        let c = colour(series.colour);
        let dots = series
            .points
            .iter()
            .filter_map(|&(x, y)| Some(Circle::new((x, plotted(chart, y)?), 3, c.mix(0.8).filled())));
        let drawn = ctx.draw_series(dots).map_err(err)?;
        if let Some(label) = &series.label {
            legend = true;
            drawn
                .label(label)
                .legend(move |(x, y)| Circle::new((x + 12, y), 5, c.filled()));
        }
    }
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
    if let Some((lo, hi)) = scale {
        colour_bar(
            root,
            (columns.end + 30, rows.start, rows.end),
            (lo, hi),
            &chart.cell_label,
        )
        .map_err(err)?;
    }
    Ok(Frame {
        columns: (columns.start, columns.end),
        rows: (rows.start, rows.end),
        x: (x0, x1),
        y: (y0, y1),
    })
}

/// The right margin of a chart with a colour bar, px.
const COLOUR_BAR_MARGIN: u32 = 190;

/// The log₁₀ of the smallest and largest positive cell value (equal ones widened by 1), or
/// `None` without a positive value.
fn cell_scale(cells: &[Cell]) -> Option<(f64, f64)> {
    let logs = cells
        .iter()
        .filter(|c| c.value > 0.0 && c.value.is_finite())
        .map(|c| c.value.log10());
    let (lo, hi) = logs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    match lo <= hi {
        true if hi > lo => Some((lo, hi)),
        true => Some((lo - 0.5, hi + 0.5)),
        false => None,
    }
}

/// `v` mapped from [lo, hi] to [0, 1].
fn unit_interval(v: f64, lo: f64, hi: f64) -> f64 {
    ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// The colour at `t` ∈ [0, 1] of a viridis-like map (dark blue, teal, green, yellow),
/// linear between five stops: it reads in grey too and is kind to colour-blind eyes.
pub fn heat(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The colour bar of a heat map at pixel column `x`, from row `top` to `bottom`: the log₁₀
/// scale `(lo, hi)` in 64 steps, its ends and middle labelled as values, `title` above it.
fn colour_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, top, bottom): (i32, i32, i32),
    (lo, hi): (f64, f64),
    title: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    const STEPS: i32 = 64;
    let height = (bottom - top).max(STEPS);
    for k in 0..STEPS {
        let (r0, r1) = (bottom - height * (k + 1) / STEPS, bottom - height * k / STEPS);
        let t = (k as f64 + 0.5) / STEPS as f64;
        root.draw(&Rectangle::new([(x, r0), (x + 24, r1)], heat(t).filled()))?;
    }
    root.draw(&Rectangle::new([(x, bottom - height), (x + 24, bottom)], BLACK))?;
    let style = ("sans-serif", 16).into_font();
    for (t, row) in [(0.0, bottom), (0.5, bottom - height / 2), (1.0, bottom - height)] {
        let value = 10f64.powf(lo + t * (hi - lo));
        root.draw(&Text::new(format!("{value:.3e}"), (x + 30, row - 8), style.clone()))?;
    }
    root.draw(&Text::new(title.to_owned(), (x - 10, top - 24), style))?;
    Ok(())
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

    /// `chart` rendered as a PNG and decoded: its RGB bytes ([`WIDTH`] × [`HEIGHT`], checked)
    /// and the frame.
    fn rendered(chart: &Chart) -> (Vec<u8>, Frame) {
        let (bytes, frame) = render(chart, Format::Png).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut rgb).unwrap();
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        (rgb, frame)
    }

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
        let (rgb, frame) = rendered(&chart);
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
        let (rgb, frame) = rendered(&chart);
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

    /// Two heat-map cells, 1 and 100 cycles, are filled with the two ends of the colour scale
    /// at the pixels the frame maps their centres to; a zero cell is left white (or the grid's
    /// light grey).
    #[test]
    fn heat_map_cells_take_their_colour_on_the_log_scale() {
        let cell = |x0: f64, value: f64| Cell {
            x0,
            x1: x0 + 1.0,
            y0: 0.0,
            y1: 1.0,
            value,
        };
        let chart = Chart {
            cells: vec![cell(0.0, 1.0), cell(1.0, 100.0), cell(2.0, 0.0), cell(3.0, 10.0)],
            cell_label: "cycles".into(),
            ..Chart::default()
        };
        let (rgb, frame) = rendered(&chart);
        let pixel = |x: f64, y: f64| {
            let (c0, c1) = frame.columns;
            let (r0, r1) = frame.rows;
            let col = c0 + ((x - frame.x.0) / (frame.x.1 - frame.x.0) * (c1 - c0) as f64) as i32;
            let row = r0 + ((frame.y.1 - y) / (frame.y.1 - frame.y.0) * (r1 - r0) as f64) as i32;
            let at = ((row as u32 * WIDTH + col as u32) * 3) as usize;
            RGBColor(rgb[at], rgb[at + 1], rgb[at + 2])
        };
        assert_eq!(pixel(0.3, 0.3), heat(0.0));
        assert_eq!(pixel(1.3, 0.3), heat(1.0));
        assert_eq!(pixel(3.3, 0.3), heat(0.5));
        let RGBColor(r, g, b) = pixel(2.3, 0.3);
        assert!(
            r.min(g).min(b) > 180,
            "the zero cell is ({r}, {g}, {b}), not white or grid grey"
        );
    }

    #[test]
    fn the_colour_scale_runs_through_its_stops() {
        assert_eq!(heat(0.0), RGBColor(68, 1, 84));
        assert_eq!(heat(0.5), RGBColor(33, 145, 140));
        assert_eq!(heat(1.0), RGBColor(253, 231, 37));
        assert_eq!(heat(-1.0), heat(0.0));
        assert_eq!(heat(0.125), RGBColor(64, 42, 112));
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
