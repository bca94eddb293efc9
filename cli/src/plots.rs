//! Plots people look at: learning curves, comparisons (the paper's Fig. 3)
//! and end-effector coverage (Fig. 5), each as PNG and SVG.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use waymaker_experiment::seed_results::{human_steps, Band};
use waymaker_experiment::CellCounts;

/// The palette, one colour per config.
const COLOURS: [RGBColor; 8] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
];

/// The colour of series `i`.
pub fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Pixel size.
    fn size(&self) -> (u32, u32);
    /// Draws the figure.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// The two files of a figure: `<stem>.png` and `<stem>.svg`. The suffix is
/// appended, so a dot in the stem (`approach-0.9-0`) stays; a stem that
/// already ends in `.png` or `.svg` loses that ending first.
pub fn figure_paths(stem: &Path) -> [PathBuf; 2] {
    let stem = match stem.extension().and_then(|e| e.to_str()) {
        Some("png" | "svg") => stem.with_extension(""),
        _ => stem.to_path_buf(),
    };
    ["png", "svg"].map(|ext| {
        let mut name = stem.clone().into_os_string();
        name.push(".");
        name.push(ext);
        PathBuf::from(name)
    })
}

/// Draws `figure` into `<stem>.png` and `<stem>.svg` ([`figure_paths`]);
/// returns both paths.
pub fn save_both(stem: &Path, figure: &impl Figure) -> Result<[PathBuf; 2]> {
    let [png, svg] = figure_paths(stem);
    if let Some(dir) = stem.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    {
        let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
        figure.draw(&root)?;
        root.present()
            .with_context(|| format!("writing {}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        figure.draw(&root)?;
        root.present()
            .with_context(|| format!("writing {}", svg.display()))?;
    }
    Ok([png, svg])
}

/// One chart of a [`BandGrid`].
pub struct Panel {
    /// Caption.
    pub title: String,
    /// Label of the x axis.
    pub x_desc: &'static str,
    /// Label of the y axis.
    pub y_desc: &'static str,
    /// The y range, `None` to fit the data.
    pub y_range: Option<(f64, f64)>,
    /// The curves, one colour each (the same index, the same colour, in
    /// every panel).
    pub bands: Vec<Band>,
}

/// Panels of curves with shaded bands in rows and columns: success over
/// seeds for several tasks (the paper's Fig. 3), a share over training.
pub struct BandGrid {
    /// Rows of panels; every row has the same number of panels.
    pub rows: Vec<Vec<Panel>>,
}

impl Figure for BandGrid {
    fn size(&self) -> (u32, u32) {
        let cols = self.rows.iter().map(Vec::len).max().unwrap_or(1).max(1) as u32;
        let rows = self.rows.len().max(1) as u32;
        let legend = self
            .rows
            .iter()
            .flatten()
            .map(|p| legend_height(&p.bands))
            .max()
            .unwrap_or(0);
        (640 * cols, (440 + legend) * rows)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(plot_err)?;
        let cols = self.rows.iter().map(Vec::len).max().unwrap_or(1).max(1);
        let areas = root.split_evenly((self.rows.len().max(1), cols));
        for (r, row) in self.rows.iter().enumerate() {
            for (c, p) in row.iter().enumerate() {
                draw_bands(
                    &areas[r * cols + c],
                    &p.title,
                    p.x_desc,
                    p.y_desc,
                    p.y_range,
                    &p.bands,
                )?;
            }
        }
        Ok(())
    }
}

/// A run's learning curve: evaluation success (top) and evaluation return
/// (bottom), one band per evaluation mode. Success stays at 0 for a long
/// time; the return shows progress before it moves.
pub struct LearningCurve<'a> {
    /// Title of the success panel.
    pub title: &'a str,
    /// Success rate with its interval, per mode.
    pub success: &'a [Band],
    /// Mean evaluation return, per mode (no interval).
    pub returns: &'a [Band],
}

impl Figure for LearningCurve<'_> {
    fn size(&self) -> (u32, u32) {
        (960, 1000)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(plot_err)?;
        let areas = root.split_evenly((2, 1));
        draw_bands(
            &areas[0],
            self.title,
            "environment steps",
            "success rate",
            Some((0.0, 1.02)),
            self.success,
        )?;
        draw_bands(
            &areas[1],
            "evaluation return",
            "environment steps",
            "mean episode return",
            None,
            self.returns,
        )
    }
}

