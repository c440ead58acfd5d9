//! Utility maps (the paper's Fig. 5): every grid point drawn as a cell in the colour of its
//! value's level, labelled isolines along the cell boundaries, a colour bar of the levels, and
//! overlays of located values (the ridge of peak utility, the 1 % and 5 % edges).
//!
//! Cells, not an interpolated contour: along apex height the utility jumps where a model's best
//! gait family changes, and interpolating linearly between grid points across such a jump (as
//! marching squares does) invents values that were never computed and draws diamonds between a
//! high point and its low neighbours. A cell, centred on its grid point and spanning half-way to
//! the neighbours, shows only what was computed and where; the located overlays give the
//! positions finer than the grid.

use super::{label_font, tick, tick_font, title_font, DrawError, Figure, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;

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
    /// Lower ends of the colour levels, increasing: level `k` holds `levels[k] ≤ z <
    /// levels[k + 1]`, the last level is open-ended. Values below the first level get a colour
    /// of their own (shown in the bar only if present).
    pub levels: Vec<f64>,
    /// Values below the first level by at most this much count as the first level (solver noise
    /// of −1e-5 % is no negative utility).
    pub below_tolerance: f64,
    /// Levels of the drawn and labelled isolines: each is the boundary between the cells at or
    /// above the level and those below it (failed cells have no boundary).
    pub isolines: Vec<f64>,
    /// The located ridge: one `(x, y)` per row (the position of the row's peak), joined in the
    /// given order and marked.
    pub ridge: Vec<(f64, f64)>,
    /// The value at each ridge point (the row's located peak): its marker is filled in that
    /// value's level colour, so a peak finer than the grid shows its height. Missing entries
    /// are drawn in the ridge's colour.
    pub ridge_values: Vec<f64>,
    /// Located edges (crossings of a level), drawn as marked, dashed polylines.
    pub edges: Vec<Edge>,
}

/// Located crossings of one level, drawn on a map.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// The level crossed (in the map's unit).
    pub level: f64,
    /// Polylines joining located crossing points row to row (a single point is drawn as a
    /// marker only).
    pub lines: Vec<Vec<(f64, f64)>>,
}

/// The levels of the utility maps, in percent: resolved below 5 %, where most of a map lies,
/// coarser above, open-ended from 20 % (one outlier must not set the scale of everything else).
pub const UTILITY_LEVELS: [f64; 9] = [0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0];

/// Colours of the levels, lowest first: ordered from a pale grey ("nothing") through blues and a
/// green (below the paper's 5 %) to yellow, orange and reds (above it), each clearly distinct
/// from its neighbours.
const PALETTE: [RGBColor; 9] = [
    RGBColor(236, 236, 236),
    RGBColor(190, 214, 238),
    RGBColor(116, 169, 214),
    RGBColor(44, 110, 180),
    RGBColor(95, 180, 100),
    RGBColor(250, 220, 90),
    RGBColor(248, 140, 50),
    RGBColor(210, 40, 30),
    RGBColor(100, 0, 20),
];

/// Colour of values below the first level.
const BELOW_COLOUR: RGBColor = RGBColor(170, 120, 200);
/// Colour of the located ridge (distinct from every level colour).
pub(crate) const RIDGE_COLOUR: RGBColor = RGBColor(170, 0, 170);
/// Colour of the located edges.
const EDGE_COLOUR: RGBColor = RGBColor(0, 0, 0);
/// Colour of a failed point's cross.
const FAILED_COLOUR: RGBColor = RGBColor(230, 40, 40);

/// The level of `v`: `Some(k)` with `levels[k] ≤ v < levels[k + 1]` (the last open-ended),
/// `None` below the first level or for a non-finite value.
pub fn level_of(levels: &[f64], v: f64) -> Option<usize> {
    if !v.is_finite() {
        return None;
    }
    levels.iter().rposition(|l| v >= *l)
}

/// The colour of level `k` of `n`: the palette itself for up to nine levels (spread over it for
/// fewer), viridis beyond.
pub fn level_colour(k: usize, n: usize) -> RGBColor {
    if n > PALETTE.len() {
        return super::viridis(k as f64 / (n.max(2) - 1) as f64);
    }
    let i = if n <= 1 {
        0
    } else {
        (k * (PALETTE.len() - 1) + (n - 1) / 2) / (n - 1)
    };
    PALETTE[i.min(PALETTE.len() - 1)]
}

