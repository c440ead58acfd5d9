//! Up-looking simplicial LDLᵀ on a structure fixed in advance.
//!
//! The numeric kernel of `faer`'s simplicial LDLᵀ recomputes each row's pattern (an elimination
//! tree walk) at every factorization. Here the structure of `L` comes from `faer`'s symbolic
//! analysis once, and the row patterns are stored with the positions their entries take in the
//! columns of `L`, so a factorization is a single pass of scatter, sparse triangular solve per
//! row and store. The pivot magnitudes used for zero-pivot detection are accumulated on the way.

use faer::sparse::linalg::cholesky::simplicial::SymbolicSimplicialCholesky;

use super::LinearSolverError;

/// Factor `L D Lᵀ` of a permuted matrix, stored by columns with `D_kk` in place of the unit
/// diagonal of `L`.
pub(super) struct UpLooking {
    n: usize,
    /// Start of each column of `L` (its diagonal entry), `n + 1` entries.
    col_ptr: Vec<u32>,
    /// Row of each entry of `L`, increasing within a column.
    row_idx: Vec<u32>,
    /// Rows of the strict lower part of `L`: for row `k`, `row_ptr[k]..row_ptr[k + 1]` indexes
    /// `row_col` (the columns `j < k` with `L_kj ≠ 0`, increasing) and `row_pos` (where `L_kj`
    /// is stored in `values`).
    row_ptr: Vec<u32>,
    row_col: Vec<u32>,
    row_pos: Vec<u32>,
    /// Entries of `L`, with `D_kk` at `col_ptr[k]`.
    values: Vec<f64>,
    /// `1 / D_kk`.
    d_inv: Vec<f64>,
    /// Dense accumulator, all zero between rows.
    work: Vec<f64>,
}

/// A pivot came out exactly zero or not finite.
pub(super) struct ZeroPivot;

impl UpLooking {
    /// Take the structure of `L` from `faer`'s simplicial symbolic factor.
    pub(super) fn new(symbolic: &SymbolicSimplicialCholesky<usize>) -> Result<Self, LinearSolverError> {
        let n = symbolic.nrows();
        let (col_ptr, row_idx) = (symbolic.col_ptr(), symbolic.row_idx());
        let nnz = row_idx.len();
        if u32::try_from(nnz).is_err() {
            return Err(LinearSolverError::InvalidStructure(format!(
                "the factor would have {nnz} entries, more than this solver indexes"
            )));
        }
        // Check the layout the kernel relies on: diagonal first, rows increasing and in range.
        for j in 0..n {
            let col = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            if col.first() != Some(&j) || col.windows(2).any(|w| w[0] >= w[1]) || col.last() >= Some(&n) {
                return Err(LinearSolverError::InvalidStructure(
                    "unexpected layout of the symbolic factor".into(),
                ));
            }
        }
        // Transpose the strict lower part, keeping each entry's position.
        let mut row_ptr = vec![0u32; n + 1];
        for j in 0..n {
            for &i in &row_idx[col_ptr[j] + 1..col_ptr[j + 1]] {
                row_ptr[i + 1] += 1;
            }
        }
        for k in 0..n {
            row_ptr[k + 1] += row_ptr[k];
        }
        let n_off = nnz - n;
        let mut row_col = vec![0u32; n_off];
        let mut row_pos = vec![0u32; n_off];
        let mut next: Vec<u32> = row_ptr[..n].to_vec();
        for j in 0..n {
            let (c0, c1) = (col_ptr[j] + 1, col_ptr[j + 1]);
            for (p, &i) in (c0..c1).zip(&row_idx[c0..c1]) {
                let q = next[i] as usize;
                row_col[q] = j as u32;
                row_pos[q] = p as u32;
                next[i] += 1;
            }
        }
        // What the unchecked factorization relies on (true of any valid factor structure).
        for k in 0..n {
            for q in row_ptr[k] as usize..row_ptr[k + 1] as usize {
                let (j, p) = (row_col[q] as usize, row_pos[q] as usize);
                if j >= k || p <= col_ptr[j] || p >= col_ptr[j + 1] {
                    return Err(LinearSolverError::InvalidStructure(
                        "inconsistent row patterns of the symbolic factor".into(),
                    ));
                }
            }
        }
        Ok(Self {
            n,
            col_ptr: col_ptr.iter().map(|&p| p as u32).collect(),
            row_idx: row_idx.iter().map(|&i| i as u32).collect(),
            row_ptr,
            row_col,
            row_pos,
            values: vec![0.0; nnz],
            d_inv: vec![0.0; n],
            work: vec![0.0; n],
        })
    }

