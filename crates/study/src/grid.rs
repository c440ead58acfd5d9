//! Sweep grids: which parameters vary, over which values, and how grid points are numbered.
//!
//! A varied parameter is written `NAME=SPEC[,SPEC…]`, where `NAME` is a gait or model flag name
//! (`apex-height`, `alpha`, …) and each `SPEC` is either `START:STOP:STEP` (inclusive of `STOP`
//! up to a floating tolerance) or a single value. Several specs are merged, so a grid can be
//! refined where it matters: `apex-height=0.6:0.9:0.02,0.9:1.0:0.005,1.0:1.2:0.02`.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Most points one axis may have; a guard against typos such as a step of `1e-9`.
pub const MAX_AXIS_POINTS: usize = 100_000;

/// Most axes a grid may have.
pub const MAX_AXES: usize = 5;

/// Most points a whole grid may have (10⁷), checked from the axes' lengths before anything
/// is allocated for the grid's points.
pub const MAX_GRID_POINTS: usize = 10_000_000;

/// A gait or model parameter that a sweep can vary or fix, named by its command-line flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamName {
    /// Apex height `h`.
    ApexHeight,
    /// Apex horizontal velocity `v`.
    ApexVelocity,
    /// Cost weight `α` between positive work (0) and thermal losses (1).
    Alpha,
    /// Leg damping `c`.
    Damping,
    /// Leg stiffness `k`.
    Stiffness,
    /// Body mass `m`.
    Mass,
    /// Gravity `g`.
    Gravity,
    /// Nominal leg length `l0`.
    LegLength,
    /// Foot length `lf`.
    FootLength,
    /// Thermal loss coefficient of the leg actuator `R_leg`.
    RLeg,
    /// Thermal loss coefficient of the ankle actuator `R_ankle`.
    RAnkle,
}

impl ParamName {
    /// Every parameter, in the order used for CSV columns.
    pub const ALL: [ParamName; 11] = [
        ParamName::ApexHeight,
        ParamName::ApexVelocity,
        ParamName::Alpha,
        ParamName::Damping,
        ParamName::Stiffness,
        ParamName::Mass,
        ParamName::Gravity,
        ParamName::LegLength,
        ParamName::FootLength,
        ParamName::RLeg,
        ParamName::RAnkle,
    ];

    /// The command-line flag name, e.g. `apex-height`.
    pub fn flag(self) -> &'static str {
        match self {
            ParamName::ApexHeight => "apex-height",
            ParamName::ApexVelocity => "apex-velocity",
            ParamName::Alpha => "alpha",
            ParamName::Damping => "damping",
            ParamName::Stiffness => "stiffness",
            ParamName::Mass => "mass",
            ParamName::Gravity => "gravity",
            ParamName::LegLength => "leg-length",
            ParamName::FootLength => "foot-length",
            ParamName::RLeg => "r-leg",
            ParamName::RAnkle => "r-ankle",
        }
    }

    /// The column name used in exported tables, e.g. `apex_height`.
    pub fn column(self) -> &'static str {
        match self {
            ParamName::ApexHeight => "apex_height",
            ParamName::ApexVelocity => "apex_velocity",
            ParamName::Alpha => "alpha",
            ParamName::Damping => "damping",
            ParamName::Stiffness => "stiffness",
            ParamName::Mass => "mass",
            ParamName::Gravity => "gravity",
            ParamName::LegLength => "leg_length",
            ParamName::FootLength => "foot_length",
            ParamName::RLeg => "r_leg",
            ParamName::RAnkle => "r_ankle",
        }
    }

    /// A label for figure axes, e.g. `apex height h`.
    pub fn label(self) -> &'static str {
        match self {
            ParamName::ApexHeight => "apex height h",
            ParamName::ApexVelocity => "apex velocity v",
            ParamName::Alpha => "cost weight α",
            ParamName::Damping => "leg damping c",
            ParamName::Stiffness => "leg stiffness k",
            ParamName::Mass => "mass m",
            ParamName::Gravity => "gravity g",
            ParamName::LegLength => "leg length l0",
            ParamName::FootLength => "foot length lf",
            ParamName::RLeg => "R_leg",
            ParamName::RAnkle => "R_ankle",
        }
    }

    /// The parameter whose flag (or column) name is `name`.
    pub fn from_flag(name: &str) -> Option<ParamName> {
        ParamName::ALL
            .into_iter()
            .find(|p| p.flag() == name || p.column() == name)
    }
}

