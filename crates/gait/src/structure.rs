//! The program's sparsity structure: which Jacobian and Hessian entries can be nonzero (found by
//! evaluating the derivative pass at generic points), their slots, and the plans that scatter
//! the per-point derivative blocks into them.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use num_dual::Dual2SVec64;

use crate::hd::{self, NT};
use crate::layout::{Layout, NJ};
use crate::lcg::Lcg;
use crate::point::{derivative_pass, generic_ctx, objective_of, out, random_point};
use crate::rows::Rows;

/// Position of `∂ output[out] / ∂ (derivative slot s)` of `point` in the flattened gradient cache.
fn grad_index(point: usize, out: usize, s: usize) -> usize {
    (point * out::COUNT + out) * NJ + s
}

/// One Jacobian entry fed by a term: `values[slot] += coef (T?) · cache[src]`, with `coef` the
/// term's coefficient (copied from the rows, see [`Structure::copy_coefs`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct JacTerm {
    pub slot: u32,
    pub src: u32,
    pub term: u32,
    pub coef: f64,
}

/// One row term as the constraint and Hessian-weight loops read it: `row += coef (T?) ·
/// values[src]`, with `src = point · out::COUNT + out` in the flattened per-point caches and
/// `coef` the term's coefficient (copied from the rows, see [`Structure::copy_coefs`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ValTerm {
    pub row: u32,
    pub src: u32,
    pub term: u32,
    pub coef: f64,
}

/// Moves the entries of `list` whose slot is not `seen` yet (the first to write it) to the front,
/// both parts in their order, marks their slots seen, and returns how many there are. Each slot's
/// entries keep their order, so its sum is unchanged.
fn partition_first<T: Copy>(list: &mut Vec<T>, seen: &mut [bool], slot: impl Fn(&T) -> usize) -> usize {
    let (mut first, rest): (Vec<T>, Vec<T>) = list
        .iter()
        .partition(|e| !std::mem::replace(&mut seen[slot(e)], true));
    let n = first.len();
    first.extend(rest);
    *list = first;
    n
}

/// The sparsity structure and the plans that scatter per-point blocks into it.
#[derive(Debug, Clone)]
pub(crate) struct Structure {
    pub jac_positions: Vec<(usize, usize)>,
    /// `(slot, lin index)`.
    pub jac_lin: Vec<(usize, usize)>,
    /// `coef ∂out/∂z_l` for the terms without the `T` factor, from the flattened gradient cache
    /// (see [`grad_index`]).
    pub jac_grad: Vec<JacTerm>,
    /// The same for the terms with the `T` factor: `coef T ∂out/∂z_l`.
    pub jac_grad_t: Vec<JacTerm>,
    /// `coef out` in the `T` column, from the flattened value cache.
    pub jac_tcol: Vec<JacTerm>,
    /// How many entries lead `jac_grad`, `jac_grad_t` and `jac_tcol`: those that write their
    /// slot first (in the order the three are summed), which start from the constant part
    /// instead of adding to a copy of it.
    pub jac_first: [usize; 3],
    /// The slots no term writes: only the constant part.
    pub jac_base_only: Vec<usize>,
    pub hess_positions: Vec<(usize, usize)>,
    /// Per point: `(slot, k)` with `k` the packed index of nonlinear indices `a ≥ b`.
    pub hess_block: Vec<Vec<(usize, usize)>>,
    /// Outputs whose Hessian block can be nonzero.
    pub hess_outs: Vec<usize>,
    /// Per point: `(slot, derivative slot of z_l)` of the `(T, z_l)` cross terms.
    pub hess_tcross: Vec<Vec<(usize, usize)>>,
    /// Outputs that appear multiplied by `T`.
    pub tcross_outs: Vec<usize>,
    /// `(slot, a, b)` over `(E, d)` of the objective Hessian.
    pub hess_obj: Vec<(usize, usize, usize)>,
    /// Per point, how many entries lead `hess_block` and `hess_tcross`: those that write their
    /// slot first (in the order the plans are summed), which set it instead of adding to it.
    pub hess_first: Vec<[usize; 2]>,
    /// The same for `hess_obj`.
    pub hess_obj_first: usize,
    /// The row terms without the `T` factor, in the rows' order.
    pub val_terms: Vec<ValTerm>,
    /// The row terms with the `T` factor, in the rows' order. A row's terms all have the
    /// factor or all lack it, and so do an output's (a test checks it): each row's sum, and
    /// each output's weight sum, keeps its order when the two lists are summed one after
    /// the other.
    pub val_terms_t: Vec<ValTerm>,
}

