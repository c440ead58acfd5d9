//! Figures of single gaits: the cycle drawn in space (Fig. 1) and the stance trajectories
//! against time (Fig. 3).

use super::{
    label_font, legend, padded_range, tick, tick_font, title_font, DrawError, Figure, AASLIP_COLOUR,
    ASLIP_COLOUR,
};
use gait::SolvedGait;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One apex-to-apex cycle of a gait drawn in space, foot at the origin, travelling to the right.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitCycle {
    /// Caption above the figure.
    pub title: String,
    /// The gait drawn in full (legs, foot, centre of pressure, flight arcs).
    pub gait: SolvedGait,
    /// Another gait whose body path is drawn thinly for comparison (e.g. the ASLIP optimum).
    pub compare: Option<SolvedGait>,
    /// How many stance instants to draw the leg at (at least 2).
    pub instants: usize,
}

/// The body's path: flight from the apex down to touchdown, stance, flight up to the apex.
pub fn body_path(g: &SolvedGait) -> Vec<(f64, f64)> {
    let (Some(first), Some(last)) = (g.knots.first(), g.knots.last()) else {
        return Vec::new();
    };
    let grav = g.params.gravity;
    let steps = 40;
    let mut path = Vec::new();
    // Down from the apex: at time s before touchdown the body was at x_td − v s, y_td + |vy| s − g s²/2.
    let fall = (-first.vy / grav).max(0.0);
    for i in 0..steps {
        let s = fall * (1.0 - i as f64 / steps as f64);
        path.push((
            first.x - first.vx * s,
            first.y - first.vy * s - 0.5 * grav * s * s,
        ));
    }
    path.extend(g.knots.iter().map(|k| (k.x, k.y)));
    let rise = (last.vy / grav).max(0.0);
    for i in 1..=steps {
        let s = rise * i as f64 / steps as f64;
        path.push((last.x + last.vx * s, last.y + last.vy * s - 0.5 * grav * s * s));
    }
    path
}

