//! Dense Bunch–Kaufman (pivoting LBLᵀ) factorization with `faer`.
//!
//! The matrix is assembled densely (`dim²` numbers) and factorized as `P K Pᵀ = L B Lᵀ` with
//! `B` block diagonal (1×1 and 2×2 blocks), using `faer`'s blocked Bunch–Kaufman with partial
//! pivoting on the column and the remaining diagonal. The pivoting makes it robust for any
//! symmetric matrix, at `O(dim³)` cost: meant for small problems and as the reference of the
//! tests (chosen by `LinearSolverKind::DenseBunchKaufman`; no solve falls back to it).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::lblt;
use faer::perm::PermRef;
use faer::{Col, Conj, Mat, MatMut, Par, Spec};

use super::{check_lower_triplets, Inertia, KktSolver, LinearSolverError, DEFAULT_ZERO_PIVOT_TOLERANCE};

/// Dense pivoting LBLᵀ (Bunch–Kaufman) solver.
///
/// The inertia is counted over the blocks of `B`: the sign of each 1×1 pivot, and the signs of
/// both eigenvalues of each 2×2 pivot. A pivot lost to cancellation (see
/// [`DEFAULT_ZERO_PIVOT_TOLERANCE`]; for a 2×2 block, an eigenvalue below the tolerance times
/// the larger of its rows' magnitudes and its off-diagonal entry) counts as zero; a non-finite
/// matrix entry makes [`KktSolver::factorize`] return [`LinearSolverError::Singular`].
///
/// `factorize` and `solve` do not allocate, except that `faer`'s dense products set up a
/// per-thread buffer on their first use in a thread.
pub struct DenseBunchKaufman {
    zero_pivot_tol: f64,
    dim: usize,
    /// Lower-triangle position of each input triplet.
    rows: Vec<usize>,
    cols: Vec<usize>,
    /// The matrix, overwritten by `L` (strict lower part) and the diagonal of `B`.
    a: Mat<f64>,
    /// Sub-diagonal of `B`: nonzero at `i` when rows `i, i+1` form a 2×2 block.
    subdiag: Col<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    /// Diagonal of the matrix before factorization.
    diag: Vec<f64>,
    /// `|a_kk| + Σ_j |L_kj B_jj' L_kj'|` for every row `k` of the permuted matrix.
    magnitude: Vec<f64>,
    mem: MemBuffer,
    analyzed: bool,
    factorized: bool,
}

impl std::fmt::Debug for DenseBunchKaufman {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseBunchKaufman")
            .field("zero_pivot_tol", &self.zero_pivot_tol)
            .field("dim", &self.dim)
            .field("entries", &self.rows.len())
            .field("analyzed", &self.analyzed)
            .field("factorized", &self.factorized)
            .finish()
    }
}

impl Default for DenseBunchKaufman {
    fn default() -> Self {
        Self::new()
    }
}

impl DenseBunchKaufman {
    /// A solver with the default zero-pivot tolerance.
    pub fn new() -> Self {
        Self {
            zero_pivot_tol: DEFAULT_ZERO_PIVOT_TOLERANCE,
            dim: 0,
            rows: Vec::new(),
            cols: Vec::new(),
            a: Mat::new(),
            subdiag: Col::zeros(0),
            perm: Vec::new(),
            perm_inv: Vec::new(),
            diag: Vec::new(),
            magnitude: Vec::new(),
            mem: MemBuffer::new(StackReq::EMPTY),
            analyzed: false,
            factorized: false,
        }
    }
}

/// Count the eigenvalue `lambda` into `inertia`.
fn count(inertia: &mut Inertia, lambda: f64, tol: f64) {
    if lambda.abs() <= tol {
        inertia.zero += 1;
    } else if lambda > 0.0 {
        inertia.positive += 1;
    } else {
        inertia.negative += 1;
    }
}

/// Eigenvalues of the symmetric 2×2 block `[a, b; b, c]`, the larger-magnitude one computed
/// directly and the other from the determinant to avoid cancellation.
fn eigenvalues_2x2(a: f64, b: f64, c: f64) -> (f64, f64) {
    let mid = 0.5 * (a + c);
    let rad = f64::hypot(0.5 * (a - c), b);
    let det = a.mul_add(c, -b * b);
    let big = if mid >= 0.0 { mid + rad } else { mid - rad };
    if big == 0.0 {
        (0.0, 0.0)
    } else {
        (big, det / big)
    }
}

