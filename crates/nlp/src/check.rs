//! Finite-difference check of a problem's derivatives.
