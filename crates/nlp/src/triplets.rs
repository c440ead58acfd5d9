//! Sparse derivatives written once: the same code gives the structure and the values.
//!
//! [`Problem`](crate::Problem) asks for a Jacobian (or Hessian) twice: its positions, once, and
//! its values, at every point, in the same order. Written as two functions they can drift
//! apart position by position, silently. [`Triplets`] runs one function that calls
//! [`Entries::add`]`(row, column, value)` for every nonzero: first to record the positions
//! (values ignored), then at every point to fill the values, checking that the same positions
//! come in the same order.

use std::collections::HashMap;

use crate::{EvalError, EvalResult};

/// The recorded positions of a sparse matrix and the way its values are filled.
///
/// Record with [`Triplets::general`] (a Jacobian) or [`Triplets::lower_triangle`] (a Hessian of
/// the Lagrangian; positions above the diagonal are mirrored below it, so give each
/// off-diagonal entry once, in either triangle). Repeated positions are merged into one entry of
/// the [structure](Triplets::structure) whose value is their sum, unless
/// [`Triplets::keep_repeats`] keeps them apart (the solver then sums them).
///
/// The code that adds the entries must add the same positions in the same order at every
/// point: it may branch on dimensions, never on `x` or the multipliers. The recording pass may
/// be given any point (e.g. the initial one); its values are ignored.
///
/// ```
/// use nlp::{Entries, Triplets};
///
/// // The Jacobian of g(x) = (x₀ x₁, x₁²): one function for positions and values.
/// fn jacobian(x: &[f64], j: &mut Entries<'_>) {
///     j.add(0, 0, x[1]);
///     j.add(0, 1, x[0]);
///     j.add(1, 1, 2.0 * x[1]);
/// }
///
/// let pattern = Triplets::general(|j| jacobian(&[0.0, 0.0], j));
/// assert_eq!(pattern.structure(), &[(0, 0), (0, 1), (1, 1)]);
/// let mut values = [0.0; 3];
/// pattern.fill(&mut values, |j| jacobian(&[2.0, 3.0], j))?;
/// assert_eq!(values, [3.0, 2.0, 6.0]);
/// # Ok::<(), nlp::EvalError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Triplets {
    lower: bool,
    /// Positions in the order the code adds them (mirrored into the lower triangle if `lower`).
    added: Vec<(usize, usize)>,
    /// The declared structure: the distinct positions in order of first appearance, or `added`.
    structure: Vec<(usize, usize)>,
    /// For each added entry, its index in `structure`.
    slot: Vec<usize>,
}

