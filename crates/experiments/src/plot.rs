//! Figures: line plots of time series with a legend, vertical markers for
//! switching instants and horizontal reference lines, written as PNG and SVG.
//!
//! All text is set in the bundled DejaVu Sans, so labels such as
//! `‖e_x‖ [mm]`, `ξ` or `N1 → N3` render the same on every machine.
//!
//! ```no_run
//! use impedance_experiments::plot::{render, Figure, Series};
//! # use std::path::Path;
//! let t: Vec<f64> = (0..=2400).map(|i| i as f64 * 0.01).collect();
//! let e: Vec<f64> = t.iter().map(|t| 40.0 * (-t / 5.0).exp()).collect();
//! let fig = Figure::new("Position error", "t [s]", "‖e_x‖ [mm]")
//!     .series(Series::new("N1", t, e))
//!     .marker(8.0, "N1 → N3")
//!     .hline(40.0, "40 mm target");
//! render(&fig, Path::new("error.png"), Path::new("error.svg"))?;
//! # Ok::<(), impedance_experiments::plot::PlotError>(())
//! ```

use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Once;

use plotters::backend::{BitMapBackend, DrawingBackend, SVGBackend};
use plotters::chart::ChartBuilder;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, IntoDrawingArea};
use plotters::element::{Circle, PathElement, Rectangle};
use plotters::series::{DashedLineSeries, LineSeries};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    register_font, Color as _, FontDesc, FontFamily, FontStyle, RGBColor, ShapeStyle, TextStyle,
    WHITE,
};
use serde::{Deserialize, Serialize};

use plotters::coord::ranged1d::Ranged as _;

/// Default figure width in pixels.
pub const DEFAULT_WIDTH: u32 = 1000;
/// Default figure height in pixels.
pub const DEFAULT_HEIGHT: u32 = 560;
/// Series with more visible points than this are thinned for drawing
/// (keeping the minimum and maximum of each bucket, so peaks stay visible).
pub const MAX_DRAWN_POINTS: usize = 4000;

/// The colour cycle: blue, orange, green, red, purple, brown (readable with
/// the common forms of colour blindness).
pub const PALETTE: [(u8, u8, u8); 6] = [
    (0, 114, 178),   // blue
    (230, 159, 0),   // orange
    (0, 158, 115),   // green
    (213, 94, 0),    // red (vermilion)
    (204, 121, 167), // purple
    (140, 86, 75),   // brown
];

// ---------------------------------------------------------------------------
// Figure description
// ---------------------------------------------------------------------------

/// The colour of a line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Color {
    /// The palette colour at the series' position in its figure; from the
    /// seventh series on the cycle repeats with dashed lines.
    #[default]
    Auto,
    /// A palette colour by index (wraps around).
    Palette(usize),
    /// An explicit colour.
    Rgb(u8, u8, u8),
}

impl Color {
    /// Palette blue.
    pub const BLUE: Color = Color::Palette(0);
    /// Palette orange.
    pub const ORANGE: Color = Color::Palette(1);
    /// Palette green.
    pub const GREEN: Color = Color::Palette(2);
    /// Palette red.
    pub const RED: Color = Color::Palette(3);
    /// Palette purple.
    pub const PURPLE: Color = Color::Palette(4);
    /// Palette brown.
    pub const BROWN: Color = Color::Palette(5);

    /// The RGB value, `index` being the series' position (used by `Auto`).
    pub fn rgb(self, index: usize) -> (u8, u8, u8) {
        match self {
            Color::Auto => PALETTE[index % PALETTE.len()],
            Color::Palette(i) => PALETTE[i % PALETTE.len()],
            Color::Rgb(r, g, b) => (r, g, b),
        }
    }
}

/// How a series' line is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LineStyle {
    /// Line colour.
    pub color: Color,
    /// Line width in pixels.
    pub width: u32,
    /// Dashed instead of solid.
    pub dashed: bool,
}

impl Default for LineStyle {
    fn default() -> Self {
        LineStyle {
            color: Color::Auto,
            width: 2,
            dashed: false,
        }
    }
}

impl LineStyle {
    /// Solid, width 2, in palette colour `index`.
    pub fn palette(index: usize) -> Self {
        LineStyle {
            color: Color::Palette(index),
            ..LineStyle::default()
        }
    }

    /// Solid, width 2, in an explicit colour.
    pub fn rgb(r: u8, g: u8, b: u8) -> Self {
        LineStyle {
            color: Color::Rgb(r, g, b),
            ..LineStyle::default()
        }
    }

    /// The same style, dashed or solid.
    pub fn dashed(self, dashed: bool) -> Self {
        LineStyle { dashed, ..self }
    }

    /// Colour, width and dash of the series at position `index`.
    fn resolve(&self, index: usize) -> (RGBColor, u32, bool) {
        let (r, g, b) = self.color.rgb(index);
        let repeated = self.color == Color::Auto && index >= PALETTE.len();
        (RGBColor(r, g, b), self.width, self.dashed || repeated)
    }
}

