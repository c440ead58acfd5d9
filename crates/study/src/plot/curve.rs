//! Ankle utility against one parameter, with both models' cost of transport (the paper's Fig. 4).

use super::{
    label_font, legend, padded_range, runs, tick, tick_font, title_font, DrawError, Figure, AASLIP_COLOUR,
    ASLIP_COLOUR,
};
use gait::{Family, Model};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The cost of transport of one model's optima of one gait family, where found.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyCot {
    /// The model.
    pub model: Model,
    /// The family.
    pub family: Family,
    /// `(parameter value, CoT)` of the family's best optimum at each point where one was found,
    /// increasing in the parameter; consecutive points are joined unless `gap` lies between.
    pub points: Vec<(f64, f64)>,
}

/// Colour of refined points' markers.
pub(crate) const REFINED_COLOUR: RGBColor = RGBColor(230, 140, 0);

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
    /// Points added by refinement, `(parameter value, U)`: the utility curve runs through them
    /// and the grid points together, and they get a marker of their own.
    pub refined: Vec<(f64, f64)>,
    /// Each model's CoT per gait family, where found (from the stored local optima). When
    /// given, these are drawn instead of the two best-CoT curves (the best of each model is the
    /// lower of its families).
    pub families: Vec<FamilyCot>,
}

impl UtilityCurve {
    /// The utility curve through the grid and refined points, by parameter value, split where a
    /// grid point failed.
    fn utility_runs(&self) -> Vec<Vec<(f64, f64)>> {
        let mut all: Vec<(f64, Option<f64>)> =
            self.x.iter().copied().zip(self.utility.iter().copied()).collect();
        all.extend(self.refined.iter().map(|&(x, u)| (x, Some(u))));
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (x, u): (Vec<f64>, Vec<Option<f64>>) = all.into_iter().unzip();
        runs(&x, &u)
    }

    /// Runs of one family's points: consecutive points are joined unless a grid point lies
    /// between them at which the family was not found.
    fn family_runs(&self, f: &FamilyCot) -> Vec<Vec<(f64, f64)>> {
        let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
        for &p in &f.points {
            let joined = out.last().and_then(|r| r.last()).is_some_and(|q| {
                !self
                    .x
                    .iter()
                    .any(|x| *x > q.0 && *x < p.0 && !f.points.iter().any(|r| r.0 == *x))
            });
            match out.last_mut() {
                Some(run) if joined => run.push(p),
                _ => out.push(vec![p]),
            }
        }
        out
    }
}