/// What `inspect` draws: the histogram of planner-action durations `H`
/// (left) and shares over training (right).
pub struct RunInspection<'a> {
    /// Title (the run).
    pub title: &'a str,
    /// `(bin label, count)`, shortest durations first.
    pub histogram: Vec<(String, u64)>,
    /// Shares in `[0, 1]` against env steps.
    pub shares: Vec<Band>,
}

impl Figure for RunInspection<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 560)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(plot_err)?;
        let areas = root.split_evenly((1, 2));
        let n = self.histogram.len().max(1);
        let top = self.histogram.iter().map(|h| h.1).max().unwrap_or(0).max(1) as f64;
        let caption = format!("{}: H of planner actions", self.title);
        let mut chart = ChartBuilder::on(&areas[0])
            .caption(
                &caption,
                ("sans-serif", caption_size(&areas[0], &caption, 22)),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d((0..n - 1).into_segmented(), 0.0..top * 1.08)
            .map_err(plot_err)?;
        let labels: Vec<String> = self.histogram.iter().map(|h| h.0.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n + 1)
            .x_desc("H (env steps)")
            .y_desc("actions")
            .x_label_formatter(&|x| match x {
                SegmentValue::CenterOf(i) => labels.get(*i).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .light_line_style(RGBColor(0xee, 0xee, 0xee))
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(self.histogram.iter().enumerate().map(|(i, h)| {
                let mut bar = Rectangle::new(
                    [
                        (SegmentValue::Exact(i), 0.0),
                        (SegmentValue::Exact(i + 1), h.1 as f64),
                    ],
                    colour(0).filled(),
                );
                bar.set_margin(0, 0, 6, 6);
                bar
            }))
            .map_err(plot_err)?;
        draw_bands(
            &areas[1],
            "over training",
            "environment steps",
            "share",
            Some((0.0, 1.02)),
            &self.shares,
        )
    }
}

/// The font size (px) of a caption on `area`: `preferred`, or smaller when
/// the caption would not fit the area's width (a sans-serif character is
/// about 0.55 of the font size wide on average), never below 12.
fn caption_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    preferred: u32,
) -> u32 {
    let width = f64::from(area.dim_in_pixel().0) - 24.0;
    let chars = caption.chars().count().max(1) as f64;
    let fits = (width / (0.55 * chars)).floor() as u32;
    fits.clamp(12, preferred)
}

/// Margin (px) round a chart of [`draw_bands`].
const CHART_MARGIN: u32 = 16;

/// Width (px) of a chart's y-label area in [`draw_bands`].
const Y_LABEL_AREA: u32 = 60;

/// Height (px) of one legend entry under a chart.
const LEGEND_ROW: u32 = 24;

/// The bands that have a legend entry: those with a label.
fn labelled(bands: &[Band]) -> impl Iterator<Item = &Band> {
    bands.iter().filter(|b| !b.label.is_empty())
}

/// Height (px) of the legend strip that [`draw_bands`] puts under its chart:
/// a row per labelled band, none when no band has a label.
fn legend_height(bands: &[Band]) -> u32 {
    let labelled = labelled(bands).count() as u32;
    if labelled == 0 {
        0
    } else {
        labelled * LEGEND_ROW + 8
    }
}