impl DenseBunchKaufman {
    /// Fill `magnitude` from the factors: `|a_kk| + Σ_j |L_kj| |B_jj'| |L_kj'|` (the sizes of the
    /// terms each pivot is computed from), `a` the permuted matrix.
    fn pivot_magnitudes(&mut self) {
        let n = self.dim;
        for (m, &p) in self.magnitude.iter_mut().zip(&self.perm) {
            *m = self.diag[p].abs();
        }
        let l = self.a.as_ref();
        let mut j = 0;
        while j < n {
            let d = l[(j, j)].abs();
            let b = self.subdiag[j].abs();
            if b != 0.0 && j + 1 < n {
                let c = l[(j + 1, j + 1)].abs();
                let (l0, l1) = (l.col(j), l.col(j + 1));
                for i in j + 2..n {
                    let (x, y) = (l0[i].abs(), l1[i].abs());
                    self.magnitude[i] += x * x * d + 2.0 * x * y * b + y * y * c;
                }
                j += 2;
            } else {
                for (m, &x) in self.magnitude[j + 1..]
                    .iter_mut()
                    .zip(l.col(j).subrows(j + 1, n - j - 1).iter())
                {
                    *m += x * x * d;
                }
                j += 1;
            }
        }
    }
}

impl KktSolver for DenseBunchKaufman {
    fn analyze(&mut self, dim: usize, rows: &[usize], cols: &[usize]) -> Result<(), LinearSolverError> {
        self.analyzed = false;
        self.factorized = false;
        check_lower_triplets(dim, rows, cols)?;
        dim.checked_mul(dim)
            .and_then(|n2| n2.checked_mul(std::mem::size_of::<f64>()))
            .ok_or_else(|| LinearSolverError::InvalidStructure(format!("{dim}×{dim} is too large")))?;
        self.dim = dim;
        self.rows = rows.to_vec();
        self.cols = cols.to_vec();
        self.a = Mat::zeros(dim, dim);
        self.subdiag = Col::zeros(dim);
        self.perm = vec![0; dim];
        self.perm_inv = vec![0; dim];
        self.diag = vec![0.0; dim];
        self.magnitude = vec![0.0; dim];
        let req = StackReq::or(
            lblt::factor::cholesky_in_place_scratch::<usize, f64>(dim, Par::Seq, Spec::default()),
            lblt::solve::solve_in_place_scratch::<usize, f64>(dim, 1, Par::Seq),
        );
        self.mem = MemBuffer::try_new(req)
            .map_err(|_| LinearSolverError::InvalidStructure("out of memory for the workspace".into()))?;
        self.analyzed = true;
        Ok(())
    }

    fn factorize(&mut self, values: &[f64]) -> Result<Inertia, LinearSolverError> {
        self.factorized = false;
        if !self.analyzed {
            return Err(LinearSolverError::NotReady("factorize before analyze"));
        }
        if values.len() != self.rows.len() {
            return Err(LinearSolverError::InvalidStructure(format!(
                "{} values for a structure of {} entries",
                values.len(),
                self.rows.len()
            )));
        }
        let n = self.dim;
        // faer's LBLᵀ reads and writes the lower triangle only.
        for j in 0..n {
            self.a.as_mut().col_mut(j).subrows_mut(j, n - j).fill(0.0);
        }
        for ((&r, &c), &v) in self.rows.iter().zip(&self.cols).zip(values) {
            self.a[(r, c)] += v;
        }
        for j in 0..n {
            if !self.a.col(j).subrows(j, n - j).iter().all(|v| v.is_finite()) {
                return Err(LinearSolverError::Singular);
            }
            self.diag[j] = self.a[(j, j)];
        }
        // faer writes the sub-diagonal of `B` only where it places a 2×2 block: entries left
        // from an earlier factorization would be read as blocks.
        self.subdiag.fill(0.0);
        let stack = MemStack::new(&mut self.mem);
        lblt::factor::cholesky_in_place(
            self.a.as_mut(),
            self.subdiag.as_mut().as_diagonal_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Spec::default(),
        );
        self.pivot_magnitudes();
        let tol = self.zero_pivot_tol;
        let mut inertia = Inertia::default();
        let mut i = 0;
        while i < n {
            let a = self.a[(i, i)];
            let b = self.subdiag[i];
            if b != 0.0 && i + 1 < n {
                let (l1, l2) = eigenvalues_2x2(a, b, self.a[(i + 1, i + 1)]);
                if !(l1.is_finite() && l2.is_finite()) {
                    return Err(LinearSolverError::Singular);
                }
                let mag = self.magnitude[i].max(self.magnitude[i + 1]).max(b.abs());
                count(&mut inertia, l1, tol * mag);
                count(&mut inertia, l2, tol * mag);
                i += 2;
            } else {
                if !a.is_finite() {
                    return Err(LinearSolverError::Singular);
                }
                count(&mut inertia, a, tol * self.magnitude[i]);
                i += 1;
            }
        }
        self.factorized = true;
        Ok(inertia)
    }

