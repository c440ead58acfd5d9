//! Up-looking simplicial LDLᵀ on a structure fixed in advance.
//!
//! The numeric kernel of `faer`'s simplicial LDLᵀ recomputes each row's pattern (an elimination
//! tree walk) at every factorization. Here the structure of `L` comes from `faer`'s symbolic
//! analysis once, and the row patterns are stored with the positions their entries take in the
//! columns of `L`, so a factorization is a single pass of scatter, sparse triangular solve per
//! row and store. The pivot magnitudes used for zero-pivot detection are accumulated on the way.
//!
//! A row's entries in a run of columns sharing their rows above it (a [group](group_entries))
//! are done together, which saves index reads and loads and stores of the targets, not arithmetic: each
//! entry of the factor gets the operations of the textbook up-looking LDLᵀ in the same order,
//! so the factor is the same bit for bit (tested against one), whatever the ordering.

use faer::sparse::linalg::cholesky::simplicial::SymbolicSimplicialCholesky;

use super::{Inertia, LinearSolverError};

/// Factor `L D Lᵀ` of a permuted matrix, stored by columns with `D_kk` in place of the unit
/// diagonal of `L`.
pub(super) struct UpLooking {
    n: usize,
    /// Start of each column of `L` (its diagonal entry), `n + 1` entries.
    col_ptr: Vec<u32>,
    /// Row of each entry of `L`, increasing within a column.
    row_idx: Vec<u32>,
    /// Rows of the strict lower part of `L`: for row `k`, `row_ptr[k]..row_ptr[k + 1]` indexes
    /// `row_entries`, one per column `j < k` with `L_kj ≠ 0`, increasing in `j`.
    row_ptr: Vec<u32>,
    row_entries: Vec<RowEntry>,
    /// The columns in the forward solve's order, grouped (see [`column_groups`]).
    col_groups: Vec<ColGroup>,
    /// Entries of `L`, with `D_kk` at `col_ptr[k]`.
    values: Vec<f64>,
    /// `1 / D_kk`.
    d_inv: Vec<f64>,
    /// Dense accumulator, all zero between rows.
    work: Vec<f64>,
    /// `work` may hold leftovers of a factorization that did not end: one stopped by a zero
    /// pivot leaves it clean, so only a panic part-way through a row can.
    dirty: bool,
    /// The input values scattered into row `k` are `inputs[input_ptr[k]..input_ptr[k + 1]]`
    /// (see [`Input`]), `n + 1` entries.
    input_ptr: Vec<u32>,
    inputs: Vec<Input>,
    /// Length of the caller's value list.
    n_values: usize,
}

/// One value of the caller's list and the row of the accumulator it is added to. A row's
/// inputs are the first value of each of its slots, then the slots' other values in the
/// caller's order: each slot gets `0.0 + v_1 + v_2 + …`, the sum a zeroed slot would hold,
/// without a gathered copy of the matrix.
#[derive(Clone, Copy)]
struct Input {
    row: u32,
    value: u32,
}

/// Where the values of the permuted matrix's upper triangle come from: its structure by
/// columns (rows `≤` column, no duplicates), the caller's value of each slot's first term
/// (`first[s]`), and the other terms as `(slot, value)` in the order they are added.
pub(super) struct InputMap<'a> {
    pub(super) col_ptr: &'a [usize],
    pub(super) row_idx: &'a [usize],
    pub(super) first: &'a [usize],
    pub(super) repeats: &'a [(usize, usize)],
    /// Length of the value lists [`UpLooking::factorize`] will get.
    pub(super) n_values: usize,
}

/// Entry `L_kj` of a row of `L`: its column, where column `j`'s entries below the diagonal
/// start in `values`, and its own position there (the entries of column `j` above row `k` are
/// `start..pos`). Kept together so that the factorization reads one stream per row.
///
/// `width` says how the kernel does it: 1 alone, `w` or `FLAT + w` as the first of a chain or
/// flat [group](group_entries) of `w` entries, 0 as a later entry of a group.
#[derive(Clone, Copy)]
struct RowEntry {
    col: u32,
    width: u32,
    start: u32,
    pos: u32,
}

/// Widest group (see [`group_entries`]): wider ones spill registers and were slower.
const MAX_WIDTH: usize = 4;

/// Added to a flat group's width in [`RowEntry::width`] and [`ColGroup::width`] (see
/// [`group_entries`]). The codes are then 1–7 (and 0 for a group's later entries, never
/// dispatched), so the kernel's dispatch on `code & 7` is one table lookup, without a range
/// check.
const FLAT: u32 = 3;
const FLAT_2: u32 = FLAT + 2;
const FLAT_3: u32 = FLAT + 3;
const FLAT_4: u32 = FLAT + 4;

/// The width code of a group of `w` entries or columns (a chain or flat; 1 alone).
fn encode_width(w: usize, chain: bool) -> u32 {
    match w {
        1 => 1,
        _ if chain => w as u32,
        _ => FLAT + w as u32,
    }
}

/// A width code's group width and whether the group is flat.
#[cfg(test)]
fn decode_width(code: u32) -> (usize, bool) {
    if code > FLAT + 1 {
        ((code - FLAT) as usize, true)
    } else {
        (code as usize, false)
    }
}

/// The one decoding of a group width (1, `w` for a chain, `FLAT + w`): `$one` for a single
/// entry or column, else `$group!(w, chain)` with the width as a constant.
macro_rules! by_width {
    ($width:expr, $one:expr, $group:ident) => {
        match {
            let code: u32 = $width;
            debug_assert!((1..8).contains(&code), "width code {code}");
            code & 7
        } {
            1 => $one,
            2 => $group!(2, true),
            3 => $group!(3, true),
            4 => $group!(4, true),
            FLAT_2 => $group!(2, false),
            FLAT_3 => $group!(3, false),
            // The only other width the grouping makes.
            w => {
                debug_assert_eq!(w, FLAT_4);
                $group!(4, false)
            }
        }
    };
}

