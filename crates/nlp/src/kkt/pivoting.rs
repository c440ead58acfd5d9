//! Multifrontal LDLᵀ with threshold partial pivoting and delayed pivots (Duff & Reid 1983; the
//! pivoting of MA27/MA57): the fallback of [`SparseLdlt`](super::SparseLdlt) when its
//! fixed-order kernel meets a zero pivot.
//!
//! The assembly tree is the elimination tree of the same (AMD-permuted) matrix, one column per
//! node. Nodes are processed in a postorder; the front of node `j` holds as *fully summed*
//! variables `j` and the pivots its children delayed, and as contribution rows everything they
//! couple to. The children's update matrices are added into it (extend-add), then pivots are
//! chosen among the fully summed variables by the threshold test with `u =` [`THRESHOLD`]:
//! - a 1×1 pivot `a_kk` when `|a_kk| ≥ u · max_{i≠k} |a_ik|` over the whole front column;
//! - else a 2×2 pivot `[a_kk a_kr; a_rk a_rr]`, `r` the fully summed row of the largest
//!   `|a_rk|`, when `|P⁻¹| (γ_k, γ_r)ᵀ ≤ (1/u, 1/u)ᵀ` (`γ` the largest entries outside `P` in
//!   the two columns), which bounds the growth in `L` by `1/u` per step as for 1×1 pivots.
//!
//! Columns that pass neither test are **delayed**: they go to the parent front as fully summed
//! variables of its own. A root front has no parent, so it pivots on what is left by
//! Bunch–Parlett (the largest remaining entry, as a 1×1 pivot on the diagonal or a 2×2 one off
//! it). A front column that is numerically zero (every entry `|a_ik| ≤ tol · √(s_i s_k)`,
//! `s` the size of the terms the entries were computed from: the largest original entry of the
//! row plus `Σ ‖D_p‖ L_ip²`) stays zero in every later Schur complement, so it is a true zero
//! pivot, counted in [`Inertia::zero`] with `D_kk = 0` (its solution component is set to zero).
//! The inertia is read from the 1×1 pivots' signs and the 2×2 blocks' determinants.
//!
//! Cost and memory: every front is a dense matrix of one column and its pattern (no
//! supernodes), zeroed, assembled, updated and copied to the stack, and every candidate pivot
//! scans its column; measured on the gait KKT matrices a factorization takes 17 (N = 30) to 43
//! (N = 300) times the instructions of the up-looking kernel. It runs only after the
//! fixed-order kernels failed. Its buffers (front, stack of update matrices, factor) are
//! sized from a symbolic pass without delays in
//! [`Pivoting::new`]; delays make fronts larger than that, and then the buffers grow (the only
//! allocations of a factorization; they keep their capacity for the next one).

// Index loops over a front's rows, with their indices and scales beside, read more clearly
// than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::{Inertia, LinearSolverError};

/// The threshold `u` of the pivot tests (MA57's default).
pub(super) const THRESHOLD: f64 = 0.01;

const NONE: usize = usize::MAX;

/// `α²` of Bunch–Kaufman's `α = (1 + √17) / 8`.
const BK_ALPHA_SQ: f64 = 0.410_097_050_800_551_9;

/// One pivot block of `D` and its column(s) of `L`.
#[derive(Debug, Clone, Copy)]
struct Block {
    /// Permuted index of the pivot(s); `p[1]` is [`NONE`] for a 1×1 block.
    p: [usize; 2],
    /// `D⁻¹` of the block: `[d00, d10, d11]` (1×1: `[1/d, 0, 0]`; a zero pivot: all zero).
    d_inv: [f64; 3],
    /// The block's rows of `L`: `l_rows[rows.0..rows.1]`, values `l_vals` from `vals`
    /// (one per row for a 1×1 block, two interleaved for a 2×2 one).
    rows: (usize, usize),
    vals: usize,
}

/// An update matrix waiting on the stack for its parent front.
#[derive(Debug, Clone, Copy)]
struct Update {
    /// Its indices are `stack_idx[idx..idx + n]`, the first `delayed` of them delayed pivots.
    idx: usize,
    n: usize,
    delayed: usize,
    /// Its values (full `n × n`, column-major) start at `stack_vals[vals]`.
    vals: usize,
}

