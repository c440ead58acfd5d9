//! Random KKT matrices and dense references for the linear-solver tests.

use faer::{Mat, Side};

use super::{Inertia, KktSolver, LinearSolverError};

/// Shorthand for an [`Inertia`].
pub(crate) fn inertia(positive: usize, negative: usize, zero: usize) -> Inertia {
    Inertia {
        positive,
        negative,
        zero,
    }
}

pub(crate) use crate::rng::Rng;

/// A symmetric matrix given as lower-triangle triplets (duplicates allowed).
#[derive(Debug, Clone)]
pub(crate) struct Triplets {
    pub(crate) dim: usize,
    pub(crate) rows: Vec<usize>,
    pub(crate) cols: Vec<usize>,
    pub(crate) vals: Vec<f64>,
}

impl Triplets {
    pub(crate) fn new(dim: usize) -> Self {
        Self {
            dim,
            rows: Vec::new(),
            cols: Vec::new(),
            vals: Vec::new(),
        }
    }
    /// Add `v` at `(i, j)` (stored in the lower triangle).
    pub(crate) fn push(&mut self, i: usize, j: usize, v: f64) {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        self.rows.push(r);
        self.cols.push(c);
        self.vals.push(v);
    }
    /// The full dense symmetric matrix, duplicates summed.
    pub(crate) fn dense(&self) -> Mat<f64> {
        let mut a = Mat::<f64>::zeros(self.dim, self.dim);
        for ((&r, &c), &v) in self.rows.iter().zip(&self.cols).zip(&self.vals) {
            a[(r, c)] += v;
            if r != c {
                a[(c, r)] += v;
            }
        }
        a
    }
}

/// What kind of KKT matrix to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `W + Σ` positive definite, `δc > 0`: inertia `(n, m, 0)`.
    QuasiDefinite,
    /// `W` indefinite and `δc > 0`: inertia from an eigen-decomposition.
    Indefinite,
    /// `W` indefinite and `δc = 0` on about half the constraint rows, as in IPOPT before any
    /// regularization of the constraint block.
    IndefiniteUnregularized,
}

/// A random sparse KKT matrix `[H, Jᵀ; J, −δc I]` of size `n + m`, the way the solver core
/// builds it: Hessian and Jacobian entries first (some positions split in two, so duplicates
/// occur), then every diagonal position appended once more.
pub(crate) fn random_kkt(rng: &mut Rng, n: usize, m: usize, kind: Kind) -> Triplets {
    let dim = n + m;
    let mut t = Triplets::new(dim);
    let mut row_abs = vec![0.0; n];
    // Hessian: a band of couplings plus a few random far ones.
    for i in 0..n {
        for j in i.saturating_sub(3)..i {
            if rng.uniform() < 0.6 {
                let v = rng.range(-1.0, 1.0);
                push_maybe_split(rng, &mut t, i, j, v);
                row_abs[i] += f64::abs(v);
                row_abs[j] += f64::abs(v);
            }
        }
        if i > 5 && rng.uniform() < 0.1 {
            let j = rng.below(i - 4);
            let v = rng.range(-1.0, 1.0);
            push_maybe_split(rng, &mut t, i, j, v);
            row_abs[i] += f64::abs(v);
            row_abs[j] += f64::abs(v);
        }
    }
    // Jacobian: each constraint touches a few variables near its "position", at least one.
    for k in 0..m {
        let centre = (k * n) / m.max(1);
        let mut any = false;
        for j in centre.saturating_sub(2)..(centre + 3).min(n) {
            if !any || rng.uniform() < 0.5 {
                let v = rng_nonzero(rng);
                push_maybe_split(rng, &mut t, n + k, j, v);
                any = true;
            }
        }
        if rng.uniform() < 0.05 {
            let (j, v) = (rng.below(n), rng_nonzero(rng));
            push_maybe_split(rng, &mut t, n + k, j, v);
        }
    }
    for (i, &ra) in row_abs.iter().enumerate() {
        let d = match kind {
            Kind::QuasiDefinite => ra + rng.range(0.1, 2.0),
            Kind::Indefinite | Kind::IndefiniteUnregularized => rng.range(-1.5, 1.5),
        };
        t.push(i, i, d);
    }
    for k in 0..m {
        let dc = match kind {
            Kind::QuasiDefinite => rng.range(0.01, 1.0),
            Kind::Indefinite => rng.range(0.01, 0.5),
            Kind::IndefiniteUnregularized => {
                if rng.uniform() < 0.5 {
                    0.0
                } else {
                    rng.range(0.0, 0.5)
                }
            }
        };
        t.push(n + k, n + k, -dc);
    }
    t
}