/// The colour bar's labels, one per level: `a–b`, the last `a+`.
pub fn bar_labels(levels: &[f64]) -> Vec<String> {
    levels
        .iter()
        .enumerate()
        .map(|(k, l)| match levels.get(k + 1) {
            Some(next) => format!("{}–{}", tick(*l), tick(*next)),
            None => format!("{}+", tick(*l)),
        })
        .collect()
}

/// Cell boundaries of grid values: half-way between neighbours, the ends half a step beyond the
/// first and last values (so each cell is centred on its grid point).
fn cell_edges(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    let mut e = Vec::with_capacity(n + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

/// Polylines or rings in data coordinates.
type Paths = Vec<Vec<(f64, f64)>>;

/// One drawn cell.
#[derive(Debug, Clone, PartialEq)]
struct Cell {
    /// Lower-left and upper-right corners.
    corners: [(f64, f64); 2],
    /// `Ok(level)` (`None`: below the first), `Err(())` for a failed point.
    level: Result<Option<usize>, ()>,
}

/// What a map draws, computed once for both backends.
struct Prepared {
    /// Cell boundaries along x and y.
    ex: Vec<f64>,
    ey: Vec<f64>,
    cells: Vec<Cell>,
    /// For each isoline level with a boundary: its polylines.
    lines: Vec<(f64, Paths)>,
    failed: Vec<(f64, f64)>,
    /// Whether some value lies below the first level.
    any_below: bool,
}

impl ContourMap {
    fn prepare(&self) -> Result<Prepared, PlotError> {
        let (nx, ny) = (self.x.len(), self.y.len());
        if nx < 2 || ny < 2 || self.z.len() != nx * ny {
            return Err(PlotError::NoData(format!(
                "a map needs at least 2 × 2 grid values, got {nx} × {ny} with {} values",
                self.z.len()
            )));
        }
        if self.levels.is_empty() {
            return Err(PlotError::NoData(format!("{}: no colour levels", self.title)));
        }
        let value = |ix: usize, iy: usize| self.z[ix * ny + iy].filter(|v| v.is_finite());
        if !(0..nx * ny).any(|i| value(i / ny, i % ny).is_some()) {
            return Err(PlotError::NoData(format!("{}: no point succeeded", self.title)));
        }
        let (ex, ey) = (cell_edges(&self.x), cell_edges(&self.y));
        let mut cells = Vec::with_capacity(nx * ny);
        let mut failed = Vec::new();
        let mut any_below = false;
        for ix in 0..nx {
            for iy in 0..ny {
                let level = match value(ix, iy) {
                    Some(v) => {
                        let v = if v < self.levels[0] && v >= self.levels[0] - self.below_tolerance {
                            self.levels[0]
                        } else {
                            v
                        };
                        let l = level_of(&self.levels, v);
                        any_below |= l.is_none();
                        Ok(l)
                    }
                    None => {
                        failed.push((self.x[ix], self.y[iy]));
                        Err(())
                    }
                };
                cells.push(Cell {
                    corners: [(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])],
                    level,
                });
            }
        }
        let mut lines = Vec::new();
        for &level in &self.isolines {
            let above = |ix: usize, iy: usize| value(ix, iy).map(|v| v >= level);
            let paths = boundary(nx, ny, &above, &ex, &ey);
            if !paths.is_empty() {
                lines.push((level, paths));
            }
        }
        Ok(Prepared {
            ex,
            ey,
            cells,
            lines,
            failed,
            any_below,
        })
    }
}

/// The boundary between cells where `above` is `Some(true)` and cells where it is
/// `Some(false)`, chained into polylines along the cell edges (`ex`, `ey`).
fn boundary(
    nx: usize,
    ny: usize,
    above: &dyn Fn(usize, usize) -> Option<bool>,
    ex: &[f64],
    ey: &[f64],
) -> Paths {
    // Segments between vertices (i, j) of the cell-edge lattice.
    type V = (usize, usize);
    let mut segments: Vec<(V, V)> = Vec::new();
    let differs = |a: Option<bool>, b: Option<bool>| matches!((a, b), (Some(p), Some(q)) if p != q);
    for ix in 0..nx {
        for iy in 0..ny {
            if ix + 1 < nx && differs(above(ix, iy), above(ix + 1, iy)) {
                segments.push(((ix + 1, iy), (ix + 1, iy + 1)));
            }
            if iy + 1 < ny && differs(above(ix, iy), above(ix, iy + 1)) {
                segments.push(((ix, iy + 1), (ix + 1, iy + 1)));
            }
        }
    }
    let mut at: HashMap<V, Vec<usize>> = HashMap::new();
    for (k, (a, b)) in segments.iter().enumerate() {
        at.entry(*a).or_default().push(k);
        at.entry(*b).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    // Open chains start at an end (a vertex of odd degree), then closed ones anywhere.
    let mut starts: Vec<V> = at
        .iter()
        .filter(|(_, s)| s.len() % 2 == 1)
        .map(|(v, _)| *v)
        .collect();
    starts.sort_unstable();
    let mut rest: Vec<V> = segments.iter().map(|s| s.0).collect();
    rest.sort_unstable();
    starts.extend(rest);
    let mut paths = Vec::new();
    for start in starts {
        let mut cur = start;
        let mut chain = vec![cur];
        while let Some(&k) = at.get(&cur).and_then(|s| s.iter().find(|&&k| !used[k])) {
            used[k] = true;
            let (a, b) = segments[k];
            cur = if a == cur { b } else { a };
            chain.push(cur);
        }
        if chain.len() > 1 {
            paths.push(chain.into_iter().map(|(i, j)| (ex[i], ey[j])).collect());
        }
    }
    paths
}

/// A label's box in pixels: `(left, top, right, bottom)`.
type PixelRect = (i32, i32, i32, i32);

/// Whether segment `p`–`q` meets the rectangle `r`.
fn segment_meets_rect(p: (i32, i32), q: (i32, i32), r: PixelRect) -> bool {
    let inside = |a: (i32, i32)| a.0 >= r.0 && a.0 <= r.2 && a.1 >= r.1 && a.1 <= r.3;
    if inside(p) || inside(q) {
        return true;
    }
    let corners = [(r.0, r.1), (r.2, r.1), (r.2, r.3), (r.0, r.3)];
    (0..4).any(|i| segments_cross(p, q, corners[i], corners[(i + 1) % 4]))
}

fn segments_cross(a: (i32, i32), b: (i32, i32), c: (i32, i32), d: (i32, i32)) -> bool {
    let orient = |p: (i32, i32), q: (i32, i32), r: (i32, i32)| {
        let v = (q.0 - p.0) as i64 * (r.1 - p.1) as i64 - (q.1 - p.1) as i64 * (r.0 - p.0) as i64;
        v.signum()
    };
    let on = |p: (i32, i32), q: (i32, i32), r: (i32, i32)| {
        r.0 >= p.0.min(q.0) && r.0 <= p.0.max(q.0) && r.1 >= p.1.min(q.1) && r.1 <= p.1.max(q.1)
    };
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    (o1 != o2 && o3 != o4)
        || (o1 == 0 && on(a, b, c))
        || (o2 == 0 && on(a, b, d))
        || (o3 == 0 && on(c, d, a))
        || (o4 == 0 && on(c, d, b))
}

fn rects_overlap(a: PixelRect, b: PixelRect) -> bool {
    a.0 <= b.2 && b.0 <= a.2 && a.1 <= b.3 && b.1 <= a.3
}

/// A placed isoline label.
#[derive(Debug, Clone, PartialEq)]
struct Label {
    /// Index of the isoline level in the list given to [`place_labels`].
    line: usize,
    /// Centre, in pixels (a point of the labelled polyline).
    at: (i32, i32),
    /// The box the label covers.
    rect: PixelRect,
}

/// Places at most one label on each polyline of each level (`lines[k]`: the polylines of level
/// `k`, in pixels), centred on a point of the polyline, its box (`size[k]`: width and height)
/// inside `frame` and clear of every other label. Each label is placed clear of the other
/// levels' polylines and of the `obstacles` (other drawn lines) if it can be; failing that,
/// clear of the other levels' polylines only (it may cover an overlay); failing that (the
/// polyline coincides with another level's everywhere: a jump across both levels between two
/// cells), anywhere on its polyline. Longer polylines are labelled first; a polyline too short
/// to carry its label gets none.
fn place_labels(
    lines: &[Vec<Vec<(i32, i32)>>],
    size: &[(i32, i32)],
    obstacles: &[Vec<(i32, i32)>],
    frame: PixelRect,
) -> Vec<Label> {
    let dist = |a: (i32, i32), b: (i32, i32)| (((b.0 - a.0).pow(2) + (b.1 - a.1).pow(2)) as f64).sqrt();
    let len = |pl: &[(i32, i32)]| -> f64 { pl.windows(2).map(|w| dist(w[0], w[1])).sum() };
    let point_at = |pl: &[(i32, i32)], s: f64| -> (i32, i32) {
        let mut run = 0.0;
        for w in pl.windows(2) {
            let d = dist(w[0], w[1]);
            if run + d >= s && d > 0.0 {
                let t = (s - run) / d;
                return (
                    w[0].0 + ((w[1].0 - w[0].0) as f64 * t).round() as i32,
                    w[0].1 + ((w[1].1 - w[0].1) as f64 * t).round() as i32,
                );
            }
            run += d;
        }
        pl[pl.len() - 1]
    };
    let meets = |pl: &[(i32, i32)], r: PixelRect| pl.windows(2).any(|w| segment_meets_rect(w[0], w[1], r));
    let mut placed: Vec<Label> = Vec::new();
    for (k, polylines) in lines.iter().enumerate() {
        let (w, h) = size[k];
        let mut order: Vec<&Vec<(i32, i32)>> = polylines.iter().filter(|p| p.len() > 1).collect();
        order.sort_by(|a, b| len(b).total_cmp(&len(a)));
        for pl in order {
            let total = len(pl);
            if total < w as f64 {
                continue;
            }
            let candidates: Vec<(i32, i32)> = (0..=20)
                .map(|i| {
                    // From the middle outwards: 0.5, 0.45, 0.55, 0.4, …
                    let j = i as f64 / 2.0;
                    let f = if i % 2 == 0 {
                        0.5 + 0.05 * j
                    } else {
                        0.5 - 0.05 * (j + 0.5)
                    };
                    point_at(pl, total * f.clamp(0.0, 1.0))
                })
                .collect();
            let rect_at = |at: (i32, i32)| (at.0 - w / 2, at.1 - h / 2, at.0 + w / 2, at.1 + h / 2);
            let free = |r: PixelRect| {
                r.0 >= frame.0
                    && r.1 >= frame.1
                    && r.2 <= frame.2
                    && r.3 <= frame.3
                    && placed.iter().all(|l| !rects_overlap(l.rect, r))
            };
            let clear_of_levels = |r: PixelRect| {
                lines
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != k)
                    .all(|(_, other)| other.iter().all(|o| !meets(o, r)))
            };
            let clear_of_overlays = |r: PixelRect| obstacles.iter().all(|o| !meets(o, r));
            let tests: [&dyn Fn(PixelRect) -> bool; 3] = [
                &|r| free(r) && clear_of_levels(r) && clear_of_overlays(r),
                &|r| free(r) && clear_of_levels(r),
                &free,
            ];
            let found = tests.iter().find_map(|ok| {
                candidates
                    .iter()
                    .map(|at| (*at, rect_at(*at)))
                    .find(|(_, r)| ok(*r))
                    .map(|(at, rect)| Label { line: k, at, rect })
            });
            placed.extend(found);
        }
    }
    placed
}

/// Words of `text` wrapped into lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

impl Figure for ContourMap {
    fn size(&self) -> (u32, u32) {
        (1300, 900)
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
        let (main, bar) = root.split_horizontally(w.saturating_sub(230));
        let (x0, x1) = (prepared.ex[0], prepared.ex[prepared.ex.len() - 1]);
        let (y0, y1) = (prepared.ey[0], prepared.ey[prepared.ey.len() - 1]);
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, title_font())
            .margin(20)
            .x_label_area_size(80)
            .y_label_area_size(100)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let n = self.levels.len();
        let cell_colour = |c: &Cell| match c.level {
            Ok(Some(k)) => level_colour(k, n),
            Ok(None) => BELOW_COLOUR,
            Err(()) => WHITE,
        };
        chart.draw_series(
            prepared
                .cells
                .iter()
                .map(|c| Rectangle::new(c.corners, cell_colour(c).filled())),
        )?;
        for (_, polylines) in &prepared.lines {
            chart.draw_series(
                polylines
                    .iter()
                    .map(|pl| PathElement::new(pl.clone(), BLACK.stroke_width(2))),
            )?;
        }
        chart.draw_series(
            prepared
                .failed
                .iter()
                .map(|p| Cross::new(*p, 8, FAILED_COLOUR.stroke_width(3))),
        )?;
        // Overlays: each line on a white halo so it reads on every level's colour.
        for edge in &self.edges {
            let label = format!("U = {} % edge (located)", tick(edge.level));
            let five = edge.level >= 5.0;
            for pl in &edge.lines {
                chart.draw_series(std::iter::once(PathElement::new(
                    pl.clone(),
                    WHITE.stroke_width(7),
                )))?;
                chart.draw_series(DashedLineSeries::new(
                    pl.clone(),
                    if five { 14 } else { 6 },
                    6,
                    EDGE_COLOUR.stroke_width(3),
                ))?;
            }
            let marks = edge.lines.iter().flatten().copied();
            let shown = edge.lines.iter().any(|l| !l.is_empty());
            let line =
                |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 30, y)], EDGE_COLOUR.stroke_width(3));
            if five {
                let s = chart.draw_series(marks.map(|p| {
                    EmptyElement::at(p)
                        + Rectangle::new([(-6, -6), (6, 6)], WHITE.filled())
                        + Rectangle::new([(-6, -6), (6, 6)], EDGE_COLOUR.stroke_width(2))
                }))?;
                if shown {
                    s.label(label).legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + line((0, 0))
                            + Rectangle::new([(9, -6), (21, 6)], EDGE_COLOUR.stroke_width(2))
                    });
                }
            } else {
                let s = chart.draw_series(marks.map(|p| {
                    EmptyElement::at(p)
                        + TriangleMarker::new((0, 0), 8, WHITE.filled())
                        + TriangleMarker::new((0, 0), 6, EDGE_COLOUR.filled())
                }))?;
                if shown {
                    s.label(label).legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + line((0, 0))
                            + TriangleMarker::new((15, 0), 6, EDGE_COLOUR.filled())
                    });
                }
            }
        }
        if !self.ridge.is_empty() {
            chart.draw_series(std::iter::once(PathElement::new(
                self.ridge.clone(),
                WHITE.stroke_width(8),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                self.ridge.clone(),
                RIDGE_COLOUR.stroke_width(4),
            )))?;
            chart
                .draw_series(self.ridge.iter().enumerate().map(|(i, p)| {
                    let fill = self
                        .ridge_values
                        .get(i)
                        .and_then(|v| level_of(&self.levels, *v))
                        .map_or(RIDGE_COLOUR, |k| level_colour(k, n));
                    EmptyElement::at(*p)
                        + Circle::new((0, 0), 9, WHITE.filled())
                        + Circle::new((0, 0), 8, RIDGE_COLOUR.filled())
                        + Circle::new((0, 0), 5, fill.filled())
                }))?
                .label("peak of U per row (located; fill: its level)")
                .legend(|(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (30, 0)], RIDGE_COLOUR.stroke_width(4))
                        + Circle::new((15, 0), 5, RIDGE_COLOUR.filled())
                });
        }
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
        if !self.ridge.is_empty() || !self.edges.is_empty() {
            super::legend(&mut chart, SeriesLabelPosition::UpperLeft, tick_font())?;
        }
        // Isoline labels, last, each on a point of its own line, clear of the others.
        let px =
            |pl: &Vec<(f64, f64)>| -> Vec<(i32, i32)> { pl.iter().map(|p| chart.backend_coord(p)).collect() };
        let style = tick_font().pos(Pos::new(HPos::Center, VPos::Center));
        let mut texts = Vec::new();
        let mut sizes = Vec::new();
        let mut pixel_lines = Vec::new();
        for (level, polylines) in &prepared.lines {
            let text = format!("{} %", tick(*level));
            let (tw, th) = main.estimate_text_size(&text, &style)?;
            sizes.push((tw as i32 + 8, th as i32 + 4));
            texts.push(text);
            pixel_lines.push(polylines.iter().map(px).collect::<Vec<_>>());
        }
        let mut obstacles: Vec<Vec<(i32, i32)>> =
            self.edges.iter().flat_map(|e| e.lines.iter().map(px)).collect();
        obstacles.push(px(&self.ridge));
        let (a, b) = (chart.backend_coord(&(x0, y1)), chart.backend_coord(&(x1, y0)));
        for label in place_labels(&pixel_lines, &sizes, &obstacles, (a.0, a.1, b.0, b.1)) {
            let r = label.rect;
            main.draw(&Rectangle::new([(r.0, r.1), (r.2, r.3)], WHITE.mix(0.9).filled()))?;
            main.draw(&Text::new(texts[label.line].clone(), label.at, style.clone()))?;
        }
        self.draw_bar(&bar, &prepared)
    }
}