/// Label of a family's series, e.g. `CoT ASLIP, grounded (right)`.
fn family_label(f: &FamilyCot) -> String {
    let model = match f.model {
        Model::Aslip => "ASLIP",
        Model::Aaslip => "AASLIP",
    };
    format!("CoT {model}, {} (right)", f.family)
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
            .chain(self.refined.iter().map(|p| p.1))
            .chain([0.0])
            .chain(self.reference_levels.clone());
        let (u0, u1) = padded_range(u_values, 0.08).unwrap_or((0.0, 1.0));
        let cots = self
            .cot_aslip
            .iter()
            .chain(&self.cot_aaslip)
            .flatten()
            .copied()
            .chain(self.families.iter().flat_map(|f| f.points.iter().map(|p| p.1)));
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
        if self.families.is_empty() {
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
        }
        // Families: colour by model, solid line and circles for aerial, dashed line and squares
        // for grounded.
        for f in &self.families {
            let colour = match f.model {
                Model::Aslip => ASLIP_COLOUR,
                Model::Aaslip => AASLIP_COLOUR,
            };
            let grounded = f.family == Family::Grounded;
            // The AASLIP's markers larger, so both show where the CoTs coincide.
            let r = if f.model == Model::Aaslip { 7 } else { 4 };
            for run in self.family_runs(f) {
                if grounded {
                    chart.draw_secondary_series(DashedLineSeries::new(
                        run.clone(),
                        10,
                        6,
                        colour.stroke_width(2),
                    ))?;
                } else {
                    chart.draw_secondary_series(LineSeries::new(run.clone(), colour.stroke_width(2)))?;
                }
            }
            let label = family_label(f);
            if grounded {
                chart
                    .draw_secondary_series(f.points.iter().map(move |p| {
                        EmptyElement::at(*p) + Rectangle::new([(-r, -r), (r, r)], colour.filled())
                    }))?
                    .label(label)
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (30, 0)], colour.stroke_width(2))
                            + Rectangle::new([(11, -4), (19, 4)], colour.filled())
                    });
            } else {
                chart
                    .draw_secondary_series(
                        f.points
                            .iter()
                            .map(|p| Circle::new(*p, r, colour.stroke_width(2))),
                    )?
                    .label(label)
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (30, 0)], colour.stroke_width(2))
                            + Circle::new((15, 0), 4, colour.stroke_width(2))
                    });
            }
        }
        for (i, run) in self.utility_runs().into_iter().enumerate() {
            let s = chart.draw_series(LineSeries::new(run, BLACK.stroke_width(3)))?;
            if i == 0 {
                s.label("ankle utility U (left)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], BLACK.stroke_width(3)));
            }
        }
        let grid: Vec<(f64, f64)> = runs(&self.x, &self.utility).into_iter().flatten().collect();
        chart.draw_series(grid.into_iter().map(|p| Circle::new(p, 4, BLACK.filled())))?;
        if !self.refined.is_empty() {
            chart
                .draw_series(self.refined.iter().map(|p| {
                    EmptyElement::at(*p)
                        + TriangleMarker::new((0, 0), 11, BLACK.filled())
                        + TriangleMarker::new((0, 0), 8, REFINED_COLOUR.filled())
                }))?
                .label("refined point (located)")
                .legend(|(x, y)| TriangleMarker::new((x + 15, y), 8, REFINED_COLOUR.filled()));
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
                        .map(|p| Circle::new(p, 9, RGBColor(120, 120, 120).stroke_width(3))),
                )?
                .label("several local optima")
                .legend(|(x, y)| Circle::new((x + 15, y), 8, RGBColor(120, 120, 120).stroke_width(3)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, label_font())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::testing::assert_real_figure;

    fn test_curve() -> UtilityCurve {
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
        // The ASLIP's aerial family everywhere, its grounded one from 0.9 to 0.96 but for 0.93;
        // the AASLIP's aerial family only.
        let aerial = |c: &[Option<f64>]| -> Vec<(f64, f64)> {
            x.iter()
                .zip(c)
                .filter_map(|(x, c)| c.map(|c| (*x, c + 0.001)))
                .collect()
        };
        let grounded: Vec<(f64, f64)> = x
            .iter()
            .zip(&cot_a)
            .filter(|(x, _)| (0.895..0.965).contains(*x) && (**x - 0.93).abs() > 1e-9)
            .map(|(x, c)| (*x, c.unwrap()))
            .collect();
        UtilityCurve {
            title: "test".into(),
            x_label: "apex height h".into(),
            x: x.clone(),
            utility: u,
            cot_aslip: cot_a.clone(),
            cot_aaslip: cot_b.clone(),
            disagree: vec![x[35]],
            reference_levels: vec![5.0],
            refined: vec![(0.9512, 6.01), (0.9437, 5.0), (0.9563, 5.0)],
            families: vec![
                FamilyCot {
                    model: Model::Aslip,
                    family: Family::Aerial,
                    points: aerial(&cot_a),
                },
                FamilyCot {
                    model: Model::Aslip,
                    family: Family::Grounded,
                    points: grounded,
                },
                FamilyCot {
                    model: Model::Aaslip,
                    family: Family::Aerial,
                    points: aerial(&cot_b),
                },
            ],
        }
    }

    #[test]
    fn writes_png_and_svg_with_content() {
        let (_keep, dir) = crate::plot::testing::figure_dir();
        let stem = dir.join("test-curve");
        let curve = test_curve();
        crate::plot::save(&curve, &stem).unwrap();
        assert_real_figure(&stem, 20);
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        for label in [
            "refined point (located)",
            "CoT ASLIP, grounded (right)",
            "CoT ASLIP, aerial (right)",
            "CoT AASLIP, aerial (right)",
        ] {
            assert!(svg.contains(label), "{label}");
        }
        assert!(!svg.contains("CoT AASLIP, grounded"));
        // Without families, the best CoTs are drawn.
        let mut plain = curve.clone();
        plain.families.clear();
        plain.refined.clear();
        let stem = dir.join("test-curve-plain");
        crate::plot::save(&plain, &stem).unwrap();
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.contains("CoT ASLIP (right)") && !svg.contains("refined point"));
    }

    #[test]
    fn refined_points_join_the_utility_curve_and_families_break_at_gaps() {
        let curve = test_curve();
        let runs = curve.utility_runs();
        // The grid fails nowhere in U: one run, through all 61 grid and 3 refined points, sorted.
        assert_eq!(runs.len(), 1);
        assert_eq!(runs[0].len(), 64);
        assert!(runs[0].windows(2).all(|w| w[0].0 <= w[1].0));
        assert!(runs[0].contains(&(0.9512, 6.01)));
        // The grounded ASLIP family is missing at 0.93: two runs, 0.90–0.92 and 0.94–0.96.
        let g = curve.family_runs(&curve.families[1]);
        assert_eq!(g.iter().map(Vec::len).collect::<Vec<_>>(), vec![3, 3], "{g:?}");
        assert_eq!(curve.family_runs(&curve.families[0]).len(), 1);
    }
}