/// The rows' entries, with each group's first entry marked by the group's width and the
/// others by 0 (see [`RowEntry`]). `row_entries` must be valid single entries (checked in
/// [`UpLooking::new`]); grouping only marks them, so the kernel stays within the bounds checked
/// for them.
///
/// The entries `L_kj` of row `k` in columns `j_0 < … < j_{w−1}`, consecutive in the row, form a
/// group when each column's rows above `k` that come after `j_{w−1}` (the rows `S` of the last
/// column) are the same: they end each column's entries above `k`, and what precedes them are
/// rows among the group's own columns. A row then updates `S` in one pass for all `w` columns
/// (one index, one load and one store of each target instead of `w`), as runs of columns of a
/// supernode do, but also columns with equal patterns that are not a chain. The kernel does
/// two kinds, checked here: chains, where what precedes `S` in each column is all the group's
/// later columns, and flat groups, where nothing does.
fn group_entries(row_idx: &[usize], row_ptr: &[u32], row_entries: &mut [RowEntry]) {
    let n = row_ptr.len() - 1;
    // Positions of the rows above `k` of an entry's column.
    let above = |e: &RowEntry| e.start as usize..e.pos as usize;
    for k in 0..n {
        let row = &mut row_entries[row_ptr[k] as usize..row_ptr[k + 1] as usize];
        let mut t = 0;
        while t < row.len() {
            let mut w = 1;
            // A chain (each column's rows include all the group's later columns) or flat (no
            // column's rows include another's), as the kernel does only those two.
            let mut chain = false;
            while w < MAX_WIDTH && t + w < row.len() {
                let last = above(&row[t + w]);
                let shared = &row_idx[last.clone()];
                let fits = row[t..t + w].iter().all(|e| {
                    let r = above(e);
                    r.len() >= shared.len() && row_idx[r.end - shared.len()..r.end] == *shared
                });
                if !fits {
                    break;
                }
                // Rows of column `q` before the shared ones.
                let internal = |q: usize| {
                    let r = above(&row[t + q]);
                    &row_idx[r.start..r.end - shared.len()]
                };
                let is_chain = (0..w).all(|q| {
                    let later = row[t + q + 1..=t + w].iter().map(|e| e.col as usize);
                    internal(q).iter().copied().eq(later)
                });
                let is_flat = (0..w).all(|q| internal(q).is_empty());
                if !(is_chain && (w == 1 || chain) || is_flat && !chain) {
                    break;
                }
                chain = is_chain;
                w += 1;
            }
            row[t].width = encode_width(w, chain);
            for e in &mut row[t + 1..t + w] {
                e.width = 0;
            }
            t += w;
        }
    }
}

/// Consecutive columns `j_0, …, j_0 + w − 1` of `L` whose patterns end with the same rows
/// `S` (the last column's pattern), preceded by the group's later columns (a chain, as in a
/// supernode) or by nothing (flat): the forward solve updates `S` in one pass for all `w`.
/// `width` is 1, `w` or `FLAT + w`.
#[derive(Clone, Copy)]
struct ColGroup {
    col: u32,
    width: u32,
}

/// The columns of `L` in groups of at most [`MAX_WIDTH`] (see [`ColGroup`]), in order.
fn column_groups(col_ptr: &[usize], row_idx: &[usize]) -> Vec<ColGroup> {
    let n = col_ptr.len() - 1;
    let pattern = |j: usize| &row_idx[col_ptr[j] + 1..col_ptr[j + 1]];
    let mut groups = Vec::new();
    let mut j = 0;
    while j < n {
        let (mut w, mut chain) = (1, false);
        while w < MAX_WIDTH && j + w < n {
            let last = pattern(j + w);
            let fits = |chain: bool| {
                (0..w).all(|q| {
                    let p = pattern(j + q);
                    let internal = if chain { w - q } else { 0 };
                    p.len() == internal + last.len()
                        && p[internal..] == *last
                        && (!chain || p[..internal].iter().copied().eq(j + q + 1..=j + w))
                })
            };
            if fits(true) && (w == 1 || chain) {
                chain = true;
            } else if chain || !fits(false) {
                break;
            }
            w += 1;
        }
        let width = encode_width(w, chain);
        // `n` fits in u32: the factor's entry count does (checked in `new`).
        groups.push(ColGroup { col: j as u32, width });
        j += w;
    }
    groups
}

/// The inputs of each row (see [`Input`]), checked against the structure the kernel's
/// unchecked scatter relies on: rows at most the column, values within `n_values`.
fn scatter_inputs(n: usize, input: &InputMap) -> Result<(Vec<u32>, Vec<Input>), LinearSolverError> {
    let bad = || LinearSolverError::InvalidStructure("inconsistent input map of the factorization".into());
    let (col_ptr, row_idx) = (input.col_ptr, input.row_idx);
    let n_slots = row_idx.len();
    if col_ptr.len() != n + 1
        || col_ptr[0] != 0
        || col_ptr[n] != n_slots
        || col_ptr.windows(2).any(|w| w[0] > w[1])
        || input.first.len() != n_slots
    {
        return Err(bad());
    }
    let mut slot_col = vec![0usize; n_slots];
    for k in 0..n {
        slot_col[col_ptr[k]..col_ptr[k + 1]].fill(k);
    }
    // Each column's repeats, in the order given.
    let mut n_repeats = vec![0usize; n + 1];
    for &(slot, _) in input.repeats {
        n_repeats[*slot_col.get(slot).ok_or_else(bad)? + 1] += 1;
    }
    for k in 0..n {
        n_repeats[k + 1] += n_repeats[k];
    }
    let mut repeats = vec![(0, 0); input.repeats.len()];
    for &(slot, value) in input.repeats {
        let k = slot_col[slot];
        repeats[n_repeats[k]] = (slot, value);
        n_repeats[k] += 1;
    }
    let mut input_ptr = Vec::with_capacity(n + 1);
    let mut inputs = Vec::with_capacity(n_slots + repeats.len());
    let mut next_repeat = 0;
    input_ptr.push(0);
    for k in 0..n {
        let column = (col_ptr[k]..col_ptr[k + 1]).map(|s| (s, input.first[s]));
        let column_repeats = repeats[next_repeat..n_repeats[k]].iter().copied();
        next_repeat = n_repeats[k];
        for (slot, value) in column.chain(column_repeats) {
            let row = row_idx[slot];
            if row > k || value >= input.n_values {
                return Err(bad());
            }
            // In range: `row ≤ k < n ≤ nnz` (each column holds its diagonal; `new` rejects any
            // other layout) and `value < n_values`, both of which `new` checked fit in u32.
            inputs.push(Input {
                row: row as u32,
                value: value as u32,
            });
        }
        let len = u32::try_from(inputs.len()).map_err(|_| bad())?;
        input_ptr.push(len);
    }
    Ok((input_ptr, inputs))
}

