//! Minimal PNG line/point plots for validation figures.
//!
//! A [`Figure`] holds a title, axis labels and a list of [`Series`]; [`save_png`] renders it to a
//! 900×600 PNG using plotters' bitmap backend. The DejaVu Sans font is embedded in the binary and
//! registered with plotters on first use, so no system fonts are required.

use std::cell::RefCell;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

/// Image width in pixels.
const WIDTH: u32 = 900;
/// Image height in pixels.
const HEIGHT: u32 = 600;
/// Fractional margin added on each side of the data range.
const MARGIN: f64 = 0.05;

/// The font all text is drawn with (registered under the family name "sans-serif").
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FONT_FAMILY: &str = "sans-serif";

pub mod table;

/// Distinct series colours (a colour-blind-friendly qualitative palette).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Solid line joining the points in order.
    Line,
    /// Filled circular markers, no joining line.
    Points,
    /// Dashed line joining the points in order.
    Dashed,
    /// One-pixel dots, for particle snapshots.
    Dots,
}

/// One data series of a figure.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry; an empty label gets no legend entry.
    pub label: String,
    /// Data points `(x, y)`; non-finite points are skipped when drawing.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
}

/// A 2-D plot with any number of series.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Use a logarithmic x axis (points with `x <= 0` are then skipped).
    pub log_x: bool,
}

impl Figure {
    /// A new, empty figure with a linear x axis.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            log_x: false,
        }
    }

    /// Add a series (builder style).
    pub fn add(mut self, label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        self.series.push(Series {
            label: label.into(),
            points,
            style,
        });
        self
    }

    /// Switch to a logarithmic x axis (builder style).
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }
}

/// Register the embedded font with plotters exactly once.
fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!(
            "failed to register embedded font assets/DejaVuSans.ttf"
        ))
    }
}

/// Whether a point can be drawn on the figure's axes.
fn drawable(p: (f64, f64), log_x: bool) -> bool {
    p.0.is_finite() && p.1.is_finite() && (!log_x || p.0 > 0.0)
}

/// Min and max of the values, or `None` if there are none.
fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Linear axis range from data extremes with a `MARGIN` on each side; a zero-width range is
/// widened around its value.
fn linear_range(extent: Option<(f64, f64)>) -> Range<f64> {
    let Some((lo, hi)) = extent else {
        return 0.0..1.0;
    };
    let span = hi - lo;
    if span > 0.0 && span.is_finite() {
        let pad = span * MARGIN;
        return (lo - pad)..(hi + pad);
    }
    let half = if lo == 0.0 {
        1.0
    } else {
        (lo.abs() * MARGIN).max(f64::MIN_POSITIVE)
    };
    (lo - half)..(hi + half)
}

/// Logarithmic axis range (all values positive) with a `MARGIN` on each side in log space. The
/// lower end may be widened to a power of ten, since plotters only labels a log axis at powers
/// of ten and their multiples.
fn log_range(extent: Option<(f64, f64)>) -> Range<f64> {
    let Some((lo, hi)) = extent else {
        return 1.0..10.0;
    };
    let (llo, lhi) = (lo.log10(), hi.log10());
    let span = lhi - llo;
    let (mut a, b) = if span > 0.0 {
        (llo - span * MARGIN, lhi + span * MARGIN)
    } else {
        (llo - 0.5, lhi + 0.5)
    };
    // Extend down to the power of ten below when there is none inside [a, b] (otherwise the
    // axis would have no labels), or when that costs at most half the current span (so the left
    // end of the axis is labelled too).
    let gap = a - a.floor();
    if gap > 0.0 && (a.floor() == b.floor() || gap <= 0.5 * (b - a)) {
        // Nudge below the power of ten so rounding in plotters still puts a tick on it.
        a = a.floor() - 1e-9;
    }
    10f64.powf(a)..10f64.powf(b)
}

