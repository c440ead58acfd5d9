//! "The ridge" (Fig. 6, not in the paper): the located peak of the ankle utility and its apex
//! height against a second parameter, one panel per map, with the stretches where the utility
//! exceeds 1 % and 5 % and their widths. It answers the paper's trend claims (with α, v, c)
//! directly from located values instead of a map's colours.

use super::{label_font, padded_range, tick, tick_font, title_font, DrawError, Figure, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One row of a map as the ridge figure sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct RidgeRow {
    /// The row's value of the second parameter.
    pub x: f64,
    /// The located peak utility, percent.
    pub peak_u: Option<f64>,
    /// The apex height of the peak.
    pub peak_h: Option<f64>,
    /// For each level (percent, increasing): the apex-height intervals where `U` exceeds it.
    pub bands: Vec<(f64, Vec<(f64, f64)>)>,
}

impl RidgeRow {
    /// Total width (in apex height) of the intervals above `level`, if that level is given.
    pub fn width(&self, level: f64) -> Option<f64> {
        self.bands
            .iter()
            .find(|(l, _)| *l == level)
            .map(|(_, iv)| iv.iter().fold(0.0, |acc, (a, b)| acc + (b - a)))
    }
}

/// One panel: the rows of one map against its second parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct RidgePanel {
    /// The panel's caption (e.g. `Fig. 5a: α`).
    pub title: String,
    /// Description of the second parameter.
    pub x_label: String,
    /// The rows, by increasing `x`.
    pub rows: Vec<RidgeRow>,
}

/// The ridge figure: panels side by side, each a utility plot over its apex-height plot.
#[derive(Debug, Clone, PartialEq)]
pub struct RidgeFigure {
    /// Caption above the figure.
    pub title: String,
    /// The panels, left to right.
    pub panels: Vec<RidgePanel>,
}

/// Colours of the band levels, lightest (lowest level) first.
const BAND_COLOURS: [RGBColor; 3] = [
    RGBColor(170, 200, 235),
    RGBColor(40, 90, 170),
    RGBColor(10, 30, 80),
];
const PEAK_COLOUR: RGBColor = RGBColor(170, 0, 170);

fn band_colour(k: usize) -> RGBColor {
    BAND_COLOURS[k.min(BAND_COLOURS.len() - 1)]
}

/// The levels of a panel's bands, in the order given by its first row that has any.
fn levels(panel: &RidgePanel) -> Vec<f64> {
    panel
        .rows
        .iter()
        .find(|r| !r.bands.is_empty())
        .map(|r| r.bands.iter().map(|(l, _)| *l).collect())
        .unwrap_or_default()
}

impl RidgeFigure {
    /// An error if there is nothing to draw.
    pub fn check(&self) -> Result<(), PlotError> {
        if self
            .panels
            .iter()
            .any(|p| p.rows.iter().any(|r| r.peak_u.is_some()))
        {
            Ok(())
        } else {
            Err(PlotError::NoData(format!("{}: no located peak", self.title)))
        }
    }
}

