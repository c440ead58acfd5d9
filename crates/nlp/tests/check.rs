//! `check_derivatives` finds each kind of defect, on the suite's HS071 with one entry spoilt.

mod common;

use common::hs_problems::hs071;
use common::DefProblem;
use nlp::check::{check_derivatives, CheckSettings, DerivativeReport, Part, StructureIssueKind};
use nlp::{EvalResult, Problem};

/// A change to one entry, at `(row, col)`, of a sparse derivative.
#[derive(Debug, Clone, Copy)]
enum Edit {
    /// Multiply its value.
    Scale((usize, usize), f64),
    /// Add to its value.
    Shift((usize, usize), f64),
    /// Leave it out of the structure (its value is lost).
    Drop((usize, usize)),
    /// Declare it above the diagonal, `(col, row)`.
    Transpose((usize, usize)),
    /// Keep this fraction of its value and give the rest to a repeat appended to the structure.
    Split((usize, usize), f64),
}

impl Edit {
    fn at(self, structure: &[(usize, usize)]) -> usize {
        let (Edit::Scale(p, _) | Edit::Shift(p, _) | Edit::Drop(p) | Edit::Transpose(p) | Edit::Split(p, _)) =
            self;
        structure.iter().position(|&q| q == p).unwrap()
    }

    fn structure(self, mut s: Vec<(usize, usize)>) -> Vec<(usize, usize)> {
        let k = self.at(&s);
        match self {
            Edit::Drop(_) => {
                s.remove(k);
            }
            Edit::Transpose((r, c)) => s[k] = (c, r),
            Edit::Split(p, _) => s.push(p),
            Edit::Scale(..) | Edit::Shift(..) => {}
        }
        s
    }

    /// `values` on the edited structure from `base` on the original one.
    fn values(self, structure: &[(usize, usize)], mut base: Vec<f64>, values: &mut [f64]) {
        let k = self.at(structure);
        match self {
            Edit::Scale(_, f) => base[k] *= f,
            Edit::Shift(_, d) => base[k] += d,
            Edit::Drop(_) => {
                base.remove(k);
            }
            Edit::Transpose(_) => {}
            Edit::Split(_, keep) => {
                let v = base[k];
                base[k] = keep * v;
                base.push((1.0 - keep) * v);
            }
        }
        values.copy_from_slice(&base);
    }
}

/// A problem with at most one edit per derivative.
struct Spoilt<'a> {
    inner: DefProblem<'a>,
    gradient: Option<(usize, f64)>,
    jacobian: Option<Edit>,
    hessian: Option<Edit>,
}

impl<'a> Spoilt<'a> {
    fn new(inner: DefProblem<'a>) -> Self {
        Self {
            inner,
            gradient: None,
            jacobian: None,
            hessian: None,
        }
    }
}

impl Problem for Spoilt<'_> {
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
        let s = self.inner.jacobian_structure();
        self.jacobian.map_or(s.clone(), |e| e.structure(s))
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let s = self.inner.hessian_structure();
        self.hessian.map_or(s.clone(), |e| e.structure(s))
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        self.inner.objective(x)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        self.inner.gradient(x, grad)?;
        if let Some((i, d)) = self.gradient {
            grad[i] += d;
        }
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.inner.constraints(x, g)
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        let s = self.inner.jacobian_structure();
        let mut base = vec![0.0; s.len()];
        self.inner.jacobian_values(x, &mut base)?;
        match self.jacobian {
            Some(e) => e.values(&s, base, values),
            None => values.copy_from_slice(&base),
        }
        Ok(())
    }
    fn hessian_values(&mut self, x: &[f64], sigma: f64, lambda: &[f64], values: &mut [f64]) -> EvalResult {
        let s = self.inner.hessian_structure();
        let mut base = vec![0.0; s.len()];
        self.inner.hessian_values(x, sigma, lambda, &mut base)?;
        match self.hessian {
            Some(e) => e.values(&s, base, values),
            None => values.copy_from_slice(&base),
        }
        Ok(())
    }
}

const X: [f64; 4] = [1.3, 4.1, 3.7, 1.9];

/// Check HS071 at [`X`] with the given defects.
fn check(gradient: Option<(usize, f64)>, jacobian: Option<Edit>, hessian: Option<Edit>) -> DerivativeReport {
    let def = hs071();
    let mut p = Spoilt {
        gradient,
        jacobian,
        hessian,
        ..Spoilt::new(DefProblem::new(&def))
    };
    check_derivatives(&mut p, &X, &CheckSettings::default()).unwrap()
}

#[test]
fn correct_derivatives_pass() {
    let report = check(None, None, None);
    assert!(report.passed(), "{report}");
    assert_eq!(report.gradient.compared, 4);
    assert_eq!(report.jacobian.compared, 8);
    assert_eq!(report.hessian.unwrap().compared, 10);
    assert!(report.gradient.max_abs_error() < 1e-7, "{report}");
    assert!(report.hessian.unwrap().max_abs_error() < 1e-6, "{report}");
}