/// One curve: `y` against `x`. Non-finite points are left out, breaking the line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, as many as abscissae.
    pub y: Vec<f64>,
    /// Line style.
    pub style: LineStyle,
}

impl Series {
    /// A series in the default style (next palette colour, width 2, solid).
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style: LineStyle::default(),
        }
    }

    /// A series from `(x, y)` pairs.
    pub fn from_points(
        label: impl Into<String>,
        points: impl IntoIterator<Item = (f64, f64)>,
    ) -> Self {
        let (x, y) = points.into_iter().unzip();
        Series::new(label, x, y)
    }

    /// Sets the whole line style.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }

    /// Sets the colour.
    pub fn color(mut self, color: Color) -> Self {
        self.style.color = color;
        self
    }

    /// Sets the line width in pixels.
    pub fn width(mut self, width: u32) -> Self {
        self.style.width = width;
        self
    }

    /// Draws the line dashed.
    pub fn dashed(mut self) -> Self {
        self.style.dashed = true;
        self
    }
}

/// A vertical dashed line at `x` with `label` written above the plot (e.g. a switching instant).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Abscissa of the line.
    pub x: f64,
    /// Text above the line.
    pub label: String,
}

impl Marker {
    /// A marker at `x`.
    pub fn new(x: f64, label: impl Into<String>) -> Self {
        Marker {
            x,
            label: label.into(),
        }
    }
}

/// A horizontal reference line at `y` (e.g. a target), listed in the legend.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Ordinate of the line.
    pub y: f64,
    /// Legend text.
    pub label: String,
}

impl Band {
    /// A reference line at `y`.
    pub fn new(y: f64, label: impl Into<String>) -> Self {
        Band {
            y,
            label: label.into(),
        }
    }
}

/// A line plot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// Title above the plot (may be empty).
    pub title: String,
    /// Abscissa label, with units.
    pub x_label: String,
    /// Ordinate label, with units.
    pub y_label: String,
    /// Curves, drawn in order.
    pub series: Vec<Series>,
    /// Vertical markers.
    pub markers: Vec<Marker>,
    /// Horizontal reference lines.
    pub hlines: Vec<Band>,
    /// Abscissa range; the data's extent when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Ordinate range; when `None`, the data's extent with headroom for the legend.
    pub y_range: Option<(f64, f64)>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Figure {
    /// An empty figure of the default size.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            markers: Vec::new(),
            hlines: Vec::new(),
            x_range: None,
            y_range: None,
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
        }
    }

    /// Adds a series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a series in the default style.
    pub fn line(self, label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        self.series(Series::new(label, x, y))
    }

    /// Adds a vertical marker.
    pub fn marker(mut self, x: f64, label: impl Into<String>) -> Self {
        self.markers.push(Marker::new(x, label));
        self
    }

    /// Adds a horizontal reference line.
    pub fn hline(mut self, y: f64, label: impl Into<String>) -> Self {
        self.hlines.push(Band::new(y, label));
        self
    }

    /// Fixes the abscissa range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the ordinate range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets the size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file could not be written.
    #[error("cannot write figure {}: {source}", path.display())]
    Io {
        /// The file that was to be written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// Drawing failed.
    #[error("cannot draw figure {}: {message}", path.display())]
    Draw {
        /// The file that was to be written.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The figure description is unusable.
    #[error("invalid figure for {}: {message}", path.display())]
    Invalid {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

// ---------------------------------------------------------------------------
// Font
// ---------------------------------------------------------------------------

static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/fonts/DejaVuSans.ttf"
));
static FONT_INIT: Once = Once::new();
static FONT_OK: AtomicBool = AtomicBool::new(false);

/// Registers the bundled font for plotters' generic families (once per
/// process, safe to call from any thread). Returns whether it is usable.
pub fn ensure_font() -> bool {
    FONT_INIT.call_once(|| {
        let ok = ["sans-serif", "serif", "monospace"]
            .iter()
            .all(|family| register_font(family, FontStyle::Normal, FONT_BYTES).is_ok());
        FONT_OK.store(ok, Ordering::Release);
    });
    FONT_OK.load(Ordering::Acquire)
}

const TITLE_SIZE: f64 = 23.0;
const DESC_SIZE: f64 = 19.0;
const TICK_SIZE: f64 = 16.0;
const LEGEND_SIZE: f64 = 16.0;
const MARKER_SIZE: f64 = 15.0;

fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, size, FontStyle::Normal)
}

fn text_style(size: f64, color: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from(font(size)).color(color)
}

fn text_size(size: f64, text: &str) -> (i32, i32) {
    if text.is_empty() {
        return (0, 0);
    }
    font(size)
        .box_size(text)
        .map(|(w, h)| (w as i32, h as i32))
        .unwrap_or((text.chars().count() as i32 * size as i32 / 2, size as i32))
}

// ---------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------

/// Writes `fig` as a PNG and as an SVG. Each file is written under a temporary
/// name in its directory and renamed into place.
pub fn render(fig: &Figure, png_path: &Path, svg_path: &Path) -> Result<(), PlotError> {
    render_stack(std::slice::from_ref(fig), png_path, svg_path)
}