/// Indices of `n` knots spread evenly over the stance, first and last included.
fn instants(knots: usize, n: usize) -> Vec<usize> {
    if knots == 0 {
        return Vec::new();
    }
    let n = n.clamp(2, knots.max(2));
    let mut v: Vec<usize> = (0..n)
        .map(|i| ((knots - 1) as f64 * i as f64 / (n - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

impl GaitCycle {
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut pts = body_path(&self.gait);
        if let Some(c) = &self.compare {
            pts.extend(body_path(c));
        }
        let lf = self.gait.params.foot_length;
        pts.extend([(-lf / 2.0, 0.0), (lf / 2.0, 0.0)]);
        let (x0, x1) = padded_range(pts.iter().map(|p| p.0), 0.04).unwrap_or((-1.0, 1.0));
        let (_, y1) = padded_range(pts.iter().map(|p| p.1), 0.04).unwrap_or((0.0, 1.0));
        // Headroom above the apexes for the legend.
        ((x0, x1), (-0.08, y1.max(0.2) + 0.25))
    }
}

impl Figure for GaitCycle {
    fn size(&self) -> (u32, u32) {
        // Equal scales on both axes: the plot area's aspect follows the data's.
        let ((x0, x1), (y0, y1)) = self.ranges();
        let width = 1500.0;
        let plot_w = width - 140.0;
        let h = (plot_w * (y1 - y0) / (x1 - x0) + 190.0).clamp(450.0, 1400.0);
        (width as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError<DB>> {
        let g = &self.gait;
        if g.knots.is_empty() {
            root.draw(&Text::new(
                format!("{}: no trajectory", self.title),
                (40, 40),
                label_font(),
            ))?;
            return Ok(());
        }
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, title_font())
            .margin(20)
            .x_label_area_size(80)
            .y_label_area_size(100)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(220, 220, 220))
            .x_desc("horizontal position x (leg lengths)")
            .y_desc("height y (leg lengths)")
            .axis_desc_style(label_font())
            .label_style(tick_font())
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        // Ground and foot.
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y0), (x1, 0.0)],
            RGBColor(225, 215, 195).filled(),
        )))?;
        let lf = g.params.foot_length;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(-lf / 2.0, 0.0), (lf / 2.0, 0.0)],
            BLACK.stroke_width(9),
        )))?;
        // Comparison path.
        if let Some(c) = &self.compare {
            chart
                .draw_series(DashedLineSeries::new(
                    body_path(c),
                    10,
                    7,
                    ASLIP_COLOUR.stroke_width(3),
                ))?
                .label(format!("{} body path", c.model.as_str().to_uppercase()))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], ASLIP_COLOUR.stroke_width(3)));
        }
        // Flight arcs (thin) and stance (thick) of the main gait.
        let path = body_path(g);
        let steps = 40;
        let stance_end = steps + g.knots.len();
        chart.draw_series(LineSeries::new(
            path[..=steps].to_vec(),
            AASLIP_COLOUR.stroke_width(2),
        ))?;
        chart.draw_series(LineSeries::new(
            path[stance_end - 1..].to_vec(),
            AASLIP_COLOUR.stroke_width(2),
        ))?;
        chart
            .draw_series(LineSeries::new(
                path[steps..stance_end].to_vec(),
                AASLIP_COLOUR.stroke_width(5),
            ))?
            .label(format!(
                "{} body path (thick: stance)",
                g.model.as_str().to_uppercase()
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], AASLIP_COLOUR.stroke_width(5)));
        // Legs at several instants, darker later in stance; the centre of pressure under each.
        let picks = instants(g.knots.len(), self.instants);
        for (n, &k) in picks.iter().enumerate() {
            let knot = &g.knots[k];
            let shade = 0.35 + 0.65 * n as f64 / (picks.len().max(2) - 1) as f64;
            let colour = BLACK.mix(shade);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (knot.x, knot.y)],
                colour.stroke_width(4),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                (knot.x, knot.y),
                11,
                colour.filled(),
            )))?;
            chart.draw_series(std::iter::once(TriangleMarker::new(
                (knot.cop, -0.025),
                9,
                RGBColor(0, 140, 70).mix(shade).filled(),
            )))?;
        }
        chart
            .draw_series(
                g.knots
                    .iter()
                    .map(|k| Circle::new((k.cop, -0.05), 3, RGBColor(0, 140, 70).filled())),
            )?
            .label("centre of pressure (markers: leg instants; dots: every knot)")
            .legend(|(x, y)| TriangleMarker::new((x + 15, y), 9, RGBColor(0, 140, 70).filled()));
        chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 7, WHITE.filled())))?;
        chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 7, BLACK.stroke_width(2))))?;
        // Apexes, touchdown and liftoff.
        let (first, last) = (path[0], path[path.len() - 1]);
        let td = g.knots[0];
        let lo = g.knots[g.knots.len() - 1];
        for (p, name) in [
            (first, "apex"),
            (last, "apex"),
            ((td.x, td.y), "touchdown"),
            ((lo.x, lo.y), "liftoff"),
        ] {
            chart.draw_series(std::iter::once(Circle::new(p, 6, BLACK.filled())))?;
            chart.draw_series(std::iter::once(Text::new(
                name.to_string(),
                (p.0, p.1 + 0.04 * (y1 - y0)),
                tick_font(),
            )))?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperMiddle, tick_font())?;
        Ok(())
    }
}

/// Stance trajectories of the ASLIP and AASLIP optima against time since touchdown.
#[derive(Debug, Clone, PartialEq)]
pub struct StanceTrajectories {
    /// Caption above the figure.
    pub title: String,
    /// The gait without ankle.
    pub aslip: SolvedGait,
    /// The gait with ankle.
    pub aaslip: SolvedGait,
}

type Pick = fn(&gait::KnotRecord) -> f64;