/// The pivoting factorization of a permuted matrix `P K Pᵀ`, on the structure given once.
pub(super) struct Pivoting {
    dim: usize,
    /// Lower triangle by columns (rows ≥ `j`), with the slot of each entry in the values.
    col_ptr: Vec<usize>,
    row: Vec<usize>,
    slot: Vec<usize>,
    /// Parent of each node in the elimination tree ([`NONE`] for a root).
    parent: Vec<usize>,
    /// Number of children of each node.
    n_children: Vec<usize>,
    /// The nodes in a postorder of the tree.
    post: Vec<usize>,
    /// Per-index scale `s_i` (see the module docs).
    scale: Vec<f64>,
    /// Position of each index in the current front ([`NONE`] outside it).
    pos: Vec<usize>,
    /// The current front: its indices and its values (full, column-major).
    idx: Vec<usize>,
    front: Vec<f64>,
    /// A child's indices as positions in the current front.
    map: Vec<usize>,
    stack_idx: Vec<usize>,
    stack_vals: Vec<f64>,
    stack: Vec<Update>,
    blocks: Vec<Block>,
    l_rows: Vec<usize>,
    l_vals: Vec<f64>,
    /// Delays in the last factorization (a pivot delayed twice counts twice).
    delayed: usize,
}

impl Pivoting {
    /// The kernel for a `dim × dim` matrix whose structure is given by columns (`col_ptr`,
    /// `row_idx`, entry `p` of the values at index `p`): the upper triangle (`upper`) or the
    /// lower one.
    pub(super) fn new(dim: usize, col_ptr: &[usize], row_idx: &[usize], upper: bool) -> Self {
        let nnz = row_idx.len();
        // Lower triangle by columns, and the strict upper triangle by columns (for the tree).
        let mut lower_ptr = vec![0usize; dim + 1];
        let mut upper_ptr = vec![0usize; dim + 1];
        for j in 0..dim {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                let (r, c) = if upper { (j, i) } else { (i, j) };
                lower_ptr[c + 1] += 1;
                if r != c {
                    upper_ptr[r + 1] += 1;
                }
            }
        }
        for j in 0..dim {
            lower_ptr[j + 1] += lower_ptr[j];
            upper_ptr[j + 1] += upper_ptr[j];
        }
        let mut row = vec![0usize; nnz];
        let mut slot = vec![0usize; nnz];
        let mut up_row = vec![0usize; upper_ptr[dim]];
        let (mut next_l, mut next_u) = (lower_ptr.clone(), upper_ptr.clone());
        for j in 0..dim {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let i = row_idx[p];
                let (r, c) = if upper { (j, i) } else { (i, j) };
                row[next_l[c]] = r;
                slot[next_l[c]] = p;
                next_l[c] += 1;
                if r != c {
                    up_row[next_u[r]] = c;
                    next_u[r] += 1;
                }
            }
        }
        // Elimination tree (Liu's algorithm with path compression).
        let mut parent = vec![NONE; dim];
        let mut ancestor = vec![NONE; dim];
        for j in 0..dim {
            for &i in &up_row[upper_ptr[j]..upper_ptr[j + 1]] {
                let mut r = i;
                while ancestor[r] != NONE && ancestor[r] != j {
                    let t = ancestor[r];
                    ancestor[r] = j;
                    r = t;
                }
                if ancestor[r] == NONE {
                    ancestor[r] = j;
                    parent[r] = j;
                }
            }
        }
        // Postorder by depth-first search from the roots.
        let mut head = vec![NONE; dim];
        let mut next = vec![NONE; dim];
        let mut n_children = vec![0usize; dim];
        for j in (0..dim).rev() {
            if parent[j] != NONE {
                next[j] = head[parent[j]];
                head[parent[j]] = j;
                n_children[parent[j]] += 1;
            }
        }
        let mut post = Vec::with_capacity(dim);
        let mut dfs = Vec::new();
        for root in (0..dim).filter(|&j| parent[j] == NONE) {
            dfs.push(root);
            while let Some(&top) = dfs.last() {
                let child = head[top];
                if child == NONE {
                    post.push(top);
                    dfs.pop();
                } else {
                    head[top] = next[child];
                    dfs.push(child);
                }
            }
        }
        let mut kernel = Self {
            dim,
            col_ptr: lower_ptr,
            row,
            slot,
            parent,
            n_children,
            post,
            scale: vec![0.0; dim],
            pos: vec![NONE; dim],
            idx: Vec::new(),
            front: Vec::new(),
            map: Vec::new(),
            stack_idx: Vec::new(),
            stack_vals: Vec::new(),
            stack: Vec::new(),
            blocks: Vec::new(),
            l_rows: Vec::new(),
            l_vals: Vec::new(),
            delayed: 0,
        };
        kernel.reserve();
        kernel
    }

    /// Sizes the buffers for a factorization without delays (a symbolic pass over the tree).
    fn reserve(&mut self) {
        let (mut max_front, mut factor, mut stack_idx, mut stack_vals) = (0, 0, 0, 0);
        let (mut max_stack_idx, mut max_stack_vals) = (0usize, 0usize);
        // Index lists of the pending update matrices.
        let mut pending: Vec<Vec<usize>> = Vec::new();
        for &j in &self.post {
            let mut idx = vec![j];
            self.pos[j] = 0;
            let first = pending.len() - self.n_children[j];
            let lower = self.col_ptr[j]..self.col_ptr[j + 1];
            let children = pending.split_off(first);
            for &i in self.row[lower].iter().chain(children.iter().flatten()) {
                if self.pos[i] == NONE {
                    self.pos[i] = idx.len();
                    idx.push(i);
                }
            }
            for c in &children {
                stack_idx -= c.len();
                stack_vals -= c.len() * c.len();
            }
            for &i in &idx {
                self.pos[i] = NONE;
            }
            let nf = idx.len();
            max_front = max_front.max(nf);
            factor += nf - 1;
            stack_idx += nf - 1;
            stack_vals += (nf - 1) * (nf - 1);
            max_stack_idx = max_stack_idx.max(stack_idx);
            max_stack_vals = max_stack_vals.max(stack_vals);
            pending.push(idx[1..].to_vec());
        }
        self.idx.reserve(max_front);
        self.map.reserve(max_front);
        self.front.reserve(max_front * max_front);
        self.stack_idx.reserve(max_stack_idx);
        self.stack_vals.reserve(max_stack_vals);
        self.stack.reserve(self.dim);
        self.blocks.reserve(self.dim);
        self.l_rows.reserve(factor);
        self.l_vals.reserve(factor);
    }

    /// Delays in the last factorization (a pivot delayed twice counts twice).
    #[cfg(test)]
    pub(super) fn delayed(&self) -> usize {
        self.delayed
    }

    /// Factorizes the matrix with values `a` (indexed like the structure given to
    /// [`Pivoting::new`], finite) and returns its inertia; pivots are zero when
    /// `|d| ≤ tol · s` (see the module docs).
    pub(super) fn factorize(&mut self, a: &[f64], tol: f64) -> Result<Inertia, LinearSolverError> {
        self.scale.fill(0.0);
        for j in 0..self.dim {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let (i, v) = (self.row[p], a[self.slot[p]].abs());
                self.scale[i] = self.scale[i].max(v);
                self.scale[j] = self.scale[j].max(v);
            }
        }
        self.stack_idx.clear();
        self.stack_vals.clear();
        self.stack.clear();
        self.blocks.clear();
        self.l_rows.clear();
        self.l_vals.clear();
        self.delayed = 0;
        let mut inertia = Inertia::default();
        for t in 0..self.post.len() {
            let j = self.post[t];
            let nfs = self.assemble(j, a);
            let root = self.parent[j] == NONE;
            let k = self.eliminate(nfs, root, tol, &mut inertia);
            // The update matrix: what is left of the front.
            let nf = self.idx.len();
            let n = nf - k;
            self.delayed += nfs - k;
            self.stack.push(Update {
                idx: self.stack_idx.len(),
                n,
                delayed: nfs - k,
                vals: self.stack_vals.len(),
            });
            self.stack_idx.extend_from_slice(&self.idx[k..]);
            for c in k..nf {
                self.stack_vals
                    .extend_from_slice(&self.front[c * nf + k..(c + 1) * nf]);
            }
            for &i in &self.idx {
                self.pos[i] = NONE;
            }
        }
        // Every root eliminated all it had; nothing can be left.
        if self.stack.iter().any(|u| u.n > 0) {
            return Err(LinearSolverError::NotReady("pivoting factorization left pivots"));
        }
        Ok(inertia)
    }

    /// Builds the front of node `j` (indices, values) from its original column and its
    /// children's update matrices (popped from the stack); returns the number of fully summed
    /// variables.
    fn assemble(&mut self, j: usize, a: &[f64]) -> usize {
        // The delayed pivots first: they are tried first, each in a 2×2 pivot with the
        // largest entry of its column if need be; trying `j` first would eliminate it alone
        // and leave a delayed constraint row with a small diagonal and no partner, delayed
        // again.
        self.idx.clear();
        let first = self.stack.len() - self.n_children[j];
        for u in &self.stack[first..] {
            for &i in &self.stack_idx[u.idx..u.idx + u.delayed] {
                self.pos[i] = self.idx.len();
                self.idx.push(i);
            }
        }
        let pj = self.idx.len();
        self.pos[j] = pj;
        self.idx.push(j);
        let nfs = self.idx.len();
        let lower = self.col_ptr[j]..self.col_ptr[j + 1];
        for &i in &self.row[lower.clone()] {
            if self.pos[i] == NONE {
                self.pos[i] = self.idx.len();
                self.idx.push(i);
            }
        }
        for u in &self.stack[first..] {
            for &i in &self.stack_idx[u.idx + u.delayed..u.idx + u.n] {
                if self.pos[i] == NONE {
                    self.pos[i] = self.idx.len();
                    self.idx.push(i);
                }
            }
        }
        let nf = self.idx.len();
        self.front.clear();
        self.front.resize(nf * nf, 0.0);
        let f = &mut self.front;
        for p in lower {
            let (pi, v) = (self.pos[self.row[p]], a[self.slot[p]]);
            f[pj * nf + pi] += v;
            if pi != pj {
                f[pi * nf + pj] += v;
            }
        }
        for u in &self.stack[first..] {
            let (ix, vals) = (
                &self.stack_idx[u.idx..u.idx + u.n],
                &self.stack_vals[u.vals..u.vals + u.n * u.n],
            );
            // The child's indices as positions in this front, looked up once.
            self.map.clear();
            self.map.extend(ix.iter().map(|&i| self.pos[i]));
            for (&pc, col) in self.map.iter().zip(vals.chunks_exact(u.n)) {
                let fcol = &mut f[pc * nf..(pc + 1) * nf];
                for (&pi, &v) in self.map.iter().zip(col) {
                    fcol[pi] += v;
                }
            }
        }
        if let Some(u) = self.stack.get(first) {
            let (i0, v0) = (u.idx, u.vals);
            self.stack_idx.truncate(i0);
            self.stack_vals.truncate(v0);
            self.stack.truncate(first);
        }
        nfs
    }

    /// Eliminates pivots among the first `nfs` front variables; returns how many were
    /// eliminated (all of them at a root).
    fn eliminate(&mut self, nfs: usize, root: bool, tol: f64, inertia: &mut Inertia) -> usize {
        let nf = self.idx.len();
        let mut k = 0;
        while k < nfs {
            match self.choose(k, nfs, root, tol) {
                Choice::Zero(c) => {
                    self.swap(k, c);
                    self.blocks.push(Block {
                        p: [self.idx[k], NONE],
                        d_inv: [0.0; 3],
                        rows: (self.l_rows.len(), self.l_rows.len()),
                        vals: self.l_vals.len(),
                    });
                    inertia.zero += 1;
                    k += 1;
                }
                Choice::One(c) => {
                    self.swap(k, c);
                    let d = self.front[k * nf + k];
                    if d > 0.0 {
                        inertia.positive += 1;
                    } else {
                        inertia.negative += 1;
                    }
                    self.pivot_1x1(k, d);
                    k += 1;
                }
                Choice::Two(c, r) => {
                    if r == k {
                        self.swap(k + 1, c);
                    } else {
                        self.swap(k, c);
                        self.swap(k + 1, r);
                    }
                    let f = &self.front;
                    let (d00, d10, d11) = (f[k * nf + k], f[k * nf + k + 1], f[(k + 1) * nf + k + 1]);
                    let det = d00 * d11 - d10 * d10;
                    if det < 0.0 {
                        inertia.positive += 1;
                        inertia.negative += 1;
                    } else if d00 + d11 > 0.0 {
                        inertia.positive += 2;
                    } else {
                        inertia.negative += 2;
                    }
                    self.pivot_2x2(
                        k,
                        [d11 / det, -d10 / det, d00 / det],
                        d00.abs().max(d11.abs()) + d10.abs(),
                    );
                    k += 2;
                }
                Choice::Delay => break,
            }
        }
        k
    }

    /// The next pivot at step `k` of a front with `nfs` fully summed variables.
    fn choose(&self, k: usize, nfs: usize, root: bool, tol: f64) -> Choice {
        let nf = self.idx.len();
        let f = &self.front;
        let s = |p: usize| self.scale[self.idx[p]];
        for c in k..nfs {
            let col = &f[c * nf..(c + 1) * nf];
            let sc = s(c);
            // γ_c, and whether the whole column is numerically zero.
            // (Squared: `|a_ic| ≤ tol √(s_i s_c)` without a square root per entry.)
            let (mut gamma, mut zero) = (0.0f64, true);
            let tol_c = tol * tol * sc;
            for i in k..nf {
                let v = col[i].abs();
                zero &= v * v <= tol_c * s(i);
                if i != c {
                    gamma = gamma.max(v);
                }
            }
            if zero {
                return Choice::Zero(c);
            }
            let dc = col[c].abs();
            if dc >= THRESHOLD * gamma && dc > tol * sc {
                return Choice::One(c);
            }
            // The 2×2 pivot with the largest fully summed entry of the column.
            let mut r = NONE;
            let mut best = 0.0;
            for i in k..nfs {
                if i != c && col[i].abs() > best {
                    best = col[i].abs();
                    r = i;
                }
            }
            if r == NONE {
                continue;
            }
            let colr = &f[r * nf..(r + 1) * nf];
            let (mut gc, mut gr) = (0.0f64, 0.0f64);
            for i in k..nf {
                if i != c && i != r {
                    gc = gc.max(col[i].abs());
                    gr = gr.max(colr[i].abs());
                }
            }
            let (a, b, e) = (col[c], col[r], colr[r]);
            let det = (a * e - b * b).abs();
            // Bunch–Kaufman's bound `|a e| ≤ α² b²` (α = (1 + √17) / 8): the determinant
            // does not come from cancellation, so its sign (the inertia) and inverse are
            // accurate.
            if (a * e).abs() <= BK_ALPHA_SQ * b * b
                && det > tol * sc * s(r)
                && THRESHOLD * (e.abs() * gc + b.abs() * gr) <= det
                && THRESHOLD * (b.abs() * gc + a.abs() * gr) <= det
            {
                return Choice::Two(c, r);
            }
        }
        if !root {
            return Choice::Delay;
        }
        // Bunch–Parlett on what is left of the root: the largest entry.
        let (mut bi, mut bc, mut best) = (NONE, NONE, 0.0);
        for c in k..nfs {
            for i in c..nfs {
                let v = f[c * nf + i].abs();
                if v > best {
                    (bi, bc, best) = (i, c, v);
                }
            }
        }
        if bc == NONE {
            return Choice::Zero(k);
        }
        if bi == bc {
            return Choice::One(bc);
        }
        let (a, b, e) = (f[bc * nf + bc], f[bc * nf + bi], f[bi * nf + bi]);
        if a * e - b * b == 0.0 {
            // |a e| = b² with |b| the largest entry: |a| = |b| > 0, a 1×1 pivot as good.
            return Choice::One(bc);
        }
        Choice::Two(bc, bi)
    }

    /// Swaps front variables `a` and `b` (rows, columns and indices).
    fn swap(&mut self, a: usize, b: usize) {
        if a == b {
            return;
        }
        let nf = self.idx.len();
        self.idx.swap(a, b);
        let f = &mut self.front;
        for c in 0..nf {
            f.swap(c * nf + a, c * nf + b);
        }
        for i in 0..nf {
            f.swap(a * nf + i, b * nf + i);
        }
    }

    /// Eliminates the 1×1 pivot `d` at position `k`.
    fn pivot_1x1(&mut self, k: usize, d: f64) {
        let nf = self.idx.len();
        let start = self.l_rows.len();
        let vals = self.l_vals.len();
        let (head, tail) = self.front.split_at_mut((k + 1) * nf);
        let pc = &head[k * nf..];
        for i in k + 1..nf {
            let l = pc[i] / d;
            self.l_rows.push(self.idx[i]);
            self.l_vals.push(l);
            self.scale[self.idx[i]] += d.abs() * l * l;
        }
        for (jj, col) in tail.chunks_exact_mut(nf).enumerate() {
            let j = k + 1 + jj;
            let m = pc[j] / d;
            if m == 0.0 {
                continue;
            }
            for i in k + 1..nf {
                col[i] -= pc[i] * m;
            }
        }
        self.blocks.push(Block {
            p: [self.idx[k], NONE],
            d_inv: [1.0 / d, 0.0, 0.0],
            rows: (start, self.l_rows.len()),
            vals,
        });
    }

    /// Eliminates the 2×2 pivot at positions `k, k + 1` with inverse `d_inv` and norm `dnorm`.
    fn pivot_2x2(&mut self, k: usize, d_inv: [f64; 3], dnorm: f64) {
        let nf = self.idx.len();
        let start = self.l_rows.len();
        let vals = self.l_vals.len();
        let [i00, i10, i11] = d_inv;
        let (head, tail) = self.front.split_at_mut((k + 2) * nf);
        let (p0, p1) = (&head[k * nf..(k + 1) * nf], &head[(k + 1) * nf..]);
        for i in k + 2..nf {
            let (l0, l1) = (p0[i] * i00 + p1[i] * i10, p0[i] * i10 + p1[i] * i11);
            self.l_rows.push(self.idx[i]);
            self.l_vals.push(l0);
            self.l_vals.push(l1);
            self.scale[self.idx[i]] += dnorm * (l0 * l0 + l1 * l1);
        }
        for (jj, col) in tail.chunks_exact_mut(nf).enumerate() {
            let j = k + 2 + jj;
            let (m0, m1) = (p0[j] * i00 + p1[j] * i10, p0[j] * i10 + p1[j] * i11);
            if m0 == 0.0 && m1 == 0.0 {
                continue;
            }
            for i in k + 2..nf {
                col[i] -= p0[i] * m0 + p1[i] * m1;
            }
        }
        self.blocks.push(Block {
            p: [self.idx[k], self.idx[k + 1]],
            d_inv,
            rows: (start, self.l_rows.len()),
            vals,
        });
    }

    /// Solves `P K Pᵀ x = b` in place with the last factorization (zero pivots give zero
    /// components).
    pub(super) fn solve(&self, x: &mut [f64]) {
        let (rows, vals) = (&self.l_rows, &self.l_vals);
        for b in &self.blocks {
            let r = &rows[b.rows.0..b.rows.1];
            if b.p[1] == NONE {
                let x0 = x[b.p[0]];
                if x0 != 0.0 {
                    for (&i, &l) in r.iter().zip(&vals[b.vals..]) {
                        x[i] -= l * x0;
                    }
                }
            } else {
                let (x0, x1) = (x[b.p[0]], x[b.p[1]]);
                for (&i, l) in r.iter().zip(vals[b.vals..].chunks_exact(2)) {
                    x[i] -= l[0] * x0 + l[1] * x1;
                }
            }
        }
        for b in &self.blocks {
            let [i00, i10, i11] = b.d_inv;
            if b.p[1] == NONE {
                x[b.p[0]] *= i00;
            } else {
                let (x0, x1) = (x[b.p[0]], x[b.p[1]]);
                x[b.p[0]] = i00 * x0 + i10 * x1;
                x[b.p[1]] = i10 * x0 + i11 * x1;
            }
        }
        for b in self.blocks.iter().rev() {
            let r = &rows[b.rows.0..b.rows.1];
            if b.p[1] == NONE {
                let mut s = 0.0;
                for (&i, &l) in r.iter().zip(&vals[b.vals..]) {
                    s += l * x[i];
                }
                x[b.p[0]] -= s;
            } else {
                let (mut s0, mut s1) = (0.0, 0.0);
                for (&i, l) in r.iter().zip(vals[b.vals..].chunks_exact(2)) {
                    s0 += l[0] * x[i];
                    s1 += l[1] * x[i];
                }
                x[b.p[0]] -= s0;
                x[b.p[1]] -= s1;
            }
        }
    }
}