fn rng_nonzero(rng: &mut Rng) -> f64 {
    let v = rng.range(0.2, 2.0);
    if rng.uniform() < 0.5 {
        -v
    } else {
        v
    }
}

fn push_maybe_split(rng: &mut Rng, t: &mut Triplets, i: usize, j: usize, v: f64) {
    if rng.uniform() < 0.2 {
        let a = rng.range(-1.0, 1.0);
        // Upper-triangle input is normalised by `push`, so swap sometimes to exercise it.
        t.push(j, i, a);
        t.push(i, j, v - a);
    } else {
        t.push(i, j, v);
    }
}

/// Inertia by a dense symmetric eigen-decomposition; eigenvalues within `rel_tol · max|λ|`
/// of zero count as zero.
pub(crate) fn eigen_inertia(a: &Mat<f64>, rel_tol: f64) -> (Inertia, f64) {
    let ev = a.self_adjoint_eigenvalues(Side::Lower).unwrap();
    let scale = ev.iter().fold(0.0f64, |s, &e| s.max(e.abs()));
    let mut inertia = Inertia::default();
    let mut min_abs = f64::INFINITY;
    for &e in &ev {
        min_abs = min_abs.min(e.abs());
        if e.abs() <= rel_tol * scale {
            inertia.zero += 1;
        } else if e > 0.0 {
            inertia.positive += 1;
        } else {
            inertia.negative += 1;
        }
    }
    (inertia, min_abs / scale)
}

/// Relative residual `‖b − A x‖∞ / (‖A‖∞ ‖x‖∞ + ‖b‖∞)`.
pub(crate) fn relative_residual(a: &Mat<f64>, x: &[f64], b: &[f64]) -> f64 {
    let n = a.nrows();
    let mut r_max = 0.0f64;
    let mut a_norm = 0.0f64;
    for i in 0..n {
        let mut s = b[i];
        let mut row = 0.0;
        for j in 0..n {
            s -= a[(i, j)] * x[j];
            row += a[(i, j)].abs();
        }
        r_max = r_max.max(s.abs());
        a_norm = a_norm.max(row);
    }
    let x_norm = x.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let b_norm = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    r_max / (a_norm * x_norm + b_norm)
}

/// Analyse, factorize and solve with `solver`; returns the inertia and the relative residual.
pub(crate) fn factor_and_solve<S: KktSolver>(solver: &mut S, t: &Triplets, rng: &mut Rng) -> (Inertia, f64) {
    solver.analyze(t.dim, &t.rows, &t.cols).unwrap();
    refactor_and_solve(solver, t, rng)
}

/// Factorize (structure already analysed) and solve a random right-hand side.
pub(crate) fn refactor_and_solve<S: KktSolver>(
    solver: &mut S,
    t: &Triplets,
    rng: &mut Rng,
) -> (Inertia, f64) {
    let inertia = solver.factorize(&t.vals).unwrap();
    let b: Vec<f64> = (0..t.dim).map(|_| rng.range(-1.0, 1.0)).collect();
    let mut x = b.clone();
    solver.solve(&mut x).unwrap();
    (inertia, relative_residual(&t.dense(), &x, &b))
}

/// The misuses every linear solver refuses with an error (not a panic): factorizing or solving
/// before an analysis, a structure entry outside the matrix, values or a right-hand side of the
/// wrong length; and the empty matrix works.
pub(crate) fn check_misuse(solver: &mut impl KktSolver) {
    assert!(matches!(
        solver.factorize(&[]),
        Err(LinearSolverError::NotReady(_))
    ));
    assert!(matches!(
        solver.solve(&mut []),
        Err(LinearSolverError::NotReady(_))
    ));
    assert!(matches!(
        solver.analyze(2, &[0], &[1]),
        Err(LinearSolverError::InvalidStructure(_))
    ));
    solver.analyze(2, &[0, 1], &[0, 1]).unwrap();
    assert!(matches!(
        solver.factorize(&[1.0]),
        Err(LinearSolverError::InvalidStructure(_))
    ));
    solver.factorize(&[1.0, -1.0]).unwrap();
    assert!(matches!(
        solver.solve(&mut [1.0]),
        Err(LinearSolverError::InvalidStructure(_))
    ));
    let mut x = [2.0, 3.0];
    solver.solve(&mut x).unwrap();
    assert_eq!(x, [2.0, -3.0]);
    solver.analyze(0, &[], &[]).unwrap();
    assert_eq!(solver.factorize(&[]).unwrap(), Inertia::default());
    solver.solve(&mut []).unwrap();
}