impl UpLooking {
    /// Take the structure of `L` from `faer`'s simplicial symbolic factor, and where the
    /// matrix's values come from (`input`, on the same structure as the symbolic analysis).
    pub(super) fn new(
        symbolic: &SymbolicSimplicialCholesky<usize>,
        input: &InputMap,
    ) -> Result<Self, LinearSolverError> {
        let n = symbolic.nrows();
        let (col_ptr, row_idx) = (symbolic.col_ptr(), symbolic.row_idx());
        let nnz = row_idx.len();
        if u32::try_from(nnz).is_err() || u32::try_from(input.n_values).is_err() {
            return Err(LinearSolverError::InvalidStructure(format!(
                "the factor would have {nnz} entries and the matrix {} input values, more than this solver indexes",
                input.n_values
            )));
        }
        let (input_ptr, inputs) = scatter_inputs(n, input)?;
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
        let mut row_entries = vec![
            RowEntry {
                col: 0,
                width: 1,
                start: 0,
                pos: 0
            };
            n_off
        ];
        let mut next: Vec<u32> = row_ptr[..n].to_vec();
        for j in 0..n {
            let (c0, c1) = (col_ptr[j] + 1, col_ptr[j + 1]);
            for (p, &i) in (c0..c1).zip(&row_idx[c0..c1]) {
                let q = next[i] as usize;
                // In range: `nnz` fits in u32 (checked above).
                row_entries[q] = RowEntry {
                    col: j as u32,
                    width: 1,
                    start: c0 as u32,
                    pos: p as u32,
                };
                next[i] += 1;
            }
        }
        // What the unchecked factorization relies on (true of any valid factor structure).
        for k in 0..n {
            for e in &row_entries[row_ptr[k] as usize..row_ptr[k + 1] as usize] {
                let (j, c0, p) = (e.col as usize, e.start as usize, e.pos as usize);
                if j >= k || c0 != col_ptr[j] + 1 || p < c0 || p >= col_ptr[j + 1] {
                    return Err(LinearSolverError::InvalidStructure(
                        "inconsistent row patterns of the symbolic factor".into(),
                    ));
                }
            }
        }
        group_entries(row_idx, &row_ptr, &mut row_entries);
        let col_groups = column_groups(col_ptr, row_idx);
        Ok(Self {
            n,
            col_ptr: col_ptr.iter().map(|&p| p as u32).collect(),
            row_idx: row_idx.iter().map(|&i| i as u32).collect(),
            row_ptr,
            row_entries,
            col_groups,
            values: vec![0.0; nnz],
            d_inv: vec![0.0; n],
            work: vec![0.0; n],
            dirty: false,
            input_ptr,
            inputs,
            n_values: input.n_values,
        })
    }

    /// Number of stored entries of `L` (diagonal included).
    pub(super) fn len(&self) -> usize {
        self.values.len()
    }

    /// Factorize the matrix whose values are `values` (see [`InputMap`]) and count the signs
    /// of the pivots: a pivot with `|d_kk| ≤ zero_pivot_tol · (|a_kk| + Σ_j L_kj² |D_jj|)`
    /// counts as zero.
    ///
    /// An exactly zero or non-finite pivot stops the factorization with
    /// [`LinearSolverError::Singular`], and so does any non-finite value (or sum of a slot's
    /// values): each is added into the accumulator of its row `k`, and a non-finite `x_i` makes
    /// `d_kk` non-finite (its `L_ki² D_ii` term is, and no later term makes it finite again).
    pub(super) fn factorize(
        &mut self,
        values: &[f64],
        zero_pivot_tol: f64,
    ) -> Result<Inertia, LinearSolverError> {
        self.factorize_rows::<false>(values, zero_pivot_tol, &mut [])
    }

    /// [`UpLooking::factorize`], storing `|a_kk| + Σ_j L_kj² |D_jj|` in `magnitude[k]`.
    #[cfg(test)]
    fn factorize_with_magnitudes(
        &mut self,
        values: &[f64],
        zero_pivot_tol: f64,
        magnitude: &mut [f64],
    ) -> Result<Inertia, LinearSolverError> {
        assert_eq!(magnitude.len(), self.n);
        self.factorize_rows::<true>(values, zero_pivot_tol, magnitude)
    }

    /// The factorization, with `MAGNITUDE` storing the pivot magnitudes (then `magnitude` has
    /// `n` entries).
    #[inline(always)]
    fn factorize_rows<const MAGNITUDE: bool>(
        &mut self,
        values: &[f64],
        zero_pivot_tol: f64,
        magnitude: &mut [f64],
    ) -> Result<Inertia, LinearSolverError> {
        let n = self.n;
        // Makes the unchecked writes of the magnitudes sound; folds away without them.
        if MAGNITUDE {
            assert_eq!(magnitude.len(), n);
        }
        if values.len() != self.n_values {
            return Err(LinearSolverError::InvalidStructure(format!(
                "{} values for a structure of {} entries",
                values.len(),
                self.n_values
            )));
        }
        // A previous factorization may have stopped halfway (see `dirty`).
        if self.dirty {
            self.work.fill(0.0);
        }
        self.dirty = true;
        let Self {
            col_ptr,
            row_idx,
            row_ptr,
            row_entries,
            values: l_values,
            d_inv,
            work,
            input_ptr,
            inputs,
            ..
        } = self;
        let x = &mut work[..n];
        // Counted without branches: the signs of the pivots follow no pattern.
        let (mut zero, mut positive) = (0usize, 0usize);
        for k in 0..n {
            // SAFETY: `new` checked for every entry `j < k < n` and
            // `col_ptr[j] < start ≤ pos < col_ptr[j + 1] ≤ values.len()`, and every row of `L`
            // below `n`; `work` and `d_inv` have `n` entries; `row_ptr` has `n + 1` entries,
            // increasing up to `row_entries.len()`, and each column has its diagonal entry
            // first, so `col_ptr[k] < col_ptr[k + 1] ≤ values.len()`. `input_ptr` has `n + 1`
            // entries, increasing up to `inputs.len()`, and every input's row is at most `k`
            // and its value below `n_values = values.len()` (checked in `scatter_inputs` and
            // above); `magnitude` has `n` entries when it is written (`MAGNITUDE`).
            unsafe {
                let (i0, i1) = (*input_ptr.get_unchecked(k), *input_ptr.get_unchecked(k + 1));
                // Two per turn, one after the other (two may share a slot): the loop's own
                // bookkeeping was a third of the work.
                let mut pairs = inputs.get_unchecked(i0 as usize..i1 as usize).chunks_exact(2);
                for p in &mut pairs {
                    let (a, b) = (p.get_unchecked(0), p.get_unchecked(1));
                    *x.get_unchecked_mut(a.row as usize) += *values.get_unchecked(a.value as usize);
                    *x.get_unchecked_mut(b.row as usize) += *values.get_unchecked(b.value as usize);
                }
                for a in pairs.remainder() {
                    *x.get_unchecked_mut(a.row as usize) += *values.get_unchecked(a.value as usize);
                }
                let (r0, r1) = (*row_ptr.get_unchecked(k), *row_ptr.get_unchecked(k + 1));
                let (d, mag) = factor_row(
                    x,
                    l_values,
                    d_inv,
                    row_idx,
                    row_entries.get_unchecked(r0 as usize..r1 as usize),
                    k,
                );
                // Zero, or infinite or NaN (then `d - d` is NaN).
                #[allow(clippy::eq_op)]
                if d == 0.0 || d - d != 0.0 {
                    return Err(LinearSolverError::Singular);
                }
                *l_values.get_unchecked_mut(*col_ptr.get_unchecked(k) as usize) = d;
                *d_inv.get_unchecked_mut(k) = d.recip();
                let z = d.abs() <= zero_pivot_tol * mag;
                zero += usize::from(z);
                positive += usize::from(!z & (d > 0.0));
                if MAGNITUDE {
                    *magnitude.get_unchecked_mut(k) = mag;
                }
            }
        }
        self.dirty = false;
        Ok(Inertia {
            positive,
            negative: n - zero - positive,
            zero,
        })
    }

