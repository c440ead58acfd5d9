//! Sparse LDLᵀ factorization on `faer`'s symbolic analysis: without pivoting first, with
//! pivoting where that meets a zero pivot.
//!
//! [`KktSolver::analyze`] computes an AMD fill-reducing ordering `P` and the symbolic factor of
//! `P K Pᵀ` with `faer`, and the map from each input triplet to its slot in the permuted matrix;
//! every buffer the later calls need is allocated there. [`KktSolver::factorize`] computes
//! `L D Lᵀ = P K Pᵀ` (the up-looking kernel reads the input triplets through that map itself;
//! the values are gathered into the permuted matrix only for the supernodal kernel and the
//! pivoting fallback) and reads the inertia from the signs of `D`.
//! [`KktSolver::solve`] applies the permutation and the two triangular solves.
//!
//! `faer`'s heuristic (flops per factor entry) picks one of two numeric kernels:
//! - *simplicial*, for very sparse factors (the gait KKT matrices): an up-looking LDLᵀ of our
//!   own (`uplooking.rs`) on `faer`'s symbolic structure, which stores the row patterns once
//!   instead of recomputing them from the elimination tree at every factorization as `faer`'s
//!   simplicial kernel does (about twice as fast on these matrices);
//! - *supernodal*, for factors with dense blocks: `faer`'s supernodal LDLᵀ.
//!
//! **These kernels do not pivot.** The elimination order is fixed by the symbolic analysis, so
//! a pivot can come out tiny or zero even when the matrix is well conditioned: with `δc = 0` a
//! constraint row that AMD eliminates before any of its variables (a low-degree row, such as a
//! boundary condition on one variable) has an exactly zero pivot although the matrix is
//! nonsingular. Then (a kernel error, or a pivot counted zero) the same values are
//! factorized again by the pivoting multifrontal kernel of `pivoting.rs` (threshold partial
//! pivoting with 1×1 and 2×2 pivots and delays, on the elimination tree of the same order),
//! whose inertia is right for every nonsingular matrix; only what it finds zero is reported
//! (as zero pivots). [`KktSolver::solve`] uses whichever factorization was made last. Every
//! factorization tries the fixed order first, so matrices it can do (all of those with
//! `δc > 0` in practice) keep its speed and its result bit for bit; a structure that failed
//! once is not sent straight to the fallback, because the next matrix (another `δc`, or the
//! Newton matrix after the least-squares one) may well succeed and the failed attempt stops
//! at its first zero pivot (about 1% of the fallback's cost on the gait matrices). The fallback
//! is built on its first use and may allocate when delays make its fronts larger than the
//! analysis planned. For the regularized IPOPT matrix
//! `[W + Σ + δw I, Jᵀ; J, −δc I]` the factorization is safe when the matrix is quasi-definite
//! (`W + Σ + δw I ≻ 0`, `δc > 0`): every symmetric ordering then has an LDLᵀ factorization; with
//! `δc > 0` it exists generically for other inertias too. The caller therefore keeps `δc > 0`
//! (IPOPT's `perturb_always_cd`), corrects the inertia (raises `δw`, `δc` when the inertia is
//! wrong or a pivot is zero), and refines the solution iteratively to recover accuracy lost to
//! growth in `L`.
//!
//! `faer` can also regularize pivots dynamically (replace a pivot of the wrong sign by ±δ, given
//! the expected signs: `+` for the first `n` rows, `−` for the last `m`). That would always
//! produce the quasi-definite inertia and so hide the information the interior-point method
//! needs; it is deliberately not used here. A caller that only wants a solution of a system it
//! knows to be quasi-definite up to rounding could use it instead of a refactorization.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side, Spec};

use super::pivoting::Pivoting;
use super::uplooking::{InputMap, UpLooking};
use super::{check_lower_triplets, Inertia, KktSolver, LinearSolverError, DEFAULT_ZERO_PIVOT_TOLERANCE};

/// How the numeric LDLᵀ factorization is organised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SparseLdltMethod {
    /// Let `faer`'s heuristic choose from the flop count per factor entry.
    #[default]
    Auto,
    /// Column by column (up-looking); fastest when the factor stays very sparse.
    Simplicial,
    /// By supernodes (blocks of columns sharing a pattern), with dense kernels; fastest when
    /// the factor has dense parts.
    Supernodal,
}

/// Sparse LDLᵀ solver (AMD ordering): `faer`'s ordering and symbolic analysis, this crate's
/// up-looking numeric kernel or `faer`'s supernodal one, without pivoting, and a pivoting
/// multifrontal kernel where those meet a zero pivot (see the module docs).
///
/// The inertia is read from the signs of `D` (and the 2×2 blocks of the pivoting kernel). A
/// pivot lost to cancellation (see [`DEFAULT_ZERO_PIVOT_TOLERANCE`]) is counted as zero; so is
/// a column the pivoting kernel finds numerically zero. A non-finite matrix entry makes
/// [`KktSolver::factorize`] return [`LinearSolverError::Singular`]. After a factorization that
/// counted zero pivots, [`KktSolver::solve`] still runs, but its result is meaningless for the
/// singular directions.
///
/// The fixed-order `factorize` and `solve` do not allocate; the supernodal kernel's dense
/// products may set up a per-thread buffer on their first use in a thread. The pivoting
/// fallback is built on its first use and may grow its buffers when pivots are delayed.
pub struct SparseLdlt {
    method: SparseLdltMethod,
    /// Refactor with pivoting where the fixed order meets a zero pivot (else report it).
    fallback: bool,
    zero_pivot_tol: f64,
    analysis: Option<Analysis>,
    factorized: bool,
}