/// A multiplicative hash of the `(row, column)` keys: the structure is built at every solver's
/// start, and SipHash (which no adversary needs here) cost as much as the rest of the build.
#[derive(Default)]
struct PairHasher(u64);

impl Hasher for PairHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

struct Slots {
    map: HashMap<(usize, usize), usize, BuildHasherDefault<PairHasher>>,
    positions: Vec<(usize, usize)>,
}

impl Slots {
    fn with_capacity(n: usize) -> Self {
        Self {
            map: HashMap::with_capacity_and_hasher(n, BuildHasherDefault::default()),
            positions: Vec::with_capacity(n),
        }
    }
    fn slot(&mut self, row: usize, col: usize) -> usize {
        let n = self.positions.len();
        *self.map.entry((row, col)).or_insert_with(|| {
            self.positions.push((row, col));
            n
        })
    }
}

impl Structure {
    /// Copy the terms' coefficients into the Jacobian plans (after the rows were rebuilt).
    pub(crate) fn copy_coefs(&mut self, rows: &Rows) {
        for e in self
            .jac_grad
            .iter_mut()
            .chain(&mut self.jac_grad_t)
            .chain(&mut self.jac_tcol)
        {
            e.coef = rows.terms[e.term as usize].coef;
        }
        for e in self.val_terms.iter_mut().chain(&mut self.val_terms_t) {
            e.coef = rows.terms[e.term as usize].coef;
        }
    }