impl fmt::Display for ParamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.flag())
    }
}

/// Why a `--vary` specification was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// No `=` between the name and the values.
    #[error("`{0}`: expected NAME=START:STOP:STEP")]
    MissingEquals(String),
    /// The name is not a parameter.
    #[error("unknown parameter `{name}`; valid names are: {}", valid_names())]
    UnknownName {
        /// The name given.
        name: String,
    },
    /// A number did not parse or is not finite.
    #[error("{name}: `{text}` is not a finite number")]
    BadNumber {
        /// The parameter.
        name: ParamName,
        /// The offending text.
        text: String,
    },
    /// A segment did not have one or three fields.
    #[error("{name}: `{text}` must be START:STOP:STEP or a single value")]
    BadSegment {
        /// The parameter.
        name: ParamName,
        /// The offending segment.
        text: String,
    },
    /// `STEP` is zero or negative.
    #[error("{name}: step must be positive, got {step}")]
    BadStep {
        /// The parameter.
        name: ParamName,
        /// The step given.
        step: f64,
    },
    /// `STOP` equals `START`: the range is empty.
    #[error("{name}: empty range {start}:{stop} (to fix a parameter, pass --{name} VALUE instead)")]
    EmptyRange {
        /// The parameter.
        name: ParamName,
        /// Start of the range.
        start: f64,
        /// End of the range.
        stop: f64,
    },
    /// `STOP` is below `START`.
    #[error("{name}: reversed range {start}:{stop} (STOP must exceed START)")]
    ReversedRange {
        /// The parameter.
        name: ParamName,
        /// Start of the range.
        start: f64,
        /// End of the range.
        stop: f64,
    },
    /// The axis would have more than [`MAX_AXIS_POINTS`] points.
    #[error("{name}: {count} points is too many (at most {MAX_AXIS_POINTS} per axis)")]
    TooManyPoints {
        /// The parameter.
        name: ParamName,
        /// How many points the spec asked for.
        count: f64,
    },
    /// The grid as a whole would have more than [`MAX_GRID_POINTS`] points.
    #[error("{count} grid points is too many (at most {MAX_GRID_POINTS} in a grid): use coarser steps")]
    TooManyGridPoints {
        /// How many points the axes give together.
        count: f64,
    },
    /// A `--at` names a parameter the grid does not vary, or a value not on its axis.
    #[error("{0}")]
    BadSlice(String),
    /// The same parameter is varied twice.
    #[error("{0} is varied more than once")]
    DuplicateAxis(ParamName),
    /// More than [`MAX_AXES`] axes.
    #[error("at most {MAX_AXES} parameters can vary at once, got {0}")]
    TooManyAxes(usize),
}

fn valid_names() -> String {
    ParamName::ALL
        .iter()
        .map(|p| p.flag())
        .collect::<Vec<_>>()
        .join(", ")
}

/// One varied parameter and its values, strictly increasing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// The parameter.
    pub name: ParamName,
    /// The grid values, strictly increasing.
    pub values: Vec<f64>,
}

impl Axis {
    /// An axis from explicit values (sorted and de-duplicated here).
    pub fn new(name: ParamName, values: impl IntoIterator<Item = f64>) -> Self {
        let mut values: Vec<f64> = values.into_iter().map(tidy).collect();
        values.sort_by(f64::total_cmp);
        values.dedup_by(|a, b| same_value(*a, *b));
        Self { name, values }
    }