/// Format a tick value compactly: round to six significant digits (so that 9.999999e-5 prints
/// as 1e-4), use plain notation for moderate magnitudes and scientific notation otherwise.
/// Values smaller than `zero_tol` in magnitude print as "0".
fn format_tick(v: f64, zero_tol: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 || v.abs() < zero_tol {
        return "0".to_string();
    }
    // Round to 6 significant digits via scientific formatting.
    let sci = format!("{v:.5e}");
    let (mantissa, exp) = sci
        .split_once('e')
        .expect("scientific format has an exponent");
    let exp: i32 = exp.parse().expect("exponent is an integer");
    let mantissa = trim_zeros(mantissa);
    if (-3..6).contains(&exp) {
        let rounded: f64 = format!("{mantissa}e{exp}").parse().expect("valid float");
        let decimals = (5 - exp).max(0) as usize;
        trim_zeros(&format!("{rounded:.decimals$}")).to_string()
    } else {
        format!("{mantissa}e{exp}")
    }
}

/// Tick label on a log axis spanning `decades` decades: ticks at 1, 2 and 5 times a power of
/// ten are labelled (only powers of ten beyond three decades); the other grid lines get no label
/// so that labels do not crowd near the top of each decade.
fn log_tick_label(v: f64, decades: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let mantissa = v / 10f64.powf(v.log10().floor());
    let m = mantissa.round();
    let allowed: &[f64] = if decades > 3.0 {
        &[1.0, 10.0]
    } else {
        &[1.0, 2.0, 5.0, 10.0]
    };
    if (mantissa - m).abs() < 1e-6 * m && allowed.contains(&m) {
        format_tick(v, 0.0)
    } else {
        String::new()
    }
}

/// Strip trailing zeros (and a trailing decimal point) from a decimal string.
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// A temporary sibling of `path` (same directory, `.png` extension so the encoder picks PNG).
fn temp_path_for(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("plot");
    let name = format!(".{stem}.tmp-{}-{n}.png", std::process::id());
    path.with_file_name(name)
}

/// Render `fig` as a 900×600 PNG at `path`. The image is written to a temporary file in the same
/// directory and renamed onto `path`, so readers never see a partial file. The parent directory
/// is created if needed.
pub fn save_png(fig: &Figure, path: &Path) -> anyhow::Result<()> {
    save_atomically(path, |tmp| render(fig, tmp))
}

/// Draws a PNG with `draw` into a temporary sibling of `path` and renames it onto `path`
/// (creating the directory), with the embedded font registered first.
fn save_atomically(
    path: &Path,
    draw: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    ensure_font()?;
    if path.file_name().is_none() {
        return Err(anyhow!("plot path {} has no file name", path.display()));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating directory {}", dir.display()))?;
    }
    let tmp = temp_path_for(path);
    let result = draw(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("saving plot {}", path.display()))
}

/// Draw the figure into a PNG file at `file`.
fn render(fig: &Figure, file: &Path) -> anyhow::Result<()> {
    let log_x = fig.log_x;
    let pts = || {
        fig.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(move |&p| drawable(p, log_x))
    };
    let x_ext = min_max(pts().map(|p| p.0));
    let y_ext = min_max(pts().map(|p| p.1));
    let y_range = linear_range(y_ext);
    let y_tol = (y_range.end - y_range.start).abs() * 1e-9;
    let y_fmt = move |v: &f64| format_tick(*v, y_tol);

    let root = BitMapBackend::new(file, (WIDTH, HEIGHT)).into_drawing_area();
    if log_x {
        let x_range = log_range(x_ext);
        let decades = (x_range.end / x_range.start).log10();
        // plotters can emit a power of ten twice (as the last multiple of one decade and the
        // first of the next), so only the first tick to get a given label keeps it. The mesh
        // is drawn once per render, so the formatter sees each tick once.
        let used: RefCell<Vec<String>> = RefCell::new(Vec::new());
        let x_fmt = move |v: &f64| {
            let label = log_tick_label(*v, decades);
            let mut used = used.borrow_mut();
            if label.is_empty() || used.contains(&label) {
                return String::new();
            }
            used.push(label.clone());
            label
        };
        draw(
            &root,
            fig,
            x_range.log_scale(),
            y_range,
            &x_fmt,
            &y_fmt,
            true,
        )?;
    } else {
        let x_range = linear_range(x_ext);
        let x_tol = (x_range.end - x_range.start).abs() * 1e-9;
        let x_fmt = move |v: &f64| format_tick(*v, x_tol);
        draw(&root, fig, x_range, y_range, &x_fmt, &y_fmt, false)?;
    }
    root.present()
        .map_err(|e| anyhow!("writing {}: {e}", file.display()))?;
    Ok(())
}