/// Draws `bands` (line with a shaded interval) on `area`, with their legend
/// in a strip under the chart, where it cannot hide a curve; `y_range`
/// `None` fits the data.
fn draw_bands<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    y_range: Option<(f64, f64)>,
    bands: &[Band],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let x_max = bands
        .iter()
        .flat_map(|b| b.points.iter().map(|p| p.0))
        .fold(1.0f64, f64::max);
    let (y_lo, y_hi) = y_range.unwrap_or_else(|| {
        let (lo, hi) = bands
            .iter()
            .flat_map(|b| b.points.iter().flat_map(|p| [p.1, p.2, p.3]))
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        if lo.is_finite() && hi > lo {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else if lo.is_finite() {
            (lo - 1.0, lo + 1.0)
        } else {
            (0.0, 1.0)
        }
    });
    let height = area.dim_in_pixel().1;
    let (plot_area, legend_area) =
        area.split_vertically(height.saturating_sub(legend_height(bands)));
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(title, ("sans-serif", caption_size(area, title, 24)))
        .margin(CHART_MARGIN)
        .x_label_area_size(48)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(0.0..x_max, y_lo..y_hi)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|x| human_steps(*x))
        .light_line_style(RGBColor(0xee, 0xee, 0xee))
        .draw()
        .map_err(plot_err)?;
    for band in bands {
        let c = colour(band.colour);
        if band.points.iter().any(|p| p.2 != p.1 || p.3 != p.1) {
            let mut poly: Vec<(f64, f64)> = band.points.iter().map(|p| (p.0, p.3)).collect();
            poly.extend(band.points.iter().rev().map(|p| (p.0, p.2)));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))
                .map_err(plot_err)?;
        }
        chart
            .draw_series(LineSeries::new(
                band.points.iter().map(|p| (p.0, p.1)),
                c.stroke_width(3),
            ))
            .map_err(plot_err)?;
        chart
            .draw_series(
                band.points
                    .iter()
                    .map(|p| Circle::new((p.0, p.1), 3, c.filled())),
            )
            .map_err(plot_err)?;
    }
    draw_legend(&legend_area, bands)
}

/// One row per labelled band on `area`: a line of the band's colour and its
/// label, indented to the chart's y axis.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, bands: &[Band]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let x = (CHART_MARGIN + Y_LABEL_AREA) as i32;
    for (row, band) in labelled(bands).enumerate() {
        let c = colour(band.colour);
        let y = row as i32 * LEGEND_ROW as i32 + LEGEND_ROW as i32 / 2;
        area.draw(&PathElement::new(
            vec![(x, y), (x + 28, y)],
            c.stroke_width(3),
        ))
        .map_err(plot_err)?;
        area.draw(&Text::new(
            band.label.as_str(),
            (x + 36, y - 9),
            ("sans-serif", 18).into_font().color(&BLACK),
        ))
        .map_err(plot_err)?;
    }
    Ok(())
}

/// Where the end effector went, one panel per run, side by side: every
/// visited cell shaded by its number of visits (log scale).
pub struct Exploration<'a> {
    /// `(run label, palette colour, cell counts)` per panel.
    pub panels: &'a [(String, usize, CellCounts)],
    /// The env-step budget the counts cover.
    pub steps: u64,
}

impl Figure for Exploration<'_> {
    fn size(&self) -> (u32, u32) {
        (520 * self.panels.len().max(1) as u32, 560)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (mut lo, mut hi) = (-0.45f64, 0.45f64);
        for (_, _, c) in self.panels {
            for &(ix, iy) in c.visits.keys() {
                let (x, y) = (ix as f64 * c.cell_m, iy as f64 * c.cell_m);
                lo = lo.min(x.min(y));
                hi = hi.max(x.max(y) + c.cell_m);
            }
        }
        root.fill(&WHITE).map_err(plot_err)?;
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        for ((name, colour_index, counts), area) in self.panels.iter().zip(areas.iter()) {
            let caption = format!("{name}: first {} env steps", human_steps(self.steps as f64));
            let mut chart = ChartBuilder::on(area)
                .caption(&caption, ("sans-serif", caption_size(area, &caption, 20)))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(lo..hi, lo..hi)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .x_desc("x (m)")
                .y_desc("y (m)")
                .light_line_style(RGBColor(0xee, 0xee, 0xee))
                .draw()
                .map_err(plot_err)?;
            let c = colour(*colour_index);
            let most = counts.visits.values().copied().max().unwrap_or(1).max(1) as f64;
            let side = counts.cell_m;
            chart
                .draw_series(counts.visits.iter().map(|(&(ix, iy), &v)| {
                    let (x, y) = (ix as f64 * side, iy as f64 * side);
                    let shade = 0.15 + 0.85 * (1.0 + v as f64).ln() / (1.0 + most).ln();
                    Rectangle::new([(x, y), (x + side, y + side)], c.mix(shade).filled())
                }))
                .map_err(plot_err)?;
        }
        Ok(())
    }
}