    /// A uniform axis `start, start + step, …` up to `stop` inclusive (with a floating
    /// tolerance), validated like a command-line range.
    pub fn range(name: ParamName, start: f64, stop: f64, step: f64) -> Result<Self, GridError> {
        Ok(Self::new(name, range_values(name, start, stop, step)?))
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// `true` if the axis has no values.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// `true` if consecutive values are equally spaced (to a relative 1e-6).
    pub fn is_uniform(&self) -> bool {
        if self.values.len() < 3 {
            return true;
        }
        let h0 = self.values[1] - self.values[0];
        self.values
            .windows(2)
            .all(|w| ((w[1] - w[0]) - h0).abs() <= 1e-6 * h0.abs())
    }

    /// The smallest spacing between consecutive values (`None` for fewer than two values).
    pub fn finest_step(&self) -> Option<f64> {
        self.values.windows(2).map(|w| w[1] - w[0]).min_by(f64::total_cmp)
    }
}

impl FromStr for Axis {
    type Err = GridError;

    /// Parses `NAME=SPEC[,SPEC…]`.
    fn from_str(text: &str) -> Result<Self, GridError> {
        let (name, specs) = text
            .split_once('=')
            .ok_or_else(|| GridError::MissingEquals(text.to_string()))?;
        let name = name.trim();
        let param = ParamName::from_flag(name).ok_or_else(|| GridError::UnknownName {
            name: name.to_string(),
        })?;
        let mut values = Vec::new();
        for segment in specs.split(',') {
            let segment = segment.trim();
            let fields: Vec<&str> = segment.split(':').collect();
            let number = |t: &str| -> Result<f64, GridError> {
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| GridError::BadNumber {
                        name: param,
                        text: t.to_string(),
                    })
            };
            // Counted over all segments, so that many segments cannot add up past the cap.
            let budget = MAX_AXIS_POINTS.saturating_sub(values.len());
            match fields.as_slice() {
                [single] => values.push(number(single)?),
                [start, stop, step] => values.extend(range_values_within(
                    param,
                    number(start)?,
                    number(stop)?,
                    number(step)?,
                    budget,
                )?),
                _ => {
                    return Err(GridError::BadSegment {
                        name: param,
                        text: segment.to_string(),
                    })
                }
            }
        }
        let axis = Axis::new(param, values);
        if axis.len() > MAX_AXIS_POINTS {
            return Err(GridError::TooManyPoints {
                name: param,
                count: axis.len() as f64,
            });
        }
        Ok(axis)
    }
}

impl fmt::Display for Axis {
    /// Writes the axis back as `NAME=v0,v1,…`, which parses to the same axis.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}=", self.name)?;
        for (i, v) in self.values.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{v}")?;
        }
        Ok(())
    }
}

/// Values of `start:stop:step`, with `stop` included when it is within a small fraction of a
/// step of the last point. Values are computed as `start + k·step` (not accumulated) and
/// tidied, so `0.6:1.2:0.01` gives exactly the doubles nearest to 0.6, 0.61, …, 1.2.
fn range_values(name: ParamName, start: f64, stop: f64, step: f64) -> Result<Vec<f64>, GridError> {
    range_values_within(name, start, stop, step, MAX_AXIS_POINTS)
}

/// [`range_values`] refusing, before allocating, more than `budget` values.
fn range_values_within(
    name: ParamName,
    start: f64,
    stop: f64,
    step: f64,
    budget: usize,
) -> Result<Vec<f64>, GridError> {
    if step.is_nan() || step <= 0.0 {
        return Err(GridError::BadStep { name, step });
    }
    if stop == start {
        return Err(GridError::EmptyRange { name, start, stop });
    }
    if stop < start {
        return Err(GridError::ReversedRange { name, start, stop });
    }
    let count = ((stop - start) / step + 1e-9).floor();
    if count.is_nan() || count >= budget as f64 {
        return Err(GridError::TooManyPoints {
            name,
            count: count + 1.0,
        });
    }
    let n = count as usize;
    let mut values: Vec<f64> = (0..=n).map(|k| tidy(start + k as f64 * step)).collect();
    if let Some(last) = values.last_mut() {
        if (*last - stop).abs() <= 1e-9 * step {
            *last = stop;
        }
    }
    Ok(values)
}