/// Draw title, mesh, series and legend onto `root` for either kind of x axis.
fn draw<XS, X>(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    fig: &Figure,
    x_spec: XS,
    y_range: Range<f64>,
    x_fmt: &dyn Fn(&f64) -> String,
    y_fmt: &dyn Fn(&f64) -> String,
    log_x: bool,
) -> anyhow::Result<()>
where
    XS: AsRangedCoord<CoordDescType = X, Value = f64>,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("drawing plot: {e}");
    root.fill(&WHITE).map_err(err)?;

    let mut chart = ChartBuilder::on(root)
        .caption(&fig.title, (FONT_FAMILY, 26))
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(x_spec, y_range)
        .map_err(err)?;

    let mut mesh = chart.configure_mesh();
    if log_x {
        // plotters already places a grid line at every multiple of each power of ten; the
        // subdivisions between those would only add clutter.
        mesh.x_max_light_lines(0);
    }
    mesh.x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .axis_desc_style((FONT_FAMILY, 20))
        .label_style((FONT_FAMILY, 15))
        .x_label_formatter(x_fmt)
        .y_label_formatter(y_fmt)
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(err)?;

    let mut any_label = false;
    for (i, series) in fig.series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let data: Vec<(f64, f64)> = series
            .points
            .iter()
            .copied()
            .filter(|&p| drawable(p, fig.log_x))
            .collect();
        let line = colour.stroke_width(2);
        let anno = match series.style {
            Style::Line => chart
                .draw_series(LineSeries::new(data, line))
                .map_err(err)?,
            Style::Dashed => chart
                .draw_series(DashedLineSeries::new(data, 10, 6, line))
                .map_err(err)?,
            Style::Points => chart
                .draw_series(data.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
                .map_err(err)?,
            Style::Dots => chart
                .draw_series(data.into_iter().map(|p| Circle::new(p, 1, colour.filled())))
                .map_err(err)?,
        };
        if series.label.is_empty() {
            continue;
        }
        any_label = true;
        let style = series.style;
        anno.label(series.label.as_str())
            .legend(move |(x, y)| match style {
                Style::Line => PathElement::new(vec![(x, y), (x + 24, y)], line).into_dyn(),
                Style::Dashed => {
                    DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, line).into_dyn()
                }
                Style::Points | Style::Dots => {
                    Circle::new((x + 12, y), 4, colour.filled()).into_dyn()
                }
            });
    }

    if any_label {
        chart
            .configure_series_labels()
            .label_font((FONT_FAMILY, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

    fn unique_temp(name: &str) -> PathBuf {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        std::env::temp_dir()
            .join(format!("isph-plot-test-{}-{nanos}", std::process::id()))
            .join(name)
    }

    fn check_png(path: &Path) {
        let bytes = std::fs::read(path).expect("png written");
        assert!(
            bytes.starts_with(&PNG_SIGNATURE),
            "not a PNG: {}",
            path.display()
        );
        assert!(
            bytes.len() > 4096,
            "PNG suspiciously small: {} bytes",
            bytes.len()
        );
        // No temporary files left behind.
        let dir = path.parent().unwrap();
        let leftovers: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    }

    #[test]
    fn plot_two_series_png() {
        let line: Vec<(f64, f64)> = (0..=100)
            .map(|i| {
                let x = i as f64 * 0.1;
                (x, x.sin())
            })
            .collect();
        let mut points: Vec<(f64, f64)> = (0..=20)
            .map(|i| {
                let x = i as f64 * 0.5;
                (x, 0.8 * (x * 0.9).cos())
            })
            .collect();
        points.push((f64::NAN, 1.0));
        points.push((3.0, f64::INFINITY));
        let fig = Figure::new("Two series: sin and cos", "time t (s)", "elevation η (m)")
            .add("sin(t)", line, Style::Line)
            .add("0.8 cos(0.9 t)", points, Style::Points)
            .add("dashed 0.5", vec![(0.0, 0.5), (10.0, 0.5)], Style::Dashed);
        let path = unique_temp("two_series.png");
        save_png(&fig, &path).expect("save_png");
        check_png(&path);
        // Overwriting an existing file works too.
        save_png(&fig, &path).expect("save_png overwrite");
        check_png(&path);
        if std::env::var_os("ISPH_KEEP_PLOTS").is_none() {
            let _ = std::fs::remove_dir_all(path.parent().unwrap());
        }
    }

    #[test]
    fn plot_log_x_png() {
        let dx = [0.04, 0.02, 0.01, 0.005, 0.0025];
        let err1: Vec<(f64, f64)> = dx.iter().map(|&h| (h, 0.5 * h)).collect();
        let err2: Vec<(f64, f64)> = dx.iter().map(|&h| (h, 3.0 * h * h)).collect();
        // Non-positive x must be skipped on a log axis.
        let mut err2_bad = err2.clone();
        err2_bad.push((0.0, 1.0));
        err2_bad.push((-1.0, 1.0));
        let fig = Figure::new("Convergence", "particle spacing Δx (m)", "L2 error")
            .add("first order", err1, Style::Dashed)
            .add("measured", err2_bad, Style::Points)
            .add("second order", err2, Style::Line)
            .log_x();
        assert!(fig.log_x);
        let path = unique_temp("log_x.png");
        save_png(&fig, &path).expect("save_png log_x");
        check_png(&path);
        if std::env::var_os("ISPH_KEEP_PLOTS").is_none() {
            let _ = std::fs::remove_dir_all(path.parent().unwrap());
        }
    }

    #[test]
    fn plot_degenerate_ranges() {
        let dir = unique_temp("degenerate");
        // Single point, constant series, empty figure and all non-finite data all render.
        let figs = [
            Figure::new("single", "x", "y").add("p", vec![(2.0, 3.0)], Style::Points),
            Figure::new("zero", "x", "y").add("c", vec![(0.0, 0.0), (0.0, 0.0)], Style::Line),
            Figure::new("empty", "x", "y"),
            Figure::new("nan", "x", "y").add("n", vec![(f64::NAN, f64::NAN)], Style::Line),
            Figure::new("log single", "x", "y")
                .add("p", vec![(5.0, 1.0)], Style::Points)
                .log_x(),
        ];
        for (i, fig) in figs.iter().enumerate() {
            let path = dir.join(format!("fig{i}.png"));
            save_png(fig, &path).unwrap_or_else(|e| panic!("{}: {e:#}", fig.title));
            check_png(&path);
        }
        let _ = std::fs::remove_dir_all(dir.parent().unwrap());
    }

    #[test]
    fn plot_ranges_and_ticks() {
        let r = linear_range(Some((0.0, 10.0)));
        assert!((r.start + 0.5).abs() < 1e-12 && (r.end - 10.5).abs() < 1e-12);
        let r = linear_range(Some((2.0, 2.0)));
        assert!(r.start < 2.0 && r.end > 2.0);
        let r = linear_range(Some((0.0, 0.0)));
        assert!(r.start < 0.0 && r.end > 0.0);
        let r = log_range(Some((2.0, 8.0)));
        assert!(r.start <= 1.0 && r.end > 8.0);
        let r = log_range(Some((0.01, 1.0)));
        assert!(r.start < 0.01 && r.end > 1.0);
        let r = log_range(Some((0.0025, 0.04)));
        assert!((r.start - 0.001).abs() < 1e-10 && r.start <= 0.001 && r.end > 0.04);
        let r = log_range(Some((0.9e-5, 1.0)));
        assert!(r.start < 0.9e-5 && r.end > 1.0);

        assert_eq!(format_tick(9.999999999e-5, 0.0), "1e-4");
        assert_eq!(format_tick(0.30000000000000004, 0.0), "0.3");
        assert_eq!(format_tick(0.001, 0.0), "0.001");
        assert_eq!(format_tick(-2.5, 0.0), "-2.5");
        assert_eq!(format_tick(1000.0, 0.0), "1000");
        assert_eq!(format_tick(123456.0, 0.0), "123456");
        assert_eq!(format_tick(2.5e7, 0.0), "2.5e7");
        assert_eq!(format_tick(1.2e-17, 1e-9), "0");
        assert_eq!(format_tick(0.0, 0.0), "0");

        assert_eq!(log_tick_label(0.001, 1.5), "0.001");
        assert_eq!(log_tick_label(0.0099999999999, 1.5), "0.01");
        assert_eq!(log_tick_label(0.02, 1.5), "0.02");
        assert_eq!(log_tick_label(0.05, 1.5), "0.05");
        assert_eq!(log_tick_label(0.03, 1.5), "");
        assert_eq!(log_tick_label(0.02, 4.0), "");
        assert_eq!(log_tick_label(1e-5, 4.0), "1e-5");
    }
}
