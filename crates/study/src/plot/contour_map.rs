//! Filled contour maps with labelled isolines and a colour bar (the paper's Fig. 5).

use super::{label_font, tick, tick_font, title_font, viridis, DrawError, Figure, PlotError};
use contour::{ContourBuilder, Pt};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A map of a quantity `z` over a (possibly non-uniform) rectangular grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ContourMap {
    /// Caption above the map.
    pub title: String,
    /// Description of the horizontal axis.
    pub x_label: String,
    /// Description of the vertical axis.
    pub y_label: String,
    /// Description of the colour bar.
    pub z_label: String,
    /// Horizontal grid values, strictly increasing (at least two).
    pub x: Vec<f64>,
    /// Vertical grid values, strictly increasing (at least two).
    pub y: Vec<f64>,
    /// Values at the grid points, `z[ix * y.len() + iy]` (the store's grid order with `x` as the
    /// first axis); `None` where the point failed.
    pub z: Vec<Option<f64>>,
    /// Levels of the drawn and labelled isolines (those inside the data range are drawn).
    pub isolines: Vec<f64>,
}

/// Polylines or rings in data coordinates.
type Paths = Vec<Vec<(f64, f64)>>;

/// What a map draws, computed once for both backends.
struct Prepared {
    levels: Vec<f64>,
    /// For each band above the lowest: polygons (keyholed rings) of the region `z ≥ level`.
    fills: Vec<Paths>,
    /// For each drawn isoline level: its polylines.
    lines: Vec<(f64, Paths)>,
    failed: Vec<(f64, f64)>,
}

impl ContourMap {
    fn prepare(&self) -> Result<Prepared, PlotError> {
        let (nx, ny) = (self.x.len(), self.y.len());
        if nx < 2 || ny < 2 || self.z.len() != nx * ny {
            return Err(PlotError::NoData(format!(
                "a contour map needs at least 2 × 2 grid values, got {nx} × {ny} with {} values",
                self.z.len()
            )));
        }
        let present: Vec<f64> = self
            .z
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        if present.is_empty() {
            return Err(PlotError::NoData(format!("{}: no point succeeded", self.title)));
        }
        let filled = fill_gaps(&self.z, nx, ny);
        // The contour crate wants row-major values with x fastest.
        let mut values = vec![0.0; nx * ny];
        for ix in 0..nx {
            for iy in 0..ny {
                values[iy * nx + ix] = filled[ix * ny + iy];
            }
        }
        let min = present.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = present.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // Start the colour scale at zero unless values go clearly below it (solver noise of
        // −1e-5 % must not add a band of its own).
        let lo = if min < -1e-3 * (hi - min).abs().max(1e-12) {
            min
        } else {
            0.0
        };
        let levels = band_levels(lo, hi);
        let builder = ContourBuilder::new(nx, ny, true);
        let to_data = |ring: &[Pt]| -> Vec<(f64, f64)> {
            ring.iter()
                .map(|p| (map_axis(&self.x, p.x), map_axis(&self.y, p.y)))
                .collect()
        };
        let err = |e: contour::Error| PlotError::NoData(format!("contouring {}: {e:?}", self.title));
        let mut fills = Vec::new();
        for level in &levels[1..levels.len() - 1] {
            let regions = builder.contours(&values, &[*level]).map_err(err)?;
            let mut rings = Vec::new();
            for region in &regions {
                for poly in &region.geometry().0 {
                    let holes: Vec<Vec<(f64, f64)>> =
                        poly.interiors().iter().map(|h| to_data(&h.0)).collect();
                    rings.push(keyhole(to_data(&poly.exterior().0), &holes));
                }
            }
            fills.push(rings);
        }
        let wanted: Vec<f64> = self
            .isolines
            .iter()
            .copied()
            .filter(|l| *l > lo && *l < hi)
            .collect();
        let mut lines = Vec::new();
        for line in builder.lines(&values, &wanted).map_err(err)? {
            let polylines = line
                .geometry()
                .0
                .iter()
                .flat_map(|ls| interior_runs(&ls.0, nx, ny))
                .map(|run| to_data(&run))
                .collect();
            lines.push((line.threshold(), polylines));
        }
        let failed = (0..nx * ny)
            .filter(|&i| !self.z[i].is_some_and(f64::is_finite))
            .map(|i| (self.x[i / ny], self.y[i % ny]))
            .collect();
        Ok(Prepared {
            levels,
            fills,
            lines,
            failed,
        })
    }
}