impl Figure for RidgeFigure {
    fn size(&self) -> (u32, u32) {
        (600 * self.panels.len().max(1) as u32, 1100)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError<DB>> {
        if let Err(e) = self.check() {
            root.draw(&Text::new(e.to_string(), (40, 40), label_font()))?;
            return Ok(());
        }
        let root = root.margin(10, 0, 0, 0).titled(&self.title, title_font())?;
        let columns = root.split_evenly((1, self.panels.len().max(1)));
        for (panel, area) in self.panels.iter().zip(&columns) {
            let (_, h) = area.dim_in_pixel();
            let (top, bottom) = area.split_vertically(h * 9 / 20);
            draw_utility(panel, &top)?;
            draw_heights(panel, &bottom)?;
        }
        Ok(())
    }
}

/// The smallest spacing of the rows' parameter values (a quarter of the range if unknown).
fn spacing(panel: &RidgePanel) -> f64 {
    let s = panel
        .rows
        .windows(2)
        .map(|w| w[1].x - w[0].x)
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if s.is_finite() {
        s
    } else {
        0.25
    }
}

/// The parameter's range, widened by half a row spacing so the end rows' bars show in full.
fn x_range(panel: &RidgePanel) -> (f64, f64) {
    let (lo, hi) = padded_range(panel.rows.iter().map(|r| r.x), 0.0).unwrap_or((0.0, 1.0));
    let pad = 0.5 * spacing(panel);
    (lo - pad, hi + pad)
}

/// Peak utility (left axis) and the widths of the bands (right axis) against the parameter.
fn draw_utility<DB: DrawingBackend>(
    panel: &RidgePanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawError<DB>> {
    let (x0, x1) = x_range(panel);
    let peaks: Vec<(f64, f64)> = panel.rows.iter().filter_map(|r| Some((r.x, r.peak_u?))).collect();
    let (u0, u1) = padded_range(peaks.iter().map(|p| p.1).chain([0.0, 5.0]), 0.08).unwrap_or((0.0, 1.0));
    let levels = levels(panel);
    let widths: Vec<Vec<(f64, f64)>> = levels
        .iter()
        .map(|l| {
            panel
                .rows
                .iter()
                .filter_map(|r| Some((r.x, r.width(*l)?)))
                .collect()
        })
        .collect();
    let (w0, w1) =
        padded_range(widths.iter().flatten().map(|p| p.1).chain([0.0]), 0.08).unwrap_or((0.0, 1.0));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, label_font())
        .margin(15)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .right_y_label_area_size(100)
        .build_cartesian_2d(x0..x1, u0..u1)?
        .set_secondary_coord(x0..x1, w0..w1);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(220, 220, 220))
        .x_labels(6)
        .x_desc(&panel.x_label)
        .y_desc("peak U (%)")
        .axis_desc_style(tick_font())
        .label_style(tick_font())
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("width in apex height")
        .axis_desc_style(tick_font())
        .label_style(tick_font())
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    chart.draw_series(DashedLineSeries::new(
        vec![(x0, 5.0), (x1, 5.0)],
        8,
        6,
        RGBColor(130, 130, 130).stroke_width(2),
    ))?;
    for (k, (level, series)) in levels.iter().zip(&widths).enumerate() {
        let colour = band_colour(k);
        chart.draw_secondary_series(LineSeries::new(series.clone(), colour.stroke_width(2)))?;
        chart
            .draw_secondary_series(series.iter().map(|p| Circle::new(*p, 5, colour.stroke_width(2))))?
            .label(format!("width of U > {} % (right)", tick(*level)))
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (30, 0)], colour.stroke_width(2))
                    + Circle::new((15, 0), 5, colour.stroke_width(2))
            });
    }
    chart.draw_series(LineSeries::new(peaks.clone(), PEAK_COLOUR.stroke_width(3)))?;
    chart
        .draw_series(peaks.iter().map(|p| Circle::new(*p, 6, PEAK_COLOUR.filled())))?
        .label("peak U (left)")
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (30, 0)], PEAK_COLOUR.stroke_width(3))
                + Circle::new((15, 0), 6, PEAK_COLOUR.filled())
        });
    super::legend(
        &mut chart,
        SeriesLabelPosition::UpperLeft,
        (super::FONT_FAMILY, 20).into_font().color(&BLACK),
    )
}