impl Default for SparseLdlt {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for SparseLdlt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLdlt")
            .field("method", &self.method)
            .field("zero_pivot_tol", &self.zero_pivot_tol)
            .field("dim", &self.analysis.as_ref().map(|a| a.dim))
            .field("chosen_method", &self.chosen_method())
            .field("factor_len", &self.factor_len())
            .field("factorized", &self.factorized)
            .finish()
    }
}

/// Everything fixed by the structure, and the buffers reused by every factorization.
struct Analysis {
    dim: usize,
    /// Number of input triplets.
    n_entries: usize,
    /// `perm_fwd[i]` = original index of permuted row `i`.
    perm_fwd: Vec<usize>,
    /// `perm_inv[j]` = permuted index of original row `j`.
    perm_inv: Vec<usize>,
    /// Structure of `P K Pᵀ`: upper triangle for the simplicial kernel, lower for the
    /// supernodal one (what each kernel reads), rows sorted, no duplicates.
    a_structure: SymbolicSparseColMat<usize>,
    /// The values of `P K Pᵀ`, gathered for the supernodal kernel and the pivoting fallback
    /// (the up-looking kernel reads the input values itself).
    a_values: Vec<f64>,
    /// The first input triplet of each slot of `a_values` (every slot has one).
    first: Vec<usize>,
    /// `(slot, triplet)` for the other triplets of repeated entries, in the input's order.
    repeats: Vec<(usize, usize)>,
    /// `|a_kk| + Σ_j L_kj² |d_j|`: the size of the terms pivot `k` is computed from (the
    /// supernodal kernel's; the up-looking one keeps its own in registers).
    magnitude: Vec<f64>,
    kernel: Kernel,
    /// Permuted right-hand side.
    x: Vec<f64>,
    /// The pivoting fallback, built the first time the fixed order meets a zero pivot.
    pivoting: Option<Pivoting>,
    /// The last factorization is the fallback's.
    pivoted: bool,
}

/// The numeric factorization and its storage.
enum Kernel {
    Simplicial(UpLooking),
    Supernodal(Supernodal),
}

/// `faer`'s supernodal LDLᵀ.
struct Supernodal {
    symbolic: SymbolicCholesky<usize>,
    /// Values of `L` and `D` (`D` on the diagonal of each supernode's top block).
    l_values: Vec<f64>,
    /// Position of each pivot `D_kk` in `l_values`.
    d_pos: Vec<usize>,
    /// Slot in `a_values` of each diagonal entry of `P K Pᵀ` ([`NONE`] if not in the structure).
    diag_slot: Vec<usize>,
    /// Workspace of the numeric factorization and of the solve.
    mem: MemBuffer,
}

/// Marks a diagonal entry absent from the structure.
const NONE: usize = usize::MAX;

impl SparseLdlt {
    /// A solver with `faer`'s choice between simplicial and supernodal factorization.
    pub fn new() -> Self {
        Self::with_method(SparseLdltMethod::Auto)
    }

    /// A solver that always uses the given factorization method.
    pub fn with_method(method: SparseLdltMethod) -> Self {
        Self {
            method,
            fallback: true,
            zero_pivot_tol: DEFAULT_ZERO_PIVOT_TOLERANCE,
            analysis: None,
            factorized: false,
        }
    }

    /// A solver in the fixed order only, without the pivoting fallback: a zero pivot is
    /// reported (as [`LinearSolverError::Singular`] or through `Inertia::zero`) as it is met.
    /// See [`LinearSolverKind::SparseLdlt`](crate::LinearSolverKind::SparseLdlt).
    pub fn fixed_order() -> Self {
        Self {
            fallback: false,
            ..Self::new()
        }
    }

    /// Set the relative threshold under which a pivot counts as zero (see
    /// [`DEFAULT_ZERO_PIVOT_TOLERANCE`]). `0` leaves only exact zeros, which the fixed order
    /// reports as [`LinearSolverError::Singular`] (and the pivoting fallback, where it is on,
    /// then pivots past).
    #[cfg(test)]
    pub fn set_zero_pivot_tolerance(&mut self, tol: f64) {
        self.zero_pivot_tol = tol.max(0.0);
    }

    /// The method the last analysis chose ([`SparseLdltMethod::Simplicial`] or
    /// [`SparseLdltMethod::Supernodal`]), or `None` before [`KktSolver::analyze`].
    pub fn chosen_method(&self) -> Option<SparseLdltMethod> {
        self.analysis.as_ref().map(|a| match a.kernel {
            Kernel::Simplicial(_) => SparseLdltMethod::Simplicial,
            Kernel::Supernodal(_) => SparseLdltMethod::Supernodal,
        })
    }

    /// Number of stored entries of the factor `L` (diagonal included), or `None` before
    /// [`KktSolver::analyze`].
    pub fn factor_len(&self) -> Option<usize> {
        self.analysis.as_ref().map(|a| match &a.kernel {
            Kernel::Simplicial(k) => k.len(),
            Kernel::Supernodal(k) => k.l_values.len(),
        })
    }

    /// The analysis, once a factorization has succeeded: what a solve needs.
    fn factorized_analysis(&mut self) -> Result<&mut Analysis, LinearSolverError> {
        if !self.factorized {
            return Err(LinearSolverError::NotReady(
                "solve without a successful factorization",
            ));
        }
        self.analysis
            .as_mut()
            .ok_or(LinearSolverError::NotReady("solve before analyze"))
    }
}

/// The lower-triangle CSC structure of the distinct positions of a triplet list.
struct LowerCsc {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// For each triplet, the index of its distinct position.
    distinct: Vec<usize>,
}