/// Writes `figs` stacked vertically (first on top) as one PNG and one SVG.
/// The panels share the abscissa range (the first explicit `x_range`, else the
/// union of the data) and their plot areas are aligned. The image is as wide as
/// the widest panel and as tall as all panels together.
pub fn render_stack(figs: &[Figure], png_path: &Path, svg_path: &Path) -> Result<(), PlotError> {
    if !ensure_font() {
        return Err(PlotError::Draw {
            path: png_path.to_path_buf(),
            message: "the bundled font could not be loaded".into(),
        });
    }
    let plan = plan_stack(figs).map_err(|message| PlotError::Invalid {
        path: png_path.to_path_buf(),
        message,
    })?;
    // Both targets are checked before anything is written.
    let png_tmp = temp_sibling(png_path, "png")?;
    let svg_tmp = temp_sibling(svg_path, "svg")?;
    write_png(&plan, &png_tmp, png_path)?;
    write_svg(&plan, &svg_tmp, svg_path)
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Checks that `path` names a file in an existing directory and returns a
/// temporary sibling ending in `.ext`.
fn temp_sibling(path: &Path, ext: &str) -> Result<PathBuf, PlotError> {
    let name = path.file_name().ok_or_else(|| PlotError::Invalid {
        path: path.to_path_buf(),
        message: "the path names no file".into(),
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(PlotError::Io {
            path: path.to_path_buf(),
            source: io::Error::new(
                io::ErrorKind::NotFound,
                format!("directory {} does not exist", dir.display()),
            ),
        });
    }
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    Ok(dir.join(format!(
        ".{}.{}-{}.tmp.{}",
        name.to_string_lossy(),
        std::process::id(),
        n,
        ext
    )))
}

fn move_into_place(tmp: &Path, path: &Path) -> Result<(), PlotError> {
    std::fs::rename(tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(tmp);
        PlotError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

fn write_png(plan: &StackPlan, tmp: &Path, path: &Path) -> Result<(), PlotError> {
    // The backend is dropped at the end of this block, before the file is
    // moved or removed.
    let drawn = {
        let root = BitMapBackend::new(tmp, (plan.width, plan.height)).into_drawing_area();
        draw_stack(&root, plan, BITMAP_TEXT_NUDGE)
    };
    match drawn {
        Ok(()) if tmp.is_file() => move_into_place(tmp, path),
        Ok(()) => Err(PlotError::Draw {
            path: path.to_path_buf(),
            message: "no image was written".into(),
        }),
        Err(message) => {
            let _ = std::fs::remove_file(tmp);
            Err(PlotError::Draw {
                path: path.to_path_buf(),
                message,
            })
        }
    }
}

fn write_svg(plan: &StackPlan, tmp: &Path, path: &Path) -> Result<(), PlotError> {
    let mut text = String::new();
    {
        let root =
            SVGBackend::with_string(&mut text, (plan.width, plan.height)).into_drawing_area();
        draw_stack(&root, plan, 0.0).map_err(|message| PlotError::Draw {
            path: path.to_path_buf(),
            message,
        })?;
    }
    std::fs::write(tmp, text.as_bytes()).map_err(|source| {
        let _ = std::fs::remove_file(tmp);
        PlotError::Io {
            path: path.to_path_buf(),
            source,
        }
    })?;
    move_into_place(tmp, path)
}

// ---------------------------------------------------------------------------
// Layout
// ---------------------------------------------------------------------------

const MARGIN: i32 = 12;
const RIGHT_MARGIN: i32 = 30;
const TICK_MARK: i32 = 5;
const LEGEND_INSET: i32 = 10;
const LEGEND_PAD: i32 = 10;
const LEGEND_SAMPLE: i32 = 32;
const LEGEND_GAP: i32 = 8;
const LEGEND_ROW_GAP: i32 = 7;
/// Marker labels that would overlap go on further rows above the plot, up to this many.
const MARKER_ROWS: usize = 4;

const GRID: RGBColor = RGBColor(225, 225, 225);
const AXIS: RGBColor = RGBColor(60, 60, 60);
const TEXT: RGBColor = RGBColor(20, 20, 20);
const MARKER_LINE: RGBColor = RGBColor(130, 130, 130);
const MARKER_TEXT: RGBColor = RGBColor(70, 70, 70);
const BAND_LINE: RGBColor = RGBColor(50, 50, 50);

/// A curve ready to draw: clipped to the axes and thinned.
struct Curve {
    color: RGBColor,
    width: u32,
    dashed: bool,
    paths: Vec<Vec<(f64, f64)>>,
}

enum LegendSample {
    Line {
        color: RGBColor,
        width: u32,
        dashed: bool,
    },
    Band,
}

struct LegendEntry {
    sample: LegendSample,
    label: String,
}

struct MarkerLabel {
    x: f64,
    label: String,
    row: usize,
}

struct PanelPlan {
    height: u32,
    title: String,
    x_desc: String,
    y_desc: String,
    x_range: (f64, f64),
    y_range: (f64, f64),
    x_ticks: usize,
    y_ticks: usize,
    x_decimals: Decimals,
    y_decimals: Decimals,
    /// Distance from the panel's top to the plot area.
    top: i32,
    x_label_area: i32,
    curves: Vec<Curve>,
    markers: Vec<f64>,
    marker_labels: Vec<MarkerLabel>,
    bands: Vec<f64>,
    legend: Vec<LegendEntry>,
    legend_size: (i32, i32),
}

struct StackPlan {
    width: u32,
    height: u32,
    y_label_area: i32,
    panels: Vec<PanelPlan>,
}

fn check_range(what: &str, r: Option<(f64, f64)>) -> Result<(), String> {
    match r {
        Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && lo < hi) => {
            Err(format!("{what} ({lo}, {hi}) must be finite and increasing"))
        }
        _ => Ok(()),
    }
}

fn validate(fig: &Figure) -> Result<(), String> {
    if fig.width < 200 || fig.height < 150 {
        return Err(format!(
            "size {}×{} is too small (at least 200×150 pixels)",
            fig.width, fig.height
        ));
    }
    check_range("x range", fig.x_range)?;
    check_range("y range", fig.y_range)?;
    for s in &fig.series {
        if s.x.len() != s.y.len() {
            return Err(format!(
                "series \"{}\" has {} abscissae but {} ordinates",
                s.label,
                s.x.len(),
                s.y.len()
            ));
        }
        if s.style.width == 0 {
            return Err(format!("series \"{}\" has line width 0", s.label));
        }
    }
    Ok(())
}

/// Extent of the finite values, if any.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

fn merge(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some((a0, a1)), Some((b0, b1))) => Some((a0.min(b0), a1.max(b1))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// Widens a degenerate range.
fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        (lo - d, hi + d)
    }
}

fn data_x_extent(fig: &Figure) -> Option<(f64, f64)> {
    fig.series.iter().fold(None, |acc, s| {
        let e = extent(
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, _)| *x),
        );
        merge(acc, e)
    })
}