/// A pivot decision.
enum Choice {
    /// A numerically zero column at this position.
    Zero(usize),
    /// A 1×1 pivot.
    One(usize),
    /// A 2×2 pivot on these two positions.
    Two(usize, usize),
    /// No acceptable pivot: delay the rest to the parent.
    Delay,
}

#[cfg(test)]
pub(super) mod tests {
    use proptest::prelude::*;

    use super::super::test_support::{
        eigen_inertia, inertia, random_kkt, relative_residual, Kind, Rng, Triplets,
    };
    use super::super::{DenseBunchKaufman, KktSolver};
    use super::*;

    /// The kernel on `t` in the order `order` (`order[p]` = original index at position `p`):
    /// its lower triangle by columns, duplicates summed. Returns the kernel and the values.
    fn kernel_in_order(t: &Triplets, order: &[usize]) -> (Pivoting, Vec<f64>) {
        let dim = t.dim;
        let mut inv = vec![0; dim];
        for (p, &i) in order.iter().enumerate() {
            inv[i] = p;
        }
        let mut entries: Vec<(usize, usize, f64)> = t
            .rows
            .iter()
            .zip(&t.cols)
            .zip(&t.vals)
            .map(|((&r, &c), &v)| {
                let (a, b) = (inv[r], inv[c]);
                (a.max(b), a.min(b), v)
            })
            .collect();
        entries.sort_by_key(|&(r, c, _)| (c, r));
        let (mut col_ptr, mut rows, mut vals) = (vec![0; dim + 1], Vec::new(), Vec::new());
        let mut last = None;
        for (r, c, v) in entries {
            if last == Some((r, c)) {
                *vals.last_mut().unwrap() += v;
            } else {
                rows.push(r);
                vals.push(v);
                col_ptr[c + 1] += 1;
                last = Some((r, c));
            }
        }
        for j in 0..dim {
            col_ptr[j + 1] += col_ptr[j];
        }
        (Pivoting::new(dim, &col_ptr, &rows, false), vals)
    }

