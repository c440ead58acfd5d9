//! Numbers the reproduction report states: peaks, bands above a level, trends.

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
}