    fn solve(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        if !self.factorized {
            return Err(LinearSolverError::NotReady(
                "solve without a successful factorization",
            ));
        }
        let n = self.dim;
        if rhs.len() != n {
            return Err(LinearSolverError::InvalidStructure(format!(
                "right-hand side of length {} for a {n}×{n} matrix",
                rhs.len()
            )));
        }
        let stack = MemStack::new(&mut self.mem);
        lblt::solve::solve_in_place_with_conj(
            self.a.as_ref(),
            self.a.as_ref().diagonal(),
            self.subdiag.as_ref().as_diagonal(),
            Conj::No,
            PermRef::new_checked(&self.perm, &self.perm_inv, n),
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            stack,
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{
        check_misuse, eigen_inertia, factor_and_solve, inertia, random_kkt, refactor_and_solve, Kind, Rng,
    };
    use super::*;

    #[test]
    fn inertia_matches_eigenvalues_for_all_kinds() {
        let mut rng = Rng::new(11);
        let mut checked = 0;
        for trial in 0..60 {
            let kind = [
                Kind::QuasiDefinite,
                Kind::Indefinite,
                Kind::IndefiniteUnregularized,
            ][trial % 3];
            let n = 1 + rng.below(90);
            let m = rng.below(n + 1);
            let t = random_kkt(&mut rng, n, m, kind);
            let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
            if min_rel < 1e-8 {
                continue;
            }
            checked += 1;
            let mut solver = DenseBunchKaufman::new();
            let (found, residual) = factor_and_solve(&mut solver, &t, &mut rng);
            assert_eq!(found, reference, "trial {trial} {kind:?} n={n} m={m}");
            // Pivoting bounds the growth: backward stable.
            assert!(residual < 1e-13, "trial {trial}: residual {residual:e}");
        }
        assert!(checked >= 50, "only {checked} well-conditioned draws");
    }

    #[test]
    fn two_by_two_blocks_give_both_signs() {
        // [0 1; 1 0] needs a 2×2 pivot: eigenvalues ±1.
        let mut solver = DenseBunchKaufman::new();
        solver.analyze(2, &[0, 1, 1], &[0, 0, 1]).unwrap();
        let found = solver.factorize(&[0.0, 1.0, 0.0]).unwrap();
        assert_eq!(found, inertia(1, 1, 0));
        assert_ne!(solver.subdiag[0], 0.0, "expected a 2×2 pivot");
        let mut x = [3.0, 5.0];
        solver.solve(&mut x).unwrap();
        assert_eq!(x, [5.0, 3.0]);
        // Two 2×2 blocks: [ε 1; 1 ε] ⊕ [−ε 1; 1 −ε] has eigenvalues ±1 + ε, ±1 − ε.
        let e = 1e-3;
        solver
            .analyze(4, &[0, 1, 1, 2, 3, 3], &[0, 0, 1, 2, 2, 3])
            .unwrap();
        let found = solver.factorize(&[e, 1.0, e, -e, 1.0, -e]).unwrap();
        assert_eq!(found, inertia(2, 2, 0));
        assert!(
            solver.subdiag[0] != 0.0 && solver.subdiag[2] != 0.0,
            "expected 2×2 pivots"
        );
        // Blocks with eigenvalues of one sign (possible in larger matrices) are counted too.
        let (l1, l2) = eigenvalues_2x2(2.0, 1.0, 2.0);
        assert!((l1 - 3.0).abs() < 1e-15 && (l2 - 1.0).abs() < 1e-15);
        let (l1, l2) = eigenvalues_2x2(-2.0, 1.0, -2.0);
        assert!((l1 + 3.0).abs() < 1e-15 && (l2 + 1.0).abs() < 1e-15);
    }

    #[test]
    fn duplicates_are_summed() {
        let rows = [0, 1, 0, 1, 2, 1, 2, 2, 1];
        let cols = [0, 0, 0, 1, 1, 0, 2, 2, 1];
        let vals = [3.0, 0.25, 1.0, 3.5, 2.0, 0.75, -2.0, -3.0, -0.5];
        let x_true = [1.0, -2.0, 0.5];
        let b = [
            4.0 * 1.0 + 1.0 * -2.0,
            1.0 * 1.0 + 3.0 * -2.0 + 2.0 * 0.5,
            2.0 * -2.0 - 5.0 * 0.5,
        ];
        let mut solver = DenseBunchKaufman::new();
        solver.analyze(3, &rows, &cols).unwrap();
        assert_eq!(solver.factorize(&vals).unwrap(), inertia(2, 1, 0));
        let mut x = b;
        solver.solve(&mut x).unwrap();
        for (xi, ti) in x.iter().zip(&x_true) {
            assert!((xi - ti).abs() < 1e-14, "{x:?}");
        }
    }

    #[test]
    fn singular_matrices_are_reported() {
        let mut solver = DenseBunchKaufman::new();
        // Two identical constraint rows, δc = 0: one zero eigenvalue.
        let rows = [0, 1, 2, 2, 3, 3, 2, 3];
        let cols = [0, 1, 0, 1, 0, 1, 2, 3];
        solver.analyze(4, &rows, &cols).unwrap();
        let found = solver
            .factorize(&[1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0])
            .unwrap();
        assert_eq!(found, inertia(2, 1, 1));
        // A zero row and column.
        solver.analyze(3, &[0, 1, 2, 1], &[0, 1, 2, 0]).unwrap();
        let found = solver.factorize(&[1.0, 0.0, 2.0, 0.0]).unwrap();
        assert_eq!(found, inertia(2, 0, 1));
        assert_eq!(
            solver.factorize(&[1.0, f64::NAN, 2.0, 0.0]),
            Err(LinearSolverError::Singular)
        );
        assert!(matches!(
            solver.solve(&mut [0.0; 3]),
            Err(LinearSolverError::NotReady(_))
        ));
        // A rank-one 2×2 block [1 1; 1 1] ⊕ [1]: a zero eigenvalue.
        solver.analyze(3, &[0, 1, 1, 2], &[0, 0, 1, 2]).unwrap();
        let found = solver.factorize(&[1.0, 1.0, 1.0, 1.0]).unwrap();
        assert_eq!(found, inertia(2, 0, 1));
    }

    #[test]
    fn small_pivots_from_scaling_are_not_zero() {
        // [1e10 1; 1 −1e−12] ⊕ [4 1; 1 −1e−6], indices shuffled so that the pivoting permutes:
        // eigenvalues ≈ 1e10, −1e−10 (tiny against the matrix, but not from cancellation), and
        // one of each sign from the second block.
        let rows = [3, 3, 0, 1, 2, 2, 3];
        let cols = [3, 0, 0, 1, 1, 2, 2];
        let vals = [1e10, 1.0, -1e-12, 4.0, 1.0, -1e-6, 0.0];
        let mut solver = DenseBunchKaufman::new();
        solver.analyze(4, &rows, &cols).unwrap();
        assert_eq!(solver.factorize(&vals).unwrap(), inertia(2, 2, 0));
        assert_ne!(solver.perm, [0, 1, 2, 3]);
        // [1e12 1; 1 1e−12] is singular, its second pivot 1e−12 − 1²/1e12 cancels.
        let vals = [1e12, 1.0, 1e-12, 4.0, 1.0, -1e-6, 0.0];
        assert_eq!(solver.factorize(&vals).unwrap(), inertia(2, 1, 1));
    }

    #[test]
    fn refactorize_with_new_values() {
        let mut rng = Rng::new(13);
        let t1 = random_kkt(&mut rng, 50, 20, Kind::Indefinite);
        let mut solver = DenseBunchKaufman::new();
        solver.analyze(t1.dim, &t1.rows, &t1.cols).unwrap();
        for round in 0..5 {
            let mut t = t1.clone();
            for v in &mut t.vals {
                *v *= rng.range(0.5, 1.5);
            }
            let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
            if min_rel < 1e-8 {
                continue;
            }
            let (found, residual) = refactor_and_solve(&mut solver, &t, &mut rng);
            assert_eq!(found, reference, "round {round}");
            assert!(residual < 1e-13, "round {round}: {residual:e}");
        }
    }

    /// A factorization does not inherit the 2×2 blocks of the previous one: this sequence (the
    /// least-squares multiplier system, then two Newton systems of a problem with a fixed
    /// variable) once solved the last system wrongly.
    #[test]
    fn decoupled_row_after_other_factorizations() {
        let rows = [0, 1, 1, 3, 3, 3, 0, 1, 2, 3];
        let cols = [0, 0, 1, 0, 1, 2, 0, 1, 2, 3];
        let vals = [2.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 72.4637801860599, -0.0];
        let rhs = [
            0.497362033259531,
            -0.0,
            0.6275270554930918,
            -2.220446049250313e-16,
        ];
        let mut solver = DenseBunchKaufman::new();
        solver.analyze(4, &rows, &cols).unwrap();
        let identity = [0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 1.0, 1.0, 1.0, -0.0];
        let other = [2.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.5555555555246914, -0.0];
        for first in [vals, identity, other] {
            solver.factorize(&identity).unwrap();
            solver.factorize(&first).unwrap();
            solver.factorize(&vals).unwrap();
            let mut x = rhs;
            solver.solve(&mut x).unwrap();
            let mut r = rhs;
            for ((&i, &j), &v) in rows.iter().zip(&cols).zip(&vals) {
                r[i] -= v * x[j];
                if i != j {
                    r[j] -= v * x[i];
                }
            }
            assert!(r.iter().all(|v| v.abs() < 1e-14), "residual {r:?} for x = {x:?}");
        }
    }

    #[test]
    fn misuse_is_an_error() {
        check_misuse(&mut DenseBunchKaufman::new());
    }
}