/// Check the triplets and sort them by (column, row), merging duplicates.
fn lower_csc(dim: usize, rows: &[usize], cols: &[usize]) -> Result<LowerCsc, LinearSolverError> {
    check_lower_triplets(dim, rows, cols)?;
    let nnz = rows.len();
    // Two stable counting sorts: by row, then by column, give (column, row) order.
    let by_row = counting_sort(dim, nnz, |t| rows[t], 0..nnz);
    let by_col = counting_sort(dim, nnz, |t| cols[t], by_row.into_iter());
    let mut col_ptr = vec![0usize; dim + 1];
    let mut row_idx = Vec::with_capacity(nnz);
    let mut distinct = vec![0usize; nnz];
    let mut last: Option<(usize, usize)> = None;
    for t in by_col {
        let pos = (cols[t], rows[t]);
        if last != Some(pos) {
            row_idx.push(pos.1);
            col_ptr[pos.0 + 1] += 1;
            last = Some(pos);
        }
        distinct[t] = row_idx.len() - 1;
    }
    for j in 0..dim {
        col_ptr[j + 1] += col_ptr[j];
    }
    Ok(LowerCsc {
        col_ptr,
        row_idx,
        distinct,
    })
}

/// Stable counting sort of the items `order` by `key(item) < n_keys`.
fn counting_sort(
    n_keys: usize,
    n_items: usize,
    key: impl Fn(usize) -> usize,
    order: impl Iterator<Item = usize> + Clone,
) -> Vec<usize> {
    let mut start = vec![0usize; n_keys + 1];
    for t in order.clone() {
        start[key(t) + 1] += 1;
    }
    for k in 0..n_keys {
        start[k + 1] += start[k];
    }
    let mut out = vec![0usize; n_items];
    for t in order {
        let k = key(t);
        out[start[k]] = t;
        start[k] += 1;
    }
    out
}

impl Analysis {
    fn new(
        dim: usize,
        rows: &[usize],
        cols: &[usize],
        method: SparseLdltMethod,
    ) -> Result<Self, LinearSolverError> {
        let LowerCsc {
            col_ptr,
            row_idx,
            distinct,
        } = lower_csc(dim, rows, cols)?;
        let structure = SymbolicSparseColMatRef::new_checked(dim, dim, &col_ptr, None, &row_idx);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: match method {
                SparseLdltMethod::Auto => SupernodalThreshold::AUTO,
                SparseLdltMethod::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
                SparseLdltMethod::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
            },
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(structure, Side::Lower, SymmetricOrdering::Amd, params)
            .map_err(|e| LinearSolverError::InvalidStructure(format!("symbolic analysis failed: {e:?}")))?;
        let (perm_fwd, perm_inv) = match symbolic.perm() {
            Some(p) => (p.arrays().0.to_vec(), p.arrays().1.to_vec()),
            None => ((0..dim).collect(), (0..dim).collect()),
        };
        // `permute` indexes with them unchecked.
        let inverse = |i: usize| perm_fwd.get(i).and_then(|&j| perm_inv.get(j)) == Some(&i);
        if perm_fwd.len() != dim || perm_inv.len() != dim || !(0..dim).all(inverse) {
            return Err(LinearSolverError::InvalidStructure(
                "the ordering is not a permutation".into(),
            ));
        }
        let supernodal = matches!(symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_));

