//! A problem's `structure_id` lets a kept `Solver` read the structures once per id: its solves
//! give, bit for bit, what the same solves give without an id; a new id, other dimensions or
//! other inequalities are read and analysed afresh.

mod common;

use std::cell::Cell;

use common::{fingerprint, hs_problems, Def, DefProblem};
use nlp::{EvalResult, Options, Problem, Solver};

/// `DefProblem` with a chosen id, counting the reads of its Jacobian structure (a restoration
/// phase reads it too, for its own problem, with or without an id).
struct Identified<'a> {
    inner: DefProblem<'a>,
    id: Option<u64>,
    reads: &'a Cell<usize>,
}

impl<'a> Identified<'a> {
    fn new(def: &'a Def, id: Option<u64>, reads: &'a Cell<usize>) -> Self {
        Self {
            inner: DefProblem::new(def),
            id,
            reads,
        }
    }
}

impl Problem for Identified<'_> {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        self.inner.bounds(xl, xu, gl, gu)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.reads.set(self.reads.get() + 1);
        self.inner.jacobian_structure()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.hessian_structure()
    }
    fn structure_id(&self) -> Option<u64> {
        self.id
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        self.inner.objective(x)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        self.inner.gradient(x, grad)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.inner.constraints(x, g)
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        self.inner.jacobian_values(x, values)
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        self.inner.hessian_values(x, obj_factor, lambda, values)
    }
}

fn solver() -> Solver {
    Solver::new(Options::default()).unwrap()
}

#[test]
fn an_id_reads_the_structures_once_and_changes_no_bit() {
    for def in hs_problems::all() {
        let (plain_reads, id_reads) = (Cell::new(0), Cell::new(0));
        let (mut plain, mut with_id) = (solver(), solver());
        for round in 0..3 {
            let a = plain.solve(&mut Identified::new(&def, None, &plain_reads));
            let b = with_id.solve(&mut Identified::new(&def, Some(7), &id_reads));
            assert_eq!(fingerprint(&b), fingerprint(&a), "{} round {round}", def.name);
        }
        assert_eq!(plain_reads.get() - id_reads.get(), 2, "{}", def.name);
    }
}

/// A kept solver through every problem, each with an id of its own, twice over: each change of
/// problem reads the structures again, and every solve equals that of a kept solver without ids
/// (a kept solver, not a fresh one: one that analysed the same KKT structure remembers whether
/// it needs `δc`, which only its factorization count shows).
#[test]
fn another_id_is_read_afresh() {
    let defs = hs_problems::all();
    let (reads, plain_reads) = (Cell::new(0), Cell::new(0));
    let (mut kept, mut plain) = (solver(), solver());
    for round in 0..2 {
        for (i, def) in defs.iter().enumerate() {
            let got = kept.solve(&mut Identified::new(def, Some(i as u64), &reads));
            let want = plain.solve(&mut Identified::new(def, None, &plain_reads));
            assert_eq!(
                fingerprint(&got),
                fingerprint(&want),
                "{} round {round}",
                def.name
            );
            assert_eq!(reads.get(), plain_reads.get(), "{} round {round}", def.name);
        }
    }
}

/// A problem that reuses another's id with other dimensions is read afresh (the promise is
/// broken, but no structure of the wrong size is used).
#[test]
fn an_id_with_other_dimensions_is_read_afresh() {
    let defs = hs_problems::all();
    let (reads, plain_reads) = (Cell::new(0), Cell::new(0));
    let (mut kept, mut plain) = (solver(), solver());
    let mut last: Option<(usize, usize)> = None;
    let mut checked = 0;
    for def in &defs {
        let dims = (def.n(), def.m());
        if last == Some(dims) {
            continue;
        }
        let got = kept.solve(&mut Identified::new(def, Some(1), &reads));
        let want = plain.solve(&mut Identified::new(def, None, &plain_reads));
        assert_eq!(fingerprint(&got), fingerprint(&want), "{}", def.name);
        assert_eq!(reads.get(), plain_reads.get(), "{}", def.name);
        last = Some(dims);
        checked += 1;
    }
    assert!(checked > 5, "too few changes of dimensions: {checked}");
}

/// The same id and structures with an inequality made an equality: the KKT matrix loses a slack
/// column, so its analysis must not be reused; the solves equal those without an id.
#[test]
fn other_inequalities_are_analysed_afresh() {
    let mut changed = 0;
    for def in hs_problems::all() {
        let Some(j) = (0..def.m()).find(|&j| def.gl[j] != def.gu[j] && def.gl[j].is_finite()) else {
            continue;
        };
        let mut equality = hs_problems::all()
            .into_iter()
            .find(|d| d.name == def.name)
            .unwrap();
        equality.gu[j] = equality.gl[j];
        let (reads, plain_reads) = (Cell::new(0), Cell::new(0));
        let (mut kept, mut plain) = (solver(), solver());
        for d in [&def, &equality, &def] {
            let got = kept.solve(&mut Identified::new(d, Some(3), &reads));
            let want = plain.solve(&mut Identified::new(d, None, &plain_reads));
            assert_eq!(
                fingerprint(&got),
                fingerprint(&want),
                "{} with gu[{j}] = {}",
                def.name,
                d.gu[j]
            );
        }
        assert_eq!(
            plain_reads.get() - reads.get(),
            2,
            "{}: the structures are the same",
            def.name
        );
        changed += 1;
    }
    assert!(changed > 3, "too few problems with an inequality: {changed}");
}
