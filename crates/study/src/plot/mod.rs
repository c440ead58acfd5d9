//! Figures, drawn with `plotters` into PNG and SVG files.
//!
//! Text is set in DejaVu Sans, bundled into the library and registered with plotters as
//! `sans-serif`, so no system font library or installed font is needed.

mod contour_map;
mod curve;
mod gait_figs;
mod ridge;

pub use contour_map::{bar_labels, level_colour, level_of, ContourMap, Edge, UTILITY_LEVELS};
pub use curve::{FamilyCot, UtilityCurve};
pub use gait_figs::{body_path, GaitCycle, StanceTrajectories};
pub use ridge::{RidgeFigure, RidgePanel, RidgeRow};

use crate::atomic;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// What can go wrong drawing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (often: the file could not be written).
    #[error("drawing {path}: {message}")]
    Draw {
        /// The file being drawn.
        path: String,
        /// What the backend said.
        message: String,
    },
    /// The bundled font did not load.
    #[error("the bundled font could not be loaded")]
    Font,
    /// There is nothing to draw.
    #[error("nothing to plot: {0}")]
    NoData(String),
}

/// The family name under which the bundled font is registered.
pub const FONT_FAMILY: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the bundled font with plotters (once per process).
pub fn register_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ]
        .into_iter()
        .all(|style| plotters::style::register_font(FONT_FAMILY, style, FONT_BYTES).is_ok())
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// The error type of drawing on backend `DB`.
pub type DrawError<DB> = DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>;

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Size in pixels (PNG) and user units (SVG).
    fn size(&self) -> (u32, u32);

    /// Draws the figure on `root`, which has been filled white.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError<DB>>;
}

/// Writes `figure` to `stem.png` and `stem.svg`, returning both paths. Each file is drawn into
/// a temporary file beside it and renamed into place, so a kill never leaves a truncated figure.
pub fn save(figure: &impl Figure, stem: &Path) -> Result<[PathBuf; 2], PlotError> {
    save_checked(figure, stem, &[])
}

/// [`save`], refusing to replace any of `inputs` (see [`crate::atomic::same_file`]).
pub fn save_checked(
    figure: &impl Figure,
    stem: &Path,
    inputs: &[PathBuf],
) -> Result<[PathBuf; 2], PlotError> {
    register_font()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let fail = |path: &Path| {
        let path = path.display().to_string();
        move |e: &dyn std::fmt::Display| PlotError::Draw {
            path: path.clone(),
            message: e.to_string(),
        }
    };
    for out in [&png, &svg] {
        atomic::check_not_input(out, inputs).map_err(|e| fail(out)(&e))?;
    }
    {
        // plotters writes to a path and picks the format from its extension.
        let temp = atomic::temp_path(&png, ".png");
        let f = fail(&png);
        let drawn = (|| {
            let root = BitMapBackend::new(&temp, figure.size()).into_drawing_area();
            root.fill(&WHITE).map_err(|e| f(&e))?;
            figure.draw(&root).map_err(|e| f(&e))?;
            root.present().map_err(|e| f(&e))
        })();
        if let Err(e) = drawn {
            let _ = std::fs::remove_file(&temp);
            return Err(e);
        }
        atomic::rename_into_place(&temp, &png).map_err(|e| f(&e))?;
    }
    {
        let mut text = String::new();
        let f = fail(&svg);
        {
            let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
            root.fill(&WHITE).map_err(|e| f(&e))?;
            figure.draw(&root).map_err(|e| f(&e))?;
            root.present().map_err(|e| f(&e))?;
        }
        atomic::write_atomic(&svg, inputs, |w| w.write_all(text.as_bytes())).map_err(|e| f(&e))?;
    }
    Ok([png, svg])
}

/// Font of tick labels.
/// Draw the chart's series legend at `position` in `font`, on a white, framed box.
pub(crate) fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font: TextStyle<'static>,
) -> Result<(), DrawError<DB>>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(font)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}

pub(crate) fn tick_font() -> TextStyle<'static> {
    (FONT_FAMILY, 24).into_font().color(&BLACK)
}

/// Font of axis descriptions and legends.
pub(crate) fn label_font() -> TextStyle<'static> {
    (FONT_FAMILY, 28).into_font().color(&BLACK)
}

/// Font of figure captions.
pub(crate) fn title_font() -> TextStyle<'static> {
    (FONT_FAMILY, 32).into_font().color(&BLACK)
}