        // Permuted structure, in the triangle the numeric kernel reads.
        let n_distinct = row_idx.len();
        let mut perm_row = vec![0usize; n_distinct];
        let mut perm_col = vec![0usize; n_distinct];
        for j in 0..dim {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let (a, b) = (perm_inv[row_idx[p]], perm_inv[j]);
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                (perm_row[p], perm_col[p]) = if supernodal { (hi, lo) } else { (lo, hi) };
            }
        }
        let by_row = counting_sort(dim, n_distinct, |p| perm_row[p], 0..n_distinct);
        let by_col = counting_sort(dim, n_distinct, |p| perm_col[p], by_row.into_iter());
        let mut a_col_ptr = vec![0usize; dim + 1];
        let mut a_row_idx = vec![0usize; n_distinct];
        let mut distinct_slot = vec![0usize; n_distinct];
        let mut diag_slot = vec![NONE; dim];
        for (s, &p) in by_col.iter().enumerate() {
            a_row_idx[s] = perm_row[p];
            a_col_ptr[perm_col[p] + 1] += 1;
            distinct_slot[p] = s;
            if perm_row[p] == perm_col[p] {
                diag_slot[perm_row[p]] = s;
            }
        }
        for j in 0..dim {
            a_col_ptr[j + 1] += a_col_ptr[j];
        }
        let a_structure = SymbolicSparseColMat::new_checked(dim, dim, a_col_ptr, None, a_row_idx);
        // Each slot is written from its first triplet and the repeats are added after, in the
        // input's order: the same sums, in the same order, as adding every triplet to a zeroed
        // slot, without zeroing the slots or reading them back.
        let mut first = vec![NONE; n_distinct];
        let mut repeats = Vec::new();
        for (t, &p) in distinct.iter().enumerate() {
            let s = distinct_slot[p];
            if first[s] == NONE {
                first[s] = t;
            } else {
                repeats.push((s, t));
            }
        }

        let kernel = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let input = InputMap {
                    col_ptr: a_structure.col_ptr(),
                    row_idx: a_structure.row_idx(),
                    first: &first,
                    repeats: &repeats,
                    n_values: rows.len(),
                };
                Kernel::Simplicial(UpLooking::new(s, &input)?)
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let mut d_pos = Vec::with_capacity(dim);
                for k in 0..s.n_supernodes() {
                    let begin = s.supernode_begin()[k];
                    let ncols = s.supernode_end()[k] - begin;
                    let nrows = ncols + s.supernode(k).pattern().len();
                    // Column-major block, D on the diagonal of its top square.
                    let base = s.col_ptr_for_val()[k];
                    d_pos.extend((0..ncols).map(|j| base + j * nrows + j));
                }
                let factor_req = supernodal::factorize_supernodal_numeric_ldlt_scratch::<usize, f64>(
                    s,
                    Par::Seq,
                    Spec::default(),
                );
                let solve_req = s.solve_in_place_scratch::<f64>(1, Par::Seq);
                let mem = MemBuffer::try_new(StackReq::or(factor_req, solve_req)).map_err(|_| {
                    LinearSolverError::InvalidStructure("out of memory for the workspace".into())
                })?;
                Kernel::Supernodal(Supernodal {
                    l_values: vec![0.0; s.len_val()],
                    d_pos,
                    diag_slot,
                    mem,
                    symbolic,
                })
            }
        };
        Ok(Self {
            dim,
            n_entries: rows.len(),
            perm_fwd,
            perm_inv,
            a_structure,
            a_values: vec![0.0; n_distinct],
            first,
            repeats,
            magnitude: vec![0.0; dim],
            kernel,
            x: vec![0.0; dim],
            pivoting: None,
            pivoted: false,
        })
    }

    fn factorize(
        &mut self,
        values: &[f64],
        zero_pivot_tol: f64,
        fallback: bool,
    ) -> Result<Inertia, LinearSolverError> {
        if values.len() != self.n_entries {
            return Err(LinearSolverError::InvalidStructure(format!(
                "{} values for a structure of {} entries",
                values.len(),
                self.n_entries
            )));
        }
        self.pivoted = false;
        let fixed = match &mut self.kernel {
            // The kernel reads `values` itself, and finds non-finite ones.
            Kernel::Simplicial(k) => k.factorize(values, zero_pivot_tol),
            Kernel::Supernodal(_) => {
                self.gather(values)?;
                self.factorize_supernodal(zero_pivot_tol)
            }
        };
        match fixed {
            Ok(inertia) if inertia.zero == 0 => Ok(inertia),
            // A zero pivot in the fixed order: the same matrix again, with pivoting.
            Ok(_) | Err(LinearSolverError::Singular) if fallback => {
                // The up-looking kernel reads the upper triangle, and leaves `a_values` unset.
                let upper = matches!(self.kernel, Kernel::Simplicial(_));
                if upper {
                    // A non-finite value stops here (the supernodal path checks it first).
                    self.gather(values)?;
                }
                let a = self.a_structure.as_ref();
                let kernel = self
                    .pivoting
                    .get_or_insert_with(|| Pivoting::new(self.dim, a.col_ptr(), a.row_idx(), upper));
                let inertia = kernel.factorize(&self.a_values, zero_pivot_tol)?;
                self.pivoted = true;
                Ok(inertia)
            }
            fixed => fixed,
        }
    }

    /// The values of `P K Pᵀ` into `a_values`, or [`LinearSolverError::Singular`] if one is not
    /// finite.
    fn gather(&mut self, values: &[f64]) -> Result<(), LinearSolverError> {
        // Local slices: writing through `self` makes the compiler reload the pointers per entry.
        let a = &mut self.a_values[..];
        // `0.0 +` as in a sum into a zeroed slot: a `−0.0` entry becomes `+0.0`. Four slots per
        // step: the loop's own instructions are a third of the work at one.
        let (mut xs, mut ts) = (a.chunks_exact_mut(4), self.first.chunks_exact(4));
        for (x, t) in (&mut xs).zip(&mut ts) {
            x[0] = 0.0 + values[t[0]];
            x[1] = 0.0 + values[t[1]];
            x[2] = 0.0 + values[t[2]];
            x[3] = 0.0 + values[t[3]];
        }
        for (x, &t) in xs.into_remainder().iter_mut().zip(ts.remainder()) {
            *x = 0.0 + values[t];
        }
        for &(s, t) in &self.repeats {
            a[s] += values[t];
        }
        if crate::ipm::all_finite(a) {
            Ok(())
        } else {
            Err(LinearSolverError::Singular)
        }
    }

    /// The supernodal fixed-order factorization of the gathered values.
    fn factorize_supernodal(&mut self, zero_pivot_tol: f64) -> Result<Inertia, LinearSolverError> {
        let Kernel::Supernodal(k) = &mut self.kernel else {
            return Err(LinearSolverError::NotReady("inconsistent analysis"));
        };
        let a = SparseColMatRef::new(self.a_structure.as_ref(), &self.a_values);
        let SymbolicCholeskyRaw::Supernodal(s) = k.symbolic.raw() else {
            return Err(LinearSolverError::NotReady("inconsistent analysis"));
        };
        supernodal::factorize_supernodal_numeric_ldlt(
            &mut k.l_values,
            a,
            LdltRegularization::default(),
            s,
            Par::Seq,
            MemStack::new(&mut k.mem),
            Spec::default(),
        )
        // faer stops at an exactly zero or non-finite pivot.
        .map_err(|_| LinearSolverError::Singular)?;
        k.pivot_magnitudes(&self.a_values, &mut self.magnitude);
        let (mut zero, mut positive) = (0usize, 0usize);
        for (&p, &mag) in k.d_pos.iter().zip(&self.magnitude) {
            let d = k.l_values[p];
            if !d.is_finite() {
                return Err(LinearSolverError::Singular);
            }
            let z = d.abs() <= zero_pivot_tol * mag;
            zero += usize::from(z);
            positive += usize::from(!z & (d > 0.0));
        }
        Ok(Inertia {
            positive,
            negative: self.dim - zero - positive,
            zero,
        })
    }

    /// Checks that a vector has the matrix's dimension.
    fn check_len(&self, what: &str, len: usize) -> Result<(), LinearSolverError> {
        if len == self.dim {
            return Ok(());
        }
        Err(LinearSolverError::InvalidStructure(format!(
            "{what} of length {len} for a {}×{} matrix",
            self.dim, self.dim
        )))
    }

    fn solve(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        self.check_len("right-hand side", rhs.len())?;
        // SAFETY (both): the permutations' entries are below `dim` (checked in the analysis),
        // and `rhs` (checked above) and `x` have `dim` entries.
        unsafe { permute(&mut self.x, rhs, &self.perm_fwd) };
        self.solve_permuted()?;
        unsafe { permute(rhs, &self.x, &self.perm_inv) };
        Ok(())
    }

    fn solve_into(&mut self, rhs: &[f64], out: &mut [f64]) -> Result<(), LinearSolverError> {
        self.check_len("right-hand side", rhs.len())?;
        self.check_len("solution", out.len())?;
        // SAFETY (both): as in `solve`, with `out` checked too.
        unsafe { permute(&mut self.x, rhs, &self.perm_fwd) };
        self.solve_permuted()?;
        unsafe { permute(out, &self.x, &self.perm_inv) };
        Ok(())
    }

    /// Solves in place on the permuted right-hand side in `x`.
    fn solve_permuted(&mut self) -> Result<(), LinearSolverError> {
        match &mut self.kernel {
            _ if self.pivoted => {
                let kernel = self
                    .pivoting
                    .as_ref()
                    .ok_or(LinearSolverError::NotReady("inconsistent factorization"))?;
                kernel.solve(&mut self.x);
            }
            Kernel::Simplicial(k) => k.solve(&mut self.x),
            Kernel::Supernodal(k) => {
                let SymbolicCholeskyRaw::Supernodal(s) = k.symbolic.raw() else {
                    return Err(LinearSolverError::NotReady("inconsistent analysis"));
                };
                supernodal::SupernodalLdltRef::new(s, &k.l_values).solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut self.x, self.dim, 1),
                    Par::Seq,
                    MemStack::new(&mut k.mem),
                );
            }
        }
        Ok(())
    }
}