impl Figure for ContourMap {
    fn size(&self) -> (u32, u32) {
        (1200, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError<DB>> {
        let prepared = match self.prepare() {
            Ok(p) => p,
            Err(e) => {
                root.draw(&Text::new(e.to_string(), (40, 40), label_font()))?;
                return Ok(());
            }
        };
        let (w, _) = root.dim_in_pixel();
        let (main, bar) = root.split_horizontally(w.saturating_sub(210));
        let (x0, x1) = (self.x[0], self.x[self.x.len() - 1]);
        let (y0, y1) = (self.y[0], self.y[self.y.len() - 1]);
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, title_font())
            .margin(20)
            .x_label_area_size(80)
            .y_label_area_size(100)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let n_bands = prepared.levels.len() - 1;
        let colour = |band: usize| viridis((band as f64 + 0.5) / n_bands as f64);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y0), (x1, y1)],
            colour(0).filled(),
        )))?;
        for (k, rings) in prepared.fills.iter().enumerate() {
            let c = colour(k + 1);
            chart.draw_series(rings.iter().map(|ring| Polygon::new(ring.clone(), c.filled())))?;
        }
        for (_, polylines) in &prepared.lines {
            chart.draw_series(
                polylines
                    .iter()
                    .map(|pl| PathElement::new(pl.clone(), BLACK.stroke_width(2))),
            )?;
        }
        // Grid points as small dots, failed ones as crosses.
        let dots = self.x.iter().flat_map(|x| self.y.iter().map(move |y| (*x, *y)));
        chart.draw_series(dots.map(|p| Circle::new(p, 2, RGBColor(255, 255, 255).mix(0.5).filled())))?;
        chart.draw_series(
            prepared
                .failed
                .iter()
                .map(|p| Cross::new(*p, 7, RGBColor(255, 80, 80).stroke_width(3))),
        )?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style(label_font())
            .label_style(tick_font())
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        // Isoline labels, drawn last so lines and dots do not cover them.
        let mut placed = Vec::new();
        for (level, polylines) in &prepared.lines {
            let text = format!("{}%", tick(*level));
            for pl in polylines {
                let pixels: Vec<(i32, i32)> = pl.iter().map(|p| chart.backend_coord(p)).collect();
                if let Some(at) = label_anchor(&pixels, &placed, 90.0) {
                    placed.push(at);
                    let style = tick_font().pos(plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Center,
                    ));
                    let (tw, th) = main.estimate_text_size(&text, &style)?;
                    let (tw, th) = (tw as i32 / 2 + 4, th as i32 / 2 + 2);
                    let bg = Rectangle::new(
                        [(at.0 - tw, at.1 - th), (at.0 + tw, at.1 + th)],
                        WHITE.mix(0.85).filled(),
                    );
                    root.draw(&bg)?;
                    root.draw(&Text::new(text.clone(), at, style))?;
                }
            }
        }
        // Colour bar.
        let (lo, hi) = (prepared.levels[0], prepared.levels[n_bands]);
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(80)
            .margin_bottom(100)
            .margin_right(10)
            .y_label_area_size(0)
            .right_y_label_area_size(110)
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        cb.draw_series((0..n_bands).map(|k| {
            Rectangle::new(
                [(0.0, prepared.levels[k]), (1.0, prepared.levels[k + 1])],
                colour(k).filled(),
            )
        }))?;
        cb.draw_series(
            prepared
                .lines
                .iter()
                .map(|(l, _)| PathElement::new(vec![(0.0, *l), (1.0, *l)], BLACK.stroke_width(2))),
        )?;
        cb.draw_series(std::iter::once(Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            BLACK.stroke_width(1),
        )))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.z_label)
            .axis_desc_style(label_font())
            .label_style(tick_font())
            .y_labels(n_bands.min(12) + 1)
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        Ok(())
    }
}