    pub fn new(lay: &Layout, rows: &Rows) -> Self {
        let mut rng = Lcg(0x5eed_1234_abcd_0042);
        // Which outputs depend on which variables, and the union Hessian pattern of a point.
        let mut out_pattern = vec![Vec::new(); out::COUNT];
        let nh = lay.nonlinear.len();
        let mut hess_nz = [false; NT];
        let mut hess_outs = Vec::new();
        for _ in 0..4 {
            let c = generic_ctx(lay.transcription.objective, &mut rng);
            let xp = random_point(lay, &mut rng);
            let mut vals = [0.0; out::COUNT];
            let mut grads = [[0.0; NJ]; out::COUNT];
            let mut hess = [[0.0; NT]; out::COUNT];
            derivative_pass(lay, &c, &xp, &mut vals, &mut grads, &mut hess);
            for j in 0..out::COUNT {
                for l in 0..lay.nvp {
                    if grads[j][lay.slot[l]] != 0.0 && !out_pattern[j].contains(&l) {
                        out_pattern[j].push(l);
                    }
                }
                for a in 0..nh {
                    for b in 0..=a {
                        if hess[j][hd::packed(a, b)] != 0.0 {
                            hess_nz[hd::packed(a, b)] = true;
                            if !hess_outs.contains(&j) {
                                hess_outs.push(j);
                            }
                        }
                    }
                }
            }
        }
        hess_outs.sort_unstable();
        debug_assert!(hess_outs.iter().all(|j| out::CURVED.contains(j)));
        for p in out_pattern.iter_mut() {
            p.sort_unstable();
        }

        // Jacobian.
        let mut js = Slots::with_capacity(rows.lin.len() + rows.terms.len() * 4);
        let mut jac_lin = Vec::with_capacity(rows.lin.len());
        for (i, e) in rows.lin.iter().enumerate() {
            jac_lin.push((js.slot(e.row, e.var), i));
        }
        let (mut jac_grad, mut jac_grad_t) = (Vec::new(), Vec::new());
        let mut jac_tcol = Vec::new();
        for (i, t) in rows.terms.iter().enumerate() {
            let entry = |slot: usize, src: usize| JacTerm {
                slot: slot as u32,
                src: src as u32,
                term: i as u32,
                coef: t.coef,
            };
            for &l in &out_pattern[t.out] {
                let e = entry(
                    js.slot(t.row, lay.var(t.point, l)),
                    grad_index(t.point, t.out, lay.slot[l]),
                );
                if t.times_t {
                    jac_grad_t.push(e);
                } else {
                    jac_grad.push(e);
                }
            }
            if t.times_t {
                jac_tcol.push(entry(js.slot(t.row, lay.idx_t), t.point * out::COUNT + t.out));
            }
        }

        // Hessian (lower triangle).
        let mut hs = Slots::with_capacity(lay.points * (NT + NJ));
        let lower = |a: usize, b: usize, hs: &mut Slots| hs.slot(a.max(b), a.min(b));
        let mut hess_block = vec![Vec::new(); lay.points];
        let mut hess_tcross = vec![Vec::new(); lay.points];
        let mut tcross_locals = vec![Vec::<usize>::new(); lay.points];
        let mut tcross_outs = Vec::new();
        for t in rows.terms.iter().filter(|t| t.times_t) {
            if !tcross_outs.contains(&t.out) {
                tcross_outs.push(t.out);
            }
            for &l in &out_pattern[t.out] {
                if !tcross_locals[t.point].contains(&l) {
                    tcross_locals[t.point].push(l);
                }
            }
        }
        for pt in 0..lay.points {
            for a in 0..nh {
                for b in 0..=a {
                    if hess_nz[hd::packed(a, b)] {
                        let (va, vb) = (lay.var(pt, lay.nonlinear[a]), lay.var(pt, lay.nonlinear[b]));
                        hess_block[pt].push((lower(va, vb, &mut hs), hd::packed(a, b)));
                    }
                }
            }
            tcross_locals[pt].sort_unstable();
            for &l in &tcross_locals[pt] {
                hess_tcross[pt].push((lower(lay.idx_t, lay.var(pt, l), &mut hs), lay.slot[l]));
            }
        }
        // Objective over (E, d): detect its pattern the same way.
        let mut hess_obj = Vec::new();
        {
            let c = generic_ctx(lay.transcription.objective, &mut rng);
            let e = Dual2SVec64::<2>::from_re(rng.next(0.5, 1.5)).derivative(0);
            let d = Dual2SVec64::<2>::from_re(rng.next(0.5, 1.5)).derivative(1);
            let f = objective_of(&c.params, lay.objective_scale(), e, d);
            let idx = [lay.idx_e, lay.idx_d];
            if let Some(m) = &f.v2.0 {
                for a in 0..2 {
                    for b in 0..=a {
                        if m[(a, b)] != 0.0 {
                            hess_obj.push((lower(idx[a], idx[b], &mut hs), a, b));
                        }
                    }
                }
            }
        }
        let mut seen = vec![false; js.positions.len()];
        let jac_first = [
            partition_first(&mut jac_grad, &mut seen, |e| e.slot as usize),
            partition_first(&mut jac_grad_t, &mut seen, |e| e.slot as usize),
            partition_first(&mut jac_tcol, &mut seen, |e| e.slot as usize),
        ];
        let jac_base_only = (0..seen.len()).filter(|&s| !seen[s]).collect();
        // The Hessian's plans alike, in the order `GaitProblem::hessian_values` sums them.
        let mut seen = vec![false; hs.positions.len()];
        let mut hess_first = Vec::with_capacity(lay.points);
        for (block, tcross) in hess_block.iter_mut().zip(&mut hess_tcross) {
            hess_first.push([
                partition_first(block, &mut seen, |e| e.0),
                partition_first(tcross, &mut seen, |e| e.0),
            ]);
        }
        let hess_obj_first = partition_first(&mut hess_obj, &mut seen, |e| e.0);
        debug_assert!(seen.iter().all(|&s| s));
        let (mut val_terms, mut val_terms_t) = (Vec::new(), Vec::new());
        for (i, t) in rows.terms.iter().enumerate() {
            let e = ValTerm {
                row: t.row as u32,
                src: (t.point * out::COUNT + t.out) as u32,
                term: i as u32,
                coef: t.coef,
            };
            if t.times_t {
                val_terms_t.push(e);
            } else {
                val_terms.push(e);
            }
        }
        Self {
            jac_positions: js.positions,
            jac_lin,
            jac_grad,
            jac_grad_t,
            jac_tcol,
            jac_first,
            jac_base_only,
            hess_positions: hs.positions,
            hess_block,
            hess_outs,
            hess_tcross,
            tcross_outs,
            hess_obj,
            hess_first,
            hess_obj_first,
            val_terms,
            val_terms_t,
        }
    }
}