/// `out[k] = v[index[k]]`, four entries per step (the loop's own instructions were half of
/// the work at one), unchecked (the checks were a third of it).
///
/// # Safety
/// Every `index[k]` must be below `v.len()`.
unsafe fn permute(out: &mut [f64], v: &[f64], index: &[usize]) {
    debug_assert!(index.iter().all(|&i| i < v.len()));
    let (mut os, mut is) = (out.chunks_exact_mut(4), index.chunks_exact(4));
    for (o, i) in (&mut os).zip(&mut is) {
        // SAFETY (both loops): the caller guarantees the indices are in range.
        unsafe {
            o[0] = *v.get_unchecked(i[0]);
            o[1] = *v.get_unchecked(i[1]);
            o[2] = *v.get_unchecked(i[2]);
            o[3] = *v.get_unchecked(i[3]);
        }
    }
    for (o, &i) in os.into_remainder().iter_mut().zip(is.remainder()) {
        *o = unsafe { *v.get_unchecked(i) };
    }
}

impl Supernodal {
    /// Fill `mag` from the factor: `|a_kk| + Σ_j L_kj² |d_j|` for every pivot `k`.
    fn pivot_magnitudes(&self, a_values: &[f64], mag: &mut [f64]) {
        for (m, &s) in mag.iter_mut().zip(&self.diag_slot) {
            *m = if s == NONE { 0.0 } else { a_values[s].abs() };
        }
        let SymbolicCholeskyRaw::Supernodal(s) = self.symbolic.raw() else {
            return;
        };
        let l = &self.l_values;
        for k in 0..s.n_supernodes() {
            let start = s.supernode_begin()[k];
            let ncols = s.supernode_end()[k] - start;
            let pattern = s.supernode(k).pattern();
            let nrows = ncols + pattern.len();
            let block = &l[s.col_ptr_for_val()[k]..][..nrows * ncols];
            for (jj, col) in block.chunks_exact(nrows).enumerate() {
                let dj = col[jj].abs();
                for (r, &lij) in col.iter().enumerate().take(ncols).skip(jj + 1) {
                    mag[start + r] += lij * lij * dj;
                }
                for (&i, &lij) in pattern.iter().zip(&col[ncols..]) {
                    mag[i] += lij * lij * dj;
                }
            }
        }
    }
}

impl KktSolver for SparseLdlt {
    fn analyze(&mut self, dim: usize, rows: &[usize], cols: &[usize]) -> Result<(), LinearSolverError> {
        self.analysis = None;
        self.factorized = false;
        self.analysis = Some(Analysis::new(dim, rows, cols, self.method)?);
        Ok(())
    }

    fn factorize(&mut self, values: &[f64]) -> Result<Inertia, LinearSolverError> {
        self.factorized = false;
        let analysis = self
            .analysis
            .as_mut()
            .ok_or(LinearSolverError::NotReady("factorize before analyze"))?;
        let inertia = analysis.factorize(values, self.zero_pivot_tol, self.fallback)?;
        self.factorized = true;
        Ok(inertia)
    }

    fn last_factorization_pivoted(&self) -> bool {
        self.factorized && self.analysis.as_ref().is_some_and(|a| a.pivoted)
    }

    fn solve(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        self.factorized_analysis()?.solve(rhs)
    }

    fn solve_into(&mut self, rhs: &[f64], x: &mut [f64]) -> Result<(), LinearSolverError> {
        self.factorized_analysis()?.solve_into(rhs, x)
    }
}

#[cfg(test)]
mod tests {
    use super::super::pivoting::tests::RESIDUAL;
    use super::super::test_support::{
        check_misuse, eigen_inertia, factor_and_solve, inertia, random_kkt, refactor_and_solve, Kind, Rng,
        Triplets,
    };
    use super::super::DenseBunchKaufman;
    use super::*;

    const METHODS: [SparseLdltMethod; 3] = [
        SparseLdltMethod::Auto,
        SparseLdltMethod::Simplicial,
        SparseLdltMethod::Supernodal,
    ];