    /// Number of stored entries of `L` (diagonal included).
    pub(super) fn len(&self) -> usize {
        self.values.len()
    }

    /// Factorize the matrix whose upper triangle is given by columns (rows `≤` column, any
    /// order, no duplicates), and store `|a_kk| + Σ_j L_kj² |D_jj|` in `magnitude[k]`.
    pub(super) fn factorize(
        &mut self,
        a_col_ptr: &[usize],
        a_row_idx: &[usize],
        a_values: &[f64],
        magnitude: &mut [f64],
    ) -> Result<(), ZeroPivot> {
        let x = &mut self.work[..self.n];
        // A previous factorization may have stopped halfway.
        x.fill(0.0);
        for k in 0..self.n {
            let (a0, a1) = (a_col_ptr[k], a_col_ptr[k + 1]);
            for (&i, &v) in a_row_idx[a0..a1].iter().zip(&a_values[a0..a1]) {
                x[i] += v;
            }
            // Only a_kk lands on x[k]: the updates below touch rows < k.
            let mut d = x[k];
            x[k] = 0.0;
            let mut mag = d.abs();
            let (r0, r1) = (self.row_ptr[k] as usize, self.row_ptr[k + 1] as usize);
            for (&j, &p) in self.row_col[r0..r1].iter().zip(&self.row_pos[r0..r1]) {
                let (j, p) = (j as usize, p as usize);
                // SAFETY: `new` checked every `j < k < n`, `col_ptr[j] < p < values.len()` and
                // every row of `L` below `n`; `x`, `d_inv` have `n` entries and `col_ptr` `n + 1`.
                // (Per entry of `L` these checks cost as much as the short updates themselves.)
                unsafe {
                    let xj = *x.get_unchecked(j);
                    *x.get_unchecked_mut(j) = 0.0;
                    // Entries of column j above row k (they precede L_kj in storage).
                    let c0 = *self.col_ptr.get_unchecked(j) as usize + 1;
                    axpy_scatter(
                        x,
                        self.row_idx.get_unchecked(c0..p),
                        self.values.get_unchecked(c0..p),
                        -xj,
                    );
                    let lkj = xj * *self.d_inv.get_unchecked(j);
                    let t = lkj * xj;
                    d -= t;
                    mag += t.abs();
                    *self.values.get_unchecked_mut(p) = lkj;
                }
            }
            if d == 0.0 || !d.is_finite() {
                return Err(ZeroPivot);
            }
            self.values[self.col_ptr[k] as usize] = d;
            self.d_inv[k] = d.recip();
            magnitude[k] = mag;
        }
        Ok(())
    }

    /// The pivot `D_kk`.
    pub(super) fn pivot(&self, k: usize) -> f64 {
        self.values[self.col_ptr[k] as usize]
    }

    /// Solve `L D Lᵀ x = b` in place.
    pub(super) fn solve(&self, x: &mut [f64]) {
        let n = self.n;
        // The kernels below rely on `x` having exactly `n` entries.
        let x = &mut x[..n];
        for j in 0..n {
            let xj = x[j];
            if xj != 0.0 {
                let (c0, c1) = (self.col_ptr[j] as usize + 1, self.col_ptr[j + 1] as usize);
                // SAFETY: as in `factorize`.
                unsafe { axpy_scatter(x, &self.row_idx[c0..c1], &self.values[c0..c1], -xj) };
            }
        }
        for (xj, &d) in x.iter_mut().zip(&self.d_inv) {
            *xj *= d;
        }
        for j in (0..n).rev() {
            let (c0, c1) = (self.col_ptr[j] as usize + 1, self.col_ptr[j + 1] as usize);
            // SAFETY: as in `factorize`.
            x[j] -= unsafe { dot_gather(x, &self.row_idx[c0..c1], &self.values[c0..c1]) };
        }
    }
}