    /// Constraint rows first, then the variables: the order in which a fixed-order LDLᵀ meets
    /// an exactly zero pivot on every constraint row with `δc = 0`.
    fn constraints_first(n: usize, m: usize) -> Vec<usize> {
        (n..n + m).chain(0..n).collect()
    }

    /// Factorizes and solves a random right-hand side in the permuted order; returns the
    /// inertia, the relative residual against the original matrix, and the delays.
    fn factor_and_solve(t: &Triplets, order: &[usize], rng: &mut Rng) -> (Inertia, f64, usize) {
        let (mut kernel, vals) = kernel_in_order(t, order);
        let found = kernel.factorize(&vals, 1e-14).unwrap();
        let b: Vec<f64> = (0..t.dim).map(|_| rng.range(-1.0, 1.0)).collect();
        let mut x: Vec<f64> = order.iter().map(|&i| b[i]).collect();
        kernel.solve(&mut x);
        let mut x_orig = vec![0.0; t.dim];
        for (p, &i) in order.iter().enumerate() {
            x_orig[i] = x[p];
        }
        (
            found,
            relative_residual(&t.dense(), &x_orig, &b),
            kernel.delayed(),
        )
    }

    fn dense_inertia(t: &Triplets) -> Inertia {
        let mut dense = DenseBunchKaufman::new();
        dense.analyze(t.dim, &t.rows, &t.cols).unwrap();
        dense.factorize(&t.vals).unwrap()
    }