/// Band edges from `lo` to `hi`: a nice step giving about ten bands, at least one band.
fn band_levels(lo: f64, hi: f64) -> Vec<f64> {
    let step = super::nice_step(hi - lo, 10);
    let start = (lo / step).floor() * step;
    let mut levels = vec![start];
    while *levels.last().unwrap_or(&start) < hi - 1e-9 * step || levels.len() < 2 {
        levels.push(start + levels.len() as f64 * step);
    }
    levels.into_iter().map(|l| (l / step).round() * step).collect()
}

/// Maps a contour-crate coordinate (cell `i` spans `[i, i+1]`, its value at `i + 0.5`) to data
/// coordinates, interpolating linearly between grid values so non-uniform grids are exact.
fn map_axis(values: &[f64], c: f64) -> f64 {
    let n = values.len();
    let t = (c - 0.5).clamp(0.0, (n - 1) as f64);
    let i = (t.floor() as usize).min(n - 2);
    values[i] + (t - i as f64) * (values[i + 1] - values[i])
}

/// Replaces missing values by the mean of present neighbours (repeatedly), so failed points do
/// not cut holes in the filled map; they are marked separately.
fn fill_gaps(z: &[Option<f64>], nx: usize, ny: usize) -> Vec<f64> {
    let mut cur: Vec<Option<f64>> = z.iter().map(|v| v.filter(|v| v.is_finite())).collect();
    for _ in 0..nx + ny {
        if cur.iter().all(Option::is_some) {
            break;
        }
        let prev = cur.clone();
        for ix in 0..nx {
            for iy in 0..ny {
                if prev[ix * ny + iy].is_some() {
                    continue;
                }
                let mut near = Vec::new();
                if ix > 0 {
                    near.push(prev[(ix - 1) * ny + iy]);
                }
                if ix + 1 < nx {
                    near.push(prev[(ix + 1) * ny + iy]);
                }
                if iy > 0 {
                    near.push(prev[ix * ny + iy - 1]);
                }
                if iy + 1 < ny {
                    near.push(prev[ix * ny + iy + 1]);
                }
                let near: Vec<f64> = near.into_iter().flatten().collect();
                if !near.is_empty() {
                    cur[ix * ny + iy] = Some(near.iter().sum::<f64>() / near.len() as f64);
                }
            }
        }
    }
    cur.into_iter().map(|v| v.unwrap_or(0.0)).collect()
}

/// One ring from an exterior and its holes, each hole joined to the ring by a doubled "bridge"
/// edge. Holes run opposite to the exterior, so both even-odd and non-zero filling leave them
/// empty.
fn keyhole(exterior: Vec<(f64, f64)>, holes: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let mut ring = open(exterior);
    for hole in holes {
        let hole = open(hole.clone());
        if hole.len() < 3 || ring.is_empty() {
            continue;
        }
        let d2 = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2);
        let k = (0..ring.len())
            .min_by(|&i, &j| d2(ring[i], hole[0]).total_cmp(&d2(ring[j], hole[0])))
            .unwrap_or(0);
        let mut spliced = Vec::with_capacity(ring.len() + hole.len() + 3);
        spliced.extend_from_slice(&ring[..=k]);
        spliced.extend_from_slice(&hole);
        spliced.push(hole[0]);
        spliced.push(ring[k]);
        spliced.extend_from_slice(&ring[k + 1..]);
        ring = spliced;
    }
    ring
}

fn open(mut ring: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    ring
}