fn plan_stack(figs: &[Figure]) -> Result<StackPlan, String> {
    if figs.is_empty() {
        return Err("no panels to draw".into());
    }
    for fig in figs {
        validate(fig)?;
    }
    let x_range = figs
        .iter()
        .find_map(|f| f.x_range)
        .or_else(|| figs.iter().map(data_x_extent).fold(None, merge))
        .map(|(lo, hi)| widen(lo, hi))
        .unwrap_or((0.0, 1.0));

    let width = figs.iter().map(|f| f.width).max().unwrap_or(DEFAULT_WIDTH);
    let height: u32 = figs.iter().map(|f| f.height).sum();

    let mut panels: Vec<PanelPlan> = figs
        .iter()
        .enumerate()
        .map(|(i, fig)| {
            let show_x_desc = figs
                .get(i + 1)
                .is_none_or(|next| next.x_label != fig.x_label);
            plan_panel(fig, x_range, show_x_desc)
        })
        .collect();

    // The left label area is shared so the plot areas line up; its width
    // depends on the tick labels, which depend (weakly) on the layout.
    let mut y_label_area = 90;
    for _ in 0..3 {
        for (panel, fig) in panels.iter_mut().zip(figs) {
            layout_panel(panel, fig, width as i32, y_label_area);
        }
        let needed = y_label_area_for(&panels);
        if needed == y_label_area {
            break;
        }
        y_label_area = needed;
    }
    y_label_area = y_label_area.max(y_label_area_for(&panels));
    for (panel, fig) in panels.iter_mut().zip(figs) {
        layout_panel(panel, fig, width as i32, y_label_area);
        panel.curves = prepare_curves(fig, panel.x_range, panel.y_range);
    }
    Ok(StackPlan {
        width,
        height,
        y_label_area,
        panels,
    })
}

/// Width of the left label area: widest tick label, tick marks, rotated description.
fn y_label_area_for(panels: &[PanelPlan]) -> i32 {
    let tick_w = panels
        .iter()
        .flat_map(|p| {
            RangedCoordf64::from(p.y_range.0..p.y_range.1)
                .key_points(p.y_ticks)
                .into_iter()
                .map(|t| text_size(TICK_SIZE, &p.y_decimals.format(t)).0)
                .collect::<Vec<_>>()
        })
        .max()
        .unwrap_or(0);
    let desc_h = panels
        .iter()
        .map(|p| text_size(DESC_SIZE, &p.y_desc).1)
        .max()
        .unwrap_or(0);
    tick_w + 2 * TICK_MARK + desc_h + 18
}