    #[test]
    fn quasi_definite_inertia_and_residual() {
        let mut rng = Rng::new(1);
        for &(n, m) in &[(1, 0), (3, 1), (20, 8), (60, 40), (150, 90)] {
            let t = random_kkt(&mut rng, n, m, Kind::QuasiDefinite);
            let (reference, _) = eigen_inertia(&t.dense(), 1e-12);
            assert_eq!(reference, inertia(n, m, 0));
            for method in METHODS {
                let mut solver = SparseLdlt::with_method(method);
                let (found, residual) = factor_and_solve(&mut solver, &t, &mut rng);
                assert_eq!(found, reference, "n={n} m={m} {method:?}");
                assert!(residual < 1e-13, "n={n} m={m} {method:?}: residual {residual:e}");
            }
        }
    }

    #[test]
    fn indefinite_inertia_matches_eigenvalues_and_dense_solver() {
        let mut rng = Rng::new(2);
        let mut checked = 0;
        for trial in 0..40 {
            let n = 5 + rng.below(80);
            let m = rng.below(n);
            let t = random_kkt(&mut rng, n, m, Kind::Indefinite);
            let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
            // Nearly singular draws have no well-defined numerical found; skip them.
            if min_rel < 1e-8 {
                continue;
            }
            checked += 1;
            let mut dense = DenseBunchKaufman::new();
            let (dense_inertia, dense_residual) = factor_and_solve(&mut dense, &t, &mut rng);
            assert_eq!(dense_inertia, reference, "trial {trial}: dense");
            assert!(
                dense_residual < 1e-13,
                "trial {trial}: dense residual {dense_residual:e}"
            );
            for method in METHODS {
                let mut solver = SparseLdlt::with_method(method);
                let (found, residual) = factor_and_solve(&mut solver, &t, &mut rng);
                assert_eq!(found, reference, "trial {trial} n={n} m={m} {method:?}");
                // No pivoting: growth in L is not bounded, so the residual is only checked
                // loosely here; the caller refines iteratively.
                assert!(residual < 1e-9, "trial {trial} {method:?}: residual {residual:e}");
            }
        }
        assert!(checked >= 30, "only {checked} well-conditioned draws");
    }

    #[test]
    fn unregularized_constraint_block_factors_with_the_right_inertia() {
        // With δc = 0 a constraint row may be eliminated before any of its variables and give
        // an exactly zero pivot in the fixed order although the matrix is nonsingular: the
        // pivoting fallback must then factor it, with the inertia of the eigenvalues.
        let mut rng = Rng::new(5);
        let (mut checked, mut pivoted) = (0, 0);
        for trial in 0..40 {
            let n = 5 + rng.below(80);
            let m = 1 + rng.below(n);
            let t = random_kkt(&mut rng, n, m, Kind::IndefiniteUnregularized);
            let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
            if min_rel < 1e-8 {
                continue;
            }
            let mut dense = DenseBunchKaufman::new();
            assert_eq!(
                factor_and_solve(&mut dense, &t, &mut rng).0,
                reference,
                "trial {trial}: dense"
            );
            for method in METHODS {
                let mut solver = SparseLdlt::with_method(method);
                let (found, residual) = factor_and_solve(&mut solver, &t, &mut rng);
                assert_eq!(found, reference, "trial {trial} {method:?}");
                assert!(residual < 1e-9, "trial {trial} {method:?}: residual {residual:e}");
                checked += 1;
                pivoted += usize::from(solver.last_factorization_pivoted());
            }
        }
        assert!(
            checked >= 60 && pivoted > 0,
            "checked {checked}, pivoted {pivoted}"
        );
    }