/// Rounds to 12 significant digits, so that grid values print as the decimals the user typed.
fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { 0.0 } else { v };
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

fn same_value(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-10 * a.abs().max(b.abs()).max(1e-300)
}

/// One point of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoint {
    /// Stable index: row-major over the axes, the first axis slowest.
    pub index: usize,
    /// Index along each axis.
    pub coords: Vec<usize>,
    /// Value of each varied parameter, in axis order.
    pub values: Vec<(ParamName, f64)>,
}

/// A grid of zero to [`MAX_AXES`] varied parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// The varied parameters, in the order given.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// A grid over `axes` (at most [`MAX_AXES`], no parameter twice, none empty).
    pub fn new(axes: Vec<Axis>) -> Result<Self, GridError> {
        if axes.len() > MAX_AXES {
            return Err(GridError::TooManyAxes(axes.len()));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.name == a.name) {
                return Err(GridError::DuplicateAxis(a.name));
            }
        }
        let count: f64 = axes.iter().map(|a| a.len() as f64).product();
        if count > MAX_GRID_POINTS as f64 {
            return Err(GridError::TooManyGridPoints { count });
        }
        Ok(Self { axes })
    }

    /// Number of grid points (1 for a grid with no axes).
    pub fn len(&self) -> usize {
        // Saturating: a grid read back from a file has not been through `Grid::new`.
        self.axes.iter().map(Axis::len).fold(1, usize::saturating_mul)
    }

    /// `true` if some axis has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `true` if `name` is one of the varied parameters.
    pub fn varies(&self, name: ParamName) -> bool {
        self.axes.iter().any(|a| a.name == name)
    }

    /// Per-axis coordinates of the point with stable index `index`.
    pub fn coords(&self, index: usize) -> Vec<usize> {
        let mut coords = vec![0; self.axes.len()];
        let mut rest = index;
        for (k, axis) in self.axes.iter().enumerate().rev() {
            coords[k] = rest % axis.len().max(1);
            rest /= axis.len().max(1);
        }
        coords
    }

    /// Stable index of the point at `coords`.
    pub fn index_of(&self, coords: &[usize]) -> usize {
        coords
            .iter()
            .zip(&self.axes)
            .fold(0, |acc, (&c, a)| acc * a.len() + c)
    }

    /// The point with stable index `index` (`None` past the end).
    pub fn point(&self, index: usize) -> Option<GridPoint> {
        if index >= self.len() {
            return None;
        }
        let coords = self.coords(index);
        let values = coords
            .iter()
            .zip(&self.axes)
            .map(|(&c, a)| (a.name, a.values[c]))
            .collect();
        Some(GridPoint {
            index,
            coords,
            values,
        })
    }

    /// All points in index order.
    pub fn points(&self) -> impl Iterator<Item = GridPoint> + '_ {
        (0..self.len()).filter_map(|i| self.point(i))
    }

    /// Other points ordered from nearest to farthest: by Manhattan distance in grid steps, then
    /// by axis (the first axis first), then the lower neighbour before the upper one. The order
    /// depends only on the grid, which keeps warm starts deterministic.
    pub fn neighbours_by_distance(&self, index: usize) -> Vec<usize> {
        let here = self.coords(index);
        let mut others: Vec<(usize, Vec<u8>, usize)> = (0..self.len())
            .filter(|&j| j != index)
            .map(|j| {
                let there = self.coords(j);
                let dist = here
                    .iter()
                    .zip(&there)
                    .map(|(a, b)| a.abs_diff(*b))
                    .sum::<usize>();
                // Per axis: 0 below, 1 above, 2 level; compared lexicographically, so a move
                // along the first axis comes first and the lower neighbour before the upper.
                let key = here
                    .iter()
                    .zip(&there)
                    .map(|(a, b)| 2 - 2 * u8::from(a != b) + u8::from(b > a))
                    .collect();
                (dist, key, j)
            })
            .collect();
        others.sort_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        others.into_iter().map(|(_, _, j)| j).collect()
    }
}