fn plan_panel(fig: &Figure, x_range: (f64, f64), show_x_desc: bool) -> PanelPlan {
    let x_desc = if show_x_desc {
        fig.x_label.clone()
    } else {
        String::new()
    };
    let x_label_area = text_size(TICK_SIZE, "0").1
        + 2 * TICK_MARK
        + 8
        + if x_desc.is_empty() {
            0
        } else {
            text_size(DESC_SIZE, &x_desc).1 + 12
        };

    let mut legend = Vec::new();
    for (i, s) in fig.series.iter().enumerate() {
        if !s.label.is_empty() {
            let (color, width, dashed) = s.style.resolve(i);
            legend.push(LegendEntry {
                sample: LegendSample::Line {
                    color,
                    width,
                    dashed,
                },
                label: s.label.clone(),
            });
        }
    }
    for band in &fig.hlines {
        if !band.label.is_empty() && band.y.is_finite() {
            legend.push(LegendEntry {
                sample: LegendSample::Band,
                label: band.label.clone(),
            });
        }
    }
    let legend_size = if legend.is_empty() {
        (0, 0)
    } else {
        let row_h = text_size(LEGEND_SIZE, "Ag").1 + LEGEND_ROW_GAP;
        let text_w = legend
            .iter()
            .map(|e| text_size(LEGEND_SIZE, &e.label).0)
            .max()
            .unwrap_or(0);
        (
            2 * LEGEND_PAD + LEGEND_SAMPLE + LEGEND_GAP + text_w,
            2 * LEGEND_PAD + row_h * legend.len() as i32 - LEGEND_ROW_GAP,
        )
    };

    PanelPlan {
        height: fig.height,
        title: fig.title.clone(),
        x_desc,
        y_desc: fig.y_label.clone(),
        x_range,
        y_range: (0.0, 1.0),
        x_ticks: 10,
        y_ticks: 8,
        x_decimals: Decimals::Fixed(0),
        y_decimals: Decimals::Fixed(0),
        top: 0,
        x_label_area,
        curves: Vec::new(),
        markers: Vec::new(),
        marker_labels: Vec::new(),
        bands: Vec::new(),
        legend,
        legend_size,
    }
}

/// The ordinate range: explicit, or the data (and reference lines) within the
/// abscissa range, with room at the top so the legend does not cover data.
fn y_range_for(fig: &Figure, x_range: (f64, f64), legend_h: i32, plot_h: i32) -> (f64, f64) {
    if let Some(r) = fig.y_range {
        return r;
    }
    let (x0, x1) = x_range;
    let data = fig.series.iter().fold(None, |acc, s| {
        let e = extent(
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, y)| x.is_finite() && **x >= x0 && **x <= x1 && y.is_finite())
                .map(|(_, y)| *y),
        );
        merge(acc, e)
    });
    let bands = extent(fig.hlines.iter().map(|b| b.y));
    let Some((lo, hi)) = merge(data, bands) else {
        return (0.0, 1.0);
    };
    let (lo, hi) = if hi > lo { (lo, hi) } else { widen(lo, hi) };
    let bottom = 0.04;
    let top = if legend_h > 0 {
        (f64::from(LEGEND_INSET + legend_h + 8) / f64::from(plot_h.max(1))).clamp(0.15, 0.6)
    } else {
        0.05
    };
    let span = (hi - lo) / (1.0 - top - bottom);
    (lo - bottom * span, hi + top * span)
}

/// Places the marker labels and sets the plot area's top, the ordinate range,
/// the tick counts and the reference lines, for a given left label area.
fn layout_panel(panel: &mut PanelPlan, fig: &Figure, width: i32, y_label_area: i32) {
    let (x0, x1) = panel.x_range;
    let plot_w = width - MARGIN - y_label_area - RIGHT_MARGIN;
    panel.markers.clear();
    panel.marker_labels.clear();
    // Marker labels: greedy rows so neighbouring labels do not overlap.
    let plot_left = MARGIN + y_label_area;
    let mut row_ends: Vec<i32> = Vec::new();
    let mut visible: Vec<&Marker> = fig
        .markers
        .iter()
        .filter(|m| m.x.is_finite() && m.x >= x0 && m.x <= x1)
        .collect();
    visible.sort_by(|a, b| a.x.total_cmp(&b.x));
    for m in visible {
        panel.markers.push(m.x);
        if m.label.is_empty() {
            continue;
        }
        let w = text_size(MARKER_SIZE, &m.label).0;
        let px = plot_left + ((m.x - x0) / (x1 - x0) * f64::from(plot_w)) as i32;
        let left = (px - w / 2).clamp(4, (width - 4 - w).max(4));
        let row = row_ends
            .iter()
            .position(|&end| left > end + 8)
            .unwrap_or_else(|| {
                if row_ends.len() < MARKER_ROWS {
                    row_ends.push(i32::MIN);
                    row_ends.len() - 1
                } else {
                    // All rows taken: the row whose last label ends first.
                    (0..row_ends.len())
                        .min_by_key(|&r| row_ends[r])
                        .unwrap_or(0)
                }
            });
        row_ends[row] = row_ends[row].max(left + w);
        panel.marker_labels.push(MarkerLabel {
            x: m.x,
            label: m.label.clone(),
            row,
        });
    }
    let marker_row_h = text_size(MARKER_SIZE, "Ag").1 + 6;
    let title_h = if panel.title.is_empty() {
        0
    } else {
        text_size(TITLE_SIZE, &panel.title).1 + 12
    };
    panel.top = MARGIN
        + title_h
        + marker_row_h * row_ends.len() as i32
        + if row_ends.is_empty() { 6 } else { 10 };

    let plot_h = panel.height as i32 - panel.top - MARGIN - panel.x_label_area;
    panel.y_ticks = ((plot_h / 40).max(0) as usize).clamp(4, 11);
    panel.y_range = y_range_for(fig, panel.x_range, panel.legend_size.1, plot_h);
    panel.y_decimals = Decimals::for_axis(panel.y_range, panel.y_ticks);
    panel.x_ticks = ((plot_w / 95).max(0) as usize).clamp(3, 12);
    panel.x_decimals = Decimals::for_axis(panel.x_range, panel.x_ticks);

    let (y0, y1) = panel.y_range;
    panel.bands = fig
        .hlines
        .iter()
        .map(|b| b.y)
        .filter(|y| y.is_finite() && *y >= y0 && *y <= y1)
        .collect();
}