impl Figure for StanceTrajectories {
    fn size(&self) -> (u32, u32) {
        (1100, 1600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError<DB>> {
        let (top, rest) = root.split_vertically(60);
        top.draw(&Text::new(self.title.clone(), (30, 15), title_font()))?;
        let panels: [(&str, Pick); 5] = [
            ("leg set point r0", |k| k.r0),
            ("leg actuator r0''", |k| k.r0_ddot),
            ("leg force F", |k| k.leg_force),
            ("ankle torque τ", |k| k.tau),
            ("centre of pressure", |k| k.cop),
        ];
        let areas = rest.split_evenly((panels.len(), 1));
        let t_max = self
            .aslip
            .knots
            .iter()
            .chain(&self.aaslip.knots)
            .map(|k| k.t)
            .fold(0.0f64, f64::max)
            .max(1e-3);
        let half_foot = self.aaslip.params.foot_length / 2.0;
        for (n, ((name, pick), area)) in panels.iter().zip(&areas).enumerate() {
            let last = n + 1 == panels.len();
            let mut values: Vec<f64> = self
                .aslip
                .knots
                .iter()
                .chain(&self.aaslip.knots)
                .map(pick)
                .collect();
            if last {
                values.extend([-half_foot, half_foot]);
            }
            let (y0, y1) = padded_range(values, 0.08).unwrap_or((-1.0, 1.0));
            let mut chart = ChartBuilder::on(area)
                .margin_left(20)
                .margin_right(30)
                .margin_top(10)
                .x_label_area_size(if last { 80 } else { 40 })
                .y_label_area_size(130)
                .build_cartesian_2d(0.0..t_max, y0..y1)?;
            let mut mesh = chart.configure_mesh();
            mesh.light_line_style(RGBColor(240, 240, 240))
                .bold_line_style(RGBColor(220, 220, 220))
                .y_desc(*name)
                .axis_desc_style(label_font())
                .label_style(tick_font())
                .y_labels(5)
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v));
            if last {
                mesh.x_desc("time since touchdown t");
            }
            mesh.draw()?;
            if last {
                for limit in [-half_foot, half_foot] {
                    chart.draw_series(DashedLineSeries::new(
                        vec![(0.0, limit), (t_max, limit)],
                        10,
                        8,
                        RGBColor(120, 120, 120).stroke_width(2),
                    ))?;
                }
            }
            for (g, colour) in [(&self.aslip, ASLIP_COLOUR), (&self.aaslip, AASLIP_COLOUR)] {
                let pts: Vec<(f64, f64)> = g.knots.iter().map(|k| (k.t, pick(k))).collect();
                let s = chart.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(3)))?;
                if n == 0 {
                    let label = format!("{} (CoT {:.5})", g.model.as_str().to_uppercase(), g.cot);
                    s.label(label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 30, y)], colour.stroke_width(3))
                    });
                }
                chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, colour.filled())))?;
            }
            if n == 0 {
                legend(&mut chart, SeriesLabelPosition::LowerRight, tick_font())?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::testing::{assert_real_figure, figure_dir};
    use crate::testutil::synthetic;
    use gait::Model;

    #[test]
    fn body_path_joins_flight_and_stance_at_the_apex_height() {
        let g = synthetic(Model::Aaslip);
        let path = body_path(&g);
        assert_eq!(path.len(), 40 + 30 + 40);
        let first = g.knots[0];
        let apex = first.y + first.vy * first.vy / 2.0;
        assert!((path[0].1 - apex).abs() < 1e-12);
        assert!((path[40].0 - first.x).abs() < 1e-12);
        assert!(path.windows(2).all(|w| w[1].0 >= w[0].0), "path goes forward");
    }

    #[test]
    fn instants_span_the_stance() {
        assert_eq!(instants(30, 5), vec![0, 7, 15, 22, 29]);
        assert_eq!(instants(3, 5), vec![0, 1, 2]);
        assert_eq!(instants(0, 5), Vec::<usize>::new());
    }

    #[test]
    fn writes_cycle_and_stance_figures() {
        let (_keep, dir) = figure_dir();
        let cycle = GaitCycle {
            title: "test cycle".into(),
            gait: synthetic(Model::Aaslip),
            compare: Some(synthetic(Model::Aslip)),
            instants: 5,
        };
        crate::plot::save(&cycle, &dir.join("test-cycle")).unwrap();
        assert_real_figure(&dir.join("test-cycle"), 20);
        let stance = StanceTrajectories {
            title: "test stance".into(),
            aslip: synthetic(Model::Aslip),
            aaslip: synthetic(Model::Aaslip),
        };
        crate::plot::save(&stance, &dir.join("test-stance")).unwrap();
        assert_real_figure(&dir.join("test-stance"), 20);
    }
}