    /// Bound on the relative residual of a solve. Bunch–Kaufman bounds the growth of the
    /// entries by 2.57 per elimination step and its tests ask for 1e-13; the threshold test
    /// with `u = 0.01` only by `1 + 1/u = 101`, and draws reach 1.1e-13 (n = 54, m = 53).
    pub(in crate::kkt) const RESIDUAL: f64 = 1e-12;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Nonsingular KKT matrices with `δc = 0` on about half the constraint rows and an
        /// indefinite Hessian, eliminated constraints first: the inertia of Bunch–Kaufman and
        /// of the eigenvalues, and a solve as accurate as theirs.
        #[test]
        fn constraint_first_kkt_matrices_factor(seed in 0u64..1 << 40, n in 1usize..60, frac in 0.0f64..1.0) {
            let mut rng = Rng::new(seed);
            let m = ((n as f64 * frac) as usize).min(n);
            let t = random_kkt(&mut rng, n, m, Kind::IndefiniteUnregularized);
            let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
            prop_assume!(min_rel > 1e-8);
            prop_assert_eq!(dense_inertia(&t), reference);
            for order in [constraints_first(n, m), (0..n + m).collect()] {
                let (found, residual, _) = factor_and_solve(&t, &order, &mut rng);
                prop_assert_eq!(found, reference);
                prop_assert!(residual < RESIDUAL, "residual {:e}", residual);
            }
        }
    }

    #[test]
    fn zero_diagonals_are_delayed_and_pivoted_in_2x2_blocks() {
        let mut rng = Rng::new(11);
        let mut delayed = 0;
        for _ in 0..30 {
            let (n, m) = (40, 25);
            let mut t = random_kkt(&mut rng, n, m, Kind::IndefiniteUnregularized);
            // Zero every constraint diagonal and some Hessian ones.
            for k in 0..t.vals.len() {
                if t.rows[k] == t.cols[k] && (t.rows[k] >= n || rng.uniform() < 0.3) {
                    t.vals[k] = 0.0;
                }
            }
            let (reference, min_rel) = eigen_inertia(&t.dense(), 1e-12);
            if min_rel < 1e-8 {
                continue;
            }
            let (found, residual, d) = factor_and_solve(&t, &constraints_first(n, m), &mut rng);
            assert_eq!(found, reference);
            assert_eq!(dense_inertia(&t), reference);
            assert!(residual < RESIDUAL, "residual {residual:e}");
            delayed += d;
        }
        // The constraint rows come first with zero diagonals: they must have been delayed.
        assert!(delayed >= 25, "{delayed} delays");
    }

    #[test]
    fn singular_matrices_have_zero_pivots() {
        let mut rng = Rng::new(12);
        for _ in 0..20 {
            let (n, m) = (30, 12);
            let mut t = random_kkt(&mut rng, n, m, Kind::QuasiDefinite);
            // Constraint row 1 a copy of row 0 (and no δc): J rank-deficient.
            let mut extra = Vec::new();
            for k in 0..t.vals.len() {
                if t.rows[k] == n + 1 && t.cols[k] < n {
                    t.vals[k] = 0.0;
                }
                if t.rows[k] == t.cols[k] && t.rows[k] >= n {
                    t.vals[k] = 0.0;
                }
                if t.rows[k] == n && t.cols[k] < n {
                    extra.push((n + 1, t.cols[k], t.vals[k]));
                }
            }
            for (r, c, v) in extra {
                t.push(r, c, v);
            }
            for order in [constraints_first(n, m), (0..n + m).collect()] {
                let (found, _, _) = factor_and_solve(&t, &order, &mut rng);
                assert_eq!(found, inertia(n, m - 1, 1), "{order:?}");
            }
        }
        // The zero matrix, and a zero row among nonzero ones.
        let mut t = Triplets::new(3);
        for i in 0..3 {
            t.push(i, i, 0.0);
        }
        assert_eq!(factor_and_solve(&t, &[0, 1, 2], &mut rng).0, inertia(0, 0, 3));
        t.push(2, 0, 1.0);
        assert_eq!(factor_and_solve(&t, &[0, 1, 2], &mut rng).0, inertia(1, 1, 1));
    }
}