    /// A KKT matrix whose constraint rows AMD eliminates first: each constraint touches one or
    /// two variables (degree ≤ 2) and each variable has four Hessian neighbours on a cycle
    /// (degree ≥ 5), so with `δc = 0` the fixed order's first pivot is an exact zero. The
    /// Hessian is indefinite, with some zero diagonal entries.
    fn constraints_first_by_amd(rng: &mut Rng, n: usize, m: usize, delta_c: bool) -> Triplets {
        let mut t = Triplets::new(n + m);
        for i in 0..n {
            let d = if rng.uniform() < 0.2 {
                0.0
            } else {
                rng.range(-2.0, 2.0)
            };
            t.push(i, i, d);
            for k in 1..=2 {
                t.push(i, (i + k) % n, rng.range(-1.0, 1.0));
            }
        }
        for k in 0..m {
            let j = (k * n) / m;
            t.push(n + k, j, rng.range(0.5, 2.0));
            if rng.uniform() < 0.5 {
                t.push(n + k, (j + 1) % n, rng.range(-2.0, 2.0));
            }
            let dc = if delta_c && rng.uniform() < 0.5 {
                rng.range(0.0, 0.5)
            } else {
                0.0
            };
            t.push(n + k, n + k, -dc);
        }
        t
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(100))]
        /// Constraint rows first in AMD's order, `δc = 0` on all (or about half) of them: every
        /// nonsingular draw factors (through the fallback when all are zero) with the inertia
        /// of Bunch–Kaufman and the eigenvalues and solves to the residual of the pivoting
        /// kernel's tests.
        #[test]
        fn constraint_first_matrices_factor_through_the_fallback(
            seed in 0u64..1 << 40,
            n in 5usize..60,
            frac in 0.05f64..1.0,
            delta_c in proptest::bool::ANY,
        ) {
            let mut rng = Rng::new(seed);
            let m = ((n as f64 * frac) as usize).clamp(1, n);
            let t = constraints_first_by_amd(&mut rng, n, m, delta_c);
            let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
            proptest::prop_assume!(min_rel > 1e-8);
            let mut dense = DenseBunchKaufman::new();
            proptest::prop_assert_eq!(factor_and_solve(&mut dense, &t, &mut rng).0, reference);
            for method in METHODS {
                let mut solver = SparseLdlt::with_method(method);
                let (found, residual) = factor_and_solve(&mut solver, &t, &mut rng);
                proptest::prop_assert_eq!(found, reference, "{:?}", method);
                proptest::prop_assert!(residual < RESIDUAL, "{:?}: residual {:e}", method, residual);
                if !delta_c {
                    proptest::prop_assert!(solver.last_factorization_pivoted(), "{:?}", method);
                }
            }
        }
    }

    #[test]
    fn rank_deficient_constraint_first_matrices_are_singular() {
        let mut rng = Rng::new(9);
        for _ in 0..20 {
            let (n, m) = (30, 10);
            let mut t = constraints_first_by_amd(&mut rng, n, m, false);
            // Constraint m − 1 repeats constraint 0 (J rank-deficient, δc = 0).
            let row0: Vec<(usize, f64)> = (0..t.rows.len())
                .filter(|&k| t.rows[k] == n && t.cols[k] < n)
                .map(|k| (t.cols[k], t.vals[k]))
                .collect();
            for k in 0..t.rows.len() {
                if t.rows[k] == n + m - 1 && t.cols[k] < n {
                    t.vals[k] = 0.0;
                }
            }
            for (j, v) in row0 {
                t.push(n + m - 1, j, v);
            }
            for method in METHODS {
                let mut solver = SparseLdlt::with_method(method);
                solver.analyze(t.dim, &t.rows, &t.cols).unwrap();
                // The fixed order fails first, so the fallback must find the true zero pivot.
                let found = solver.factorize(&t.vals).unwrap();
                assert!(found.zero >= 1, "{method:?}: {found:?}");
                assert!(solver.last_factorization_pivoted(), "{method:?}");
            }
        }
    }

    #[test]
    fn duplicates_are_summed() {
        // K = [4 1 0; 1 3 2; 0 2 -5] given with split entries and a repeated diagonal.
        let rows = [0, 1, 0, 1, 2, 1, 2, 2, 1];
        let cols = [0, 0, 0, 1, 1, 0, 2, 2, 1];
        let vals = [3.0, 0.25, 1.0, 3.5, 2.0, 0.75, -2.0, -3.0, -0.5];
        let x_true = [1.0, -2.0, 0.5];
        // b = K x_true.
        let b = [
            4.0 * 1.0 + 1.0 * -2.0,
            1.0 * 1.0 + 3.0 * -2.0 + 2.0 * 0.5,
            2.0 * -2.0 - 5.0 * 0.5,
        ];
        for method in METHODS {
            let mut solver = SparseLdlt::with_method(method);
            solver.analyze(3, &rows, &cols).unwrap();
            let found = solver.factorize(&vals).unwrap();
            assert_eq!(found, inertia(2, 1, 0));
            let mut x = b;
            solver.solve(&mut x).unwrap();
            for (xi, ti) in x.iter().zip(&x_true) {
                assert!((xi - ti).abs() < 1e-14, "{x:?}");
            }
        }
    }

    #[test]
    fn non_finite_values_fail_without_the_fallback() {
        // The matrix of `duplicates_are_summed`: the fixed order itself must refuse a
        // non-finite value anywhere, and repeats whose sum overflows (triplets 0 and 2 are
        // both K[0,0]).
        let rows = [0, 1, 0, 1, 2, 1, 2, 2, 1];
        let cols = [0, 0, 0, 1, 1, 0, 2, 2, 1];
        let vals = [3.0, 0.25, 1.0, 3.5, 2.0, 0.75, -2.0, -3.0, -0.5];
        for method in METHODS {
            let mut solver = SparseLdlt {
                fallback: false,
                ..SparseLdlt::with_method(method)
            };
            solver.analyze(3, &rows, &cols).unwrap();
            assert!(solver.factorize(&vals).is_ok());
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for t in 0..vals.len() {
                    let mut v = vals;
                    v[t] = bad;
                    assert_eq!(
                        solver.factorize(&v),
                        Err(LinearSolverError::Singular),
                        "{method:?} {t} {bad}"
                    );
                }
            }
            let mut v = vals;
            (v[0], v[2]) = (f64::MAX, f64::MAX);
            assert_eq!(
                solver.factorize(&v),
                Err(LinearSolverError::Singular),
                "{method:?}"
            );
        }
    }

    #[test]
    fn singular_matrices_are_reported() {
        // Two identical constraint rows and δc = 0: rank deficient.
        let rows = [0, 1, 2, 2, 3, 3, 2, 3];
        let cols = [0, 1, 0, 1, 0, 1, 2, 3];
        let vals = [1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0];
        for method in METHODS {
            let mut solver = SparseLdlt::with_method(method);
            solver.analyze(4, &rows, &cols).unwrap();
            match solver.factorize(&vals) {
                Err(LinearSolverError::Singular) => {
                    assert!(matches!(
                        solver.solve(&mut [0.0; 4]),
                        Err(LinearSolverError::NotReady(_))
                    ));
                }
                Ok(found) => assert!(found.zero >= 1, "{method:?}: {found:?}"),
                Err(e) => panic!("{e}"),
            }
        }
        // A zero row and column.
        let mut solver = SparseLdlt::new();
        solver.analyze(3, &[0, 1, 2, 1], &[0, 1, 2, 0]).unwrap();
        let r = solver.factorize(&[1.0, 0.0, 2.0, 0.0]);
        assert!(matches!(r, Err(LinearSolverError::Singular)) || r.unwrap().zero == 1);
        // Non-finite input.
        assert_eq!(
            solver.factorize(&[1.0, f64::NAN, 2.0, 0.0]),
            Err(LinearSolverError::Singular)
        );
        assert_eq!(
            solver.factorize(&[1.0, 1.0, f64::INFINITY, 0.0]),
            Err(LinearSolverError::Singular)
        );
        // A pivot left by cancellation counts as zero: [1 1; 1 1+1e-15] ⊕ [2].
        let nearly_singular = [1.0, 1.0 + 1e-15, 2.0, 1.0];
        let found = solver.factorize(&nearly_singular).unwrap();
        assert_eq!(found, inertia(2, 0, 1));
        solver.set_zero_pivot_tolerance(0.0);
        let found = solver.factorize(&nearly_singular).unwrap();
        assert_eq!(found, inertia(3, 0, 0));
        // A small pivot that is small by scaling only is not zero.
        solver.set_zero_pivot_tolerance(DEFAULT_ZERO_PIVOT_TOLERANCE);
        let found = solver.factorize(&[1.0, 1e-17, 2.0, 0.0]).unwrap();
        assert_eq!(found, inertia(3, 0, 0));
    }

    #[test]
    fn small_pivots_from_scaling_are_not_zero() {
        // An active bound (Σ = 1e10) next to a constraint with δc = 1e-12: in either elimination
        // order the pivots (1e10 then ≈ −1e−10, or −1e−12 then ≈ 1e12) are tiny or huge against
        // the matrix but exact. Eigenvalues ≈ 1e10, −1e−10, and those of [4 1; 1 −1e-6].
        let rows = [0, 1, 1, 2, 3, 3, 3];
        let cols = [0, 0, 1, 2, 2, 3, 0];
        let vals = [1e10, 1.0, -1e-12, 4.0, 1.0, -1e-6, 0.0];
        for method in METHODS {
            let mut solver = SparseLdlt::with_method(method);
            solver.analyze(4, &rows, &cols).unwrap();
            let found = solver.factorize(&vals).unwrap();
            assert_eq!(found, inertia(2, 2, 0), "{method:?}");
            // [1e12 1; 1 1e−12] is singular: whichever pivot comes second cancels.
            match solver.factorize(&[1e12, 1.0, 1e-12, 4.0, 1.0, -1e-6, 0.0]) {
                Ok(found) => assert_eq!(found, inertia(2, 1, 1), "{method:?}"),
                Err(e) => assert_eq!(e, LinearSolverError::Singular),
            }
        }
        let mut dense = DenseBunchKaufman::new();
        dense.analyze(4, &rows, &cols).unwrap();
        assert_eq!(dense.factorize(&vals).unwrap(), inertia(2, 2, 0));
    }

    #[test]
    fn refactorize_with_new_values() {
        let mut rng = Rng::new(3);
        let (n, m) = (70, 30);
        let t1 = random_kkt(&mut rng, n, m, Kind::QuasiDefinite);
        for method in METHODS {
            let mut solver = SparseLdlt::with_method(method);
            solver.analyze(t1.dim, &t1.rows, &t1.cols).unwrap();
            for round in 0..5 {
                let mut t = t1.clone();
                // Same structure, new values: perturb, and shift the Hessian diagonal (as δw
                // does) far enough negative in odd rounds to change the found.
                for v in &mut t.vals {
                    *v *= rng.range(0.5, 1.5);
                }
                if round % 2 == 1 {
                    for (k, (&r, &c)) in t.rows.iter().zip(&t.cols).enumerate() {
                        if r == c && r < n && k % 3 == 0 {
                            t.vals[k] -= 50.0;
                        }
                    }
                }
                let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
                assert!(min_rel > 1e-10);
                let (found, residual) = refactor_and_solve(&mut solver, &t, &mut rng);
                assert_eq!(found, reference, "{method:?} round {round}");
                assert!(residual < 1e-10, "{method:?} round {round}: {residual:e}");
            }
        }
    }

    #[test]
    fn solve_into_equals_the_in_place_solve() {
        let mut rng = Rng::new(11);
        let quasi_definite = random_kkt(&mut rng, 40, 15, Kind::QuasiDefinite);
        // Constraint-first with `δc = 0`: the pivoting fallback's solve.
        let pivoted = constraints_first_by_amd(&mut rng, 30, 12, false);
        for (t, methods, fallback) in [
            (&quasi_definite, &METHODS[..], false),
            (&pivoted, &METHODS[..1], true),
        ] {
            for &method in methods {
                let mut solver = SparseLdlt::with_method(method);
                solver.analyze(t.dim, &t.rows, &t.cols).unwrap();
                solver.factorize(&t.vals).unwrap();
                assert_eq!(solver.last_factorization_pivoted(), fallback, "{method:?}");
                let rhs: Vec<f64> = (0..t.dim).map(|_| rng.range(-1.0, 1.0)).collect();
                let mut in_place = rhs.clone();
                solver.solve(&mut in_place).unwrap();
                let mut into = vec![f64::NAN; t.dim];
                solver.solve_into(&rhs, &mut into).unwrap();
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&into), bits(&in_place), "{method:?}");
                let mut short = vec![0.0; t.dim - 1];
                assert!(solver.solve_into(&rhs, &mut short).is_err());
                assert!(solver.solve_into(&rhs[1..], &mut into).is_err());
            }
        }
    }

    #[test]
    fn misuse_is_an_error() {
        let mut solver = SparseLdlt::new();
        check_misuse(&mut solver);
        // Beyond the shared checks: a row index outside the matrix, index arrays of unequal
        // lengths, and a solve before the factorization of a new structure.
        assert!(matches!(
            solver.analyze(2, &[2], &[0]),
            Err(LinearSolverError::InvalidStructure(_))
        ));
        assert!(matches!(
            solver.analyze(2, &[0, 1], &[0]),
            Err(LinearSolverError::InvalidStructure(_))
        ));
        solver.analyze(2, &[0, 1], &[0, 1]).unwrap();
        assert!(matches!(
            solver.solve(&mut [1.0, 1.0]),
            Err(LinearSolverError::NotReady(_))
        ));
    }
}