/// The parts of a closed isoring inside the data. The contour crate closes every ring through
/// the half cell around the grid (values sit at cell centres `i + 0.5`); those edges are not
/// isolines.
fn interior_runs(ring: &[Pt], nx: usize, ny: usize) -> Vec<Vec<Pt>> {
    let inside = |p: &Pt| {
        let tol = 1e-9;
        p.x >= 0.5 - tol && p.x <= nx as f64 - 0.5 + tol && p.y >= 0.5 - tol && p.y <= ny as f64 - 0.5 + tol
    };
    let border = |p: &Pt, q: &Pt| !inside(p) || !inside(q);
    let mut runs: Vec<Vec<Pt>> = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    for w in ring.windows(2) {
        if border(&w[0], &w[1]) {
            if cur.len() > 1 {
                runs.push(std::mem::take(&mut cur));
            }
            cur.clear();
        } else {
            if cur.is_empty() {
                cur.push(w[0]);
            }
            cur.push(w[1]);
        }
    }
    if cur.len() > 1 {
        runs.push(cur);
    }
    // A closed ring broken only at its start: join the last run onto the first.
    if runs.len() > 1 && runs[0].first() == runs.last().and_then(|r| r.last()) {
        if let Some(last) = runs.pop() {
            let first = std::mem::take(&mut runs[0]);
            runs[0] = last.into_iter().chain(first.into_iter().skip(1)).collect();
        }
    }
    runs
}