/// One fixed value of a slice, `NAME=VALUE` (`--at alpha=0.5`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct At {
    /// The parameter fixed.
    pub name: ParamName,
    /// Its value, which must be a value of that axis.
    pub value: f64,
}

impl FromStr for At {
    type Err = GridError;

    fn from_str(text: &str) -> Result<Self, GridError> {
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| GridError::MissingEquals(text.to_string()))?;
        let name = ParamName::from_flag(name.trim()).ok_or_else(|| GridError::UnknownName {
            name: name.trim().to_string(),
        })?;
        let value = value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| GridError::BadNumber {
                name,
                text: value.to_string(),
            })?;
        Ok(At { name, value })
    }
}

/// A slice of a grid: some axes fixed at one of their values, the others kept in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// The grid of the axes kept.
    pub grid: Grid,
    /// The fixed axes and their values, in the full grid's axis order.
    pub fixed: Vec<(ParamName, f64)>,
    /// The full grid's index of each point of [`Slice::grid`], in the slice's index order.
    pub indices: Vec<usize>,
}

impl Grid {
    /// The slice of this grid with the axes named in `at` fixed (each at a value of its axis,
    /// to the grid's tolerance); every other axis is kept.
    pub fn slice(&self, at: &[At]) -> Result<Slice, GridError> {
        let mut pos: Vec<Option<usize>> = vec![None; self.axes.len()];
        for a in at {
            let Some(k) = self.axes.iter().position(|x| x.name == a.name) else {
                return Err(GridError::BadSlice(format!(
                    "--at {}: the sweep does not vary {} (it varies {})",
                    a.name,
                    a.name,
                    self.axes
                        .iter()
                        .map(|x| x.name.flag())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            };
            if pos[k].is_some() {
                return Err(GridError::BadSlice(format!("--at {} is given twice", a.name)));
            }
            let axis = &self.axes[k];
            let Some(i) = axis.values.iter().position(|v| same_value(*v, a.value)) else {
                return Err(GridError::BadSlice(format!(
                    "--at {}={}: not a grid value of {} (its values: {})",
                    a.name,
                    a.value,
                    a.name,
                    axis.values
                        .iter()
                        .map(|v| v.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            };
            pos[k] = Some(i);
        }
        let kept: Vec<usize> = (0..self.axes.len()).filter(|&k| pos[k].is_none()).collect();
        let grid = Grid {
            axes: kept.iter().map(|&k| self.axes[k].clone()).collect(),
        };
        let fixed = (0..self.axes.len())
            .filter_map(|k| pos[k].map(|i| (self.axes[k].name, self.axes[k].values[i])))
            .collect();
        let mut indices = Vec::with_capacity(grid.len());
        let mut coords: Vec<usize> = pos.iter().map(|p| p.unwrap_or(0)).collect();
        for j in 0..grid.len() {
            for (c, &k) in grid.coords(j).into_iter().zip(&kept) {
                coords[k] = c;
            }
            indices.push(self.index_of(&coords));
        }
        Ok(Slice { grid, fixed, indices })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, ..ProptestConfig::default() })]

        /// Any text after a name: an axis within the caps, strictly increasing, without −0,
        /// that prints back to itself; or an error. Never a panic, never a huge allocation.
        #[test]
        fn any_spec_is_a_valid_axis_or_an_error(
            name in prop::sample::select(ParamName::ALL.map(ParamName::flag).to_vec()),
            spec in prop_oneof![
                "\\PC{0,16}",
                "-?[0-9]{1,2}(\\.[0-9]{1,3})?:-?[0-9]{1,2}(\\.[0-9]{1,3})?:[0-9]?\\.?[0-9]{0,6}(e-?[0-9]{1,3})?",
                "(-?[0-9]\\.?[0-9]{0,3},){0,4}-?[0-9]{0,2}",
            ],
        ) {
            if let Ok(axis) = format!("{name}={spec}").parse::<Axis>() {
                prop_assert!(axis.len() <= MAX_AXIS_POINTS);
                prop_assert!(axis.values.windows(2).all(|w| w[0] < w[1]));
                prop_assert!(axis.values.iter().all(|v| v.is_finite() && (*v != 0.0 || v.is_sign_positive())));
                let again: Axis = axis.to_string().parse().map_err(|e: GridError| TestCaseError::fail(e.to_string()))?;
                prop_assert_eq!(again, axis);
            }
        }

        /// Two axes: a grid of at most the cap, or the total-size error.
        #[test]
        fn grids_are_capped(n in 1usize..=100_000, m in 1usize..=1000) {
            // Built directly: `Axis::new` tidies every value, which is slow for 10⁵ of them.
            let a = Axis { name: ParamName::Alpha, values: (0..m).map(|i| i as f64).collect() };
            let b = Axis { name: ParamName::ApexHeight, values: (0..n).map(|i| 1.0 + i as f64).collect() };
            match Grid::new(vec![b, a]) {
                Ok(g) => prop_assert!(g.len() == n * m && g.len() <= MAX_GRID_POINTS),
                Err(e) => {
                    prop_assert!(n * m > MAX_GRID_POINTS);
                    prop_assert!(matches!(e, GridError::TooManyGridPoints { .. }), "{}", e);
                }
            }
        }
    }

    #[test]
    fn slices_fix_axes_at_grid_values_only() {
        let g = Grid::new(vec![
            "apex-height=1:3:1".parse().unwrap(),
            "alpha=0:1:0.5".parse().unwrap(),
            "damping=0.1,0.2".parse().unwrap(),
        ])
        .unwrap();
        let s = g.slice(&["alpha=0.5".parse().unwrap()]).unwrap();
        assert_eq!(s.grid.axes.len(), 2);
        assert_eq!(s.fixed, vec![(ParamName::Alpha, 0.5)]);
        assert_eq!(s.indices.len(), 6);
        for (j, &i) in s.indices.iter().enumerate() {
            let (sub, full) = (s.grid.point(j).unwrap(), g.point(i).unwrap());
            assert_eq!(full.values[1], (ParamName::Alpha, 0.5));
            assert_eq!(vec![full.values[0], full.values[2]], sub.values);
        }
        let line = g
            .slice(&["alpha=1".parse().unwrap(), "damping=0.2".parse().unwrap()])
            .unwrap();
        assert_eq!(line.indices, vec![5, 11, 17]);
        assert_eq!(g.slice(&[]).unwrap().indices, (0..18).collect::<Vec<_>>());
        let err = |at: &str| g.slice(&[at.parse().unwrap()]).unwrap_err().to_string();
        assert!(
            err("alpha=0.4").contains("not a grid value"),
            "{}",
            err("alpha=0.4")
        );
        assert!(err("mass=1").contains("does not vary"));
        assert!(g
            .slice(&["alpha=0".parse().unwrap(), "alpha=0".parse().unwrap()])
            .is_err());
        assert!("alpha".parse::<At>().is_err() && "alpha=x".parse::<At>().is_err());
    }

    #[test]
    fn parses_inclusive_range_with_clean_values() {
        let a: Axis = "apex-height=0.6:1.2:0.01".parse().unwrap();
        assert_eq!(a.name, ParamName::ApexHeight);
        assert_eq!(a.len(), 61);
        assert_eq!(a.values[0], 0.6);
        assert_eq!(a.values[35], 0.95);
        assert_eq!(*a.values.last().unwrap(), 1.2);
        assert!(a.is_uniform());
    }

    #[test]
    fn stop_not_on_grid_is_not_included() {
        let a: Axis = "alpha=0:1:0.3".parse().unwrap();
        assert_eq!(a.values, vec![0.0, 0.3, 0.6, 0.9]);
    }

    #[test]
    fn segments_merge_into_a_refined_axis() {
        let a: Axis = "apex-height=0.6:0.9:0.1,0.9:1.0:0.05,1.0:1.2:0.1, 0.97"
            .parse()
            .unwrap();
        assert_eq!(a.values, vec![0.6, 0.7, 0.8, 0.9, 0.95, 0.97, 1.0, 1.1, 1.2]);
        assert!(!a.is_uniform());
        assert_eq!(a.finest_step().map(|s| (s * 100.0).round()), Some(2.0));
        // Display gives a spec that parses back to the same axis.
        let b: Axis = a.to_string().parse().unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn every_flag_name_parses_and_columns_are_snake_case() {
        for p in ParamName::ALL {
            let a: Axis = format!("{}=1:2:0.5", p.flag()).parse().unwrap();
            assert_eq!(a.name, p);
            assert_eq!(p.column(), p.flag().replace('-', "_"));
        }
    }

    #[test]
    fn bad_specs_are_clear_errors() {
        let err = |s: &str| s.parse::<Axis>().unwrap_err();
        assert!(matches!(err("height=0:1:0.1"), GridError::UnknownName { .. }));
        assert!(err("height=0:1:0.1").to_string().contains("apex-height"));
        assert!(matches!(err("alpha"), GridError::MissingEquals(_)));
        assert!(matches!(err("alpha=0:1:0"), GridError::BadStep { .. }));
        assert!(matches!(err("alpha=0:1:-0.1"), GridError::BadStep { .. }));
        assert!(matches!(err("alpha=1:0:0.1"), GridError::ReversedRange { .. }));
        assert!(matches!(err("alpha=0.5:0.5:0.1"), GridError::EmptyRange { .. }));
        assert!(matches!(err("alpha=0:x:0.1"), GridError::BadNumber { .. }));
        assert!(matches!(err("alpha=0:nan:0.1"), GridError::BadNumber { .. }));
        assert!(matches!(err("alpha=0:1"), GridError::BadSegment { .. }));
        assert!(matches!(err("alpha="), GridError::BadNumber { .. }));
        assert!(matches!(err("alpha=0:1:1e-9"), GridError::TooManyPoints { .. }));
        // Segments count together: two of 60 000 points exceed the axis cap.
        assert!(matches!(
            err("alpha=0:0.6:0.00001,0.7:1.3:0.00001"),
            GridError::TooManyPoints { .. }
        ));
    }

    #[test]
    fn grid_total_is_capped_before_allocating() {
        let h: Axis = "apex-height=0.6:1.2:0.00001".parse().unwrap();
        let a: Axis = "alpha=0:1:0.0000100001".parse().unwrap();
        assert!(h.len() * a.len() > MAX_GRID_POINTS, "{} x {}", h.len(), a.len());
        let e = Grid::new(vec![h, a]).unwrap_err();
        assert!(matches!(e, GridError::TooManyGridPoints { .. }), "{e}");
        assert!(e.to_string().contains("10000000"), "{e}");
        // Exactly at the cap is allowed: 10⁵ × 100.
        let x: Axis = Axis::new(ParamName::Alpha, (0..100).map(|i| i as f64 / 100.0));
        let big = Axis::new(ParamName::ApexHeight, (0..100_000).map(|i| 1.0 + i as f64 * 1e-5));
        assert_eq!(Grid::new(vec![big, x]).unwrap().len(), MAX_GRID_POINTS);
    }

    #[test]
    fn negative_zero_is_zero_in_grid_values() {
        let a: Axis = "damping=-0,0.5".parse().unwrap();
        assert_eq!(a.values.len(), 2);
        assert!(a.values[0].is_sign_positive(), "{:?}", a.values);
        let b: Axis = "damping=-0:1:0.5".parse().unwrap();
        assert!(b.values[0].is_sign_positive());
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&Axis::new(ParamName::Damping, [0.0, 0.5])).unwrap()
        );
    }

    #[test]
    fn grid_rejects_duplicates_and_six_axes() {
        let a: Axis = "alpha=0:1:0.5".parse().unwrap();
        assert!(matches!(
            Grid::new(vec![a.clone(), a.clone()]),
            Err(GridError::DuplicateAxis(_))
        ));
        let axes: Vec<Axis> = ParamName::ALL[..6]
            .iter()
            .map(|p| Axis::new(*p, [1.0, 2.0]))
            .collect();
        assert_eq!(Grid::new(axes[..5].to_vec()).unwrap().len(), 32);
        assert!(matches!(Grid::new(axes), Err(GridError::TooManyAxes(6))));
    }

    #[test]
    fn five_axes_index_and_neighbour_on_every_axis() {
        let axes: Vec<Axis> = ParamName::ALL[..5]
            .iter()
            .enumerate()
            .map(|(k, p)| Axis::new(*p, (0..k + 2).map(|i| 1.0 + i as f64)))
            .collect();
        let g = Grid::new(axes).unwrap();
        assert_eq!(g.len(), 2 * 3 * 4 * 5 * 6);
        for p in g.points() {
            assert_eq!(g.index_of(&p.coords), p.index);
        }
        let c = g.index_of(&[1, 1, 1, 1, 1]);
        let near: Vec<Vec<usize>> = g.neighbours_by_distance(c)[..9]
            .iter()
            .map(|&j| g.coords(j))
            .collect();
        assert_eq!(near[0], vec![0, 1, 1, 1, 1]);
        assert_eq!(near[8], vec![1, 1, 1, 1, 2]);
    }

    #[test]
    fn indices_are_row_major_and_invertible() {
        let h: Axis = "apex-height=0.9:1:0.05".parse().unwrap();
        let a: Axis = "alpha=0:1:0.5".parse().unwrap();
        let g = Grid::new(vec![h, a]).unwrap();
        assert_eq!(g.len(), 9);
        for p in g.points() {
            assert_eq!(g.index_of(&p.coords), p.index);
        }
        let p = g.point(5).unwrap();
        assert_eq!(p.coords, vec![1, 2]);
        assert_eq!(
            p.values,
            vec![(ParamName::ApexHeight, 0.95), (ParamName::Alpha, 1.0)]
        );
        assert!(g.point(9).is_none());
        let empty = Grid::new(vec![]).unwrap();
        assert_eq!(empty.len(), 1);
        assert_eq!(empty.point(0).unwrap().values, vec![]);
    }

    #[test]
    fn neighbours_nearest_first_in_a_fixed_order() {
        let h: Axis = "apex-height=1:5:1".parse().unwrap();
        let a: Axis = "alpha=0:1:0.5".parse().unwrap();
        let g = Grid::new(vec![h, a]).unwrap();
        let centre = g.index_of(&[2, 1]);
        let n = g.neighbours_by_distance(centre);
        assert_eq!(n.len(), g.len() - 1);
        let first: Vec<Vec<usize>> = n[..4].iter().map(|&j| g.coords(j)).collect();
        assert_eq!(first, vec![vec![1, 1], vec![3, 1], vec![2, 0], vec![2, 2]]);
        let one_d = Grid::new(vec!["alpha=0:1:0.25".parse().unwrap()]).unwrap();
        assert_eq!(one_d.neighbours_by_distance(0), vec![1, 2, 3, 4]);
        assert_eq!(one_d.neighbours_by_distance(2), vec![1, 3, 0, 4]);
    }
}
