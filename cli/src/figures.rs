//! Line figures as PNG and SVG, drawn by plotters in pure Rust: the text is
//! rasterised by ab_glyph from the DejaVu Sans font embedded in the binary
//! (`cli/assets/DejaVuSans.ttf`, Bitstream Vera licence), so no system font
//! or C library is needed.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::error::Error;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// DejaVu Sans (see `cli/assets/DejaVuSans-LICENSE.txt`).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Size of every figure, in pixels (PNG) or user units (SVG).
const SIZE: (u32, u32) = (960, 540);

/// One curve, with its values at the shooting nodes marked.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// The curve (finely sampled).
    pub points: Vec<(f64, f64)>,
    /// Points marked with a dot (the nodes).
    pub markers: Vec<(f64, f64)>,
}

/// A horizontal reference line (a bound), dashed.
pub struct Level {
    /// Legend text (empty: no legend entry, e.g. the second side of a bound).
    pub name: String,
    /// Its height.
    pub y: f64,
    /// The series it bounds, whose colour it takes (`None`: red).
    pub series: Option<usize>,
}

/// Many thin curves of one kind (e.g. closed-loop runs), drawn behind the
/// series in the faded colour of series `series`, with one legend entry.
pub struct Bundle {
    /// Legend text.
    pub name: String,
    /// The series whose colour it takes.
    pub series: usize,
    /// The curves.
    pub curves: Vec<Vec<(f64, f64)>>,
}

/// A figure: curves against time and horizontal lines.
pub struct Figure {
    /// Title.
    pub caption: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// The horizontal lines.
    pub levels: Vec<Level>,
    /// Bundles of thin curves.
    pub bundles: Vec<Bundle>,
    /// Legend text of the markers (`None`: no legend entry).
    pub marker_label: Option<String>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];
const LEVEL_COLOR: RGBColor = RGBColor(214, 39, 40);

/// Registers the embedded font as plotters' `sans-serif` (once).
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok =
        *REGISTERED.get_or_init(|| register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the embedded font DejaVuSans.ttf cannot be read".into())
    }
}

/// What [`render`] draws: a figure of a known size on any plotters backend.
pub trait Drawing {
    /// Pixels (PNG) or user units (SVG).
    const SIZE: (u32, u32);
    /// Draws on `root`.
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
    ) -> Result<(), Box<dyn Error>>
    where
        DB::ErrorType: 'static;
}

impl Drawing for Figure {
    const SIZE: (u32, u32) = SIZE;
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
    ) -> Result<(), Box<dyn Error>>
    where
        DB::ErrorType: 'static,
    {
        draw(root, self)
    }
}

impl Drawing for PoseFigure {
    /// Square: four panels of equal scale.
    const SIZE: (u32, u32) = (SIZE.0, SIZE.0);
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
    ) -> Result<(), Box<dyn Error>>
    where
        DB::ErrorType: 'static,
    {
        draw_poses(root, self)
    }
}

/// Writes `figure` to `dir/stem.png` and `dir/stem.svg`; returns both paths.
pub fn render<F: Drawing>(figure: &F, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, String> {
    ensure_font()?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let fail = |path: &Path, e: Box<dyn Error>| format!("cannot draw `{}`: {e}", path.display());
    let png_area = BitMapBackend::new(&png, F::SIZE).into_drawing_area();
    figure.draw_on(png_area).map_err(|e| fail(&png, e))?;
    let svg_area = SVGBackend::new(&svg, F::SIZE).into_drawing_area();
    figure.draw_on(svg_area).map_err(|e| fail(&svg, e))?;
    Ok(vec![png, svg])
}

/// `[lo, hi]` of the finite values, padded by 5 % (a unit interval around a
/// constant; `[0, 1]` without finite values).
fn range(values: impl Iterator<Item = f64>, pad: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        return (lo - 0.5, hi + 0.5);
    }
    let margin = if pad { 0.05 * (hi - lo) } else { 0.0 };
    (lo - margin, hi + margin)
}

fn finite(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + Clone + '_ {
    points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    figure: &Figure,
) -> Result<(), Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let all = || {
        figure
            .series
            .iter()
            .flat_map(|s| s.points.iter().chain(&s.markers))
            .chain(
                figure
                    .bundles
                    .iter()
                    .flat_map(|b| b.curves.iter().flatten()),
            )
    };
    let (x0, x1) = range(all().map(|p| p.0), false);
    let (y0, y1) = range(
        all().map(|p| p.1).chain(figure.levels.iter().map(|l| l.y)),
        true,
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(&figure.caption, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(&figure.x_label)
        .y_desc(&figure.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    for level in &figure.levels {
        let color = level
            .series
            .map_or(LEVEL_COLOR, |i| COLORS[i % COLORS.len()]);
        let style = color.stroke_width(2);
        let line = chart.draw_series(DashedLineSeries::new(
            [(x0, level.y), (x1, level.y)],
            10,
            6,
            style,
        ))?;
        if !level.name.is_empty() {
            line.label(&level.name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 12, y)], style));
        }
    }
    for bundle in &figure.bundles {
        let style = COLORS[bundle.series % COLORS.len()]
            .mix(0.35)
            .stroke_width(1);
        for curve in &bundle.curves {
            chart.draw_series(LineSeries::new(finite(curve), style))?;
        }
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(&bundle.name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
    }
    for (i, series) in figure.series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                finite(&series.points),
                color.stroke_width(2),
            ))?
            .label(&series.name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
        chart.draw_series(finite(&series.markers).map(|p| Circle::new(p, 4, color.filled())))?;
    }
    if let Some(label) = &figure.marker_label {
        // A legend entry only (the markers are drawn with their curves).
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(label)
            .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    root.present()?;
    Ok(())
}