    /// The pivot `D_kk`.
    #[cfg(test)]
    fn pivot(&self, k: usize) -> f64 {
        self.values[self.col_ptr[k] as usize]
    }

    /// Solve `L D Lᵀ x = b` in place.
    pub(super) fn solve(&self, x: &mut [f64]) {
        let n = self.n;
        // The kernels below rely on `x` having exactly `n` entries.
        let x = &mut x[..n];
        let (row_idx, values) = (&self.row_idx[..], &self.values[..]);
        // SAFETY (both loops): `new` checked that each column of `L` starts with its diagonal
        // entry, within `row_idx` (as long as `values`), and that its rows are below `n`;
        // `j < n = x.len() = d_inv.len()`, and the groups, made by `column_groups` from those
        // columns, end by `n` and have the patterns `forward_group` relies on.
        let (col_ptr, d_inv) = (&self.col_ptr[..], &self.d_inv[..]);
        for g in &self.col_groups {
            let j = g.col as usize;
            macro_rules! group {
                ($w:expr, $chain:expr) => {
                    unsafe { forward_group::<$w, $chain>(x, col_ptr, row_idx, values, d_inv, j) }
                };
            }
            by_width!(
                g.width,
                unsafe {
                    let xj = *x.get_unchecked(j);
                    if xj != 0.0 {
                        let (c0, c1) = (
                            *col_ptr.get_unchecked(j) as usize + 1,
                            *col_ptr.get_unchecked(j + 1) as usize,
                        );
                        axpy_scatter(
                            x,
                            row_idx.get_unchecked(c0..c1),
                            values.get_unchecked(c0..c1),
                            -xj,
                        );
                    }
                    *x.get_unchecked_mut(j) = xj * *d_inv.get_unchecked(j);
                },
                group
            )
        }
        for (j, c) in self.col_ptr.windows(2).enumerate().rev() {
            let (c0, c1) = (c[0] as usize + 1, c[1] as usize);
            unsafe {
                let dot = dot_gather(x, row_idx.get_unchecked(c0..c1), values.get_unchecked(c0..c1));
                *x.get_unchecked_mut(j) -= dot;
            }
        }
    }
}

/// The forward solve's columns `j0..j0 + W` (a [`ColGroup`]), as column by column: each
/// nonzero `x_j` updates the group's later columns, then the shared rows (in one pass when all
/// are nonzero, which keeps each target's updates in column order), and `x_j` is scaled by
/// `1 / D_jj`.
///
/// # Safety
/// As for the solve's loops, and `j0` a group made by [`column_groups`].
#[inline(always)]
unsafe fn forward_group<const W: usize, const CHAIN: bool>(
    x: &mut [f64],
    col_ptr: &[u32],
    row_idx: &[u32],
    values: &[f64],
    d_inv: &[f64],
    j0: usize,
) {
    // SAFETY: the caller guarantees every index below is in range (see `column_groups`).
    unsafe {
        let mut xs = [0.0; W];
        for (q, xq) in xs.iter_mut().enumerate() {
            *xq = *x.get_unchecked(j0 + q);
        }
        let end = |q: usize| *col_ptr.get_unchecked(j0 + q + 1) as usize;
        let (c0, c1) = (*col_ptr.get_unchecked(j0 + W - 1) as usize + 1, end(W - 1));
        let m = c1 - c0;
        if CHAIN {
            for q in 0..W {
                let (xj, first) = (xs[q], *col_ptr.get_unchecked(j0 + q) as usize + 1);
                if xj != 0.0 {
                    for (t, xt) in xs.iter_mut().enumerate().skip(q + 1) {
                        *xt += *values.get_unchecked(first + t - q - 1) * -xj;
                    }
                }
            }
        }
        let rows = row_idx.get_unchecked(c0..c1);
        if xs.iter().all(|&v| v != 0.0) {
            let shared: [usize; W] = std::array::from_fn(|q| end(q) - m);
            shared_rows::<W>(x, rows, values, &shared, &xs.map(|v| -v));
        } else {
            for (q, &xj) in xs.iter().enumerate() {
                if xj != 0.0 {
                    axpy_scatter(x, rows, values.get_unchecked(end(q) - m..end(q)), -xj);
                }
            }
        }
        for (q, &xj) in xs.iter().enumerate() {
            *x.get_unchecked_mut(j0 + q) = xj * *d_inv.get_unchecked(j0 + q);
        }
    }
}

/// Row `k` of the factorization: the sparse triangular solve of the row's entries scattered in
/// `x`, leaving `x` zero. Returns the pivot `d_kk` and its magnitude `|a_kk| + Σ_j |L_kj² d_j|`.
///
/// The updates of each `x[i]` and of `d` come in increasing column order, as in any up-looking
/// LDLᵀ, so the arithmetic is that of the textbook kernel operation for operation.
///
/// # Safety
/// Every entry must have `col < k`, `start ≤ pos < values.len()`, `start..pos` within
/// `row_idx`, every `row_idx` below `x.len()`, `k < x.len()` and `d_inv.len() ≥ x.len()`.
#[inline(always)]
unsafe fn factor_row(
    x: &mut [f64],
    values: &mut [f64],
    d_inv: &[f64],
    row_idx: &[u32],
    entries: &[RowEntry],
    k: usize,
) -> (f64, f64) {
    // SAFETY: the caller guarantees every index below is in range.
    unsafe {
        // Only a_kk lands on x[k]: the updates below touch rows < k.
        let xk = x.get_unchecked_mut(k);
        let mut d = *xk;
        *xk = 0.0;
        let mut mag = d.abs();
        let mut t = 0;
        while t < entries.len() {
            let e = entries.get_unchecked(t);
            macro_rules! group {
                ($w:expr, $chain:expr) => {{
                    let g = entries.get_unchecked(t..t + $w);
                    factor_group::<$w, $chain>(x, values, d_inv, row_idx, g, &mut d, &mut mag);
                    t += $w;
                    continue;
                }};
            }
            // A group's later entries (marked 0) are skipped with their group.
            by_width!(e.width, {}, group);
            t += 1;
            let (j, c0, p) = (e.col as usize, e.start as usize, e.pos as usize);
            let xj_ref = x.get_unchecked_mut(j);
            let xj = *xj_ref;
            *xj_ref = 0.0;
            // Entries of column j above row k (they precede L_kj in storage).
            axpy_scatter(x, row_idx.get_unchecked(c0..p), values.get_unchecked(c0..p), -xj);
            let lkj = xj * *d_inv.get_unchecked(j);
            let t = lkj * xj;
            d -= t;
            mag += t.abs();
            *values.get_unchecked_mut(p) = lkj;
        }
        (d, mag)
    }
}

