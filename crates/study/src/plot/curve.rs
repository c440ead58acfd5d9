//! Ankle utility against one parameter, with both models' cost of transport (the paper's Fig. 4).

use super::{
    label_font, legend, padded_range, runs, tick, tick_font, title_font, DrawError, Figure, AASLIP_COLOUR,
    ASLIP_COLOUR,
};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Utility (left axis) and both CoTs (right axis) along one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct UtilityCurve {
    /// Caption above the plot.
    pub title: String,
    /// Description of the horizontal axis.
    pub x_label: String,
    /// Parameter values, increasing.
    pub x: Vec<f64>,
    /// Ankle utility in percent (`None` where a point failed).
    pub utility: Vec<Option<f64>>,
    /// CoT without ankle.
    pub cot_aslip: Vec<Option<f64>>,
    /// CoT with ankle.
    pub cot_aaslip: Vec<Option<f64>>,
    /// Parameter values where either model has several distinct local optima (marked on the utility
    /// curve).
    pub disagree: Vec<f64>,
    /// Horizontal reference lines on the utility axis (e.g. the paper's 5 % threshold).
    pub reference_levels: Vec<f64>,
}

impl Figure for UtilityCurve {
    fn size(&self) -> (u32, u32) {
        (1200, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError<DB>> {
        let Some((x0, x1)) = padded_range(self.x.iter().copied(), 0.0) else {
            root.draw(&Text::new(
                format!("{}: no points", self.title),
                (40, 40),
                label_font(),
            ))?;
            return Ok(());
        };
        let u_values = self
            .utility
            .iter()
            .flatten()
            .copied()
            .chain([0.0])
            .chain(self.reference_levels.clone());
        let (u0, u1) = padded_range(u_values, 0.08).unwrap_or((0.0, 1.0));
        let cots = self.cot_aslip.iter().chain(&self.cot_aaslip).flatten().copied();
        let (c0, c1) = padded_range(cots, 0.08).unwrap_or((0.0, 1.0));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, title_font())
            .margin(20)
            .x_label_area_size(80)
            .y_label_area_size(100)
            .right_y_label_area_size(120)
            .build_cartesian_2d(x0..x1, u0..u1)?
            .set_secondary_coord(x0..x1, c0..c1);
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215))
            .x_desc(&self.x_label)
            .y_desc("ankle utility U (%)")
            .axis_desc_style(label_font())
            .label_style(tick_font())
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        chart
            .configure_secondary_axes()
            .y_desc("cost of transport")
            .axis_desc_style(label_font())
            .label_style(tick_font())
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        for level in &self.reference_levels {
            chart.draw_series(DashedLineSeries::new(
                vec![(x0, *level), (x1, *level)],
                10,
                8,
                RGBColor(120, 120, 120).stroke_width(2),
            ))?;
        }
        for (i, run) in runs(&self.x, &self.cot_aslip).into_iter().enumerate() {
            let s = chart.draw_secondary_series(LineSeries::new(run, ASLIP_COLOUR.stroke_width(3)))?;
            if i == 0 {
                s.label("CoT ASLIP (right)").legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], ASLIP_COLOUR.stroke_width(3))
                });
            }
        }
        for (i, run) in runs(&self.x, &self.cot_aaslip).into_iter().enumerate() {
            let s = chart.draw_secondary_series(DashedLineSeries::new(
                run,
                12,
                6,
                AASLIP_COLOUR.stroke_width(3),
            ))?;
            if i == 0 {
                s.label("CoT AASLIP (right)").legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], AASLIP_COLOUR.stroke_width(3))
                });
            }
        }
        for (i, run) in runs(&self.x, &self.utility).into_iter().enumerate() {
            chart.draw_series(LineSeries::new(run.clone(), BLACK.stroke_width(3)))?;
            let s = chart.draw_series(run.into_iter().map(|p| Circle::new(p, 4, BLACK.filled())))?;
            if i == 0 {
                s.label("ankle utility U (left)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], BLACK.stroke_width(3)));
            }
        }
        let marks: Vec<(f64, f64)> = self
            .disagree
            .iter()
            .filter_map(|d| {
                let i = self.x.iter().position(|x| x == d)?;
                Some((*d, self.utility[i]?))
            })
            .collect();
        if !marks.is_empty() {
            chart
                .draw_series(
                    marks
                        .into_iter()
                        .map(|p| Circle::new(p, 9, RGBColor(230, 140, 0).stroke_width(3))),
                )?
                .label("several local optima")
                .legend(|(x, y)| Circle::new((x + 15, y), 8, RGBColor(230, 140, 0).stroke_width(3)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, label_font())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::testing::assert_real_figure;

    #[test]
    fn writes_png_and_svg_with_content() {
        let x: Vec<f64> = (0..61).map(|i| 0.6 + 0.01 * i as f64).collect();
        let cot_a: Vec<Option<f64>> = x.iter().map(|h| Some(0.03 + 0.05 * (h - 0.6))).collect();
        let u: Vec<Option<f64>> = x
            .iter()
            .map(|h| Some(6.0 * (-((h - 0.95) / 0.02f64).powi(2)).exp()))
            .collect();
        let mut cot_b: Vec<Option<f64>> = cot_a
            .iter()
            .zip(&u)
            .map(|(a, u)| Some(a.unwrap() * (1.0 - u.unwrap() / 100.0)))
            .collect();
        cot_b[10] = None;
        let curve = UtilityCurve {
            title: "test".into(),
            x_label: "apex height h".into(),
            x: x.clone(),
            utility: u,
            cot_aslip: cot_a,
            cot_aaslip: cot_b,
            disagree: vec![x[35]],
            reference_levels: vec![5.0],
        };
        let (_keep, dir) = crate::plot::testing::figure_dir();
        let stem = dir.join("test-curve");
        crate::plot::save(&curve, &stem).unwrap();
        assert_real_figure(&stem, 20);
    }
}