/// Where to put a label on a polyline (in pixels): a point along it, trying the middle first,
/// at least `gap` pixels from labels already placed; `None` if the line is shorter than `gap`.
fn label_anchor(pixels: &[(i32, i32)], placed: &[(i32, i32)], gap: f64) -> Option<(i32, i32)> {
    let dist = |a: (i32, i32), b: (i32, i32)| (((a.0 - b.0).pow(2) + (a.1 - b.1).pow(2)) as f64).sqrt();
    let total: f64 = pixels.windows(2).map(|w| dist(w[0], w[1])).sum();
    if total < gap {
        return None;
    }
    let at = |fraction: f64| {
        let mut run = 0.0;
        for w in pixels.windows(2) {
            run += dist(w[0], w[1]);
            if run >= total * fraction {
                return w[1];
            }
        }
        pixels[pixels.len() - 1]
    };
    [0.5, 0.3, 0.7, 0.15, 0.85]
        .into_iter()
        .map(at)
        .find(|p| placed.iter().all(|q| dist(*p, *q) >= gap))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::testing::assert_real_figure;

    fn bump_map() -> ContourMap {
        // A ridge along x = 0.95 on a grid refined near it, with one failed point.
        let x: Vec<f64> = [0.8, 0.85, 0.9, 0.92, 0.94, 0.95, 0.96, 0.98, 1.0, 1.1, 1.2].to_vec();
        let y: Vec<f64> = (0..6).map(|i| i as f64 * 0.2).collect();
        let mut z = Vec::new();
        for xi in &x {
            for yi in &y {
                z.push(Some((6.0 + 2.0 * yi) * (-((xi - 0.95) / 0.02f64).powi(2)).exp()));
            }
        }
        z[3] = None;
        ContourMap {
            title: "test map".into(),
            x_label: "apex height h".into(),
            y_label: "cost weight α".into(),
            z_label: "ankle utility U (%)".into(),
            x,
            y,
            z,
            isolines: vec![1.0, 3.0, 5.0, 50.0],
        }
    }

    #[test]
    fn map_axis_interpolates_non_uniform_grids() {
        let v = [0.0, 1.0, 3.0];
        assert_eq!(map_axis(&v, 0.5), 0.0);
        assert_eq!(map_axis(&v, 1.5), 1.0);
        assert_eq!(map_axis(&v, 2.0), 2.0);
        assert_eq!(map_axis(&v, 3.0), 3.0);
        assert_eq!(map_axis(&v, 0.0), 0.0);
    }

    #[test]
    fn band_levels_cover_the_range() {
        let l = band_levels(0.0, 6.3);
        assert_eq!(l.first(), Some(&0.0));
        assert!(*l.last().unwrap() >= 6.3);
        assert!(l.len() >= 8 && l.len() <= 12, "{l:?}");
        assert_eq!(band_levels(0.0, 0.0).len(), 2);
    }

    #[test]
    fn keyhole_splices_holes_into_one_ring() {
        let ext = vec![(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0), (0.0, 0.0)];
        let hole = vec![(1.0, 1.0), (1.0, 2.0), (2.0, 2.0), (2.0, 1.0), (1.0, 1.0)];
        let ring = keyhole(ext, &[hole]);
        assert_eq!(ring.len(), 4 + 4 + 2);
        assert_eq!(ring[0], (0.0, 0.0));
        assert_eq!(ring[1], (1.0, 1.0));
        assert_eq!(ring[5], (1.0, 1.0));
        assert_eq!(ring[6], (0.0, 0.0));
    }

    #[test]
    fn border_edges_are_not_isolines() {
        let pt = |x: f64, y: f64| Pt { x, y };
        // A ring around a ridge through the middle column of a 3 × 3 grid, closed outside the
        // data at the top and bottom (as the contour crate returns it).
        let v = vec![0.0, 2.0, 0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 0.0];
        let lines = ContourBuilder::new(3, 3, true).lines(&v, &[1.0]).unwrap();
        let ring = &lines[0].geometry().0[0].0;
        let runs = interior_runs(ring, 3, 3);
        assert_eq!(runs.len(), 2, "{runs:?}");
        for run in &runs {
            assert!(
                run.iter()
                    .all(|p| (p.x - 1.0).abs() < 1e-12 || (p.x - 2.0).abs() < 1e-12),
                "{run:?}"
            );
            assert_eq!(run.len(), 3);
        }
        // A ring wholly inside stays one closed run.
        let inner = vec![pt(1.0, 1.0), pt(2.0, 1.0), pt(2.0, 2.0), pt(1.0, 1.0)];
        assert_eq!(interior_runs(&inner, 4, 4), vec![inner.clone()]);
    }

    #[test]
    fn labels_keep_apart() {
        let line: Vec<(i32, i32)> = (0..=100).map(|i| (i * 4, 0)).collect();
        let first = label_anchor(&line, &[], 90.0).unwrap();
        assert_eq!(first, (200, 0));
        let second = label_anchor(&line, &[first], 90.0).unwrap();
        assert!((second.0 - first.0).abs() >= 90);
        assert_eq!(label_anchor(&line[..10], &[], 90.0), None);
    }

    #[test]
    fn gaps_are_filled_from_neighbours() {
        let z = vec![Some(1.0), None, Some(3.0), None];
        assert_eq!(fill_gaps(&z, 2, 2), vec![1.0, 1.0, 3.0, 3.0]);
        let z = vec![Some(1.0), None, Some(3.0)];
        assert_eq!(fill_gaps(&z, 3, 1), vec![1.0, 2.0, 3.0]);
    }

    #[test]
    fn prepared_map_has_bands_and_requested_isolines() {
        let p = bump_map().prepare().unwrap();
        assert!(p.fills.iter().filter(|f| !f.is_empty()).count() >= 5);
        let drawn: Vec<f64> = p.lines.iter().map(|(l, _)| *l).collect();
        assert_eq!(drawn, vec![1.0, 3.0, 5.0]);
        assert!(p.lines.iter().all(|(_, pl)| !pl.is_empty()));
        assert_eq!(p.failed.len(), 1);
        // Isolines stay within the grid's data range.
        for (_, pls) in &p.lines {
            for &(x, y) in pls.iter().flatten() {
                assert!((0.8..=1.2).contains(&x) && (0.0..=1.0 + 1e-12).contains(&y));
            }
        }
    }

    #[test]
    fn writes_png_and_svg_with_content() {
        let (_keep, dir) = crate::plot::testing::figure_dir();
        let stem = dir.join("test-map");
        crate::plot::save(&bump_map(), &stem).unwrap();
        assert_real_figure(&stem, 50);
    }

    #[test]
    fn noise_below_zero_adds_no_band() {
        let mut m = bump_map();
        m.z[0] = Some(-1e-5);
        assert_eq!(m.prepare().unwrap().levels[0], 0.0);
        m.z[0] = Some(-2.0);
        assert!(m.prepare().unwrap().levels[0] <= -2.0);
    }

    #[test]
    fn too_small_grid_is_an_error() {
        let mut m = bump_map();
        m.y = vec![0.0];
        m.z.truncate(m.x.len());
        assert!(matches!(m.prepare(), Err(PlotError::NoData(_))));
    }
}