/// Colour of the ASLIP (no ankle) in every figure.
pub(crate) const ASLIP_COLOUR: RGBColor = RGBColor(31, 119, 180);
/// Colour of the AASLIP (with ankle) in every figure.
pub(crate) const AASLIP_COLOUR: RGBColor = RGBColor(214, 39, 40);

/// The viridis colour map at `t ∈ [0, 1]` (piecewise linear through nine samples).
pub fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let s = t * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A "nice" step (1, 2, 2.5 or 5 times a power of ten) giving about `target` steps over `span`.
pub fn nice_step(span: f64, target: usize) -> f64 {
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return 1.0;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let nice = if norm <= 1.0 {
        1.0
    } else if norm <= 2.0 {
        2.0
    } else if norm <= 2.5 {
        2.5
    } else if norm <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Range `[lo, hi]` of the finite values, widened a little (or to a unit interval if flat).
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(1.0) {
        let w = (lo.abs() * 0.1).max(1e-3);
        return Some((lo - w, hi + w));
    }
    Some((lo - pad * span, hi + pad * span))
}

/// Splits a series with gaps into runs of consecutive present values.
pub(crate) fn runs(x: &[f64], y: &[Option<f64>]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (xi, yi) in x.iter().zip(y) {
        match yi.filter(|v| v.is_finite()) {
            Some(v) => cur.push((*xi, v)),
            None if !cur.is_empty() => out.push(std::mem::take(&mut cur)),
            None => {}
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Formats a tick value compactly (no trailing zeros).
pub(crate) fn tick(v: f64) -> String {
    let s = format!("{:.4}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! Checks that written figures are real images with content.
    use std::path::{Path, PathBuf};

    /// Where a test writes figures: a fresh temporary directory, or `$STUDY_KEEP_FIGURES` to
    /// look at them afterwards.
    pub fn figure_dir() -> (Option<tempfile::TempDir>, PathBuf) {
        match std::env::var_os("STUDY_KEEP_FIGURES") {
            Some(dir) => {
                std::fs::create_dir_all(&dir).unwrap();
                (None, PathBuf::from(dir))
            }
            None => {
                let t = tempfile::tempdir().unwrap();
                let p = t.path().to_path_buf();
                (Some(t), p)
            }
        }
    }

    /// Decodes a PNG and returns (width, height, number of distinct colours).
    pub fn png_colours(path: &Path) -> (u32, u32, usize) {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let bytes = &buf[..info.buffer_size()];
        let channels = info.color_type.samples();
        let colours: std::collections::HashSet<&[u8]> = bytes.chunks(channels).collect();
        (info.width, info.height, colours.len())
    }

    /// Asserts `stem.png` decodes with many colours and `stem.svg` is an SVG with paths/polygons
    /// and text.
    pub fn assert_real_figure(stem: &Path, min_colours: usize) {
        let (w, h, colours) = png_colours(&stem.with_extension("png"));
        assert!(w > 100 && h > 100, "{w}x{h}");
        assert!(
            colours >= min_colours,
            "{} has only {colours} colours",
            stem.display()
        );
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.starts_with("<svg") || svg.contains("<svg "), "not an svg");
        assert!(svg.trim_end().ends_with("</svg>"));
        let shapes =
            svg.matches("<polyline").count() + svg.matches("<polygon").count() + svg.matches("<path").count();
        assert!(shapes >= 3, "{} has {shapes} shapes", stem.display());
        assert!(svg.contains("<text"), "svg without text");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(10.0, 10), 1.0);
        assert_eq!(nice_step(7.3, 10), 1.0);
        assert_eq!(nice_step(0.6, 10), 0.1);
        assert_eq!(nice_step(14.0, 10), 2.0);
        assert_eq!(nice_step(22.0, 10), 2.5);
        assert_eq!(nice_step(0.0, 10), 1.0);
    }

    #[test]
    fn runs_split_at_gaps() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [Some(1.0), None, Some(2.0), Some(f64::NAN), Some(3.0)];
        assert_eq!(
            runs(&x, &y),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0)], vec![(4.0, 3.0)]]
        );
    }

    #[test]
    fn viridis_ends_and_font_loads() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
        register_font().unwrap();
        assert_eq!(tick(0.950000001), "0.95");
        assert_eq!(tick(-0.0), "0");
    }
}