impl ContourMap {
    /// The colour bar: one box per level, bottom up, labelled with its range; below them the
    /// colours of values below the first level and of failed points, where present.
    fn draw_bar<DB: DrawingBackend>(
        &self,
        bar: &DrawingArea<DB, Shift>,
        prepared: &Prepared,
    ) -> Result<(), DrawError<DB>> {
        let (_, height) = bar.dim_in_pixel();
        let mut boxes: Vec<(String, RGBColor, bool)> = Vec::new();
        if !prepared.failed.is_empty() {
            boxes.push(("failed".into(), WHITE, true));
        }
        if prepared.any_below {
            boxes.push((format!("below {}", tick(self.levels[0])), BELOW_COLOUR, false));
        }
        let n = self.levels.len();
        for (k, label) in bar_labels(&self.levels).into_iter().enumerate() {
            boxes.push((label, level_colour(k, n), false));
        }
        let top = 150;
        let bottom = height as i32 - 110;
        let step = ((bottom - top) / boxes.len().max(1) as i32).min(64);
        let (left, right) = (20, 64);
        let font = tick_font();
        for (i, line) in wrap(&self.z_label, 14).iter().enumerate() {
            bar.draw(&Text::new(line.clone(), (left, 60 + 30 * i as i32), label_font()))?;
        }
        for (i, (label, colour, cross)) in boxes.iter().enumerate() {
            let y_hi = bottom - (i as i32 + 1) * step;
            let y_lo = bottom - i as i32 * step;
            bar.draw(&Rectangle::new([(left, y_hi), (right, y_lo)], colour.filled()))?;
            bar.draw(&Rectangle::new(
                [(left, y_hi), (right, y_lo)],
                BLACK.stroke_width(1),
            ))?;
            if *cross {
                bar.draw(&Cross::new(
                    ((left + right) / 2, (y_hi + y_lo) / 2),
                    8,
                    FAILED_COLOUR.stroke_width(3),
                ))?;
            }
            let style = font.clone().pos(Pos::new(HPos::Left, VPos::Center));
            bar.draw(&Text::new(label.clone(), (right + 8, (y_hi + y_lo) / 2), style))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::testing::assert_real_figure;

    fn bump(xi: f64, yi: f64) -> f64 {
        (6.0 + 2.0 * yi) * (-((xi - 0.95) / 0.02f64).powi(2)).exp()
    }

    fn bump_map() -> ContourMap {
        // A ridge along x = 0.95 on a grid refined near it, with one failed point.
        let x: Vec<f64> = [0.8, 0.85, 0.9, 0.92, 0.94, 0.95, 0.96, 0.98, 1.0, 1.1, 1.2].to_vec();
        let y: Vec<f64> = (0..6).map(|i| i as f64 * 0.2).collect();
        let mut z = Vec::new();
        for xi in &x {
            for yi in &y {
                z.push(Some(bump(*xi, *yi)));
            }
        }
        z[3] = None;
        let ridge: Vec<(f64, f64)> = y.iter().map(|yi| (0.95 + 0.002 * yi, *yi)).collect();
        let edge = |w: f64| Edge {
            level: w,
            lines: vec![
                y.iter()
                    .map(|yi| (0.95 - 0.02 * (6.0 / w).ln().sqrt() - 0.001 * yi, *yi))
                    .collect(),
                y.iter()
                    .map(|yi| (0.95 + 0.02 * (6.0 / w).ln().sqrt() + 0.001 * yi, *yi))
                    .collect(),
            ],
        };
        let edges = vec![edge(1.0), edge(5.0)];
        ContourMap {
            title: "test map".into(),
            x_label: "apex height h".into(),
            y_label: "cost weight α".into(),
            z_label: "ankle utility U (%)".into(),
            x,
            y,
            z,
            levels: UTILITY_LEVELS.to_vec(),
            below_tolerance: 1e-3,
            isolines: vec![1.0, 3.0, 5.0, 50.0],
            ridge_values: vec![6.5; ridge.len()],
            ridge,
            edges,
        }
    }

    #[test]
    fn levels_of_values_and_bar_labels() {
        let l = UTILITY_LEVELS;
        assert_eq!(level_of(&l, 0.0), Some(0));
        assert_eq!(level_of(&l, 0.49), Some(0));
        assert_eq!(level_of(&l, 0.5), Some(1));
        assert_eq!(level_of(&l, 4.99), Some(4));
        assert_eq!(level_of(&l, 5.0), Some(5));
        assert_eq!(level_of(&l, 19.99), Some(7));
        assert_eq!(level_of(&l, 20.0), Some(8));
        assert_eq!(level_of(&l, 1e6), Some(8));
        assert_eq!(level_of(&l, -0.1), None);
        assert_eq!(level_of(&l, f64::NAN), None);
        assert_eq!(
            bar_labels(&l),
            ["0–0.5", "0.5–1", "1–2", "2–3", "3–5", "5–8", "8–12", "12–20", "20+"]
        );
        // Nine levels use the palette as it is, in order, each colour distinct.
        let colours: Vec<RGBColor> = (0..9).map(|k| level_colour(k, 9)).collect();
        assert_eq!(colours, PALETTE.to_vec());
        let distinct: std::collections::HashSet<(u8, u8, u8)> =
            colours.iter().map(|c| (c.0, c.1, c.2)).collect();
        assert_eq!(distinct.len(), 9);
        assert!(!colours.contains(&RIDGE_COLOUR) && !colours.contains(&BELOW_COLOUR));
        assert_eq!(level_colour(0, 3), PALETTE[0]);
        assert_eq!(level_colour(2, 3), PALETTE[8]);
    }

    #[test]
    fn cells_are_centred_on_grid_points_in_their_level_colour() {
        let m = bump_map();
        let p = m.prepare().unwrap();
        let ny = m.y.len();
        assert_eq!(p.cells.len(), m.x.len() * ny);
        // The cell of x = 0.95 (index 5), y = 0.4: half-way to 0.94 and 0.96, 0.2 and 0.6.
        let c = &p.cells[5 * ny + 2];
        let [(a, b), (cx, d)] = c.corners;
        assert!(
            (a - 0.945).abs() < 1e-12 && (cx - 0.955).abs() < 1e-12,
            "{:?}",
            c.corners
        );
        assert!(
            (b - 0.3).abs() < 1e-12 && (d - 0.5).abs() < 1e-12,
            "{:?}",
            c.corners
        );
        // U = 6.8 % lies in 5–8, level 5.
        assert_eq!(c.level, Ok(Some(5)));
        // End cells extend half a step beyond the grid.
        assert!((p.ex[0] - 0.775).abs() < 1e-12 && (p.ex[m.x.len()] - 1.25).abs() < 1e-12);
        assert!((p.ey[0] + 0.1).abs() < 1e-12);
        // Every cell's level is its own value's.
        for (i, cell) in p.cells.iter().enumerate() {
            match m.z[i] {
                Some(v) => assert_eq!(cell.level, Ok(level_of(&UTILITY_LEVELS, v.max(0.0)))),
                None => assert_eq!(cell.level, Err(())),
            }
        }
        assert_eq!(p.failed, vec![(0.8, 0.6000000000000001)]);
        assert!(!p.any_below);
    }

    #[test]
    fn isolines_run_along_cell_boundaries() {
        let p = bump_map().prepare().unwrap();
        let drawn: Vec<f64> = p.lines.iter().map(|(l, _)| *l).collect();
        // 50 % is above every value: no boundary.
        assert_eq!(drawn, vec![1.0, 3.0, 5.0]);
        for (_, paths) in &p.lines {
            for path in paths {
                for w in path.windows(2) {
                    // Each segment is axis-parallel and its ends are cell corners.
                    assert!(w[0].0 == w[1].0 || w[0].1 == w[1].1, "{w:?}");
                    for q in w {
                        assert!(p.ex.contains(&q.0) && p.ey.contains(&q.1), "{q:?}");
                    }
                }
            }
        }
        // The 5 % isoline: U ≥ 5 % only near x = 0.95, widening with y — two staircases, one on
        // either side of the ridge, each from the map's bottom to its top.
        let (_, five) = &p.lines[2];
        assert_eq!(five.len(), 2, "{five:?}");
        let (bottom, top) = (p.ey[0], p.ey[p.ey.len() - 1]);
        for path in five {
            let ys: Vec<f64> = path.iter().map(|q| q.1).collect();
            assert!(ys.contains(&bottom) && ys.contains(&top), "{path:?}");
            assert!(path.iter().all(|q| (q.0 - 0.95).abs() < 0.025), "{path:?}");
        }
    }

    #[test]
    fn boundary_chains_segments_and_skips_failed_cells() {
        let ex = [0.0, 1.0, 2.0, 3.0];
        let ey = [0.0, 1.0, 2.0, 3.0];
        // A single high cell in the middle of a 3 × 3 grid: one closed ring of four segments.
        let above = |ix: usize, iy: usize| Some(ix == 1 && iy == 1);
        let paths = boundary(3, 3, &above, &ex, &ey);
        assert_eq!(paths.len(), 1);
        assert_eq!(paths[0].len(), 5);
        assert_eq!(paths[0].first(), paths[0].last());
        // With the cell to its right failed, that side has no boundary: one open chain.
        let above = |ix: usize, iy: usize| {
            if ix == 2 && iy == 1 {
                None
            } else {
                Some(ix == 1 && iy == 1)
            }
        };
        let paths = boundary(3, 3, &above, &ex, &ey);
        assert_eq!(paths.len(), 1);
        assert_eq!(paths[0].len(), 4);
        assert_ne!(paths[0].first(), paths[0].last());
    }

    #[test]
    fn labels_sit_on_their_own_line_clear_of_the_others() {
        // Two long parallel lines 30 px apart and a third crossing them; labels 60 × 20.
        let lines = vec![
            vec![vec![(0, 100), (400, 100)]],
            vec![vec![(0, 130), (400, 130)]],
            vec![vec![(200, 0), (200, 300)]],
        ];
        let sizes = [(60, 20); 3];
        let obstacle = vec![vec![(100, 0), (100, 300)]];
        let placed = place_labels(&lines, &sizes, &obstacle, (0, 0, 400, 300));
        assert_eq!(placed.len(), 3, "{placed:?}");
        for (i, a) in placed.iter().enumerate() {
            // On its own polyline.
            let pl = &lines[a.line][0];
            assert!(pl
                .windows(2)
                .any(|w| segment_meets_rect(w[0], w[1], (a.at.0, a.at.1, a.at.0, a.at.1))));
            // Clear of the other labels, the other lines and the obstacle.
            for b in &placed[i + 1..] {
                assert!(!rects_overlap(a.rect, b.rect), "{a:?} {b:?}");
            }
            for (k, other) in lines.iter().enumerate() {
                if k != a.line {
                    assert!(
                        !segment_meets_rect(other[0][0], other[0][1], a.rect),
                        "{a:?} meets line {k}"
                    );
                }
            }
            assert!(!segment_meets_rect(obstacle[0][0], obstacle[0][1], a.rect));
        }
        // A line shorter than its label gets none.
        assert!(place_labels(
            &[vec![vec![(0, 0), (30, 0)]]],
            &[(60, 20)],
            &[],
            (-100, -100, 100, 100)
        )
        .is_empty());
    }

    #[test]
    fn svg_has_the_ridge_edges_cells_and_bar_labels() {
        let (_keep, dir) = crate::plot::testing::figure_dir();
        let stem = dir.join("test-map");
        let m = bump_map();
        crate::plot::save(&m, &stem).unwrap();
        assert_real_figure(&stem, 12);
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        // The ridge: a polyline in its colour through one point per row.
        let ridge = svg
            .split("<polyline")
            .skip(1)
            .find(|s| {
                s.split("/>")
                    .next()
                    .is_some_and(|t| t.contains("stroke=\"#AA00AA\""))
            })
            .expect("ridge polyline");
        let points = ridge
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(points.split_whitespace().count(), m.y.len(), "{points}");
        // Cells (one rect each, besides the bar's) and every bar label.
        assert!(svg.matches("<rect").count() >= m.x.len() * m.y.len());
        for label in bar_labels(&UTILITY_LEVELS) {
            assert!(
                svg.contains(&format!(">{label}<")) || svg.contains(&format!(">\n{label}\n<")),
                "{label}"
            );
        }
        assert!(svg.contains("failed"));
        assert!(
            svg.contains("U = 5 % edge (located)")
                && svg.contains("peak of U per row (located; fill: its level)")
        );
        // Ridge markers filled in the colour of their value's level (6.5 %: 5–8).
        let fill = PALETTE[5];
        assert!(svg.contains(&format!("fill=\"#{:02X}{:02X}{:02X}\"", fill.0, fill.1, fill.2)));
        // Isoline labels.
        assert!(svg.contains("3 %"));
    }

    #[test]
    fn values_below_the_first_level_get_their_own_colour() {
        let mut m = bump_map();
        m.z[0] = Some(-1e-5);
        let p = m.prepare().unwrap();
        assert!(!p.any_below, "noise is no negative value");
        assert_eq!(p.cells[0].level, Ok(Some(0)));
        m.z[0] = Some(-2.0);
        let p = m.prepare().unwrap();
        assert!(p.any_below);
        assert_eq!(p.cells[0].level, Ok(None));
    }

    #[test]
    fn too_small_grid_is_an_error() {
        let mut m = bump_map();
        m.y = vec![0.0];
        m.z.truncate(m.x.len());
        assert!(matches!(m.prepare(), Err(PlotError::NoData(_))));
        let mut m = bump_map();
        m.z = vec![None; m.z.len()];
        assert!(matches!(m.prepare(), Err(PlotError::NoData(_))));
    }

    #[test]
    fn wraps_words() {
        assert_eq!(wrap("ankle utility U (%)", 14), ["ankle utility", "U (%)"]);
    }
}