#[test]
fn duplicate_entries_are_summed() {
    let report = check(
        None,
        Some(Edit::Split((0, 2), 0.25)),
        Some(Edit::Split((3, 3), 0.5)),
    );
    assert!(report.passed(), "{report}");
    assert_eq!(report.jacobian.compared, 8);
    assert_eq!(report.hessian.unwrap().compared, 10);
}

#[test]
fn wrong_gradient_is_caught() {
    let report = check(Some((2, 1e-3)), None, None);
    assert!(!report.passed());
    assert_eq!(report.gradient.wrong, 1);
    let worst = report.gradient.worst_abs.unwrap();
    assert_eq!((worst.row, worst.col), (0, 2));
    assert!((worst.abs_error() - 1e-3).abs() < 1e-6);
    assert_eq!(report.failures[0].part, Part::Gradient);
}

#[test]
fn wrong_jacobian_entry_is_caught() {
    let report = check(None, Some(Edit::Scale((1, 3), 1.01)), None);
    assert!(!report.passed());
    assert_eq!(report.jacobian.wrong, 1);
    let worst = report.jacobian.worst_rel.unwrap();
    assert_eq!((worst.row, worst.col), (1, 3));
    assert!((worst.rel_error() - 0.01 / 1.01).abs() < 1e-6);
    assert_eq!(report.gradient.wrong, 0);
}

#[test]
fn wrong_hessian_entry_is_caught() {
    let report = check(None, None, Some(Edit::Shift((2, 1), 0.5)));
    assert!(!report.passed());
    let h = report.hessian.unwrap();
    assert_eq!(h.wrong, 1);
    let worst = h.worst_abs.unwrap();
    assert_eq!((worst.row, worst.col), (2, 1));
    assert!((worst.abs_error() - 0.5).abs() < 1e-6);
}

#[test]
fn missing_jacobian_entry_is_caught() {
    let report = check(None, Some(Edit::Drop((1, 1))), None);
    assert!(!report.passed(), "{report}");
    assert_eq!(report.jacobian.missing, 1);
    assert_eq!(report.jacobian.wrong, 0);
    let e = report.failures[0];
    assert_eq!((e.part, e.row, e.col, e.declared), (Part::Jacobian, 1, 1, false));
    assert!((e.finite_difference - 2.0 * 4.1).abs() < 1e-6);
}

#[test]
fn missing_hessian_entry_is_caught() {
    let report = check(None, None, Some(Edit::Drop((3, 0))));
    assert!(!report.passed(), "{report}");
    let h = report.hessian.unwrap();
    assert_eq!((h.missing, h.wrong), (1, 0));
    let e = report.failures[0];
    assert_eq!((e.part, e.row, e.col, e.declared), (Part::Hessian, 3, 0, false));
}

#[test]
fn upper_triangle_entry_is_reported() {
    let report = check(None, None, Some(Edit::Transpose((1, 0))));
    assert!(!report.passed());
    assert_eq!(report.structure_issues.len(), 1);
    assert_eq!(report.structure_issues[0].kind, StructureIssueKind::UpperTriangle);
    // The (1, 0) value is then unaccounted for and also shows as missing.
    assert_eq!(report.hessian.unwrap().missing, 1);
}

#[test]
fn given_multipliers_are_used() {
    let settings = CheckSettings {
        obj_factor: Some(0.0),
        lambda: Some(vec![0.0, 1.0]),
        ..Default::default()
    };
    let def = hs071();
    let mut p = Spoilt {
        hessian: Some(Edit::Shift((2, 1), 0.5)),
        ..Spoilt::new(DefProblem::new(&def))
    };
    let report = check_derivatives(&mut p, &X, &settings).unwrap();
    assert_eq!(report.obj_factor, 0.0);
    assert_eq!(report.lambda, vec![0.0, 1.0]);
    // The defect is an added constant, independent of the multipliers.
    assert!(!report.passed());
    let mut p = DefProblem::new(&def);
    let report = check_derivatives(&mut p, &X, &settings).unwrap();
    assert!(report.passed(), "{report}");
}

#[test]
fn wrong_dimensions_are_errors() {
    let def = hs071();
    let mut p = DefProblem::new(&def);
    let e = check_derivatives(&mut p, &[1.0; 3], &CheckSettings::default()).unwrap_err();
    assert!(e.reason().contains("number of variables"), "{e}");
    let settings = CheckSettings {
        lambda: Some(vec![1.0]),
        ..Default::default()
    };
    let e = check_derivatives(&mut p, &[1.0; 4], &settings).unwrap_err();
    assert!(e.reason().contains("number of constraints"), "{e}");
}

#[test]
fn report_names_the_failure() {
    let text = check(None, Some(Edit::Drop((1, 1))), None).to_string();
    assert!(text.contains("FAILED"), "{text}");
    assert!(text.contains("jacobian[1,1]"), "{text}");
    assert!(text.contains("NOT IN STRUCTURE"), "{text}");
}