/// The series clipped to the axes, split at non-finite points and thinned.
fn prepare_curves(fig: &Figure, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Vec<Curve> {
    let rect = (x0, x1, y0, y1);
    let mut curves: Vec<Curve> = fig
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (color, width, dashed) = s.style.resolve(i);
            Curve {
                color,
                width,
                dashed,
                paths: clip_polylines(&s.x, &s.y, rect),
            }
        })
        .collect();
    for c in &mut curves {
        let n: usize = c.paths.iter().map(Vec::len).sum();
        if n > MAX_DRAWN_POINTS {
            let buckets = MAX_DRAWN_POINTS / 2;
            for path in &mut c.paths {
                let share = (buckets * path.len()).div_ceil(n).max(1);
                *path = thin_min_max(path, share);
            }
        }
    }
    curves
}

// ---------------------------------------------------------------------------
// Geometry
// ---------------------------------------------------------------------------

/// Clips the segment `p`–`q` to the rectangle (Liang–Barsky).
fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (den, num) in [
        (-dx, p.0 - x0),
        (dx, x1 - p.0),
        (-dy, p.1 - y0),
        (dy, y1 - p.1),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            (p.0 + t * dx, p.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Splits the curve at non-finite points and clips it to the rectangle.
fn clip_polylines(xs: &[f64], ys: &[f64], rect: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let (x0, x1, y0, y1) = rect;
    let inside = |p: (f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let points: Vec<Option<(f64, f64)>> = xs
        .iter()
        .zip(ys)
        .map(|(&x, &y)| (x.is_finite() && y.is_finite()).then_some((x, y)))
        .collect();
    let flush = |current: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if !current.is_empty() {
            out.push(std::mem::take(current));
        }
    };
    for (i, p) in points.iter().enumerate() {
        let Some(p) = *p else {
            flush(&mut current, &mut out);
            continue;
        };
        let prev = if i > 0 { points[i - 1] } else { None };
        let next = points.get(i + 1).copied().flatten();
        if prev.is_none() && next.is_none() {
            // An isolated point.
            if inside(p) {
                out.push(vec![p]);
            }
            continue;
        }
        let Some(q) = next else { continue };
        match clip_segment(p, q, rect) {
            Some((a, b)) => {
                if current.last() != Some(&a) {
                    flush(&mut current, &mut out);
                    current.push(a);
                }
                current.push(b);
            }
            None => flush(&mut current, &mut out),
        }
    }
    flush(&mut current, &mut out);
    out
}

/// Keeps the first and last points and, of each of about `buckets` runs of
/// consecutive points, the lowest and the highest, in their original order.
fn thin_min_max(path: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let n = path.len();
    if n <= 2 * buckets + 2 {
        return path.to_vec();
    }
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push(path[0]);
    for (k, chunk) in path.chunks(size).enumerate() {
        let mut lo = 0;
        let mut hi = 0;
        for (j, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = j;
            }
            if p.1 > chunk[hi].1 {
                hi = j;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        for j in [a, b] {
            let index = k * size + j;
            if index != 0 && index != n - 1 && (j == a || a != b) {
                out.push(chunk[j]);
            }
        }
    }
    out.push(path[n - 1]);
    out
}

// ---------------------------------------------------------------------------
// Tick labels
// ---------------------------------------------------------------------------

/// How an axis' tick values are printed.
#[derive(Clone, Copy, Debug)]
enum Decimals {
    Fixed(usize),
    Scientific(usize),
}

impl Decimals {
    /// The fewest decimals that print the axis' tick values exactly.
    fn for_axis((lo, hi): (f64, f64), n: usize) -> Self {
        let ticks = RangedCoordf64::from(lo..hi).key_points(n);
        let step = ticks
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(f64::INFINITY, f64::min);
        let step = if step.is_finite() && step > 0.0 {
            step
        } else {
            (hi - lo).abs().max(f64::MIN_POSITIVE)
        };
        let tol = step * 1e-6;
        let magnitude = ticks.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
        let exact = |d: usize, sci: bool| {
            ticks.iter().all(|&t| {
                let s = if sci {
                    format!("{t:.d$e}")
                } else {
                    format!("{t:.d$}")
                };
                s.parse::<f64>().is_ok_and(|v| (v - t).abs() <= tol)
            })
        };
        if magnitude >= 1e6 || step < 1e-4 {
            let d = (0..=6).find(|&d| exact(d, true)).unwrap_or(6);
            Decimals::Scientific(d)
        } else {
            let d = (0..=8).find(|&d| exact(d, false)).unwrap_or(8);
            Decimals::Fixed(d)
        }
    }

    /// Prints `v` with a true minus sign and without "-0".
    fn format(self, v: f64) -> String {
        let s = match self {
            Decimals::Fixed(d) => format!("{v:.d$}"),
            Decimals::Scientific(d) => format!("{v:.d$e}"),
        };
        match s.strip_prefix('-') {
            Some(rest) if s.parse::<f64>().is_ok_and(|p| p != 0.0) => format!("\u{2212}{rest}"),
            Some(rest) => rest.to_string(),
            None => s,
        }
    }
}

// ---------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------

type Res = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The bitmap text renderer sets vertically centred text about a fifth of the
/// font size too high; such text is moved down by this fraction of its size.
const BITMAP_TEXT_NUDGE: f64 = 0.2;

/// Draws the panels; `nudge` corrects vertically centred text (see `BITMAP_TEXT_NUDGE`).
fn draw_stack<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plan: &StackPlan,
    nudge: f64,
) -> Res {
    root.fill(&WHITE).map_err(err)?;
    let mut breaks = Vec::with_capacity(plan.panels.len());
    let mut y = 0;
    for p in &plan.panels {
        y += p.height as i32;
        breaks.push(y);
    }
    breaks.pop();
    let areas = root.split_by_breakpoints::<i32, i32, _, _>([], breaks);
    for (area, panel) in areas.iter().zip(&plan.panels) {
        draw_panel(area, panel, plan.y_label_area, nudge)?;
    }
    root.present().map_err(err)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PanelPlan,
    y_label_area: i32,
    nudge: f64,
) -> Res {
    let (width, _) = area.dim_in_pixel();
    let width = width as i32;
    if !p.title.is_empty() {
        let style = text_style(TITLE_SIZE, &TEXT).pos(Pos::new(HPos::Center, VPos::Top));
        area.draw_text(&p.title, &style, (width / 2, MARGIN + 2))
            .map_err(err)?;
    }

    let (x0, x1) = p.x_range;
    let (y0, y1) = p.y_range;
    let mut chart = ChartBuilder::on(area)
        .margin_top(p.top)
        .margin_bottom(MARGIN)
        .margin_left(MARGIN)
        .margin_right(RIGHT_MARGIN)
        .x_label_area_size(p.x_label_area)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;

    let fx = |v: &f64| p.x_decimals.format(*v);
    let fy = |v: &f64| p.y_decimals.format(*v);
    chart
        .configure_mesh()
        .x_labels(p.x_ticks)
        .y_labels(p.y_ticks)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style(text_style(TICK_SIZE, &TEXT))
        .axis_desc_style(text_style(DESC_SIZE, &TEXT))
        .bold_line_style(ShapeStyle::from(GRID).stroke_width(1))
        .light_line_style(ShapeStyle::from(WHITE.mix(0.0)))
        .axis_style(ShapeStyle::from(AXIS).stroke_width(1))
        .set_all_tick_mark_size(TICK_MARK)
        .y_label_offset((nudge * TICK_SIZE).round() as i32)
        .draw()
        .map_err(err)?;

    // Reference lines and markers below the data.
    for &y in &p.bands {
        chart
            .draw_series(DashedLineSeries::new(
                [(x0, y), (x1, y)],
                14,
                6,
                ShapeStyle::from(BAND_LINE).stroke_width(2),
            ))
            .map_err(err)?;
    }
    for &x in &p.markers {
        chart
            .draw_series(DashedLineSeries::new(
                [(x, y0), (x, y1)],
                7,
                5,
                ShapeStyle::from(MARKER_LINE).stroke_width(2),
            ))
            .map_err(err)?;
    }

    for c in &p.curves {
        let style = ShapeStyle::from(c.color).stroke_width(c.width);
        for path in &c.paths {
            if path.len() == 1 {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        path[0],
                        c.width.max(2),
                        style.filled(),
                    )))
                    .map_err(err)?;
            } else if c.dashed {
                chart
                    .draw_series(DashedLineSeries::new(path.iter().copied(), 10, 6, style))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(LineSeries::new(path.iter().copied(), style))
                    .map_err(err)?;
            }
        }
    }

    // Frame, in panel pixels.
    let (base_x, base_y) = area.get_base_pixel();
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (left, right, top, bottom) = (
        xr.start - base_x,
        xr.end - base_x,
        yr.start - base_y,
        yr.end - base_y,
    );
    area.draw(&Rectangle::new(
        [(left - 1, top - 1), (right, bottom)],
        ShapeStyle::from(AXIS).stroke_width(1),
    ))
    .map_err(err)?;

    draw_legend(area, p, right, top, (nudge * LEGEND_SIZE).round() as i32)?;

    // Marker labels above the plot area.
    let row_h = text_size(MARKER_SIZE, "Ag").1 + 6;
    let style = text_style(MARKER_SIZE, &MARKER_TEXT).pos(Pos::new(HPos::Left, VPos::Bottom));
    for m in &p.marker_labels {
        let (px, _) = chart.backend_coord(&(m.x, y1));
        let w = text_size(MARKER_SIZE, &m.label).0;
        let lx = (px - base_x - w / 2).clamp(4, (width - 4 - w).max(4));
        let ly = top - 5 - row_h * m.row as i32;
        area.draw_text(&m.label, &style, (lx, ly)).map_err(err)?;
    }
    Ok(())
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PanelPlan,
    right: i32,
    top: i32,
    text_dy: i32,
) -> Res {
    if p.legend.is_empty() {
        return Ok(());
    }
    let (w, h) = p.legend_size;
    let x1 = right - LEGEND_INSET;
    let x0 = x1 - w;
    let y0 = top + LEGEND_INSET;
    area.draw(&Rectangle::new(
        [(x0, y0), (x1, y0 + h)],
        WHITE.mix(0.92).filled(),
    ))
    .map_err(err)?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x1, y0 + h)],
        ShapeStyle::from(RGBColor(160, 160, 160)).stroke_width(1),
    ))
    .map_err(err)?;

    let text_h = text_size(LEGEND_SIZE, "Ag").1;
    let row_h = text_h + LEGEND_ROW_GAP;
    let label_style = text_style(LEGEND_SIZE, &TEXT).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, e) in p.legend.iter().enumerate() {
        let cy = y0 + LEGEND_PAD + row_h * i as i32 + text_h / 2;
        let sx = x0 + LEGEND_PAD;
        let (color, width, dashed) = match e.sample {
            LegendSample::Line {
                color,
                width,
                dashed,
            } => (color, width, dashed),
            LegendSample::Band => (BAND_LINE, 2, true),
        };
        let style = ShapeStyle::from(color).stroke_width(width.max(2));
        if dashed {
            // Three dashes with two gaps half as long.
            let dash = LEGEND_SAMPLE * 2 / 7;
            for k in 0..3 {
                let a = sx + k * (LEGEND_SAMPLE - dash) / 2;
                area.draw(&PathElement::new(vec![(a, cy), (a + dash, cy)], style))
                    .map_err(err)?;
            }
        } else {
            area.draw(&PathElement::new(
                vec![(sx, cy), (sx + LEGEND_SAMPLE, cy)],
                style,
            ))
            .map_err(err)?;
        }
        area.draw_text(
            &e.label,
            &label_style,
            (sx + LEGEND_SAMPLE + LEGEND_GAP, cy + text_dy),
        )
        .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_inside_points_and_cuts_at_edges() {
        let xs = [0.0, 1.0, 2.0, 3.0];
        let ys = [0.0, 2.0, 0.0, 0.0];
        let paths = clip_polylines(&xs, &ys, (0.0, 3.0, -1.0, 1.0));
        assert_eq!(paths.len(), 2);
        assert_eq!(paths[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(paths[1], vec![(1.5, 1.0), (2.0, 0.0), (3.0, 0.0)]);
    }

    #[test]
    fn non_finite_points_break_the_line() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ys = [0.0, 1.0, f64::NAN, 1.0, 0.0];
        let paths = clip_polylines(&xs, &ys, (0.0, 4.0, -1.0, 2.0));
        assert_eq!(
            paths,
            vec![vec![(0.0, 0.0), (1.0, 1.0)], vec![(3.0, 1.0), (4.0, 0.0)]]
        );
        let lone = clip_polylines(
            &xs,
            &[f64::NAN, f64::INFINITY, 1.0, f64::NAN, 0.0],
            (0.0, 4.0, -1.0, 2.0),
        );
        assert_eq!(lone, vec![vec![(2.0, 1.0)], vec![(4.0, 0.0)]]);
    }

    #[test]
    fn thinning_keeps_peaks_and_ends() {
        let path: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                (
                    i as f64,
                    if i == 54_321 {
                        10.0
                    } else {
                        (i as f64 * 0.01).sin()
                    },
                )
            })
            .collect();
        let thin = thin_min_max(&path, 2000);
        assert!(thin.len() <= 4002);
        assert_eq!(thin[0], path[0]);
        assert_eq!(thin[thin.len() - 1], path[path.len() - 1]);
        assert!(thin.contains(&(54_321.0, 10.0)));
        assert!(thin.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn tick_labels_use_a_true_minus_and_no_negative_zero() {
        let d = Decimals::for_axis((-1.0, 1.0), 5);
        assert_eq!(d.format(-0.5), "\u{2212}0.5");
        assert_eq!(d.format(-0.0), "0.0");
        assert_eq!(Decimals::for_axis((0.0, 24.0), 8).format(8.0), "8");
    }

    #[test]
    fn headroom_leaves_room_for_the_legend() {
        let fig = Figure::new("", "", "").line("a", vec![0.0, 1.0], vec![0.0, 1.0]);
        let (lo, hi) = y_range_for(&fig, (0.0, 1.0), 40, 400);
        assert!(lo < 0.0 && hi >= 1.15);
    }
}