/// `x[idx[t]] += a · val[t]` for every `t`. Skipping the per-entry bounds check matters: this
/// loop is most of the factorization.
///
/// # Safety
/// Every `idx[t]` must be below `x.len()`. The callers pass rows of `L`, checked in
/// [`UpLooking::new`] to be below `n`, and an `x` of length `n`.
#[inline(always)]
unsafe fn axpy_scatter(x: &mut [f64], idx: &[u32], val: &[f64], a: f64) {
    debug_assert!(idx.iter().all(|&i| (i as usize) < x.len()));
    for (&i, &l) in idx.iter().zip(val) {
        // SAFETY: the caller guarantees the index is in range.
        unsafe {
            *x.get_unchecked_mut(i as usize) += a * l;
        }
    }
}

/// `Σ_t val[t] · x[idx[t]]`.
///
/// # Safety
/// As for [`axpy_scatter`]: every `idx[t]` must be below `x.len()`.
#[inline(always)]
unsafe fn dot_gather(x: &[f64], idx: &[u32], val: &[f64]) -> f64 {
    debug_assert!(idx.iter().all(|&i| (i as usize) < x.len()));
    let mut s = 0.0;
    for (&i, &l) in idx.iter().zip(val) {
        // SAFETY: the caller guarantees the index is in range.
        s += l * unsafe { *x.get_unchecked(i as usize) };
    }
    s
}

#[cfg(test)]
mod tests {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, simplicial, CholeskySymbolicParams, SymbolicCholeskyRaw,
        SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMat, Triplet};
    use faer::Side;

    use super::super::test_support::{random_kkt, Kind, Rng};
    use super::*;

    /// The kernel computes the same factor as `faer`'s simplicial LDLᵀ, entry for entry, up to
    /// rounding (the two sum the updates of a row in different orders). Quasi-definite matrices
    /// keep the growth in `L` small, so the rounding differences stay at the unit roundoff.
    #[test]
    fn matches_faer_simplicial_kernel() {
        let mut rng = Rng::new(21);
        for &(n, m) in &[(40, 15), (120, 70), (300, 200)] {
            let t = random_kkt(&mut rng, n, m, Kind::QuasiDefinite);
            // Upper triangle, duplicates summed by faer.
            let triplets: Vec<_> = t
                .rows
                .iter()
                .zip(&t.cols)
                .zip(&t.vals)
                .map(|((&r, &c), &v)| Triplet::new(c, r, v))
                .collect();
            let a = SparseColMat::<usize, f64>::try_new_from_triplets(t.dim, t.dim, &triplets).unwrap();
            let params = CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            };
            let symbolic =
                factorize_symbolic_cholesky(a.symbolic(), Side::Upper, SymmetricOrdering::Identity, params)
                    .unwrap();
            let SymbolicCholeskyRaw::Simplicial(s) = symbolic.raw() else {
                panic!("not simplicial")
            };
            let mut expected = vec![0.0; s.len_val()];
            let mut mem =
                MemBuffer::new(simplicial::factorize_simplicial_numeric_ldlt_scratch::<usize, f64>(t.dim));
            simplicial::factorize_simplicial_numeric_ldlt(
                &mut expected,
                a.as_ref(),
                LdltRegularization::default(),
                s,
                MemStack::new(&mut mem),
            )
            .unwrap();

            let mut kernel = UpLooking::new(s).unwrap();
            let mut magnitude = vec![0.0; t.dim];
            let (col_ptr, row_idx) = (a.symbolic().col_ptr(), a.symbolic().row_idx());
            assert!(kernel
                .factorize(col_ptr, row_idx, a.val(), &mut magnitude)
                .is_ok());
            for (p, (&got, &want)) in kernel.values.iter().zip(&expected).enumerate() {
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "entry {p}: {got} vs {want}"
                );
            }
            for (k, &mag) in magnitude.iter().enumerate() {
                assert!(
                    mag >= kernel.pivot(k).abs() * (1.0 - 1e-12),
                    "magnitude below |d| at {k}"
                );
            }
        }
    }
}