/// The `W` entries of a group of row `k` (see [`group_entries`]), as [`factor_row`] would do
/// them one by one: each column's updates of the group's later columns and its entry `L_kj`,
/// then the shared rows above `k`, each updated by the `W` columns in increasing order (the
/// same operations on each target in the same order, only interleaved differently).
///
/// # Safety
/// As for [`factor_row`], and `entries` a group marked by [`group_entries`] (so each column has
/// at least as many entries above `k` as the last).
#[inline(always)]
unsafe fn factor_group<const W: usize, const CHAIN: bool>(
    x: &mut [f64],
    values: &mut [f64],
    d_inv: &[f64],
    row_idx: &[u32],
    entries: &[RowEntry],
    d: &mut f64,
    mag: &mut f64,
) {
    // SAFETY: the caller guarantees every index below is in range (see `group_entries`).
    unsafe {
        let e = entries.get_unchecked(W - 1);
        let m = (e.pos - e.start) as usize;
        // Offsets of each column's shared rows in `values`.
        let mut shared = [0usize; W];
        let mut a = [0.0; W];
        // The group's `x_j`, updated in registers by a chain's earlier columns (the rows above
        // `k` they share are later rows, so nothing else reads or writes them here).
        let mut xs = [0.0; W];
        for (q, xq) in xs.iter_mut().enumerate() {
            let xj_ref = x.get_unchecked_mut(entries.get_unchecked(q).col as usize);
            *xq = *xj_ref;
            *xj_ref = 0.0;
        }
        for q in 0..W {
            let e = entries.get_unchecked(q);
            let (j, c0, p) = (e.col as usize, e.start as usize, e.pos as usize);
            let xj = xs[q];
            // A chain's later columns are this column's first rows (a flat group has none).
            if CHAIN {
                // Indexed: the iterator form was 0.9 M instructions slower on the range gaits.
                #[allow(clippy::needless_range_loop)]
                for t in q + 1..W {
                    xs[t] += *values.get_unchecked(c0 + t - q - 1) * -xj;
                }
            }
            a[q] = -xj;
            shared[q] = p - m;
            let lkj = xj * *d_inv.get_unchecked(j);
            let t = lkj * xj;
            *d -= t;
            *mag += t.abs();
            *values.get_unchecked_mut(p) = lkj;
        }
        let rows = row_idx.get_unchecked(e.start as usize..e.pos as usize);
        shared_rows::<W>(x, rows, values, &shared, &a);
    }
}

/// `x[rows[r]] += Σ_q values[shared[q] + r] · a[q]` for every `r`, the terms added one by one
/// in increasing `q`: the updates of the rows `W` columns share, by those columns in order.
///
/// # Safety
/// Every `rows[r]` must be below `x.len()` and distinct, and `shared[q] + rows.len()` at most
/// `values.len()`.
#[inline(always)]
unsafe fn shared_rows<const W: usize>(
    x: &mut [f64],
    rows: &[u32],
    values: &[f64],
    shared: &[usize; W],
    a: &[f64; W],
) {
    // SAFETY: the caller guarantees every access is in range.
    unsafe {
        let (xp, ip, vp) = (x.as_mut_ptr(), rows.as_ptr(), values.as_ptr());
        let mut r = 0;
        // Two rows at a time in the two lanes: rows `r` and `r + 1` of a column are adjacent in
        // `values`, so one load gives both; each lane does the scalar loop's operations in its
        // order, so the result is the same bit for bit.
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{
                _mm_add_pd, _mm_load_sd, _mm_loadh_pd, _mm_loadu_pd, _mm_mul_pd, _mm_set1_pd, _mm_storeh_pd,
                _mm_storel_pd,
            };
            let av = a.map(|v| _mm_set1_pd(v));
            // The rows are distinct, so the two targets are.
            while r + 1 < rows.len() {
                let (i0, i1) = (*ip.add(r) as usize, *ip.add(r + 1) as usize);
                let mut acc = _mm_loadh_pd(_mm_load_sd(xp.add(i0)), xp.add(i1));
                for q in 0..W {
                    acc = _mm_add_pd(acc, _mm_mul_pd(_mm_loadu_pd(vp.add(shared[q] + r)), av[q]));
                }
                _mm_storel_pd(xp.add(i0), acc);
                _mm_storeh_pd(xp.add(i1), acc);
                r += 2;
            }
        }
        while r < rows.len() {
            let xi = xp.add(*ip.add(r) as usize);
            let mut acc = *xi;
            for q in 0..W {
                acc += *vp.add(shared[q] + r) * a[q];
            }
            *xi = acc;
            r += 1;
        }
    }
}

/// `x[idx[t]] += a · val[t]` for every `t`. Skipping the per-entry bounds check matters: this
/// loop is most of the factorization.
///
/// On x86-64 (where SSE2 is part of the base instruction set) two entries at a time share one
/// packed product and one packed sum; the rows of a column are distinct, so the two scattered
/// targets are too. Each lane does the scalar loop's two roundings, so the result is the same
/// bit for bit.
///
/// # Safety
/// Every `idx[t]` must be below `x.len()`, and `idx` and `val` of equal length. The callers
/// pass rows of `L`, checked in [`UpLooking::new`] to be below `n` and distinct within a
/// column, and an `x` of length `n`.
#[inline(always)]
unsafe fn axpy_scatter(x: &mut [f64], idx: &[u32], val: &[f64], a: f64) {
    debug_assert!(idx.iter().all(|&i| (i as usize) < x.len()));
    debug_assert_eq!(idx.len(), val.len());
    let len = idx.len();
    let (xp, ip, vp) = (x.as_mut_ptr(), idx.as_ptr(), val.as_ptr());
    let mut t = 0;
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `pair(t)` is called with `t + 1 < len` only, and the caller's guarantees keep
    // every access in range; the two targets differ, so the two stores do not overlap.
    unsafe {
        use std::arch::x86_64::{
            _mm_add_pd, _mm_load_sd, _mm_loadh_pd, _mm_loadu_pd, _mm_mul_pd, _mm_set1_pd, _mm_storeh_pd,
            _mm_storel_pd,
        };
        let av = _mm_set1_pd(a);
        let pair = |t: usize| {
            let (i0, i1) = (*ip.add(t) as usize, *ip.add(t + 1) as usize);
            let prod = _mm_mul_pd(_mm_loadu_pd(vp.add(t)), av);
            let sum = _mm_add_pd(_mm_loadh_pd(_mm_load_sd(xp.add(i0)), xp.add(i1)), prod);
            _mm_storel_pd(xp.add(i0), sum);
            _mm_storeh_pd(xp.add(i1), sum);
        };
        // Two pairs per turn: the loop's own bookkeeping is a third of a short loop's work.
        while t + 3 < len {
            pair(t);
            pair(t + 2);
            t += 4;
        }
        if t + 1 < len {
            pair(t);
            t += 2;
        }
    }
    while t < len {
        // SAFETY: the caller guarantees the index is in range.
        unsafe {
            *xp.add(*ip.add(t) as usize) += *vp.add(t) * a;
        }
        t += 1;
    }
}

