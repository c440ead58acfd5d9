//! Numbers the reproduction report states: peaks, bands above a level, trends, what a line
//! along apex height shows (its located peak, stretches, family changes), and why the peak
//! utility changes from one line to the next.

use gait::{Family, Model};

/// Utility below `-NEGATIVE_TOLERANCE` percent counts as negative (beyond solver tolerance).
pub const NEGATIVE_TOLERANCE: f64 = 1e-3;

/// The largest present value and where it is.
pub fn peak(x: &[f64], u: &[Option<f64>]) -> Option<(f64, f64)> {
    x.iter()
        .zip(u)
        .filter_map(|(x, u)| u.filter(|v| v.is_finite()).map(|u| (*x, u)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// Intervals of `x` where the curve through the present points is above `level`, with the
/// crossings interpolated linearly; missing points are skipped over.
pub fn intervals_above(x: &[f64], u: &[Option<f64>], level: f64) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(u)
        .filter_map(|(x, u)| u.filter(|v| v.is_finite()).map(|u| (*x, u)))
        .collect();
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (i, &(xi, ui)) in pts.iter().enumerate() {
        let above = ui > level;
        if i == 0 {
            if above {
                start = Some(xi);
            }
            continue;
        }
        let (xp, up) = pts[i - 1];
        let cross = || xp + (level - up) / (ui - up) * (xi - xp);
        match (start, above) {
            (None, true) => start = Some(cross()),
            (Some(s), false) => {
                out.push((s, cross()));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&(xl, _))) = (start, pts.last()) {
        out.push((s, xl));
    }
    out
}

/// Total length of intervals.
pub fn total_width(intervals: &[(f64, f64)]) -> f64 {
    // A fold from +0.0: an empty float sum is −0.0.
    intervals.iter().fold(0.0, |acc, (a, b)| acc + (b - a))
}

/// The largest present value at points outside every interval (and where it is).
pub fn max_outside(x: &[f64], u: &[Option<f64>], intervals: &[(f64, f64)]) -> Option<(f64, f64)> {
    x.iter()
        .zip(u)
        .filter(|(x, _)| !intervals.iter().any(|(a, b)| **x >= *a && **x <= *b))
        .filter_map(|(x, u)| u.filter(|v| v.is_finite()).map(|u| (*x, u)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// Ranks with ties averaged (1-based).
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of two equally long series (`None` for fewer than three pairs or
/// a constant series).
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.len() != b.len() || a.len() < 3 {
        return None;
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let mean = (a.len() as f64 + 1.0) / 2.0;
    let (mut num, mut da, mut db) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        num += (x - mean) * (y - mean);
        da += (x - mean).powi(2);
        db += (y - mean).powi(2);
    }
    (da > 0.0 && db > 0.0).then(|| num / (da * db).sqrt())
}

/// A monotone tendency of one series against another.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trend {
    /// Rank correlation ≥ 0.5.
    Increasing,
    /// Rank correlation ≤ −0.5.
    Decreasing,
    /// Neither (or too few points).
    Unclear,
}

impl Trend {
    /// The trend of `b` against `a`.
    pub fn of(a: &[f64], b: &[f64]) -> (Trend, Option<f64>) {
        let rho = spearman(a, b);
        let t = match rho {
            Some(r) if r >= 0.5 => Trend::Increasing,
            Some(r) if r <= -0.5 => Trend::Decreasing,
            _ => Trend::Unclear,
        };
        (t, rho)
    }

    /// `increases`, `decreases` or `shows no clear trend`.
    pub fn words(self) -> &'static str {
        match self {
            Trend::Increasing => "increases",
            Trend::Decreasing => "decreases",
            Trend::Unclear => "shows no clear trend",
        }
    }
}

/// One evaluated point of a line along apex height: its utility and each model's best family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinePoint {
    /// Apex height.
    pub h: f64,
    /// Ankle utility, percent (`None` unless both models converged).
    pub u: Option<f64>,
    /// The family of the ASLIP's best optimum.
    pub aslip: Option<Family>,
    /// The family of the AASLIP's best optimum.
    pub aaslip: Option<Family>,
    /// The ASLIP's best CoT.
    pub cot_aslip: Option<f64>,
    /// The AASLIP's best CoT.
    pub cot_aaslip: Option<f64>,
}

impl LinePoint {
    /// The family of `model`'s best optimum.
    pub fn family(&self, model: Model) -> Option<Family> {
        match model {
            Model::Aslip => self.aslip,
            Model::Aaslip => self.aaslip,
        }
    }
}

/// A located change of one model's best family along a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FamilyStep {
    /// The model.
    pub model: Model,
    /// The bracket (at most the refinement's tolerance wide where located).
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// The family below the change.
    pub below: Family,
    /// The family above it.
    pub above: Family,
    /// `U` at `lo`.
    pub u_lo: Option<f64>,
    /// `U` at `hi`.
    pub u_hi: Option<f64>,
}

impl FamilyStep {
    /// The middle of the bracket.
    pub fn h(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
}

/// A located jump of `U` that is no family change (another local optimum of the same family).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SameFamilyJump {
    /// The model whose CoT jumps.
    pub model: Model,
    /// The bracket.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// `U` at `lo`.
    pub u_lo: f64,
    /// `U` at `hi`.
    pub u_hi: f64,
}

/// What is known of one line along apex height: every evaluated point (grid and refined), the
/// peak, and the located family changes and jumps. Built from a refinement, or from the grid
/// alone (then nothing is located and the values are the samples').
#[derive(Debug, Clone, PartialEq)]
pub struct LineFacts {
    /// The line's value of the map's second parameter (0 for a 1-D sweep).
    pub value: f64,
    /// The evaluated points, by increasing apex height.
    pub points: Vec<LinePoint>,
    /// The peak `(h, U)`: located by the refinement, else the largest sample.
    pub peak: Option<(f64, f64)>,
    /// Each model's family at the peak `(ASLIP, AASLIP)`.
    pub peak_families: (Option<Family>, Option<Family>),
    /// Located family changes, by apex height.
    pub changes: Vec<FamilyStep>,
    /// Located jumps within one family.
    pub jumps: Vec<SameFamilyJump>,
    /// Whether the values were located (refined) or only sampled.
    pub located: bool,
    /// Stretches above a level as the refinement located them, `(level, stretches)`; a level
    /// not listed is computed from the points ([`LineFacts::above`]).
    pub above_levels: Vec<(f64, Vec<(f64, f64)>)>,
}

/// Stretches of apex height where `inside` holds, from the states at consecutive points (sorted
/// by `h`): a stretch starts and ends half-way between two points of differing state (the
/// middle of a located bracket), or at a line's end. Points with no state (`None`) are skipped.
pub fn stretches(points: &[(f64, Option<bool>)]) -> Vec<(f64, f64)> {
    let known: Vec<(f64, bool)> = points.iter().filter_map(|(h, s)| s.map(|s| (*h, s))).collect();
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (i, &(h, inside)) in known.iter().enumerate() {
        let boundary = || 0.5 * (known[i - 1].0 + h);
        match (start, inside) {
            (None, true) => start = Some(if i == 0 { h } else { boundary() }),
            (Some(s), false) => {
                out.push((s, boundary()));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&(last, _))) = (start, known.last()) {
        out.push((s, last));
    }
    out
}

impl LineFacts {
    /// The stretches where `U > level`: the refinement's where it located them, else from the
    /// points.
    pub fn above(&self, level: f64) -> Vec<(f64, f64)> {
        if let Some((_, located)) = self.above_levels.iter().find(|(l, _)| *l == level) {
            return located.clone();
        }
        let s: Vec<(f64, Option<bool>)> = self
            .points
            .iter()
            .map(|p| (p.h, p.u.map(|u| u > level)))
            .collect();
        stretches(&s)
    }

    /// Total width of the stretches where `U > level`.
    pub fn width_above(&self, level: f64) -> f64 {
        total_width(&self.above(level))
    }

    /// The largest `U` at evaluated points outside `intervals`, and where.
    pub fn max_outside(&self, intervals: &[(f64, f64)]) -> Option<(f64, f64)> {
        let x: Vec<f64> = self.points.iter().map(|p| p.h).collect();
        let u: Vec<Option<f64>> = self.points.iter().map(|p| p.u).collect();
        max_outside(&x, &u, intervals)
    }

    /// The largest `U` at evaluated points farther than `distance` from the peak.
    pub fn max_farther_than(&self, distance: f64) -> Option<(f64, f64)> {
        let (ph, _) = self.peak?;
        self.points
            .iter()
            .filter(|p| (p.h - ph).abs() > distance)
            .filter_map(|p| Some((p.h, p.u?)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The stretches where the AASLIP's best gait is grounded while the ASLIP's is aerial.
    pub fn grounded_ankle_only(&self) -> Vec<(f64, f64)> {
        self.where_families(Family::Aerial, Family::Grounded)
    }

    /// The stretches where the ASLIP's best gait is of the coarse family ([`Family::coarse`]:
    /// grounded, or with a flight phase) of `aslip` and the AASLIP's of that of `aaslip`.
    pub fn where_families(&self, aslip: Family, aaslip: Family) -> Vec<(f64, f64)> {
        let s: Vec<(f64, Option<bool>)> = self
            .points
            .iter()
            .map(|p| {
                let state = match (p.aslip, p.aaslip) {
                    (Some(a), Some(b)) => Some(a.coarse() == aslip.coarse() && b.coarse() == aaslip.coarse()),
                    _ => None,
                };
                (p.h, state)
            })
            .collect();
        stretches(&s)
    }

    /// The family change or same-family jump at the peak, if the peak lies on its bracket
    /// (within `tolerance`): a peak at a jump is the high side of a discontinuity.
    pub fn change_at_peak(&self, tolerance: f64) -> Option<PeakCause> {
        let (ph, _) = self.peak?;
        let near = |lo: f64, hi: f64| ph >= lo - tolerance && ph <= hi + tolerance;
        if let Some(c) = self.changes.iter().find(|c| near(c.lo, c.hi)) {
            return Some(PeakCause::Family(*c));
        }
        self.jumps
            .iter()
            .find(|j| near(j.lo, j.hi))
            .map(|j| PeakCause::Jump(*j))
    }
}

/// Why a line's peak sits where it does, when it sits at a discontinuity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PeakCause {
    /// On a located change of a model's best family.
    Family(FamilyStep),
    /// On a located jump within one family.
    Jump(SameFamilyJump),
}

/// `dU/dp` (percentage points per unit of `p`) of `U = 100 (1 − B/A)` from the CoTs `a`
/// (ASLIP), `b` (AASLIP) and their derivatives `da`, `db`: `100 (B/A) (dA/A − dB/B)`.
pub fn utility_derivative(a: f64, da: f64, b: f64, db: f64) -> f64 {
    100.0 * (b / a) * (da / a - db / b)
}

/// How a change of the peak utility from one line to the next is explained.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakStep {
    /// The two lines' values of the second parameter.
    pub from: f64,
    /// See `from`.
    pub to: f64,
    /// The change of peak `U`, percentage points.
    pub change: f64,
    /// The located family change that explains it, in words (`None`: unexplained).
    pub explanation: Option<String>,
    /// For an unexplained step: a located jump within one family at either line's peak.
    pub note: Option<String>,
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Aslip => "ASLIP",
        Model::Aaslip => "AASLIP",
    }
}

fn u_text(u: Option<f64>) -> String {
    u.map_or("n/a".into(), |u| format!("{u:.2} %"))
}

/// Widest bracket that counts as located: the refinement's tolerance (with round-off).
pub const LOCATED: f64 = 1.0001e-4;

/// A family change in words: located (bracket at most [`LOCATED`] wide), `the ASLIP's best
/// family changes from aerial to grounded at h = 0.9653 (U 2.10 % below, 10.62 % above)`;
/// otherwise `… between h = 0.9600 and 0.9700 (not located; U …)`.
pub fn describe_change(c: &FamilyStep) -> String {
    let at = if c.hi - c.lo <= LOCATED {
        format!("at h = {:.4} (U", c.h())
    } else {
        format!("between h = {:.4} and {:.4} (not located; U", c.lo, c.hi)
    };
    format!(
        "the {}'s best family changes from {} to {} {at} {} below, {} above)",
        model_name(c.model),
        c.below,
        c.above,
        u_text(c.u_lo),
        u_text(c.u_hi)
    )
}

/// Every change of the peak utility by more than `threshold` points between consecutive lines,
/// each explained by a located family change where one accounts for it: the peak of either
/// line sits on a family change of that line (within `tolerance`), or a model's family at the
/// peak differs between the two lines (the nearest located change of that model on either line
/// is named). Otherwise it is unexplained (a located jump within one family is named, but
/// explains no family change).
pub fn explain_peak_steps(lines: &[LineFacts], name: &str, threshold: f64, tolerance: f64) -> Vec<PeakStep> {
    let mut out = Vec::new();
    for w in lines.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (Some((ha, ua)), Some((hb, ub))) = (a.peak, b.peak) else {
            continue;
        };
        let change = ub - ua;
        if change.abs() <= threshold {
            continue;
        }
        let mut why: Vec<String> = Vec::new();
        for line in [a, b] {
            if let Some(PeakCause::Family(c)) = line.change_at_peak(tolerance) {
                why.push(format!(
                    "along {name} = {}, the peak sits where {}",
                    line.value,
                    describe_change(&c)
                ));
            }
        }
        if why.is_empty() {
            for model in [Model::Aslip, Model::Aaslip] {
                let fam = |l: &LineFacts| match model {
                    Model::Aslip => l.peak_families.0,
                    Model::Aaslip => l.peak_families.1,
                };
                let (Some(fa), Some(fb)) = (fam(a), fam(b)) else {
                    continue;
                };
                if fa == fb {
                    continue;
                }
                // The change of this model nearest to either peak.
                let nearest = [(a, ha), (b, hb)]
                    .into_iter()
                    .flat_map(|(l, h)| {
                        l.changes
                            .iter()
                            .filter(|c| c.model == model)
                            .map(move |c| (l, c, (c.h() - h).abs()))
                    })
                    .min_by(|x, y| x.2.total_cmp(&y.2));
                let mut text = format!(
                    "the {}'s family at the peak is {fa} along {name} = {} and {fb} along {name} = {}",
                    model_name(model),
                    a.value,
                    b.value
                );
                if let Some((l, c, _)) = nearest {
                    text.push_str(&format!("; along {name} = {}, {}", l.value, describe_change(c)));
                }
                why.push(text);
            }
        }
        out.push(PeakStep {
            from: a.value,
            to: b.value,
            change,
            explanation: (!why.is_empty()).then(|| why.join("; ")),
            note: if why.is_empty() {
                explanation_note(a, b, name, tolerance).or_else(|| {
                    // Same families at both peaks, neither on a change: a continuous change.
                    (a.peak_families == b.peak_families && a.peak_families.0.is_some() && a.peak_families.1.is_some())
                        .then(|| {
                            format!(
                                "both peaks have the same families (ASLIP {}, AASLIP {}) and neither sits on a family \
                                 change: the peak changes continuously with {name}",
                                a.peak_families.0.map_or("?", Family::as_str),
                                a.peak_families.1.map_or("?", Family::as_str)
                            )
                        })
                })
            } else {
                None
            },
        });
    }
    out
}

impl PeakStep {
    /// The step as one line of the report: `alpha 0.8 → 0.9: +15.20 points: <explanation>.`, or
    /// flagged `**unexplained**` (with the note, if any).
    pub fn sentence(&self, name: &str) -> String {
        let head = format!("{name} {} → {}: {:+.2} points", self.from, self.to, self.change);
        match (&self.explanation, &self.note) {
            (Some(e), _) => format!("{head}: {e}."),
            (None, Some(n)) => format!("{head}: **unexplained** by a family change; {n}."),
            (None, None) => format!("{head}: **unexplained**."),
        }
    }
}

/// A same-family jump at either line's peak, in words (for an unexplained step).
fn explanation_note(a: &LineFacts, b: &LineFacts, name: &str, tolerance: f64) -> Option<String> {
    [a, b].into_iter().find_map(|l| match l.change_at_peak(tolerance) {
        Some(PeakCause::Jump(j)) => Some(format!(
            "along {name} = {}, the peak sits on a jump of U within the {}'s family at h = {:.4} (U {:.2} % → {:.2} %)",
            l.value,
            model_name(j.model),
            0.5 * (j.lo + j.hi),
            j.u_lo,
            j.u_hi
        )),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_and_band_of_a_bump() {
        let x: Vec<f64> = (0..11).map(|i| 0.9 + 0.01 * i as f64).collect();
        let u: Vec<Option<f64>> = x
            .iter()
            .map(|h| Some(10.0 - 1000.0 * (h - 0.95f64).abs()))
            .collect();
        let (px, pu) = peak(&x, &u).unwrap();
        assert!((px - 0.95).abs() < 1e-12 && (pu - 10.0).abs() < 1e-9);
        let band = intervals_above(&x, &u, 5.0);
        assert_eq!(band.len(), 1);
        assert!(
            (band[0].0 - 0.945).abs() < 1e-9 && (band[0].1 - 0.955).abs() < 1e-9,
            "{band:?}"
        );
        assert!((total_width(&band) - 0.01).abs() < 1e-9);
        let (ox, ou) = max_outside(&x, &u, &band).unwrap();
        assert!((ou - 0.0).abs() < 1e-9 && ((ox - 0.94).abs() < 1e-9 || (ox - 0.96).abs() < 1e-9));
    }

    #[test]
    fn bands_touching_the_ends_and_gaps() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let u = [Some(6.0), Some(4.0), None, Some(6.0), Some(6.0)];
        assert_eq!(intervals_above(&x, &u, 5.0), vec![(0.0, 0.5), (2.0, 4.0)]);
        assert_eq!(intervals_above(&x, &[None; 5], 5.0), vec![]);
        assert_eq!(peak(&x, &[None; 5]), None);
    }

    #[test]
    fn rank_correlation() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((spearman(&a, &[1.0, 4.0, 9.0, 16.0]).unwrap() - 1.0).abs() < 1e-12);
        assert!((spearman(&a, &[4.0, 3.0, 2.0, 1.0]).unwrap() + 1.0).abs() < 1e-12);
        assert_eq!(spearman(&a, &[1.0, 1.0, 1.0, 1.0]), None);
        assert_eq!(Trend::of(&a, &[1.0, 3.0, 2.0, 4.0]).0, Trend::Increasing);
        assert_eq!(Trend::of(&a, &[1.0, 3.0, 4.0, 1.0]).0, Trend::Unclear);
        assert_eq!(ranks(&[3.0, 1.0, 3.0]), vec![2.5, 1.0, 2.5]);
    }

    fn line(value: f64, peak: (f64, f64), fams: (Family, Family), changes: Vec<FamilyStep>) -> LineFacts {
        let points = (0..=20)
            .map(|i| {
                let h = 0.94 + 0.001 * i as f64;
                LinePoint {
                    h,
                    u: Some(peak.1 - 1000.0 * (h - peak.0).abs()),
                    aslip: Some(if h < 0.95 {
                        Family::Grounded
                    } else {
                        Family::Aerial
                    }),
                    aaslip: Some(Family::Grounded),
                    cot_aslip: None,
                    cot_aaslip: None,
                }
            })
            .collect();
        LineFacts {
            value,
            points,
            peak: Some(peak),
            peak_families: (Some(fams.0), Some(fams.1)),
            changes,
            jumps: vec![],
            located: true,
            above_levels: vec![],
        }
    }

    fn step(lo: f64, below: Family, above: Family) -> FamilyStep {
        FamilyStep {
            model: Model::Aslip,
            lo,
            hi: lo + 1e-4,
            below,
            above,
            u_lo: Some(2.0),
            u_hi: Some(10.0),
        }
    }

    #[test]
    fn stretches_end_half_way_between_differing_points() {
        let s = stretches(&[
            (0.0, Some(false)),
            (1.0, Some(true)),
            (2.0, None),
            (3.0, Some(true)),
            (4.0, Some(false)),
        ]);
        assert_eq!(s, vec![(0.5, 3.5)]);
        assert_eq!(
            stretches(&[(0.0, Some(true)), (1.0, Some(true))]),
            vec![(0.0, 1.0)]
        );
        assert_eq!(stretches(&[(0.0, Some(false))]), vec![]);
        let l = line(0.0, (0.95, 8.0), (Family::Aerial, Family::Grounded), vec![]);
        // U > 5 % where |h − 0.95| < 0.003: points 0.948…0.952, the ends half-way to the next.
        let above = l.above(5.0);
        assert_eq!(above.len(), 1);
        assert!(
            (above[0].0 - 0.9475).abs() < 1e-9 && (above[0].1 - 0.9525).abs() < 1e-9,
            "{above:?}"
        );
        assert!((l.width_above(5.0) - 0.005).abs() < 1e-9);
        // The AASLIP is grounded everywhere and the ASLIP aerial from 0.95: from 0.9495 on.
        let g = l.grounded_ankle_only();
        assert_eq!(g.len(), 1);
        assert!(
            (g[0].0 - 0.9495).abs() < 1e-9 && (g[0].1 - 0.96).abs() < 1e-9,
            "{g:?}"
        );
        let (h, u) = l.max_farther_than(0.0055).unwrap();
        assert!(
            (u - 2.0).abs() < 1e-6 && ((h - 0.944).abs() < 1e-9 || (h - 0.956).abs() < 1e-9),
            "{h} {u}"
        );
    }

    #[test]
    fn peak_steps_are_explained_by_located_family_changes() {
        let g = Family::Grounded;
        let a = Family::Aerial;
        let lines = vec![
            // 0 → 1 and 1 → 2: the peak of line 1 sits on its ASLIP change.
            line(0.0, (0.95, 3.0), (a, g), vec![]),
            line(0.1, (0.96, 10.0), (g, g), vec![step(0.95995, a, g)]),
            line(0.2, (0.95, 5.0), (g, g), vec![]),
            // 2 → 3: the ASLIP's family at the peak differs (grounded, then aerial); line 3's
            // change is away from its peak.
            line(0.3, (0.95, 7.0), (a, g), vec![step(0.92995, g, a)]),
            // 3 → 4: unexplained.
            line(0.4, (0.95, 9.0), (a, g), vec![]),
            // 4 → 5: a step under the threshold.
            line(0.5, (0.95, 9.5), (a, g), vec![]),
        ];
        let steps = explain_peak_steps(&lines, "α", 1.0, 2e-4);
        assert_eq!(steps.len(), 4, "{steps:?}");
        let on_change = "along α = 0.1, the peak sits where the ASLIP's best family changes from aerial to grounded at h = 0.9600 (U 2.00 % below, 10.00 % above)";
        for s in &steps[..2] {
            assert_eq!(s.explanation.as_deref(), Some(on_change));
        }
        let e = steps[2].explanation.as_deref().unwrap();
        assert!(
            e.starts_with(
                "the ASLIP's family at the peak is grounded along α = 0.2 and aerial along α = 0.3"
            ),
            "{e}"
        );
        assert!(
            e.contains(
                "along α = 0.3, the ASLIP's best family changes from grounded to aerial at h = 0.9300"
            ),
            "{e}"
        );
        assert_eq!(steps[3].explanation, None);
        assert!(
            steps[3]
                .note
                .as_deref()
                .is_some_and(|n| n.contains("same families (ASLIP aerial, AASLIP grounded)")),
            "{:?}",
            steps[3].note
        );
        assert!((steps[3].change - 2.0).abs() < 1e-12 && steps[3].from == 0.3 && steps[3].to == 0.4);
    }

    /// A step the data cannot account for is flagged, in the report's own words; a change known
    /// only between grid points is said to be not located.
    #[test]
    fn an_unexplained_step_is_flagged() {
        let (g, a) = (Family::Grounded, Family::Aerial);
        let mut jumpy = line(0.1, (0.95, 9.0), (a, g), vec![]);
        jumpy.jumps.push(SameFamilyJump {
            model: Model::Aslip,
            lo: 0.94995,
            hi: 0.95005,
            u_lo: 2.0,
            u_hi: 9.0,
        });
        let lines = vec![
            line(0.0, (0.95, 3.0), (g, a), vec![]),
            jumpy,
            line(0.2, (0.95, 3.0), (Family::LiftoffAtApex, g), vec![]),
        ];
        // Families at the peaks as given, none located on these lines: 0 → 0.1 has a family
        // difference at the peak (explained), 0.1 → 0.2 too; drop the families to leave none.
        let mut bare = lines.clone();
        for l in &mut bare {
            l.peak_families = (None, None);
        }
        let steps = explain_peak_steps(&bare, "alpha", 1.0, 2e-4);
        assert_eq!(steps.len(), 2, "{steps:?}");
        assert!(steps.iter().all(|s| s.explanation.is_none()));
        assert_eq!(steps[0].sentence("alpha"), format!(
            "alpha 0 → 0.1: +6.00 points: **unexplained** by a family change; along alpha = 0.1, the peak sits on a \
             jump of U within the ASLIP's family at h = 0.9500 (U 2.00 % → 9.00 %)."
        ));
        bare[1].jumps.clear();
        let steps = explain_peak_steps(&bare, "alpha", 1.0, 2e-4);
        assert_eq!(
            steps[1].sentence("alpha"),
            "alpha 0.1 → 0.2: -6.00 points: **unexplained**."
        );
        // With the families, the finer family at the last peak explains the second step.
        let steps = explain_peak_steps(&lines, "alpha", 1.0, 2e-4);
        let e = steps[1].explanation.as_deref().unwrap();
        assert!(
            e.starts_with("the ASLIP's family at the peak is aerial along alpha = 0.1 and liftoff-at-apex along alpha = 0.2"),
            "{e}"
        );
        let wide = FamilyStep {
            hi: 0.97,
            ..step(0.96, a, g)
        };
        assert!(
            describe_change(&wide).contains("between h = 0.9600 and 0.9700 (not located; U 2.00 % below"),
            "{}",
            describe_change(&wide)
        );
    }

    #[test]
    fn utility_derivative_matches_a_difference() {
        let (a, da, b, db) = (0.04, 0.01, 0.038, 0.002);
        let u = |t: f64| 100.0 * (1.0 - (b + db * t) / (a + da * t));
        let fd = (u(1e-6) - u(-1e-6)) / 2e-6;
        assert!((utility_derivative(a, da, b, db) - fd).abs() < 1e-6 * fd.abs().max(1.0));
    }
}