impl Triplets {
    /// Record the positions `entries` adds, as they are (a Jacobian).
    pub fn general(entries: impl FnOnce(&mut Entries<'_>)) -> Self {
        Self::record(false, entries)
    }

    /// Record the positions `entries` adds into the lower triangle: `(row, col)` with
    /// `row < col` is stored as `(col, row)` (a Hessian of the Lagrangian).
    pub fn lower_triangle(entries: impl FnOnce(&mut Entries<'_>)) -> Self {
        Self::record(true, entries)
    }

    fn record(lower: bool, entries: impl FnOnce(&mut Entries<'_>)) -> Self {
        let mut added = Vec::new();
        entries(&mut Entries {
            lower,
            pass: Pass::Record(&mut added),
        });
        let mut first: HashMap<(usize, usize), usize> = HashMap::with_capacity(added.len());
        let mut structure = Vec::new();
        let slot = added
            .iter()
            .map(|&p| {
                *first.entry(p).or_insert_with(|| {
                    structure.push(p);
                    structure.len() - 1
                })
            })
            .collect();
        Self {
            lower,
            added,
            structure,
            slot,
        }
    }

    /// Keep repeated positions as separate entries of the structure instead of merging them.
    pub fn keep_repeats(mut self) -> Self {
        self.structure = self.added.clone();
        self.slot = (0..self.added.len()).collect();
        self
    }

    /// The positions to declare ([`Problem::jacobian_structure`](crate::Problem::jacobian_structure)
    /// or [`Problem::hessian_structure`](crate::Problem::hessian_structure)).
    pub fn structure(&self) -> &[(usize, usize)] {
        &self.structure
    }

    /// Number of entries of the structure.
    pub fn len(&self) -> usize {
        self.structure.len()
    }

    /// `true` if the structure has no entry.
    pub fn is_empty(&self) -> bool {
        self.structure.is_empty()
    }

    /// Fill `values` (one per structure entry) from the entries `entries` adds: clears `values`,
    /// then sums each added value into its entry. Allocates nothing.
    ///
    /// Returns an [`EvalError`] if `values` does not have the structure's length or if
    /// `entries` added other positions, or in another order, than when recording: a bug in
    /// the problem, not a point where it cannot be evaluated, which its reason says (the
    /// solver backs off from it as from any evaluation error; `print_log` shows the reason).
    pub fn fill(&self, values: &mut [f64], entries: impl FnOnce(&mut Entries<'_>)) -> EvalResult {
        if values.len() != self.structure.len() {
            return Err(EvalError::new(
                "a bug in the problem: Triplets::fill got a value slice whose length differs \
                 from the recorded structure's",
            ));
        }
        values.fill(0.0);
        let mut sink = Entries {
            lower: self.lower,
            pass: Pass::Fill {
                added: &self.added,
                slot: &self.slot,
                values,
                next: 0,
                mismatch: false,
            },
        };
        entries(&mut sink);
        match sink.pass {
            Pass::Fill { next, mismatch, .. } if !mismatch && next == self.added.len() => Ok(()),
            // Not a point the functions are undefined at but a bug in the problem's code; it
            // stays an `EvalError` (the solver backs off), and its reason says so in the log.
            _ => Err(EvalError::new(
                "a bug in the problem: Triplets::fill got values given at positions other than \
                 the recorded structure",
            )),
        }
    }
}

/// Where a derivative's code adds its entries: see [`Triplets`].
#[derive(Debug)]
pub struct Entries<'a> {
    lower: bool,
    pass: Pass<'a>,
}

#[derive(Debug)]
enum Pass<'a> {
    Record(&'a mut Vec<(usize, usize)>),
    Fill {
        added: &'a [(usize, usize)],
        slot: &'a [usize],
        values: &'a mut [f64],
        next: usize,
        mismatch: bool,
    },
}

impl Entries<'_> {
    /// Add `value` at `(row, col)`; values at a repeated position are summed.
    #[inline]
    pub fn add(&mut self, row: usize, col: usize, value: f64) {
        let pos = if self.lower && row < col {
            (col, row)
        } else {
            (row, col)
        };
        match &mut self.pass {
            Pass::Record(added) => added.push(pos),
            Pass::Fill {
                added,
                slot,
                values,
                next,
                mismatch,
            } => {
                if added.get(*next) == Some(&pos) {
                    values[slot[*next]] += value;
                } else {
                    *mismatch = true;
                }
                *next += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Hessian with a repeated diagonal and an entry given above the diagonal.
    fn hessian(x: &[f64], h: &mut Entries<'_>) {
        h.add(0, 0, x[0]);
        h.add(0, 1, 2.0);
        h.add(1, 1, x[1]);
        h.add(0, 0, 10.0);
    }

    #[test]
    fn repeats_are_merged_in_order_of_first_appearance() {
        let t = Triplets::lower_triangle(|h| hessian(&[0.0; 2], h));
        assert_eq!(t.structure(), &[(0, 0), (1, 0), (1, 1)]);
        assert_eq!(t.len(), 3);
        let mut v = [f64::NAN; 3];
        t.fill(&mut v, |h| hessian(&[1.0, 3.0], h)).unwrap();
        assert_eq!(v, [11.0, 2.0, 3.0]);
    }

    #[test]
    fn repeats_can_be_kept_apart() {
        let t = Triplets::lower_triangle(|h| hessian(&[0.0; 2], h)).keep_repeats();
        assert_eq!(t.structure(), &[(0, 0), (1, 0), (1, 1), (0, 0)]);
        let mut v = [f64::NAN; 4];
        t.fill(&mut v, |h| hessian(&[1.0, 3.0], h)).unwrap();
        assert_eq!(v, [1.0, 2.0, 3.0, 10.0]);
    }

    #[test]
    fn general_positions_are_not_mirrored() {
        let t = Triplets::general(|j| {
            j.add(0, 1, 1.0);
            j.add(1, 0, 1.0);
        });
        assert_eq!(t.structure(), &[(0, 1), (1, 0)]);
        assert!(!t.is_empty());
        assert!(Triplets::general(|_| {}).is_empty());
    }

    #[test]
    fn a_different_pass_is_an_error() {
        let t = Triplets::lower_triangle(|h| hessian(&[0.0; 2], h));
        let mut v = [0.0; 3];
        // Another position, one entry fewer, one more, and a slice of the wrong length.
        let moved = t.fill(&mut v, |h| {
            h.add(0, 0, 1.0);
            h.add(1, 1, 1.0);
            h.add(1, 0, 1.0);
            h.add(0, 0, 1.0);
        });
        let fewer = t.fill(&mut v, |h| h.add(0, 0, 1.0));
        let more = t.fill(&mut v, |h| {
            hessian(&[1.0, 1.0], h);
            h.add(1, 1, 1.0);
        });
        for r in [moved, fewer, more] {
            let e = r.unwrap_err();
            assert!(
                e.reason()
                    .contains("values given at positions other than the recorded structure"),
                "{e}"
            );
        }
        let e = t.fill(&mut [0.0; 2], |h| hessian(&[1.0, 1.0], h)).unwrap_err();
        assert!(
            e.reason().contains("bug in the problem") && e.reason().contains("length"),
            "{e}"
        );
    }
}