/// `Σ_t val[t] · x[idx[t]]`, the terms added one by one in order from `0.0`.
///
/// # Safety
/// As for [`axpy_scatter`]: every `idx[t]` must be below `x.len()`, and `idx` and `val` of
/// equal length.
#[inline(always)]
unsafe fn dot_gather(x: &[f64], idx: &[u32], val: &[f64]) -> f64 {
    debug_assert!(idx.iter().all(|&i| (i as usize) < x.len()));
    debug_assert_eq!(idx.len(), val.len());
    let len = idx.len();
    let (xp, ip, vp) = (x.as_ptr(), idx.as_ptr(), val.as_ptr());
    let mut s = 0.0;
    let mut t = 0;
    // SAFETY: `t < len` for every access, and the caller guarantees the indices are in range.
    unsafe {
        let term = |t: usize| *vp.add(t) * *xp.add(*ip.add(t) as usize);
        // Four terms per turn (still summed one by one): the loop's own bookkeeping was as
        // much as its work.
        while t + 3 < len {
            s += term(t);
            s += term(t + 1);
            s += term(t + 2);
            s += term(t + 3);
            t += 4;
        }
        while t < len {
            s += term(t);
            t += 1;
        }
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
    use faer::sparse::{SparseColMat, SymbolicSparseColMat, Triplet};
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
            let (a, s) = setup(&mut rng, n, m, Kind::QuasiDefinite);
            let dim = a.nrows();
            let mut expected = vec![0.0; s.len_val()];
            let mut mem =
                MemBuffer::new(simplicial::factorize_simplicial_numeric_ldlt_scratch::<usize, f64>(dim));
            simplicial::factorize_simplicial_numeric_ldlt(
                &mut expected,
                a.as_ref(),
                LdltRegularization::default(),
                &s,
                MemStack::new(&mut mem),
            )
            .unwrap();

            let mut kernel = kernel_of(&s, &a);
            let mut magnitude = vec![0.0; dim];
            assert!(kernel
                .factorize_with_magnitudes(a.val(), 0.0, &mut magnitude)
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

    /// The kernel on `faer`'s symbolic factor of `a`, reading `a`'s values in place.
    fn kernel_of(s: &SymbolicSimplicialCholesky<usize>, a: &SparseColMat<usize, f64>) -> UpLooking {
        let first: Vec<usize> = (0..a.val().len()).collect();
        let input = InputMap {
            col_ptr: a.symbolic().col_ptr(),
            row_idx: a.symbolic().row_idx(),
            first: &first,
            repeats: &[],
            n_values: first.len(),
        };
        UpLooking::new(s, &input).unwrap()
    }

    /// Values given as several terms each: the kernel sums a slot's terms in the caller's
    /// order (first, then its repeats in turn), which is what a zeroed slot accumulating them
    /// would hold, so the factor is the one of those sums bit for bit. A non-finite term, or
    /// terms whose sum overflows, make the factorization fail.
    #[test]
    fn split_values_are_summed_in_order() {
        let mut rng = Rng::new(24);
        let (a, s) = setup(&mut rng, 80, 40, Kind::QuasiDefinite);
        let (col_ptr, row_idx) = (a.symbolic().col_ptr(), a.symbolic().row_idx());
        let n_slots = a.val().len();
        // Each slot split in 1–3 terms; the terms of all slots in a shuffled order.
        let mut terms: Vec<(usize, f64)> = Vec::new();
        for (slot, &v) in a.val().iter().enumerate() {
            let parts = 1 + rng.below(3);
            for q in 0..parts {
                let t = if q + 1 == parts { v } else { rng.range(-1.0, 1.0) };
                terms.push((slot, t));
            }
        }
        for i in (1..terms.len()).rev() {
            terms.swap(i, rng.below(i + 1));
        }
        let values: Vec<f64> = terms.iter().map(|&(_, v)| v).collect();
        let mut first = vec![usize::MAX; n_slots];
        let mut repeats = Vec::new();
        let mut summed = vec![0.0; n_slots];
        for (t, &(slot, v)) in terms.iter().enumerate() {
            summed[slot] += v;
            if first[slot] == usize::MAX {
                first[slot] = t;
            } else {
                repeats.push((slot, t));
            }
        }
        let input = InputMap {
            col_ptr,
            row_idx,
            first: &first,
            repeats: &repeats,
            n_values: values.len(),
        };
        let mut kernel = UpLooking::new(&s, &input).unwrap();
        let dim = a.nrows();
        let structure = SymbolicSparseColMat::new_checked(dim, dim, col_ptr.to_vec(), None, row_idx.to_vec());
        let a_summed = SparseColMat::new(structure, summed);
        let (want, _) = reference(&s, &a_summed);
        assert!(kernel.factorize(&values, 0.0).is_ok());
        assert!(kernel.values.iter().zip(&want).all(|(&x, &y)| same(x, y)));
        // A value list of another length is refused.
        assert!(matches!(
            kernel.factorize(&values[1..], 0.0),
            Err(LinearSolverError::InvalidStructure(_))
        ));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for t in (0..values.len()).step_by(7) {
                let mut v = values.clone();
                v[t] = bad;
                assert_eq!(
                    kernel.factorize(&v, 0.0),
                    Err(LinearSolverError::Singular),
                    "term {t}"
                );
            }
        }
        // Two finite terms of a slot whose sum overflows.
        let (slot, t) = repeats[repeats.len() / 2];
        let mut v = values.clone();
        v[first[slot]] = f64::MAX;
        v[t] = f64::MAX;
        assert_eq!(kernel.factorize(&v, 0.0), Err(LinearSolverError::Singular));
        assert!(kernel.factorize(&values, 0.0).is_ok());
        assert!(kernel.values.iter().zip(&want).all(|(&x, &y)| same(x, y)));
    }

    /// The unrolled loops (pairs, two pairs per turn, a single remainder) against plain ones
    /// at every length up to 9, so that each remainder path runs; scattered targets in a
    /// shuffled order, bit for bit.
    #[test]
    fn unrolled_loops_match_plain_ones_at_every_length() {
        let mut rng = Rng::new(25);
        let n = 12;
        for len in 0..=9 {
            let mut rows: Vec<u32> = (0..n as u32).collect();
            for i in (1..rows.len()).rev() {
                rows.swap(i, rng.below(i + 1));
            }
            let rows = &rows[..len];
            let x0: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let vals: Vec<f64> = (0..4 * len + 4).map(|_| rng.range(-1.0, 1.0)).collect();
            let a = rng.range(-2.0, 2.0);

            let mut got = x0.clone();
            // SAFETY: every row is below `n = got.len()`, and `vals` has `len` entries.
            unsafe { axpy_scatter(&mut got, rows, &vals[..len], a) };
            let mut want = x0.clone();
            for (&i, &v) in rows.iter().zip(&vals) {
                want[i as usize] += v * a;
            }
            assert!(
                got.iter().zip(&want).all(|(&g, &w)| same(g, w)),
                "axpy, length {len}"
            );

            // SAFETY: as above.
            let got = unsafe { dot_gather(&x0, rows, &vals[..len]) };
            let want = rows
                .iter()
                .zip(&vals)
                .fold(0.0, |s, (&i, &v)| s + v * x0[i as usize]);
            assert!(same(got, want), "dot, length {len}");

            fn check<const W: usize>(rng: &mut Rng, x0: &[f64], rows: &[u32], vals: &[f64]) {
                let len = rows.len();
                let shared: [usize; W] = std::array::from_fn(|q| q * (len + 1));
                let a: [f64; W] = std::array::from_fn(|_| rng.range(-2.0, 2.0));
                let mut got = x0.to_vec();
                // SAFETY: the rows are distinct and below `x0.len()`, and
                // `shared[q] + len ≤ 4 (len + 1) ≤ vals.len()`.
                unsafe { shared_rows::<W>(&mut got, rows, vals, &shared, &a) };
                let mut want = x0.to_vec();
                for (r, &i) in rows.iter().enumerate() {
                    for q in 0..W {
                        want[i as usize] += vals[shared[q] + r] * a[q];
                    }
                }
                assert!(
                    got.iter().zip(&want).all(|(&g, &w)| same(g, w)),
                    "shared rows, width {W}, length {len}"
                );
            }
            check::<1>(&mut rng, &x0, rows, &vals);
            check::<2>(&mut rng, &x0, rows, &vals);
            check::<3>(&mut rng, &x0, rows, &vals);
            check::<4>(&mut rng, &x0, rows, &vals);
        }
    }

    /// Upper triangle of a random KKT matrix and `faer`'s simplicial symbolic factor of it, in
    /// the identity order.
    fn setup(
        rng: &mut Rng,
        n: usize,
        m: usize,
        kind: Kind,
    ) -> (SparseColMat<usize, f64>, SymbolicSimplicialCholesky<usize>) {
        let t = random_kkt(rng, n, m, kind);
        let triplets: Vec<_> = t
            .rows
            .iter()
            .zip(&t.cols)
            .zip(&t.vals)
            .map(|((&r, &c), &v)| Triplet::new(c, r, v))
            .collect();
        symbolic_of(t.dim, &triplets)
    }

    /// A banded matrix of dense `block × block` diagonal blocks, each coupled to the next, and
    /// `arrow` dense last rows and columns (like the gait problems' final time): its factor
    /// has runs of columns sharing a pattern, so the kernel groups entries into chains. With
    /// `fill = 0` the blocks are diagonal: columns with equal patterns that are not a chain, so
    /// the arrow's rows group them flat.
    fn block_arrow(
        rng: &mut Rng,
        blocks: usize,
        block: usize,
        arrow: usize,
        fill: f64,
    ) -> (SparseColMat<usize, f64>, SymbolicSimplicialCholesky<usize>) {
        let dim = blocks * block + arrow;
        let mut triplets = Vec::new();
        for b in 0..blocks {
            for i in 0..block {
                let r = b * block + i;
                for j in i..2 * block {
                    let c = b * block + j;
                    let keep = if fill > 0.0 {
                        rng.range(0.0, 1.0) < fill
                    } else {
                        c == r
                    };
                    if c < blocks * block && keep {
                        let v = if c == r { 20.0 } else { rng.range(-1.0, 1.0) };
                        triplets.push(Triplet::new(r, c, v));
                    }
                }
                for c in blocks * block..dim {
                    triplets.push(Triplet::new(r, c, rng.range(-1.0, 1.0)));
                }
            }
        }
        for r in blocks * block..dim {
            for c in r..dim {
                // The arrow's own block is negative definite: the matrix is indefinite.
                let v = if c == r { -30.0 } else { rng.range(-1.0, 1.0) };
                triplets.push(Triplet::new(r, c, v));
            }
        }
        symbolic_of(dim, &triplets)
    }

    /// The matrix with the given upper-triangle triplets and its simplicial symbolic factor in
    /// the identity order.
    fn symbolic_of(
        dim: usize,
        triplets: &[Triplet<usize, usize, f64>],
    ) -> (SparseColMat<usize, f64>, SymbolicSimplicialCholesky<usize>) {
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, triplets).unwrap();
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
        (a, s.clone())
    }

    /// The textbook up-looking LDLᵀ on the same structure, written plainly: for each row `k`,
    /// the columns `j < k` of its pattern in increasing order, each updating the rows of column
    /// `j` between `j` and `k`. Returns the values of `L` (with `D` on the diagonal) and the
    /// pivot magnitudes.
    fn reference(
        s: &SymbolicSimplicialCholesky<usize>,
        a: &SparseColMat<usize, f64>,
    ) -> (Vec<f64>, Vec<f64>) {
        let n = s.nrows();
        let (lp, li) = (s.col_ptr(), s.row_idx());
        let (ap, ai) = (a.symbolic().col_ptr(), a.symbolic().row_idx());
        let mut l = vec![0.0; li.len()];
        let mut d_inv = vec![0.0; n];
        let mut mag = vec![0.0; n];
        let mut x = vec![0.0; n];
        for k in 0..n {
            for p in ap[k]..ap[k + 1] {
                x[ai[p]] += a.val()[p];
            }
            let mut d = x[k];
            x[k] = 0.0;
            mag[k] = d.abs();
            for j in 0..k {
                let Some(pk) = (lp[j] + 1..lp[j + 1]).find(|&p| li[p] == k) else {
                    continue;
                };
                let xj = x[j];
                x[j] = 0.0;
                for p in lp[j] + 1..pk {
                    x[li[p]] -= xj * l[p];
                }
                let lkj = xj * d_inv[j];
                let t = lkj * xj;
                d -= t;
                mag[k] += t.abs();
                l[pk] = lkj;
            }
            l[lp[k]] = d;
            d_inv[k] = d.recip();
        }
        (l, mag)
    }

    /// Equal as numbers and in every bit, but for the sign of a zero.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0)
    }

    /// The kernel does the textbook arithmetic operation for operation: every entry of the
    /// factor and every magnitude is bit for bit the reference's, so a faster kernel cannot
    /// change an optimum.
    #[test]
    fn bitwise_equal_to_the_textbook_kernel() {
        let mut rng = Rng::new(22);
        let mut cases = Vec::new();
        for &(n, m, kind) in &[
            (30, 12, Kind::QuasiDefinite),
            (120, 70, Kind::QuasiDefinite),
            (200, 150, Kind::QuasiDefinite),
            (80, 40, Kind::Indefinite),
            (150, 60, Kind::Indefinite),
        ] {
            cases.push(setup(&mut rng, n, m, kind));
        }
        for &(blocks, block, arrow, fill) in &[
            (10, 6, 3, 0.8),
            (20, 9, 5, 0.8),
            (4, 2, 1, 0.8),
            (6, 12, 0, 0.8),
            (3, 7, 4, 0.0),
            (2, 3, 2, 0.0),
            (1, 7, 3, 0.0),
        ] {
            cases.push(block_arrow(&mut rng, blocks, block, arrow, fill));
        }
        // Group widths the kernel used, chains and flat groups, over all the matrices, in the
        // factorization and in the forward solve.
        let mut widths = [[false; MAX_WIDTH + 1]; 2];
        let mut col_widths = [[false; MAX_WIDTH + 1]; 2];
        for (case, (a, s)) in cases.into_iter().enumerate() {
            let (n, m) = (s.nrows(), case);
            let (want, want_mag) = reference(&s, &a);
            let mut kernel = kernel_of(&s, &a);
            for e in &kernel.row_entries {
                let (w, flat) = decode_width(e.width);
                widths[usize::from(flat)][w] = true;
            }
            for g in &kernel.col_groups {
                let (w, flat) = decode_width(g.width);
                col_widths[usize::from(flat)][w] = true;
            }
            let mut magnitude = vec![0.0; s.nrows()];
            // A pivot of the reference may be zero; then the kernel must say so.
            let tol = 1e-3;
            let found = kernel.factorize_with_magnitudes(a.val(), tol, &mut magnitude);
            assert_eq!(
                found.is_ok(),
                s.col_ptr()[..s.nrows()].iter().all(|&p| want[p] != 0.0)
            );
            let Ok(found) = found else {
                continue;
            };
            // The signs counted as the solver's caller would from the reference's pivots (a
            // large tolerance, so that some count as zero).
            let pivots = || {
                s.col_ptr()[..n]
                    .iter()
                    .zip(&want_mag)
                    .map(|(&p, &mag)| (want[p], mag))
            };
            let zero = pivots().filter(|&(d, mag)| d.abs() <= tol * mag).count();
            let positive = pivots()
                .filter(|&(d, mag)| d > 0.0 && d.abs() > tol * mag)
                .count();
            assert_eq!(
                found,
                Inertia {
                    positive,
                    negative: n - positive - zero,
                    zero
                },
                "case {m}"
            );
            let no_magnitudes = kernel_of(&s, &a).factorize(a.val(), tol);
            assert_eq!(no_magnitudes, Ok(found), "case {m}");
            for (p, (&got, &w)) in kernel.values.iter().zip(&want).enumerate() {
                assert!(same(got, w), "n={n} case {m} entry {p}: {got:e} vs {w:e}");
            }
            for (k, (&got, &w)) in magnitude.iter().zip(&want_mag).enumerate() {
                assert!(same(got, w), "n={n} case {m} magnitude {k}: {got:e} vs {w:e}");
            }
            // A right-hand side with exact zeros too: the solves skip a column whose `x_j` is
            // zero, and a group with one does its columns one by one.
            for zeros in [0.0, 0.5] {
                let b: Vec<f64> = (0..s.nrows())
                    .map(|_| {
                        if rng.range(0.0, 1.0) < zeros {
                            0.0
                        } else {
                            rng.range(-1.0, 1.0)
                        }
                    })
                    .collect();
                let mut x = b.clone();
                kernel.solve(&mut x);
                let mut y = b;
                reference_solve(&s, &want, &mut y);
                for (i, (&got, &w)) in x.iter().zip(&y).enumerate() {
                    assert!(same(got, w), "n={n} case {m} solution {i}: {got:e} vs {w:e}");
                }
            }
        }
        assert!(
            widths.iter().all(|w| w[2..].iter().all(|&w| w)),
            "groups of every width and kind: {widths:?}"
        );
        assert!(
            col_widths.iter().all(|w| w[2..].iter().all(|&w| w)),
            "column groups of every width and kind: {col_widths:?}"
        );
    }

    /// `L D Lᵀ x = b` by columns forward, by rows backward, in the kernel's order.
    fn reference_solve(s: &SymbolicSimplicialCholesky<usize>, l: &[f64], x: &mut [f64]) {
        let n = s.nrows();
        let (lp, li) = (s.col_ptr(), s.row_idx());
        for j in 0..n {
            let xj = x[j];
            if xj != 0.0 {
                for p in lp[j] + 1..lp[j + 1] {
                    x[li[p]] -= xj * l[p];
                }
            }
        }
        for j in 0..n {
            x[j] *= l[lp[j]].recip();
        }
        for j in (0..n).rev() {
            let mut dot = 0.0;
            for p in lp[j] + 1..lp[j + 1] {
                dot += l[p] * x[li[p]];
            }
            x[j] -= dot;
        }
    }

    /// A factorization stopped by a zero pivot leaves nothing behind that changes the next one.
    #[test]
    fn a_failed_factorization_does_not_spoil_the_next() {
        let mut rng = Rng::new(23);
        let (a, s) = setup(&mut rng, 100, 60, Kind::QuasiDefinite);
        let (col_ptr, row_idx) = (a.symbolic().col_ptr(), a.symbolic().row_idx());
        let mut fresh = kernel_of(&s, &a);
        let mut magnitude = vec![0.0; s.nrows()];
        assert!(fresh
            .factorize_with_magnitudes(a.val(), 0.0, &mut magnitude)
            .is_ok());
        // Zero a whole column and row halfway down: its pivot is exactly zero.
        let k = s.nrows() / 2;
        let mut bad = a.val().to_vec();
        for c in 0..s.nrows() {
            for p in col_ptr[c]..col_ptr[c + 1] {
                if c == k || row_idx[p] == k {
                    bad[p] = 0.0;
                }
            }
        }
        let mut used = kernel_of(&s, &a);
        assert!(used.factorize_with_magnitudes(&bad, 0.0, &mut magnitude).is_err());
        assert!(used
            .factorize_with_magnitudes(a.val(), 0.0, &mut magnitude)
            .is_ok());
        assert!(used.values.iter().zip(&fresh.values).all(|(&x, &y)| same(x, y)));
    }
}