/// One pose of a model drawn as points: a chain of points joined in order
/// (the arm) and separate segments (the payload's edges), world frame.
pub struct Pose {
    /// Legend text.
    pub name: String,
    /// The chain.
    pub chain: Vec<[f64; 3]>,
    /// The segments.
    pub edges: Vec<[[f64; 3]; 2]>,
}

/// Poses in 3D and in the three coordinate planes, one colour each.
pub struct PoseFigure {
    /// Title.
    pub caption: String,
    /// The poses.
    pub poses: Vec<Pose>,
}

fn draw_poses<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    figure: &PoseFigure,
) -> Result<(), Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(&figure.caption, ("sans-serif", 24))?;
    let all = || {
        figure
            .poses
            .iter()
            .flat_map(|p| p.chain.iter().chain(p.edges.iter().flatten()))
    };
    // One scale on every axis, so that the projections are not distorted.
    let ranges: Vec<(f64, f64)> = (0..3).map(|i| range(all().map(|p| p[i]), true)).collect();
    let half = ranges
        .iter()
        .map(|(lo, hi)| 0.5 * (hi - lo))
        .fold(0.0, f64::max);
    let axis = |i: usize| {
        let mid = 0.5 * (ranges[i].0 + ranges[i].1);
        (mid - half)..(mid + half)
    };
    let panels = root.split_evenly((2, 2));
    let style = |k: usize| COLORS[k % COLORS.len()].stroke_width(2);
    {
        let mut chart = ChartBuilder::on(&panels[0])
            .caption("3D", ("sans-serif", 18))
            .margin(8)
            .build_cartesian_3d(axis(0), axis(2), axis(1))?;
        chart
            .configure_axes()
            .label_style(("sans-serif", 12))
            .draw()?;
        for (k, pose) in figure.poses.iter().enumerate() {
            let world = |p: &[f64; 3]| (p[0], p[2], p[1]);
            chart
                .draw_series(LineSeries::new(pose.chain.iter().map(world), style(k)))?
                .label(&pose.name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style(k)));
            for e in &pose.edges {
                chart.draw_series(LineSeries::new(e.iter().map(world), style(k)))?;
            }
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    for (panel, (a, b), (xa, xb)) in [
        (&panels[1], (0, 1), ("x (m)", "y (m)")),
        (&panels[2], (0, 2), ("x (m)", "z (m)")),
        (&panels[3], (1, 2), ("y (m)", "z (m)")),
    ] {
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("{xa} – {xb}").replace(" (m)", ""),
                ("sans-serif", 18),
            )
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(axis(a), axis(b))?;
        chart
            .configure_mesh()
            .x_desc(xa)
            .y_desc(xb)
            .label_style(("sans-serif", 12))
            .light_line_style(RGBColor(235, 235, 235))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        for (k, pose) in figure.poses.iter().enumerate() {
            let plane = |p: &[f64; 3]| (p[a], p[b]);
            chart.draw_series(LineSeries::new(pose.chain.iter().map(plane), style(k)))?;
            chart.draw_series(
                pose.chain
                    .iter()
                    .map(|p| Circle::new(plane(p), 3, COLORS[k % COLORS.len()].filled())),
            )?;
            for e in &pose.edges {
                chart.draw_series(LineSeries::new(e.iter().map(plane), style(k)))?;
            }
        }
    }
    root.present()?;
    Ok(())
}

/// A tick label: plotters' `{:.1}`-style text without a trailing `.0`.
fn tick(v: f64) -> String {
    let text = format!("{}", (v * 1e6).round() / 1e6 + 0.0);
    if text.len() > 9 {
        format!("{v:.3e}")
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_padded_and_never_empty() {
        assert_eq!(range([1.0, 3.0].into_iter(), false), (1.0, 3.0));
        assert_eq!(range([1.0, 3.0].into_iter(), true), (0.9, 3.1));
        assert_eq!(range([2.0, 2.0].into_iter(), true), (1.5, 2.5));
        assert_eq!(range([f64::NAN].into_iter(), true), (0.0, 1.0));
        assert_eq!(
            (tick(70.0), tick(0.30000000000000004), tick(-0.0)),
            ("70".into(), "0.3".into(), "0".into())
        );
    }
}