fn plot_err<E: std::error::Error + Send + Sync + 'static>(
    e: DrawingAreaErrorKind<E>,
) -> anyhow::Error {
    anyhow::anyhow!("plotting: {e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dot_in_the_stem_is_kept_and_a_figure_ending_is_not_doubled() {
        let [png, svg] = figure_paths(Path::new("figs/inspect-approach-0.9-0"));
        assert_eq!(png, Path::new("figs/inspect-approach-0.9-0.png"));
        assert_eq!(svg, Path::new("figs/inspect-approach-0.9-0.svg"));
        let [png, svg] = figure_paths(Path::new("curve.png"));
        assert_eq!(
            (png.as_path(), svg.as_path()),
            (Path::new("curve.png"), Path::new("curve.svg"))
        );
    }

    #[test]
    fn a_caption_too_long_for_its_panel_gets_a_smaller_font_and_a_short_one_keeps_its_own() {
        let mut buffer = vec![0u8; 640 * 100 * 3];
        let root = BitMapBackend::with_buffer(&mut buffer, (640, 100)).into_drawing_area();
        assert_eq!(caption_size(&root, "success", 24), 24);
        let long = "pusher-4obs-1m: deterministic evaluation, mean ± std over 2 seeds";
        let size = caption_size(&root, long, 24);
        assert!(size < 24, "{size}");
        assert!(0.55 * size as f64 * long.chars().count() as f64 <= 640.0 - 24.0);
        assert_eq!(caption_size(&root, &"x".repeat(500), 24), 12);
    }

    #[test]
    fn the_legend_is_a_strip_under_the_chart_with_a_row_per_labelled_band() {
        let band = |label: &str, colour| Band {
            label: label.to_owned(),
            points: vec![(0.0, 0.9, 0.9, 0.9), (1e5, 0.95, 0.95, 0.95)],
            colour,
        };
        let grid = BandGrid {
            rows: vec![vec![Panel {
                title: "success".to_owned(),
                x_desc: "environment steps",
                y_desc: "success rate",
                y_range: Some((0.0, 1.02)),
                bands: vec![band("first", 0), band("second", 1), band("", 2)],
            }]],
        };
        let (w, h) = grid.size();
        assert_eq!(h, 440 + 2 * LEGEND_ROW + 8, "two labelled bands, two rows");
        let mut buffer = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
            grid.draw(&root).unwrap();
            root.present().unwrap();
        }
        let has = |c: RGBColor, rows: std::ops::Range<u32>| {
            rows.into_iter().any(|y| {
                (0..w).any(|x| {
                    let i = ((y * w + x) * 3) as usize;
                    (buffer[i], buffer[i + 1], buffer[i + 2]) == (c.0, c.1, c.2)
                })
            })
        };
        let strip = 440;
        assert!(has(colour(0), strip..strip + LEGEND_ROW));
        assert!(!has(colour(0), strip + LEGEND_ROW..h));
        assert!(has(colour(1), strip + LEGEND_ROW..strip + 2 * LEGEND_ROW));
        assert!(!has(colour(2), strip..h), "an unlabelled band has no entry");
        assert!(has(colour(2), 0..strip), "but its curve is drawn");
    }
}