/// The apex height of the peak, with the stretches above each level as vertical bars.
fn draw_heights<DB: DrawingBackend>(
    panel: &RidgePanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawError<DB>> {
    let (x0, x1) = x_range(panel);
    let heights = panel.rows.iter().flat_map(|r| {
        r.peak_h.into_iter().chain(
            r.bands
                .iter()
                .flat_map(|(_, iv)| iv.iter().flat_map(|(a, b)| [*a, *b])),
        )
    });
    let (h0, h1) = padded_range(heights, 0.08).unwrap_or((0.9, 1.0));
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .margin_right(115)
        .x_label_area_size(60)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, h0..h1)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(220, 220, 220))
        .x_labels(6)
        .x_desc(&panel.x_label)
        .y_desc("apex height h")
        .axis_desc_style(tick_font())
        .label_style(tick_font())
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    // Bar half-widths in the parameter's units: wider for lower levels, so each shows around
    // the next.
    let spacing = panel
        .rows
        .windows(2)
        .map(|w| w[1].x - w[0].x)
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let spacing = if spacing.is_finite() {
        spacing
    } else {
        (x1 - x0) / 4.0
    };
    let levels = levels(panel);
    for (k, level) in levels.iter().enumerate() {
        let half = spacing * (0.3 - 0.1 * k as f64).max(0.08);
        let colour = band_colour(k);
        let bars: Vec<[(f64, f64); 2]> = panel
            .rows
            .iter()
            .flat_map(|r| {
                let x = r.x;
                r.bands
                    .iter()
                    .filter(|(l, _)| l == level)
                    .flat_map(move |(_, iv)| iv.iter().map(move |(a, b)| [(x - half, *a), (x + half, *b)]))
            })
            .collect();
        chart
            .draw_series(bars.into_iter().map(|c| Rectangle::new(c, colour.filled())))?
            .label(format!("U > {} %", tick(*level)))
            .legend(move |(x, y)| Rectangle::new([(x + 5, y - 7), (x + 25, y + 7)], colour.filled()));
    }
    let peaks: Vec<(f64, f64)> = panel.rows.iter().filter_map(|r| Some((r.x, r.peak_h?))).collect();
    chart.draw_series(LineSeries::new(peaks.clone(), PEAK_COLOUR.stroke_width(2)))?;
    chart
        .draw_series(peaks.iter().map(|p| {
            EmptyElement::at(*p)
                + Circle::new((0, 0), 7, WHITE.filled())
                + Circle::new((0, 0), 5, PEAK_COLOUR.filled())
        }))?
        .label("apex height of the peak")
        .legend(|(x, y)| Circle::new((x + 15, y), 5, PEAK_COLOUR.filled()));
    super::legend(
        &mut chart,
        SeriesLabelPosition::UpperLeft,
        (super::FONT_FAMILY, 20).into_font().color(&BLACK),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::testing::assert_real_figure;

    fn panel(name: &str, n: usize) -> RidgePanel {
        RidgePanel {
            title: format!("Fig. 5{name}"),
            x_label: name.into(),
            rows: (0..n)
                .map(|i| {
                    let x = i as f64 / (n - 1) as f64;
                    let h = 0.95 + 0.01 * x;
                    RidgeRow {
                        x,
                        peak_u: (i != 2).then_some(4.0 + 3.0 * x),
                        peak_h: (i != 2).then_some(h),
                        bands: vec![
                            (1.0, vec![(h - 0.004, h + 0.003)]),
                            (
                                5.0,
                                if x > 0.4 {
                                    vec![(h - 0.001, h + 0.001)]
                                } else {
                                    vec![]
                                },
                            ),
                        ],
                    }
                })
                .collect(),
        }
    }

    #[test]
    fn widths_sum_the_intervals() {
        let r = RidgeRow {
            x: 0.0,
            peak_u: Some(6.0),
            peak_h: Some(0.95),
            bands: vec![(1.0, vec![(0.94, 0.95), (0.96, 0.965)]), (5.0, vec![])],
        };
        assert!((r.width(1.0).unwrap() - 0.015).abs() < 1e-12);
        assert_eq!(r.width(5.0), Some(0.0));
        assert_eq!(r.width(3.0), None);
    }

    #[test]
    fn writes_three_panels() {
        let fig = RidgeFigure {
            title: "the ridge".into(),
            panels: vec![panel("a", 11), panel("b", 6), panel("c", 8)],
        };
        let (_keep, dir) = crate::plot::testing::figure_dir();
        let stem = dir.join("test-ridge");
        crate::plot::save(&fig, &stem).unwrap();
        assert_real_figure(&stem, 12);
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        for text in [
            "Fig. 5a",
            "Fig. 5b",
            "Fig. 5c",
            "width of U &gt; 5 % (right)",
            "U &gt; 1 %",
            "peak U (left)",
        ] {
            assert!(svg.contains(text), "{text}");
        }
        let empty = RidgeFigure {
            title: "none".into(),
            panels: vec![RidgePanel {
                title: "x".into(),
                x_label: "x".into(),
                rows: vec![],
            }],
        };
        assert!(matches!(empty.check(), Err(PlotError::NoData(_))));
    }
}
