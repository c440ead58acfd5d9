//! Problems of the Hock–Schittkowski collection (W. Hock, K. Schittkowski, *Test Examples for
//! Nonlinear Programming Codes*, Lecture Notes in Economics and Mathematical Systems 187,
//! Springer 1981), with their standard starting points and published optimal values, written
//! with exact hand derivatives. Indices are 0-based: `x[0]` is the book's `x1`.
//!
//! Inequalities are written as in the book (`g(x) ≥ 0`) unless a two-sided form is shorter.
//! Published values are those of the book; where the value was published as a truncated
//! decimal it is given as [`Digits`] and compared to the digits given. Where another local
//! minimum is published (CUTEst's SIF files list them) it is listed as a further optimum.
// Index loops mirror the formulas of the book.
#![allow(clippy::excessive_precision, clippy::needless_range_loop)]

use super::Published::{Digits, Exact};
use super::{free, no_c, no_jac, Def, INF};
use nlp::Entries;

/// Every problem of the suite.
pub fn all() -> Vec<Def> {
    vec![
        hs001(),
        hs002(),
        hs003(),
        hs004(),
        hs005(),
        hs006(),
        hs007(),
        hs010(),
        hs011(),
        hs012(),
        hs013(),
        hs014(),
        hs015(),
        hs016(),
        hs018(),
        hs019(),
        hs021(),
        hs023(),
        hs024(),
        hs026(),
        hs027(),
        hs028(),
        hs029(),
        hs030(),
        hs032(),
        hs034(),
        hs035(),
        hs036(),
        hs037(),
        hs038(),
        hs039(),
        hs040(),
        hs041(),
        hs042(),
        hs043(),
        hs044(),
        hs045(),
        hs046(),
        hs047(),
        hs048(),
        hs049(),
        hs050(),
        hs051(),
        hs052(),
        hs053(),
        hs056(),
        hs060(),
        hs063(),
        hs065(),
        hs066(),
        hs071(),
        hs073(),
        hs076(),
        hs077(),
        hs078(),
        hs079(),
        hs080(),
        hs081(),
        hs093(),
        hs100(),
        hs104(),
        hs106(),
        hs108(),
        hs110(),
        hs113(),
        hs116(),
        hs118(),
    ]
}

// ---------------------------------------------------------------------------------------------
// Shared pieces.

fn rosen(x: &[f64]) -> f64 {
    100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2)
}

fn rosen_grad(x: &[f64], g: &mut [f64]) {
    g[0] = -400.0 * x[0] * (x[1] - x[0] * x[0]) - 2.0 * (1.0 - x[0]);
    g[1] = 200.0 * (x[1] - x[0] * x[0]);
}

fn rosen_hess(x: &[f64], s: f64, h: &mut Entries<'_>) {
    h.add(0, 0, s * (1200.0 * x[0] * x[0] - 400.0 * x[1] + 2.0));
    h.add(1, 0, s * (-400.0 * x[0]));
    h.add(1, 1, s * 200.0);
}

/// Product of all `x[k]` with `k` not in `skip`.
fn prod_except(x: &[f64], skip: &[usize]) -> f64 {
    x.iter()
        .enumerate()
        .filter(|(k, _)| !skip.contains(k))
        .map(|(_, v)| v)
        .product()
}

/// Gradient `scale · ∂(Π x)/∂x` added into `g`.
fn prod_grad(x: &[f64], scale: f64, g: &mut [f64]) {
    for (i, gi) in g.iter_mut().enumerate() {
        *gi += scale * prod_except(x, &[i]);
    }
}

/// Lower triangle of `scale · ∇²(Π x)`, all off-diagonal entries.
fn prod_hess(x: &[f64], scale: f64, h: &mut Entries<'_>) {
    for i in 0..x.len() {
        for j in 0..i {
            h.add(i, j, scale * prod_except(x, &[i, j]));
        }
    }
}

/// Add `w · (−(x_i − x_j)²)` to a constraint: Jacobian row `row`, Hessian scaled by `w`.
fn neg_sq_diff_jac(x: &[f64], row: usize, i: usize, j: usize, jac: &mut Entries<'_>) {
    let d = x[i] - x[j];
    jac.add(row, i, -2.0 * d);
    jac.add(row, j, 2.0 * d);
}

fn neg_sq_diff_hess(w: f64, i: usize, j: usize, h: &mut Entries<'_>) {
    h.add(i, i, -2.0 * w);
    h.add(i.max(j), i.min(j), 2.0 * w);
    h.add(j, j, -2.0 * w);
}

/// `a^p b^q` with its gradient `[∂a, ∂b]` and Hessian `[∂aa, ∂ab, ∂bb]`.
fn pow2(a: f64, b: f64, p: f64, q: f64) -> (f64, [f64; 2], [f64; 3]) {
    let v = a.powf(p) * b.powf(q);
    let da = p * a.powf(p - 1.0) * b.powf(q);
    let db = q * a.powf(p) * b.powf(q - 1.0);
    let daa = p * (p - 1.0) * a.powf(p - 2.0) * b.powf(q);
    let dab = p * q * a.powf(p - 1.0) * b.powf(q - 1.0);
    let dbb = q * (q - 1.0) * a.powf(p) * b.powf(q - 2.0);
    (v, [da, db], [daa, dab, dbb])
}

// ---------------------------------------------------------------------------------------------
// Bounds only.

/// Rosenbrock's function with a lower bound on `x2`.
pub fn hs001() -> Def {
    Def {
        name: "hs001",
        x0: vec![-2.0, 1.0],
        xl: vec![-INF, -1.5],
        xu: vec![INF, INF],
        gl: vec![],
        gu: vec![],
        f: rosen,
        grad: rosen_grad,
        c: no_c,
        jac: no_jac,
        hess: |x, s, _, h| rosen_hess(x, s, h),
        optima: vec![Exact(0.0)],
        note: "bounds only, inactive bound",
    }
}

/// Rosenbrock's function with an active lower bound `x2 ≥ 1.5`.
pub fn hs002() -> Def {
    Def {
        name: "hs002",
        x0: vec![-2.0, 1.0],
        xl: vec![-INF, 1.5],
        xu: vec![INF, INF],
        gl: vec![],
        gu: vec![],
        f: rosen,
        grad: rosen_grad,
        c: no_c,
        jac: no_jac,
        hess: |x, s, _, h| rosen_hess(x, s, h),
        optima: vec![Digits("0.0504261879"), Digits("4.941229")],
        note: "bounds only; the standard start lies in the basin of the local minimum 4.941229 (x1 < 0)",
    }
}

pub fn hs003() -> Def {
    Def {
        name: "hs003",
        x0: vec![10.0, 1.0],
        xl: vec![-INF, 0.0],
        xu: vec![INF, INF],
        gl: vec![],
        gu: vec![],
        f: |x| x[1] + 1e-5 * (x[1] - x[0]).powi(2),
        grad: |x, g| {
            g[0] = -2e-5 * (x[1] - x[0]);
            g[1] = 1.0 + 2e-5 * (x[1] - x[0]);
        },
        c: no_c,
        jac: no_jac,
        hess: |_, s, _, h| {
            h.add(0, 0, s * 2e-5);
            h.add(1, 0, -s * 2e-5);
            h.add(1, 1, s * 2e-5);
        },
        optima: vec![Exact(0.0)],
        note: "bounds only, badly scaled (curvature 1e-5)",
    }
}

pub fn hs004() -> Def {
    Def {
        name: "hs004",
        x0: vec![1.125, 0.125],
        xl: vec![1.0, 0.0],
        xu: vec![INF, INF],
        gl: vec![],
        gu: vec![],
        f: |x| (x[0] + 1.0).powi(3) / 3.0 + x[1],
        grad: |x, g| {
            g[0] = (x[0] + 1.0).powi(2);
            g[1] = 1.0;
        },
        c: no_c,
        jac: no_jac,
        hess: |x, s, _, h| h.add(0, 0, s * 2.0 * (x[0] + 1.0)),
        optima: vec![Exact(8.0 / 3.0)],
        note: "bounds only, both bounds active",
    }
}

pub fn hs005() -> Def {
    Def {
        name: "hs005",
        x0: vec![0.0, 0.0],
        xl: vec![-1.5, -3.0],
        xu: vec![4.0, 3.0],
        gl: vec![],
        gu: vec![],
        f: |x| (x[0] + x[1]).sin() + (x[0] - x[1]).powi(2) - 1.5 * x[0] + 2.5 * x[1] + 1.0,
        grad: |x, g| {
            let c = (x[0] + x[1]).cos();
            g[0] = c + 2.0 * (x[0] - x[1]) - 1.5;
            g[1] = c - 2.0 * (x[0] - x[1]) + 2.5;
        },
        c: no_c,
        jac: no_jac,
        hess: |x, s, _, h| {
            let sn = (x[0] + x[1]).sin();
            h.add(0, 0, s * (2.0 - sn));
            h.add(1, 0, s * (-2.0 - sn));
            h.add(1, 1, s * (2.0 - sn));
        },
        optima: vec![Exact(-(3f64.sqrt()) / 2.0 - std::f64::consts::PI / 3.0)],
        note: "bounds only, trigonometric, nonconvex",
    }
}

pub fn hs038() -> Def {
    let (xl, xu) = (vec![-10.0; 4], vec![10.0; 4]);
    Def {
        name: "hs038",
        x0: vec![-3.0, -1.0, -3.0, -1.0],
        xl,
        xu,
        gl: vec![],
        gu: vec![],
        f: |x| {
            100.0 * (x[1] - x[0] * x[0]).powi(2)
                + (1.0 - x[0]).powi(2)
                + 90.0 * (x[3] - x[2] * x[2]).powi(2)
                + (1.0 - x[2]).powi(2)
                + 10.1 * ((x[1] - 1.0).powi(2) + (x[3] - 1.0).powi(2))
                + 19.8 * (x[1] - 1.0) * (x[3] - 1.0)
        },
        grad: |x, g| {
            g[0] = -400.0 * x[0] * (x[1] - x[0] * x[0]) - 2.0 * (1.0 - x[0]);
            g[1] = 200.0 * (x[1] - x[0] * x[0]) + 20.2 * (x[1] - 1.0) + 19.8 * (x[3] - 1.0);
            g[2] = -360.0 * x[2] * (x[3] - x[2] * x[2]) - 2.0 * (1.0 - x[2]);
            g[3] = 180.0 * (x[3] - x[2] * x[2]) + 20.2 * (x[3] - 1.0) + 19.8 * (x[1] - 1.0);
        },
        c: no_c,
        jac: no_jac,
        hess: |x, s, _, h| {
            h.add(0, 0, s * (1200.0 * x[0] * x[0] - 400.0 * x[1] + 2.0));
            h.add(1, 0, s * (-400.0 * x[0]));
            h.add(1, 1, s * 220.2);
            h.add(2, 2, s * (1080.0 * x[2] * x[2] - 360.0 * x[3] + 2.0));
            h.add(3, 2, s * (-360.0 * x[2]));
            h.add(3, 3, s * 200.2);
            h.add(3, 1, s * 19.8);
        },
        optima: vec![Exact(0.0)],
        note: "bounds only, Colville's function",
    }
}

pub fn hs045() -> Def {
    Def {
        name: "hs045",
        x0: vec![2.0; 5],
        xl: vec![0.0; 5],
        xu: vec![1.0, 2.0, 3.0, 4.0, 5.0],
        gl: vec![],
        gu: vec![],
        f: |x| 2.0 - x.iter().product::<f64>() / 120.0,
        grad: |x, g| prod_grad(x, -1.0 / 120.0, g),
        c: no_c,
        jac: no_jac,
        hess: |x, s, _, h| prod_hess(x, -s / 120.0, h),
        optima: vec![Exact(1.0)],
        note: "bounds only, all upper bounds active",
    }
}

pub fn hs110() -> Def {
    Def {
        name: "hs110",
        x0: vec![9.0; 10],
        xl: vec![2.001; 10],
        xu: vec![9.999; 10],
        gl: vec![],
        gu: vec![],
        f: |x| {
            let logs: f64 = x
                .iter()
                .map(|&v| (v - 2.0).ln().powi(2) + (10.0 - v).ln().powi(2))
                .sum();
            logs - x.iter().product::<f64>().powf(0.2)
        },
        grad: |x, g| {
            let p = x.iter().product::<f64>().powf(0.2);
            for (gi, &v) in g.iter_mut().zip(x) {
                *gi = 2.0 * (v - 2.0).ln() / (v - 2.0) - 2.0 * (10.0 - v).ln() / (10.0 - v) - 0.2 * p / v;
            }
        },
        c: no_c,
        jac: no_jac,
        hess: |x, s, _, h| {
            let p = x.iter().product::<f64>().powf(0.2);
            for i in 0..x.len() {
                for j in 0..i {
                    h.add(i, j, -s * 0.04 * p / (x[i] * x[j]));
                }
                let (a, b) = (x[i] - 2.0, 10.0 - x[i]);
                let logs = 2.0 * (1.0 - a.ln()) / (a * a) + 2.0 * (1.0 - b.ln()) / (b * b);
                h.add(i, i, s * (logs + 0.16 * p / (x[i] * x[i])));
            }
        },
        optima: vec![Digits("-45.77846971")],
        note: "bounds only, logarithmic barrier-like terms near the bounds, dense Hessian",
    }
}

// ---------------------------------------------------------------------------------------------
// Equality constraints only.

pub fn hs006() -> Def {
    let (xl, xu) = free(2);
    Def {
        name: "hs006",
        x0: vec![-1.2, 1.0],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![0.0],
        f: |x| (1.0 - x[0]).powi(2),
        grad: |x, g| g[0] = -2.0 * (1.0 - x[0]),
        c: |x, c| c[0] = 10.0 * (x[1] - x[0] * x[0]),
        jac: |x, j| {
            j.add(0, 0, -20.0 * x[0]);
            j.add(0, 1, 10.0);
        },
        hess: |_, s, l, h| h.add(0, 0, 2.0 * s - 20.0 * l[0]),
        optima: vec![Exact(0.0)],
        note: "one nonlinear equality",
    }
}

pub fn hs007() -> Def {
    let (xl, xu) = free(2);
    Def {
        name: "hs007",
        x0: vec![2.0, 2.0],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![0.0],
        f: |x| (1.0 + x[0] * x[0]).ln() - x[1],
        grad: |x, g| {
            g[0] = 2.0 * x[0] / (1.0 + x[0] * x[0]);
            g[1] = -1.0;
        },
        c: |x, c| c[0] = (1.0 + x[0] * x[0]).powi(2) + x[1] * x[1] - 4.0,
        jac: |x, j| {
            j.add(0, 0, 4.0 * x[0] * (1.0 + x[0] * x[0]));
            j.add(0, 1, 2.0 * x[1]);
        },
        hess: |x, s, l, h| {
            let q = 1.0 + x[0] * x[0];
            h.add(
                0,
                0,
                s * 2.0 * (1.0 - x[0] * x[0]) / (q * q) + l[0] * (4.0 + 12.0 * x[0] * x[0]),
            );
            h.add(1, 1, 2.0 * l[0]);
        },
        optima: vec![Exact(-(3f64.sqrt()))],
        note: "one nonlinear equality",
    }
}

pub fn hs026() -> Def {
    let (xl, xu) = free(3);
    Def {
        name: "hs026",
        x0: vec![-2.6, 2.0, 2.0],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![0.0],
        f: |x| (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(4),
        grad: |x, g| {
            let (a, b) = (x[0] - x[1], x[1] - x[2]);
            g[0] = 2.0 * a;
            g[1] = -2.0 * a + 4.0 * b.powi(3);
            g[2] = -4.0 * b.powi(3);
        },
        c: |x, c| c[0] = (1.0 + x[1] * x[1]) * x[0] + x[2].powi(4) - 3.0,
        jac: |x, j| {
            j.add(0, 0, 1.0 + x[1] * x[1]);
            j.add(0, 1, 2.0 * x[0] * x[1]);
            j.add(0, 2, 4.0 * x[2].powi(3));
        },
        hess: |x, s, l, h| {
            let b2 = 12.0 * (x[1] - x[2]).powi(2);
            h.add(0, 0, 2.0 * s);
            h.add(1, 0, -2.0 * s + 2.0 * x[1] * l[0]);
            h.add(1, 1, s * (2.0 + b2) + 2.0 * x[0] * l[0]);
            h.add(2, 1, -s * b2);
            h.add(2, 2, s * b2 + 12.0 * x[2] * x[2] * l[0]);
        },
        optima: vec![Exact(0.0)],
        note: "one equality, degenerate (quartic) minimum",
    }
}

pub fn hs027() -> Def {
    let (xl, xu) = free(3);
    Def {
        name: "hs027",
        x0: vec![2.0, 2.0, 2.0],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![0.0],
        f: |x| 0.01 * (x[0] - 1.0).powi(2) + (x[1] - x[0] * x[0]).powi(2),
        grad: |x, g| {
            g[0] = 0.02 * (x[0] - 1.0) - 4.0 * x[0] * (x[1] - x[0] * x[0]);
            g[1] = 2.0 * (x[1] - x[0] * x[0]);
        },
        c: |x, c| c[0] = x[0] + x[2] * x[2] + 1.0,
        jac: |x, j| {
            j.add(0, 0, 1.0);
            j.add(0, 2, 2.0 * x[2]);
        },
        hess: |x, s, l, h| {
            h.add(0, 0, s * (0.02 - 4.0 * x[1] + 12.0 * x[0] * x[0]));
            h.add(1, 0, -4.0 * s * x[0]);
            h.add(1, 1, 2.0 * s);
            h.add(2, 2, 2.0 * l[0]);
        },
        optima: vec![Exact(0.04)],
        note: "one equality, badly scaled objective",
    }
}

pub fn hs028() -> Def {
    let (xl, xu) = free(3);
    Def {
        name: "hs028",
        x0: vec![-4.0, 1.0, 1.0],
        xl,
        xu,
        gl: vec![1.0],
        gu: vec![1.0],
        f: |x| (x[0] + x[1]).powi(2) + (x[1] + x[2]).powi(2),
        grad: |x, g| {
            g[0] = 2.0 * (x[0] + x[1]);
            g[1] = 2.0 * (x[0] + x[1]) + 2.0 * (x[1] + x[2]);
            g[2] = 2.0 * (x[1] + x[2]);
        },
        c: |x, c| c[0] = x[0] + 2.0 * x[1] + 3.0 * x[2],
        jac: |_, j| {
            j.add(0, 0, 1.0);
            j.add(0, 1, 2.0);
            j.add(0, 2, 3.0);
        },
        hess: |_, s, _, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 0, 2.0 * s);
            h.add(1, 1, 4.0 * s);
            h.add(2, 1, 2.0 * s);
            h.add(2, 2, 2.0 * s);
        },
        optima: vec![Exact(0.0)],
        note: "one linear equality, convex quadratic",
    }
}

pub fn hs039() -> Def {
    let (xl, xu) = free(4);
    Def {
        name: "hs039",
        x0: vec![2.0; 4],
        xl,
        xu,
        gl: vec![0.0, 0.0],
        gu: vec![0.0, 0.0],
        f: |x| -x[0],
        grad: |_, g| g[0] = -1.0,
        c: |x, c| {
            c[0] = x[1] - x[0].powi(3) - x[2] * x[2];
            c[1] = x[0] * x[0] - x[1] - x[3] * x[3];
        },
        jac: |x, j| {
            j.add(0, 0, -3.0 * x[0] * x[0]);
            j.add(0, 1, 1.0);
            j.add(0, 2, -2.0 * x[2]);
            j.add(1, 0, 2.0 * x[0]);
            j.add(1, 1, -1.0);
            j.add(1, 3, -2.0 * x[3]);
        },
        hess: |x, _, l, h| {
            h.add(0, 0, -6.0 * x[0] * l[0] + 2.0 * l[1]);
            h.add(2, 2, -2.0 * l[0]);
            h.add(3, 3, -2.0 * l[1]);
        },
        optima: vec![Exact(-1.0)],
        note: "two nonlinear equalities, linear objective",
    }
}

pub fn hs040() -> Def {
    let (xl, xu) = free(4);
    Def {
        name: "hs040",
        x0: vec![0.8; 4],
        xl,
        xu,
        gl: vec![0.0; 3],
        gu: vec![0.0; 3],
        f: |x| -x.iter().product::<f64>(),
        grad: |x, g| prod_grad(x, -1.0, g),
        c: |x, c| {
            c[0] = x[0].powi(3) + x[1] * x[1] - 1.0;
            c[1] = x[0] * x[0] * x[3] - x[2];
            c[2] = x[3] * x[3] - x[1];
        },
        jac: |x, j| {
            j.add(0, 0, 3.0 * x[0] * x[0]);
            j.add(0, 1, 2.0 * x[1]);
            j.add(1, 0, 2.0 * x[0] * x[3]);
            j.add(1, 2, -1.0);
            j.add(1, 3, x[0] * x[0]);
            j.add(2, 1, -1.0);
            j.add(2, 3, 2.0 * x[3]);
        },
        hess: |x, s, l, h| {
            prod_hess(x, -s, h);
            h.add(0, 0, 6.0 * x[0] * l[0] + 2.0 * x[3] * l[1]);
            h.add(1, 1, 2.0 * l[0]);
            h.add(3, 0, 2.0 * x[0] * l[1]);
            h.add(3, 3, 2.0 * l[2]);
        },
        optima: vec![Exact(-0.25)],
        note: "three nonlinear equalities",
    }
}

pub fn hs042() -> Def {
    let (xl, xu) = free(4);
    Def {
        name: "hs042",
        x0: vec![1.0; 4],
        xl,
        xu,
        gl: vec![0.0, 0.0],
        gu: vec![0.0, 0.0],
        f: |x| (0..4).map(|i| (x[i] - (i + 1) as f64).powi(2)).sum(),
        grad: |x, g| {
            for i in 0..4 {
                g[i] = 2.0 * (x[i] - (i + 1) as f64);
            }
        },
        c: |x, c| {
            c[0] = x[0] - 2.0;
            c[1] = x[2] * x[2] + x[3] * x[3] - 2.0;
        },
        jac: |x, j| {
            j.add(0, 0, 1.0);
            j.add(1, 2, 2.0 * x[2]);
            j.add(1, 3, 2.0 * x[3]);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 1, 2.0 * s);
            h.add(2, 2, 2.0 * s + 2.0 * l[1]);
            h.add(3, 3, 2.0 * s + 2.0 * l[1]);
        },
        optima: vec![Exact(28.0 - 10.0 * 2f64.sqrt())],
        note: "linear and nonlinear equality",
    }
}

fn hs046_like_hess(x: &[f64], s: f64, l: &[f64], h: &mut Entries<'_>, first_term: bool) {
    // Objective (x1 − x2)² [+ (x1 − 1)²] + (x3 − 1)² + (x4 − 1)⁴ + (x5 − 1)⁶.
    h.add(0, 0, s * if first_term { 4.0 } else { 2.0 });
    h.add(1, 0, -2.0 * s);
    h.add(1, 1, 2.0 * s);
    h.add(2, 2, 2.0 * s);
    h.add(3, 3, s * 12.0 * (x[3] - 1.0).powi(2));
    h.add(4, 4, s * 30.0 * (x[4] - 1.0).powi(4));
    // c1 = x1² x4 + sin(x4 − x5) − const.
    let sn = (x[3] - x[4]).sin();
    h.add(0, 0, 2.0 * x[3] * l[0]);
    h.add(3, 0, 2.0 * x[0] * l[0]);
    h.add(3, 3, -sn * l[0]);
    h.add(4, 3, sn * l[0]);
    h.add(4, 4, -sn * l[0]);
    // c2 = x2 + x3⁴ x4² − const.
    h.add(2, 2, 12.0 * x[2] * x[2] * x[3] * x[3] * l[1]);
    h.add(3, 2, 8.0 * x[2].powi(3) * x[3] * l[1]);
    h.add(3, 3, 2.0 * x[2].powi(4) * l[1]);
}

fn hs046_like_jac(x: &[f64], j: &mut Entries<'_>) {
    let cs = (x[3] - x[4]).cos();
    j.add(0, 0, 2.0 * x[0] * x[3]);
    j.add(0, 3, x[0] * x[0] + cs);
    j.add(0, 4, -cs);
    j.add(1, 1, 1.0);
    j.add(1, 2, 4.0 * x[2].powi(3) * x[3] * x[3]);
    j.add(1, 3, 2.0 * x[2].powi(4) * x[3]);
}

pub fn hs046() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs046",
        x0: vec![0.5 * 2f64.sqrt(), 1.75, 0.5, 2.0, 2.0],
        xl,
        xu,
        gl: vec![0.0, 0.0],
        gu: vec![0.0, 0.0],
        f: |x| (x[0] - x[1]).powi(2) + (x[2] - 1.0).powi(2) + (x[3] - 1.0).powi(4) + (x[4] - 1.0).powi(6),
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - x[1]);
            g[1] = -2.0 * (x[0] - x[1]);
            g[2] = 2.0 * (x[2] - 1.0);
            g[3] = 4.0 * (x[3] - 1.0).powi(3);
            g[4] = 6.0 * (x[4] - 1.0).powi(5);
        },
        c: |x, c| {
            c[0] = x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 1.0;
            c[1] = x[1] + x[2].powi(4) * x[3] * x[3] - 2.0;
        },
        jac: hs046_like_jac,
        hess: |x, s, l, h| hs046_like_hess(x, s, l, h, false),
        optima: vec![Exact(0.0)],
        note: "two nonlinear equalities, degenerate (sixth-power) minimum",
    }
}

pub fn hs077() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs077",
        x0: vec![2.0; 5],
        xl,
        xu,
        gl: vec![0.0, 0.0],
        gu: vec![0.0, 0.0],
        f: |x| {
            (x[0] - 1.0).powi(2)
                + (x[0] - x[1]).powi(2)
                + (x[2] - 1.0).powi(2)
                + (x[3] - 1.0).powi(4)
                + (x[4] - 1.0).powi(6)
        },
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 1.0) + 2.0 * (x[0] - x[1]);
            g[1] = -2.0 * (x[0] - x[1]);
            g[2] = 2.0 * (x[2] - 1.0);
            g[3] = 4.0 * (x[3] - 1.0).powi(3);
            g[4] = 6.0 * (x[4] - 1.0).powi(5);
        },
        c: |x, c| {
            c[0] = x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 2.0 * 2f64.sqrt();
            c[1] = x[1] + x[2].powi(4) * x[3] * x[3] - 8.0 - 2f64.sqrt();
        },
        jac: hs046_like_jac,
        hess: |x, s, l, h| hs046_like_hess(x, s, l, h, true),
        optima: vec![Digits("0.24150513")],
        note: "two nonlinear equalities",
    }
}

fn hs047_like_jac(x: &[f64], j: &mut Entries<'_>) {
    j.add(0, 0, 1.0);
    j.add(0, 1, 2.0 * x[1]);
    j.add(0, 2, 3.0 * x[2] * x[2]);
    j.add(1, 1, 1.0);
    j.add(1, 2, -2.0 * x[2]);
    j.add(1, 3, 1.0);
    j.add(2, 0, x[4]);
    j.add(2, 4, x[0]);
}

fn hs047_like_con_hess(x: &[f64], l: &[f64], h: &mut Entries<'_>) {
    h.add(1, 1, 2.0 * l[0]);
    h.add(2, 2, 6.0 * x[2] * l[0] - 2.0 * l[1]);
    h.add(4, 0, l[2]);
}

pub fn hs047() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs047",
        x0: vec![2.0, 2f64.sqrt(), -1.0, 2.0 - 2f64.sqrt(), 0.5],
        xl,
        xu,
        gl: vec![3.0, 1.0, 1.0],
        gu: vec![3.0, 1.0, 1.0],
        f: |x| (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(3) + (x[2] - x[3]).powi(4) + (x[3] - x[4]).powi(4),
        grad: |x, g| {
            let (a, b, c, d) = (x[0] - x[1], x[1] - x[2], x[2] - x[3], x[3] - x[4]);
            g[0] = 2.0 * a;
            g[1] = -2.0 * a + 3.0 * b * b;
            g[2] = -3.0 * b * b + 4.0 * c.powi(3);
            g[3] = -4.0 * c.powi(3) + 4.0 * d.powi(3);
            g[4] = -4.0 * d.powi(3);
        },
        c: |x, c| {
            c[0] = x[0] + x[1] * x[1] + x[2].powi(3);
            c[1] = x[1] - x[2] * x[2] + x[3];
            c[2] = x[0] * x[4];
        },
        jac: hs047_like_jac,
        hess: |x, s, l, h| {
            let (b, c, d) = (x[1] - x[2], x[2] - x[3], x[3] - x[4]);
            h.add(0, 0, 2.0 * s);
            h.add(1, 0, -2.0 * s);
            h.add(1, 1, s * (2.0 + 6.0 * b));
            h.add(2, 1, -6.0 * s * b);
            h.add(2, 2, s * (6.0 * b + 12.0 * c * c));
            h.add(3, 2, -12.0 * s * c * c);
            h.add(3, 3, 12.0 * s * (c * c + d * d));
            h.add(4, 3, -12.0 * s * d * d);
            h.add(4, 4, 12.0 * s * d * d);
            hs047_like_con_hess(x, l, h);
        },
        optima: vec![Exact(0.0)],
        note: "three nonlinear equalities, cubic term in the objective",
    }
}

pub fn hs079() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs079",
        x0: vec![2.0; 5],
        xl,
        xu,
        gl: vec![2.0 + 3.0 * 2f64.sqrt(), -2.0 + 2.0 * 2f64.sqrt(), 2.0],
        gu: vec![2.0 + 3.0 * 2f64.sqrt(), -2.0 + 2.0 * 2f64.sqrt(), 2.0],
        f: |x| {
            (x[0] - 1.0).powi(2)
                + (x[0] - x[1]).powi(2)
                + (x[1] - x[2]).powi(2)
                + (x[2] - x[3]).powi(4)
                + (x[3] - x[4]).powi(4)
        },
        grad: |x, g| {
            let (a, b, c, d) = (x[0] - x[1], x[1] - x[2], x[2] - x[3], x[3] - x[4]);
            g[0] = 2.0 * (x[0] - 1.0) + 2.0 * a;
            g[1] = -2.0 * a + 2.0 * b;
            g[2] = -2.0 * b + 4.0 * c.powi(3);
            g[3] = -4.0 * c.powi(3) + 4.0 * d.powi(3);
            g[4] = -4.0 * d.powi(3);
        },
        c: |x, c| {
            c[0] = x[0] + x[1] * x[1] + x[2].powi(3);
            c[1] = x[1] - x[2] * x[2] + x[3];
            c[2] = x[0] * x[4];
        },
        jac: hs047_like_jac,
        hess: |x, s, l, h| {
            let (c, d) = (x[2] - x[3], x[3] - x[4]);
            h.add(0, 0, 4.0 * s);
            h.add(1, 0, -2.0 * s);
            h.add(1, 1, 4.0 * s);
            h.add(2, 1, -2.0 * s);
            h.add(2, 2, s * (2.0 + 12.0 * c * c));
            h.add(3, 2, -12.0 * s * c * c);
            h.add(3, 3, 12.0 * s * (c * c + d * d));
            h.add(4, 3, -12.0 * s * d * d);
            h.add(4, 4, 12.0 * s * d * d);
            hs047_like_con_hess(x, l, h);
        },
        optima: vec![Digits("0.0787768209")],
        note: "three nonlinear equalities",
    }
}

pub fn hs048() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs048",
        x0: vec![3.0, 5.0, -3.0, 2.0, -2.0],
        xl,
        xu,
        gl: vec![5.0, -3.0],
        gu: vec![5.0, -3.0],
        f: |x| (x[0] - 1.0).powi(2) + (x[1] - x[2]).powi(2) + (x[3] - x[4]).powi(2),
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 1.0);
            g[1] = 2.0 * (x[1] - x[2]);
            g[2] = -2.0 * (x[1] - x[2]);
            g[3] = 2.0 * (x[3] - x[4]);
            g[4] = -2.0 * (x[3] - x[4]);
        },
        c: |x, c| {
            c[0] = x.iter().sum();
            c[1] = x[2] - 2.0 * (x[3] + x[4]);
        },
        jac: |_, j| {
            for i in 0..5 {
                j.add(0, i, 1.0);
            }
            j.add(1, 2, 1.0);
            j.add(1, 3, -2.0);
            j.add(1, 4, -2.0);
        },
        hess: |_, s, _, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 1, 2.0 * s);
            h.add(2, 1, -2.0 * s);
            h.add(2, 2, 2.0 * s);
            h.add(3, 3, 2.0 * s);
            h.add(4, 3, -2.0 * s);
            h.add(4, 4, 2.0 * s);
        },
        optima: vec![Exact(0.0)],
        note: "linear equalities, convex quadratic",
    }
}

pub fn hs049() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs049",
        x0: vec![10.0, 7.0, 2.0, -3.0, 0.8],
        xl,
        xu,
        gl: vec![7.0, 6.0],
        gu: vec![7.0, 6.0],
        f: |x| (x[0] - x[1]).powi(2) + (x[2] - 1.0).powi(2) + (x[3] - 1.0).powi(4) + (x[4] - 1.0).powi(6),
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - x[1]);
            g[1] = -2.0 * (x[0] - x[1]);
            g[2] = 2.0 * (x[2] - 1.0);
            g[3] = 4.0 * (x[3] - 1.0).powi(3);
            g[4] = 6.0 * (x[4] - 1.0).powi(5);
        },
        c: |x, c| {
            c[0] = x[0] + x[1] + x[2] + 4.0 * x[3];
            c[1] = x[2] + 5.0 * x[4];
        },
        jac: |_, j| {
            j.add(0, 0, 1.0);
            j.add(0, 1, 1.0);
            j.add(0, 2, 1.0);
            j.add(0, 3, 4.0);
            j.add(1, 2, 1.0);
            j.add(1, 4, 5.0);
        },
        hess: |x, s, _, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 0, -2.0 * s);
            h.add(1, 1, 2.0 * s);
            h.add(2, 2, 2.0 * s);
            h.add(3, 3, 12.0 * s * (x[3] - 1.0).powi(2));
            h.add(4, 4, 30.0 * s * (x[4] - 1.0).powi(4));
        },
        optima: vec![Exact(0.0)],
        note: "linear equalities, degenerate (sixth-power) minimum",
    }
}

pub fn hs050() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs050",
        x0: vec![35.0, -31.0, 11.0, 5.0, -5.0],
        xl,
        xu,
        gl: vec![6.0; 3],
        gu: vec![6.0; 3],
        f: |x| (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(2) + (x[2] - x[3]).powi(4) + (x[3] - x[4]).powi(2),
        grad: |x, g| {
            let (a, b, c, d) = (x[0] - x[1], x[1] - x[2], x[2] - x[3], x[3] - x[4]);
            g[0] = 2.0 * a;
            g[1] = -2.0 * a + 2.0 * b;
            g[2] = -2.0 * b + 4.0 * c.powi(3);
            g[3] = -4.0 * c.powi(3) + 2.0 * d;
            g[4] = -2.0 * d;
        },
        c: |x, c| {
            for i in 0..3 {
                c[i] = x[i] + 2.0 * x[i + 1] + 3.0 * x[i + 2];
            }
        },
        jac: |_, j| {
            for i in 0..3 {
                j.add(i, i, 1.0);
                j.add(i, i + 1, 2.0);
                j.add(i, i + 2, 3.0);
            }
        },
        hess: |x, s, _, h| {
            let c2 = 12.0 * (x[2] - x[3]).powi(2);
            h.add(0, 0, 2.0 * s);
            h.add(1, 0, -2.0 * s);
            h.add(1, 1, 4.0 * s);
            h.add(2, 1, -2.0 * s);
            h.add(2, 2, s * (2.0 + c2));
            h.add(3, 2, -s * c2);
            h.add(3, 3, s * (c2 + 2.0));
            h.add(4, 3, -2.0 * s);
            h.add(4, 4, 2.0 * s);
        },
        optima: vec![Exact(0.0)],
        note: "linear equalities, far start point",
    }
}

fn hs051_f(x: &[f64]) -> f64 {
    (x[0] - x[1]).powi(2) + (x[1] + x[2] - 2.0).powi(2) + (x[3] - 1.0).powi(2) + (x[4] - 1.0).powi(2)
}

fn hs051_grad(x: &[f64], g: &mut [f64]) {
    let (a, b) = (x[0] - x[1], x[1] + x[2] - 2.0);
    g[0] = 2.0 * a;
    g[1] = -2.0 * a + 2.0 * b;
    g[2] = 2.0 * b;
    g[3] = 2.0 * (x[3] - 1.0);
    g[4] = 2.0 * (x[4] - 1.0);
}

fn hs051_hess(s: f64, h: &mut Entries<'_>) {
    h.add(0, 0, 2.0 * s);
    h.add(1, 0, -2.0 * s);
    h.add(1, 1, 4.0 * s);
    h.add(2, 1, 2.0 * s);
    h.add(2, 2, 2.0 * s);
    h.add(3, 3, 2.0 * s);
    h.add(4, 4, 2.0 * s);
}

/// Constraints of hs051–hs053: `x1 + 3x2`, `x3 + x4 − 2x5`, `x2 − x5`.
fn hs051_c(x: &[f64], c: &mut [f64]) {
    c[0] = x[0] + 3.0 * x[1];
    c[1] = x[2] + x[3] - 2.0 * x[4];
    c[2] = x[1] - x[4];
}

fn hs051_jac(_: &[f64], j: &mut Entries<'_>) {
    j.add(0, 0, 1.0);
    j.add(0, 1, 3.0);
    j.add(1, 2, 1.0);
    j.add(1, 3, 1.0);
    j.add(1, 4, -2.0);
    j.add(2, 1, 1.0);
    j.add(2, 4, -1.0);
}

pub fn hs051() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs051",
        x0: vec![2.5, 0.5, 2.0, -1.0, 0.5],
        xl,
        xu,
        gl: vec![4.0, 0.0, 0.0],
        gu: vec![4.0, 0.0, 0.0],
        f: hs051_f,
        grad: hs051_grad,
        c: hs051_c,
        jac: hs051_jac,
        hess: |_, s, _, h| hs051_hess(s, h),
        optima: vec![Exact(0.0)],
        note: "linear equalities, convex quadratic",
    }
}

pub fn hs052() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs052",
        x0: vec![2.0; 5],
        xl,
        xu,
        gl: vec![0.0; 3],
        gu: vec![0.0; 3],
        f: |x| {
            (4.0 * x[0] - x[1]).powi(2)
                + (x[1] + x[2] - 2.0).powi(2)
                + (x[3] - 1.0).powi(2)
                + (x[4] - 1.0).powi(2)
        },
        grad: |x, g| {
            let (a, b) = (4.0 * x[0] - x[1], x[1] + x[2] - 2.0);
            g[0] = 8.0 * a;
            g[1] = -2.0 * a + 2.0 * b;
            g[2] = 2.0 * b;
            g[3] = 2.0 * (x[3] - 1.0);
            g[4] = 2.0 * (x[4] - 1.0);
        },
        c: hs051_c,
        jac: hs051_jac,
        hess: |_, s, _, h| {
            h.add(0, 0, 32.0 * s);
            h.add(1, 0, -8.0 * s);
            h.add(1, 1, 4.0 * s);
            h.add(2, 1, 2.0 * s);
            h.add(2, 2, 2.0 * s);
            h.add(3, 3, 2.0 * s);
            h.add(4, 4, 2.0 * s);
        },
        optima: vec![Exact(1859.0 / 349.0)],
        note: "linear equalities, convex quadratic",
    }
}

pub fn hs056() -> Def {
    let (xl, xu) = free(7);
    let a = (1.0f64 / 4.2).sqrt().asin();
    let b = (5.0f64 / 7.2).sqrt().asin();
    Def {
        name: "hs056",
        x0: vec![1.0, 1.0, 1.0, a, a, a, b],
        xl,
        xu,
        gl: vec![0.0; 4],
        gu: vec![0.0; 4],
        f: |x| -x[0] * x[1] * x[2],
        grad: |x, g| {
            g[0] = -x[1] * x[2];
            g[1] = -x[0] * x[2];
            g[2] = -x[0] * x[1];
        },
        c: |x, c| {
            for i in 0..3 {
                c[i] = x[i] - 4.2 * x[i + 3].sin().powi(2);
            }
            c[3] = x[0] + 2.0 * x[1] + 2.0 * x[2] - 7.2 * x[6].sin().powi(2);
        },
        jac: |x, j| {
            for i in 0..3 {
                j.add(i, i, 1.0);
                j.add(i, i + 3, -4.2 * (2.0 * x[i + 3]).sin());
            }
            j.add(3, 0, 1.0);
            j.add(3, 1, 2.0);
            j.add(3, 2, 2.0);
            j.add(3, 6, -7.2 * (2.0 * x[6]).sin());
        },
        hess: |x, s, l, h| {
            h.add(1, 0, -s * x[2]);
            h.add(2, 0, -s * x[1]);
            h.add(2, 1, -s * x[0]);
            for i in 0..3 {
                h.add(i + 3, i + 3, -8.4 * (2.0 * x[i + 3]).cos() * l[i]);
            }
            h.add(6, 6, -14.4 * (2.0 * x[6]).cos() * l[3]);
        },
        optima: vec![Exact(-3.456)],
        note: "four trigonometric equalities",
    }
}

pub fn hs060() -> Def {
    Def {
        name: "hs060",
        x0: vec![2.0; 3],
        xl: vec![-10.0; 3],
        xu: vec![10.0; 3],
        gl: vec![4.0 + 3.0 * 2f64.sqrt()],
        gu: vec![4.0 + 3.0 * 2f64.sqrt()],
        f: |x| (x[0] - 1.0).powi(2) + (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(4),
        grad: |x, g| {
            let b3 = 4.0 * (x[1] - x[2]).powi(3);
            g[0] = 2.0 * (x[0] - 1.0) + 2.0 * (x[0] - x[1]);
            g[1] = -2.0 * (x[0] - x[1]) + b3;
            g[2] = -b3;
        },
        c: |x, c| c[0] = x[0] * (1.0 + x[1] * x[1]) + x[2].powi(4),
        jac: |x, j| {
            j.add(0, 0, 1.0 + x[1] * x[1]);
            j.add(0, 1, 2.0 * x[0] * x[1]);
            j.add(0, 2, 4.0 * x[2].powi(3));
        },
        hess: |x, s, l, h| {
            let b2 = 12.0 * (x[1] - x[2]).powi(2);
            h.add(0, 0, 4.0 * s);
            h.add(1, 0, -2.0 * s + 2.0 * x[1] * l[0]);
            h.add(1, 1, s * (2.0 + b2) + 2.0 * x[0] * l[0]);
            h.add(2, 1, -s * b2);
            h.add(2, 2, s * b2 + 12.0 * x[2] * x[2] * l[0]);
        },
        optima: vec![Digits("0.0325682003")],
        note: "one nonlinear equality with bounds",
    }
}

pub fn hs078() -> Def {
    let (xl, xu) = free(5);
    Def {
        name: "hs078",
        x0: vec![-2.0, 1.5, 2.0, -1.0, -1.0],
        xl,
        xu,
        gl: vec![10.0, 0.0, -1.0],
        gu: vec![10.0, 0.0, -1.0],
        f: |x| x.iter().product(),
        grad: |x, g| prod_grad(x, 1.0, g),
        c: hs078_c,
        jac: hs078_jac,
        hess: |x, s, l, h| {
            prod_hess(x, s, h);
            hs078_con_hess(x, l, h);
        },
        optima: vec![Digits("-2.91970041")],
        note: "three nonlinear equalities",
    }
}

fn hs078_c(x: &[f64], c: &mut [f64]) {
    c[0] = x.iter().map(|v| v * v).sum();
    c[1] = x[1] * x[2] - 5.0 * x[3] * x[4];
    c[2] = x[0].powi(3) + x[1].powi(3);
}

fn hs078_jac(x: &[f64], j: &mut Entries<'_>) {
    for i in 0..5 {
        j.add(0, i, 2.0 * x[i]);
    }
    j.add(1, 1, x[2]);
    j.add(1, 2, x[1]);
    j.add(1, 3, -5.0 * x[4]);
    j.add(1, 4, -5.0 * x[3]);
    j.add(2, 0, 3.0 * x[0] * x[0]);
    j.add(2, 1, 3.0 * x[1] * x[1]);
}

fn hs078_con_hess(x: &[f64], l: &[f64], h: &mut Entries<'_>) {
    for i in 0..5 {
        h.add(i, i, 2.0 * l[0]);
    }
    h.add(2, 1, l[1]);
    h.add(4, 3, -5.0 * l[1]);
    h.add(0, 0, 6.0 * x[0] * l[2]);
    h.add(1, 1, 6.0 * x[1] * l[2]);
}

// ---------------------------------------------------------------------------------------------
// Equalities with bounds.

pub fn hs041() -> Def {
    Def {
        name: "hs041",
        x0: vec![2.0; 4],
        xl: vec![0.0; 4],
        xu: vec![1.0, 1.0, 1.0, 2.0],
        gl: vec![0.0],
        gu: vec![0.0],
        f: |x| 2.0 - x[0] * x[1] * x[2],
        grad: |x, g| {
            g[0] = -x[1] * x[2];
            g[1] = -x[0] * x[2];
            g[2] = -x[0] * x[1];
        },
        c: |x, c| c[0] = x[0] + 2.0 * x[1] + 2.0 * x[2] - x[3],
        jac: |_, j| {
            j.add(0, 0, 1.0);
            j.add(0, 1, 2.0);
            j.add(0, 2, 2.0);
            j.add(0, 3, -1.0);
        },
        hess: |x, s, _, h| {
            h.add(1, 0, -s * x[2]);
            h.add(2, 0, -s * x[1]);
            h.add(2, 1, -s * x[0]);
        },
        optima: vec![Exact(52.0 / 27.0)],
        note: "linear equality with bounds; start outside the bounds",
    }
}

pub fn hs053() -> Def {
    Def {
        name: "hs053",
        x0: vec![2.0; 5],
        xl: vec![-10.0; 5],
        xu: vec![10.0; 5],
        gl: vec![0.0; 3],
        gu: vec![0.0; 3],
        f: hs051_f,
        grad: hs051_grad,
        c: hs051_c,
        jac: hs051_jac,
        hess: |_, s, _, h| hs051_hess(s, h),
        optima: vec![Exact(176.0 / 43.0)],
        note: "linear equalities with bounds",
    }
}

pub fn hs063() -> Def {
    Def {
        name: "hs063",
        x0: vec![2.0; 3],
        xl: vec![0.0; 3],
        xu: vec![INF; 3],
        gl: vec![56.0, 25.0],
        gu: vec![56.0, 25.0],
        f: |x| 1000.0 - x[0] * x[0] - 2.0 * x[1] * x[1] - x[2] * x[2] - x[0] * x[1] - x[0] * x[2],
        grad: |x, g| {
            g[0] = -2.0 * x[0] - x[1] - x[2];
            g[1] = -4.0 * x[1] - x[0];
            g[2] = -2.0 * x[2] - x[0];
        },
        c: |x, c| {
            c[0] = 8.0 * x[0] + 14.0 * x[1] + 7.0 * x[2];
            c[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
        },
        jac: |x, j| {
            j.add(0, 0, 8.0);
            j.add(0, 1, 14.0);
            j.add(0, 2, 7.0);
            for i in 0..3 {
                j.add(1, i, 2.0 * x[i]);
            }
        },
        hess: |_, s, l, h| {
            h.add(0, 0, -2.0 * s + 2.0 * l[1]);
            h.add(1, 0, -s);
            h.add(1, 1, -4.0 * s + 2.0 * l[1]);
            h.add(2, 0, -s);
            h.add(2, 2, -2.0 * s + 2.0 * l[1]);
        },
        optima: vec![Digits("961.715172")],
        note: "linear and nonlinear equality, concave objective",
    }
}

pub fn hs080() -> Def {
    Def {
        name: "hs080",
        x0: vec![-2.0, 2.0, 2.0, -1.0, -1.0],
        xl: vec![-2.3, -2.3, -3.2, -3.2, -3.2],
        xu: vec![2.3, 2.3, 3.2, 3.2, 3.2],
        gl: vec![10.0, 0.0, -1.0],
        gu: vec![10.0, 0.0, -1.0],
        f: |x| x.iter().product::<f64>().exp(),
        grad: |x, g| prod_grad(x, x.iter().product::<f64>().exp(), g),
        c: hs078_c,
        jac: hs078_jac,
        hess: |x, s, l, h| {
            hs080_exp_hess(x, s, h);
            hs078_con_hess(x, l, h);
        },
        optima: vec![Digits("0.0539498478")],
        note: "three nonlinear equalities with bounds, exponential objective",
    }
}

/// `s · ∇² exp(Π x)`, dense lower triangle.
fn hs080_exp_hess(x: &[f64], s: f64, h: &mut Entries<'_>) {
    let e = x.iter().product::<f64>().exp();
    for i in 0..5 {
        let pi = prod_except(x, &[i]);
        for j in 0..i {
            let pj = prod_except(x, &[j]);
            h.add(i, j, s * e * (pi * pj + prod_except(x, &[i, j])));
        }
        h.add(i, i, s * e * pi * pi);
    }
}

pub fn hs081() -> Def {
    Def {
        name: "hs081",
        x0: vec![-2.0, 2.0, 2.0, -1.0, -1.0],
        xl: vec![-2.3, -2.3, -3.2, -3.2, -3.2],
        xu: vec![2.3, 2.3, 3.2, 3.2, 3.2],
        gl: vec![10.0, 0.0, -1.0],
        gu: vec![10.0, 0.0, -1.0],
        f: |x| x.iter().product::<f64>().exp() - 0.5 * (x[0].powi(3) + x[1].powi(3) + 1.0).powi(2),
        grad: |x, g| {
            prod_grad(x, x.iter().product::<f64>().exp(), g);
            let r = x[0].powi(3) + x[1].powi(3) + 1.0;
            g[0] -= r * 3.0 * x[0] * x[0];
            g[1] -= r * 3.0 * x[1] * x[1];
        },
        c: hs078_c,
        jac: hs078_jac,
        hess: |x, s, l, h| {
            hs080_exp_hess(x, s, h);
            let r = x[0].powi(3) + x[1].powi(3) + 1.0;
            h.add(0, 0, -s * (9.0 * x[0].powi(4) + 6.0 * x[0] * r));
            h.add(1, 0, -s * 9.0 * x[0] * x[0] * x[1] * x[1]);
            h.add(1, 1, -s * (9.0 * x[1].powi(4) + 6.0 * x[1] * r));
            hs078_con_hess(x, l, h);
        },
        optima: vec![Digits("0.0539498478")],
        note: "three nonlinear equalities with bounds",
    }
}

// ---------------------------------------------------------------------------------------------
// Inequality constraints.

pub fn hs010() -> Def {
    let (xl, xu) = free(2);
    Def {
        name: "hs010",
        x0: vec![-10.0, 10.0],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| x[0] - x[1],
        grad: |_, g| {
            g[0] = 1.0;
            g[1] = -1.0;
        },
        c: |x, c| c[0] = -3.0 * x[0] * x[0] + 2.0 * x[0] * x[1] - x[1] * x[1] + 1.0,
        jac: |x, j| {
            j.add(0, 0, -6.0 * x[0] + 2.0 * x[1]);
            j.add(0, 1, 2.0 * x[0] - 2.0 * x[1]);
        },
        hess: |_, _, l, h| {
            h.add(0, 0, -6.0 * l[0]);
            h.add(1, 0, 2.0 * l[0]);
            h.add(1, 1, -2.0 * l[0]);
        },
        optima: vec![Exact(-1.0)],
        note: "one nonlinear inequality, linear objective",
    }
}

pub fn hs011() -> Def {
    let (xl, xu) = free(2);
    Def {
        name: "hs011",
        x0: vec![4.9, 0.1],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| (x[0] - 5.0).powi(2) + x[1] * x[1] - 25.0,
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 5.0);
            g[1] = 2.0 * x[1];
        },
        c: |x, c| c[0] = -x[0] * x[0] + x[1],
        jac: |x, j| {
            j.add(0, 0, -2.0 * x[0]);
            j.add(0, 1, 1.0);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 2.0 * s - 2.0 * l[0]);
            h.add(1, 1, 2.0 * s);
        },
        optima: vec![Digits("-8.498464223")],
        note: "one nonlinear inequality; start infeasible",
    }
}

pub fn hs012() -> Def {
    let (xl, xu) = free(2);
    Def {
        name: "hs012",
        x0: vec![0.0, 0.0],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| 0.5 * x[0] * x[0] + x[1] * x[1] - x[0] * x[1] - 7.0 * x[0] - 7.0 * x[1],
        grad: |x, g| {
            g[0] = x[0] - x[1] - 7.0;
            g[1] = 2.0 * x[1] - x[0] - 7.0;
        },
        c: |x, c| c[0] = 25.0 - 4.0 * x[0] * x[0] - x[1] * x[1],
        jac: |x, j| {
            j.add(0, 0, -8.0 * x[0]);
            j.add(0, 1, -2.0 * x[1]);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, s - 8.0 * l[0]);
            h.add(1, 0, -s);
            h.add(1, 1, 2.0 * s - 2.0 * l[0]);
        },
        optima: vec![Exact(-30.0)],
        note: "one nonlinear inequality",
    }
}

pub fn hs029() -> Def {
    let (xl, xu) = free(3);
    Def {
        name: "hs029",
        x0: vec![1.0; 3],
        xl,
        xu,
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| -x[0] * x[1] * x[2],
        grad: |x, g| {
            g[0] = -x[1] * x[2];
            g[1] = -x[0] * x[2];
            g[2] = -x[0] * x[1];
        },
        c: |x, c| c[0] = -x[0] * x[0] - 2.0 * x[1] * x[1] - 4.0 * x[2] * x[2] + 48.0,
        jac: |x, j| {
            j.add(0, 0, -2.0 * x[0]);
            j.add(0, 1, -4.0 * x[1]);
            j.add(0, 2, -8.0 * x[2]);
        },
        hess: |x, s, l, h| {
            h.add(0, 0, -2.0 * l[0]);
            h.add(1, 0, -s * x[2]);
            h.add(1, 1, -4.0 * l[0]);
            h.add(2, 0, -s * x[1]);
            h.add(2, 1, -s * x[0]);
            h.add(2, 2, -8.0 * l[0]);
        },
        optima: vec![Exact(-16.0 * 2f64.sqrt())],
        note: "one nonlinear inequality, several global minima",
    }
}

pub fn hs043() -> Def {
    let (xl, xu) = free(4);
    Def {
        name: "hs043",
        x0: vec![0.0; 4],
        xl,
        xu,
        gl: vec![0.0; 3],
        gu: vec![INF; 3],
        f: |x| {
            x[0] * x[0] + x[1] * x[1] + 2.0 * x[2] * x[2] + x[3] * x[3]
                - 5.0 * x[0]
                - 5.0 * x[1]
                - 21.0 * x[2]
                + 7.0 * x[3]
        },
        grad: |x, g| {
            g[0] = 2.0 * x[0] - 5.0;
            g[1] = 2.0 * x[1] - 5.0;
            g[2] = 4.0 * x[2] - 21.0;
            g[3] = 2.0 * x[3] + 7.0;
        },
        c: |x, c| {
            let sq = |i: usize| x[i] * x[i];
            c[0] = 8.0 - sq(0) - sq(1) - sq(2) - sq(3) - x[0] + x[1] - x[2] + x[3];
            c[1] = 10.0 - sq(0) - 2.0 * sq(1) - sq(2) - 2.0 * sq(3) + x[0] + x[3];
            c[2] = 5.0 - 2.0 * sq(0) - sq(1) - sq(2) - 2.0 * x[0] + x[1] + x[3];
        },
        jac: |x, j| {
            j.add(0, 0, -2.0 * x[0] - 1.0);
            j.add(0, 1, -2.0 * x[1] + 1.0);
            j.add(0, 2, -2.0 * x[2] - 1.0);
            j.add(0, 3, -2.0 * x[3] + 1.0);
            j.add(1, 0, -2.0 * x[0] + 1.0);
            j.add(1, 1, -4.0 * x[1]);
            j.add(1, 2, -2.0 * x[2]);
            j.add(1, 3, -4.0 * x[3] + 1.0);
            j.add(2, 0, -4.0 * x[0] - 2.0);
            j.add(2, 1, -2.0 * x[1] + 1.0);
            j.add(2, 2, -2.0 * x[2]);
            j.add(2, 3, 1.0);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 2.0 * s - 2.0 * l[0] - 2.0 * l[1] - 4.0 * l[2]);
            h.add(1, 1, 2.0 * s - 2.0 * l[0] - 4.0 * l[1] - 2.0 * l[2]);
            h.add(2, 2, 4.0 * s - 2.0 * l[0] - 2.0 * l[1] - 2.0 * l[2]);
            h.add(3, 3, 2.0 * s - 2.0 * l[0] - 4.0 * l[1]);
        },
        optima: vec![Exact(-44.0)],
        note: "three convex quadratic inequalities (Rosen–Suzuki)",
    }
}

pub fn hs065() -> Def {
    Def {
        name: "hs065",
        x0: vec![-5.0, 5.0, 0.0],
        xl: vec![-4.5, -4.5, -5.0],
        xu: vec![4.5, 4.5, 5.0],
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| (x[0] - x[1]).powi(2) + (x[0] + x[1] - 10.0).powi(2) / 9.0 + (x[2] - 5.0).powi(2),
        grad: |x, g| {
            let (a, b) = (x[0] - x[1], (x[0] + x[1] - 10.0) / 9.0);
            g[0] = 2.0 * a + 2.0 * b;
            g[1] = -2.0 * a + 2.0 * b;
            g[2] = 2.0 * (x[2] - 5.0);
        },
        c: |x, c| c[0] = 48.0 - x[0] * x[0] - x[1] * x[1] - x[2] * x[2],
        jac: |x, j| {
            for i in 0..3 {
                j.add(0, i, -2.0 * x[i]);
            }
        },
        hess: |_, s, l, h| {
            h.add(0, 0, s * (2.0 + 2.0 / 9.0) - 2.0 * l[0]);
            h.add(1, 0, s * (-2.0 + 2.0 / 9.0));
            h.add(1, 1, s * (2.0 + 2.0 / 9.0) - 2.0 * l[0]);
            h.add(2, 2, 2.0 * s - 2.0 * l[0]);
        },
        optima: vec![Digits("0.9535288567")],
        note: "one nonlinear inequality with bounds; start outside the bounds",
    }
}

pub fn hs100() -> Def {
    let (xl, xu) = free(7);
    Def {
        name: "hs100",
        x0: vec![1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0],
        xl,
        xu,
        gl: vec![0.0; 4],
        gu: vec![INF; 4],
        f: |x| {
            (x[0] - 10.0).powi(2)
                + 5.0 * (x[1] - 12.0).powi(2)
                + x[2].powi(4)
                + 3.0 * (x[3] - 11.0).powi(2)
                + 10.0 * x[4].powi(6)
                + 7.0 * x[5] * x[5]
                + x[6].powi(4)
                - 4.0 * x[5] * x[6]
                - 10.0 * x[5]
                - 8.0 * x[6]
        },
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 10.0);
            g[1] = 10.0 * (x[1] - 12.0);
            g[2] = 4.0 * x[2].powi(3);
            g[3] = 6.0 * (x[3] - 11.0);
            g[4] = 60.0 * x[4].powi(5);
            g[5] = 14.0 * x[5] - 4.0 * x[6] - 10.0;
            g[6] = 4.0 * x[6].powi(3) - 4.0 * x[5] - 8.0;
        },
        c: |x, c| {
            c[0] = 127.0 - 2.0 * x[0] * x[0] - 3.0 * x[1].powi(4) - x[2] - 4.0 * x[3] * x[3] - 5.0 * x[4];
            c[1] = 282.0 - 7.0 * x[0] - 3.0 * x[1] - 10.0 * x[2] * x[2] - x[3] + x[4];
            c[2] = 196.0 - 23.0 * x[0] - x[1] * x[1] - 6.0 * x[5] * x[5] + 8.0 * x[6];
            c[3] = -4.0 * x[0] * x[0] - x[1] * x[1] + 3.0 * x[0] * x[1] - 2.0 * x[2] * x[2] - 5.0 * x[5]
                + 11.0 * x[6];
        },
        jac: |x, j| {
            j.add(0, 0, -4.0 * x[0]);
            j.add(0, 1, -12.0 * x[1].powi(3));
            j.add(0, 2, -1.0);
            j.add(0, 3, -8.0 * x[3]);
            j.add(0, 4, -5.0);
            j.add(1, 0, -7.0);
            j.add(1, 1, -3.0);
            j.add(1, 2, -20.0 * x[2]);
            j.add(1, 3, -1.0);
            j.add(1, 4, 1.0);
            j.add(2, 0, -23.0);
            j.add(2, 1, -2.0 * x[1]);
            j.add(2, 5, -12.0 * x[5]);
            j.add(2, 6, 8.0);
            j.add(3, 0, -8.0 * x[0] + 3.0 * x[1]);
            j.add(3, 1, -2.0 * x[1] + 3.0 * x[0]);
            j.add(3, 2, -4.0 * x[2]);
            j.add(3, 5, -5.0);
            j.add(3, 6, 11.0);
        },
        hess: |x, s, l, h| {
            h.add(0, 0, 2.0 * s - 4.0 * l[0] - 8.0 * l[3]);
            h.add(1, 0, 3.0 * l[3]);
            h.add(
                1,
                1,
                10.0 * s - 36.0 * x[1] * x[1] * l[0] - 2.0 * l[2] - 2.0 * l[3],
            );
            h.add(2, 2, 12.0 * s * x[2] * x[2] - 20.0 * l[1] - 4.0 * l[3]);
            h.add(3, 3, 6.0 * s - 8.0 * l[0]);
            h.add(4, 4, 300.0 * s * x[4].powi(4));
            h.add(5, 5, 14.0 * s - 12.0 * l[2]);
            h.add(6, 5, -4.0 * s);
            h.add(6, 6, 12.0 * s * x[6] * x[6]);
        },
        optima: vec![Digits("680.6300573")],
        note: "four nonlinear inequalities, high-degree polynomials",
    }
}

pub fn hs108() -> Def {
    let mut xl = vec![-INF; 9];
    xl[8] = 0.0;
    Def {
        name: "hs108",
        x0: vec![1.0; 9],
        xl,
        xu: vec![INF; 9],
        gl: vec![0.0; 13],
        gu: vec![INF; 13],
        f: |x| -0.5 * (x[0] * x[3] - x[1] * x[2] + x[2] * x[8] - x[4] * x[8] + x[4] * x[7] - x[5] * x[6]),
        grad: |x, g| {
            g[0] = -0.5 * x[3];
            g[1] = 0.5 * x[2];
            g[2] = -0.5 * (-x[1] + x[8]);
            g[3] = -0.5 * x[0];
            g[4] = -0.5 * (x[7] - x[8]);
            g[5] = 0.5 * x[6];
            g[6] = 0.5 * x[5];
            g[7] = -0.5 * x[4];
            g[8] = -0.5 * (x[2] - x[4]);
        },
        c: |x, c| {
            let sq = |v: f64| v * v;
            c[0] = 1.0 - sq(x[2]) - sq(x[3]);
            c[1] = 1.0 - sq(x[8]);
            c[2] = 1.0 - sq(x[4]) - sq(x[5]);
            c[3] = 1.0 - sq(x[0]) - sq(x[1] - x[8]);
            c[4] = 1.0 - sq(x[0] - x[4]) - sq(x[1] - x[5]);
            c[5] = 1.0 - sq(x[0] - x[6]) - sq(x[1] - x[7]);
            c[6] = 1.0 - sq(x[2] - x[4]) - sq(x[3] - x[5]);
            c[7] = 1.0 - sq(x[2] - x[6]) - sq(x[3] - x[7]);
            c[8] = 1.0 - sq(x[6]) - sq(x[7] - x[8]);
            c[9] = x[0] * x[3] - x[1] * x[2];
            c[10] = x[2] * x[8];
            c[11] = -x[4] * x[8];
            c[12] = x[4] * x[7] - x[5] * x[6];
        },
        jac: |x, j| {
            j.add(0, 2, -2.0 * x[2]);
            j.add(0, 3, -2.0 * x[3]);
            j.add(1, 8, -2.0 * x[8]);
            j.add(2, 4, -2.0 * x[4]);
            j.add(2, 5, -2.0 * x[5]);
            j.add(3, 0, -2.0 * x[0]);
            neg_sq_diff_jac(x, 3, 1, 8, j);
            neg_sq_diff_jac(x, 4, 0, 4, j);
            neg_sq_diff_jac(x, 4, 1, 5, j);
            neg_sq_diff_jac(x, 5, 0, 6, j);
            neg_sq_diff_jac(x, 5, 1, 7, j);
            neg_sq_diff_jac(x, 6, 2, 4, j);
            neg_sq_diff_jac(x, 6, 3, 5, j);
            neg_sq_diff_jac(x, 7, 2, 6, j);
            neg_sq_diff_jac(x, 7, 3, 7, j);
            j.add(8, 6, -2.0 * x[6]);
            neg_sq_diff_jac(x, 8, 7, 8, j);
            j.add(9, 0, x[3]);
            j.add(9, 3, x[0]);
            j.add(9, 1, -x[2]);
            j.add(9, 2, -x[1]);
            j.add(10, 2, x[8]);
            j.add(10, 8, x[2]);
            j.add(11, 4, -x[8]);
            j.add(11, 8, -x[4]);
            j.add(12, 4, x[7]);
            j.add(12, 7, x[4]);
            j.add(12, 5, -x[6]);
            j.add(12, 6, -x[5]);
        },
        hess: |_, s, l, h| {
            h.add(3, 0, -0.5 * s);
            h.add(2, 1, 0.5 * s);
            h.add(8, 2, -0.5 * s);
            h.add(8, 4, 0.5 * s);
            h.add(7, 4, -0.5 * s);
            h.add(6, 5, 0.5 * s);
            h.add(2, 2, -2.0 * l[0]);
            h.add(3, 3, -2.0 * l[0]);
            h.add(8, 8, -2.0 * l[1]);
            h.add(4, 4, -2.0 * l[2]);
            h.add(5, 5, -2.0 * l[2]);
            h.add(0, 0, -2.0 * l[3]);
            neg_sq_diff_hess(l[3], 1, 8, h);
            neg_sq_diff_hess(l[4], 0, 4, h);
            neg_sq_diff_hess(l[4], 1, 5, h);
            neg_sq_diff_hess(l[5], 0, 6, h);
            neg_sq_diff_hess(l[5], 1, 7, h);
            neg_sq_diff_hess(l[6], 2, 4, h);
            neg_sq_diff_hess(l[6], 3, 5, h);
            neg_sq_diff_hess(l[7], 2, 6, h);
            neg_sq_diff_hess(l[7], 3, 7, h);
            h.add(6, 6, -2.0 * l[8]);
            neg_sq_diff_hess(l[8], 7, 8, h);
            h.add(3, 0, l[9]);
            h.add(2, 1, -l[9]);
            h.add(8, 2, l[10]);
            h.add(8, 4, -l[11]);
            h.add(7, 4, l[12]);
            h.add(6, 5, -l[12]);
        },
        optima: vec![Digits("-0.8660254038")],
        note: "thirteen nonlinear inequalities (largest hexagon), several equivalent solutions",
    }
}

pub fn hs113() -> Def {
    let (xl, xu) = free(10);
    Def {
        name: "hs113",
        x0: vec![2.0, 3.0, 5.0, 5.0, 1.0, 2.0, 7.0, 3.0, 6.0, 10.0],
        xl,
        xu,
        gl: vec![0.0; 8],
        gu: vec![INF; 8],
        f: |x| {
            x[0] * x[0] + x[1] * x[1] + x[0] * x[1] - 14.0 * x[0] - 16.0 * x[1]
                + (x[2] - 10.0).powi(2)
                + 4.0 * (x[3] - 5.0).powi(2)
                + (x[4] - 3.0).powi(2)
                + 2.0 * (x[5] - 1.0).powi(2)
                + 5.0 * x[6] * x[6]
                + 7.0 * (x[7] - 11.0).powi(2)
                + 2.0 * (x[8] - 10.0).powi(2)
                + (x[9] - 7.0).powi(2)
                + 45.0
        },
        grad: |x, g| {
            g[0] = 2.0 * x[0] + x[1] - 14.0;
            g[1] = 2.0 * x[1] + x[0] - 16.0;
            g[2] = 2.0 * (x[2] - 10.0);
            g[3] = 8.0 * (x[3] - 5.0);
            g[4] = 2.0 * (x[4] - 3.0);
            g[5] = 4.0 * (x[5] - 1.0);
            g[6] = 10.0 * x[6];
            g[7] = 14.0 * (x[7] - 11.0);
            g[8] = 4.0 * (x[8] - 10.0);
            g[9] = 2.0 * (x[9] - 7.0);
        },
        c: |x, c| {
            c[0] = 105.0 - 4.0 * x[0] - 5.0 * x[1] + 3.0 * x[6] - 9.0 * x[7];
            c[1] = -10.0 * x[0] + 8.0 * x[1] + 17.0 * x[6] - 2.0 * x[7];
            c[2] = 8.0 * x[0] - 2.0 * x[1] - 5.0 * x[8] + 2.0 * x[9] + 12.0;
            c[3] = -3.0 * (x[0] - 2.0).powi(2) - 4.0 * (x[1] - 3.0).powi(2) - 2.0 * x[2] * x[2]
                + 7.0 * x[3]
                + 120.0;
            c[4] = -5.0 * x[0] * x[0] - 8.0 * x[1] - (x[2] - 6.0).powi(2) + 2.0 * x[3] + 40.0;
            c[5] = -0.5 * (x[0] - 8.0).powi(2) - 2.0 * (x[1] - 4.0).powi(2) - 3.0 * x[4] * x[4] + x[5] + 30.0;
            c[6] = -x[0] * x[0] - 2.0 * (x[1] - 2.0).powi(2) + 2.0 * x[0] * x[1] - 14.0 * x[4] + 6.0 * x[5];
            c[7] = 3.0 * x[0] - 6.0 * x[1] - 12.0 * (x[8] - 8.0).powi(2) + 7.0 * x[9];
        },
        jac: |x, j| {
            j.add(0, 0, -4.0);
            j.add(0, 1, -5.0);
            j.add(0, 6, 3.0);
            j.add(0, 7, -9.0);
            j.add(1, 0, -10.0);
            j.add(1, 1, 8.0);
            j.add(1, 6, 17.0);
            j.add(1, 7, -2.0);
            j.add(2, 0, 8.0);
            j.add(2, 1, -2.0);
            j.add(2, 8, -5.0);
            j.add(2, 9, 2.0);
            j.add(3, 0, -6.0 * (x[0] - 2.0));
            j.add(3, 1, -8.0 * (x[1] - 3.0));
            j.add(3, 2, -4.0 * x[2]);
            j.add(3, 3, 7.0);
            j.add(4, 0, -10.0 * x[0]);
            j.add(4, 1, -8.0);
            j.add(4, 2, -2.0 * (x[2] - 6.0));
            j.add(4, 3, 2.0);
            j.add(5, 0, -(x[0] - 8.0));
            j.add(5, 1, -4.0 * (x[1] - 4.0));
            j.add(5, 4, -6.0 * x[4]);
            j.add(5, 5, 1.0);
            j.add(6, 0, -2.0 * x[0] + 2.0 * x[1]);
            j.add(6, 1, -4.0 * (x[1] - 2.0) + 2.0 * x[0]);
            j.add(6, 4, -14.0);
            j.add(6, 5, 6.0);
            j.add(7, 0, 3.0);
            j.add(7, 1, -6.0);
            j.add(7, 8, -24.0 * (x[8] - 8.0));
            j.add(7, 9, 7.0);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 2.0 * s - 6.0 * l[3] - 10.0 * l[4] - l[5] - 2.0 * l[6]);
            h.add(1, 0, s + 2.0 * l[6]);
            h.add(1, 1, 2.0 * s - 8.0 * l[3] - 4.0 * l[5] - 4.0 * l[6]);
            h.add(2, 2, 2.0 * s - 4.0 * l[3] - 2.0 * l[4]);
            h.add(3, 3, 8.0 * s);
            h.add(4, 4, 2.0 * s - 6.0 * l[5]);
            h.add(5, 5, 4.0 * s);
            h.add(6, 6, 10.0 * s);
            h.add(7, 7, 14.0 * s);
            h.add(8, 8, 4.0 * s - 24.0 * l[7]);
            h.add(9, 9, 2.0 * s);
        },
        optima: vec![Digits("24.3062091")],
        note: "linear and convex quadratic inequalities (Wong's second problem)",
    }
}

// ---------------------------------------------------------------------------------------------
// Inequalities with bounds.

pub fn hs013() -> Def {
    Def {
        name: "hs013",
        x0: vec![-2.0, -2.0],
        xl: vec![0.0, 0.0],
        xu: vec![INF, INF],
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| (x[0] - 2.0).powi(2) + x[1] * x[1],
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 2.0);
            g[1] = 2.0 * x[1];
        },
        c: |x, c| c[0] = (1.0 - x[0]).powi(3) - x[1],
        jac: |x, j| {
            j.add(0, 0, -3.0 * (1.0 - x[0]).powi(2));
            j.add(0, 1, -1.0);
        },
        hess: |x, s, l, h| {
            h.add(0, 0, 2.0 * s + 6.0 * (1.0 - x[0]) * l[0]);
            h.add(1, 1, 2.0 * s);
        },
        optima: vec![Exact(1.0)],
        note: "degenerate: the constraint qualification fails at the cusp x* = (1, 0), no multipliers exist",
    }
}

pub fn hs014() -> Def {
    let (xl, xu) = free(2);
    Def {
        name: "hs014",
        x0: vec![2.0, 2.0],
        xl,
        xu,
        gl: vec![-1.0, 0.0],
        gu: vec![-1.0, INF],
        f: |x| (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 2.0);
            g[1] = 2.0 * (x[1] - 1.0);
        },
        c: |x, c| {
            c[0] = x[0] - 2.0 * x[1];
            c[1] = -0.25 * x[0] * x[0] - x[1] * x[1] + 1.0;
        },
        jac: |x, j| {
            j.add(0, 0, 1.0);
            j.add(0, 1, -2.0);
            j.add(1, 0, -0.5 * x[0]);
            j.add(1, 1, -2.0 * x[1]);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 2.0 * s - 0.5 * l[1]);
            h.add(1, 1, 2.0 * s - 2.0 * l[1]);
        },
        optima: vec![Exact(9.0 - 2.875 * 7f64.sqrt())],
        note: "mixed: linear equality and nonlinear inequality",
    }
}

pub fn hs015() -> Def {
    Def {
        name: "hs015",
        x0: vec![-2.0, 1.0],
        xl: vec![-INF, -INF],
        xu: vec![0.5, INF],
        gl: vec![0.0, 0.0],
        gu: vec![INF, INF],
        f: rosen,
        grad: rosen_grad,
        c: |x, c| {
            c[0] = x[0] * x[1] - 1.0;
            c[1] = x[0] + x[1] * x[1];
        },
        jac: |x, j| {
            j.add(0, 0, x[1]);
            j.add(0, 1, x[0]);
            j.add(1, 0, 1.0);
            j.add(1, 1, 2.0 * x[1]);
        },
        hess: |x, s, l, h| {
            rosen_hess(x, s, h);
            h.add(1, 0, l[0]);
            h.add(1, 1, 2.0 * l[1]);
        },
        optima: vec![Exact(306.5)],
        note: "Rosenbrock with nonlinear inequalities and an active upper bound",
    }
}

pub fn hs016() -> Def {
    Def {
        name: "hs016",
        x0: vec![-2.0, 1.0],
        xl: vec![-0.5, -INF],
        xu: vec![0.5, 1.0],
        gl: vec![0.0, 0.0],
        gu: vec![INF, INF],
        f: rosen,
        grad: rosen_grad,
        c: |x, c| {
            c[0] = x[0] + x[1] * x[1];
            c[1] = x[0] * x[0] + x[1];
        },
        jac: |x, j| {
            j.add(0, 0, 1.0);
            j.add(0, 1, 2.0 * x[1]);
            j.add(1, 0, 2.0 * x[0]);
            j.add(1, 1, 1.0);
        },
        hess: |x, s, l, h| {
            rosen_hess(x, s, h);
            h.add(0, 0, 2.0 * l[1]);
            h.add(1, 1, 2.0 * l[0]);
        },
        optima: vec![Exact(0.25)],
        note: "Rosenbrock with nonlinear inequalities; start outside the bounds",
    }
}

pub fn hs018() -> Def {
    Def {
        name: "hs018",
        x0: vec![2.0, 2.0],
        xl: vec![2.0, 0.0],
        xu: vec![50.0, 50.0],
        gl: vec![0.0, 0.0],
        gu: vec![INF, INF],
        f: |x| 0.01 * x[0] * x[0] + x[1] * x[1],
        grad: |x, g| {
            g[0] = 0.02 * x[0];
            g[1] = 2.0 * x[1];
        },
        c: |x, c| {
            c[0] = x[0] * x[1] - 25.0;
            c[1] = x[0] * x[0] + x[1] * x[1] - 25.0;
        },
        jac: |x, j| {
            j.add(0, 0, x[1]);
            j.add(0, 1, x[0]);
            j.add(1, 0, 2.0 * x[0]);
            j.add(1, 1, 2.0 * x[1]);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 0.02 * s + 2.0 * l[1]);
            h.add(1, 0, l[0]);
            h.add(1, 1, 2.0 * s + 2.0 * l[1]);
        },
        optima: vec![Exact(5.0)],
        note: "nonlinear inequalities with bounds, badly scaled objective",
    }
}

pub fn hs019() -> Def {
    Def {
        name: "hs019",
        x0: vec![20.1, 5.84],
        xl: vec![13.0, 0.0],
        xu: vec![100.0, 100.0],
        gl: vec![0.0, 0.0],
        gu: vec![INF, INF],
        f: |x| (x[0] - 10.0).powi(3) + (x[1] - 20.0).powi(3),
        grad: |x, g| {
            g[0] = 3.0 * (x[0] - 10.0).powi(2);
            g[1] = 3.0 * (x[1] - 20.0).powi(2);
        },
        c: |x, c| {
            c[0] = (x[0] - 5.0).powi(2) + (x[1] - 5.0).powi(2) - 100.0;
            c[1] = -(x[1] - 5.0).powi(2) - (x[0] - 6.0).powi(2) + 82.81;
        },
        jac: |x, j| {
            j.add(0, 0, 2.0 * (x[0] - 5.0));
            j.add(0, 1, 2.0 * (x[1] - 5.0));
            j.add(1, 0, -2.0 * (x[0] - 6.0));
            j.add(1, 1, -2.0 * (x[1] - 5.0));
        },
        hess: |x, s, l, h| {
            h.add(0, 0, 6.0 * s * (x[0] - 10.0) + 2.0 * l[0] - 2.0 * l[1]);
            h.add(1, 1, 6.0 * s * (x[1] - 20.0) + 2.0 * l[0] - 2.0 * l[1]);
        },
        optima: vec![Digits("-6961.81381")],
        note: "nonlinear inequalities with bounds, narrow feasible region, start infeasible",
    }
}

pub fn hs021() -> Def {
    Def {
        name: "hs021",
        x0: vec![-1.0, -1.0],
        xl: vec![2.0, -50.0],
        xu: vec![50.0, 50.0],
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| 0.01 * x[0] * x[0] + x[1] * x[1] - 100.0,
        grad: |x, g| {
            g[0] = 0.02 * x[0];
            g[1] = 2.0 * x[1];
        },
        c: |x, c| c[0] = 10.0 * x[0] - x[1] - 10.0,
        jac: |_, j| {
            j.add(0, 0, 10.0);
            j.add(0, 1, -1.0);
        },
        hess: |_, s, _, h| {
            h.add(0, 0, 0.02 * s);
            h.add(1, 1, 2.0 * s);
        },
        optima: vec![Exact(-99.96)],
        note: "linear inequality with bounds; start outside the bounds",
    }
}

pub fn hs023() -> Def {
    Def {
        name: "hs023",
        x0: vec![3.0, 1.0],
        xl: vec![-50.0; 2],
        xu: vec![50.0; 2],
        gl: vec![0.0; 5],
        gu: vec![INF; 5],
        f: |x| x[0] * x[0] + x[1] * x[1],
        grad: |x, g| {
            g[0] = 2.0 * x[0];
            g[1] = 2.0 * x[1];
        },
        c: |x, c| {
            c[0] = x[0] + x[1] - 1.0;
            c[1] = x[0] * x[0] + x[1] * x[1] - 1.0;
            c[2] = 9.0 * x[0] * x[0] + x[1] * x[1] - 9.0;
            c[3] = x[0] * x[0] - x[1];
            c[4] = x[1] * x[1] - x[0];
        },
        jac: |x, j| {
            j.add(0, 0, 1.0);
            j.add(0, 1, 1.0);
            j.add(1, 0, 2.0 * x[0]);
            j.add(1, 1, 2.0 * x[1]);
            j.add(2, 0, 18.0 * x[0]);
            j.add(2, 1, 2.0 * x[1]);
            j.add(3, 0, 2.0 * x[0]);
            j.add(3, 1, -1.0);
            j.add(4, 0, -1.0);
            j.add(4, 1, 2.0 * x[1]);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 2.0 * s + 2.0 * l[1] + 18.0 * l[2] + 2.0 * l[3]);
            h.add(1, 1, 2.0 * s + 2.0 * l[1] + 2.0 * l[2] + 2.0 * l[4]);
        },
        optima: vec![Exact(2.0)],
        note: "five inequalities, nonconvex feasible set",
    }
}

pub fn hs024() -> Def {
    Def {
        name: "hs024",
        x0: vec![1.0, 0.5],
        xl: vec![0.0, 0.0],
        xu: vec![INF, INF],
        gl: vec![0.0; 3],
        gu: vec![INF; 3],
        f: |x| ((x[0] - 3.0).powi(2) - 9.0) * x[1].powi(3) / (27.0 * 3f64.sqrt()),
        grad: |x, g| {
            let k = 1.0 / (27.0 * 3f64.sqrt());
            g[0] = k * 2.0 * (x[0] - 3.0) * x[1].powi(3);
            g[1] = k * 3.0 * ((x[0] - 3.0).powi(2) - 9.0) * x[1] * x[1];
        },
        c: |x, c| {
            let r3 = 3f64.sqrt();
            c[0] = x[0] / r3 - x[1];
            c[1] = x[0] + r3 * x[1];
            c[2] = -x[0] - r3 * x[1] + 6.0;
        },
        jac: |_, j| {
            let r3 = 3f64.sqrt();
            j.add(0, 0, 1.0 / r3);
            j.add(0, 1, -1.0);
            j.add(1, 0, 1.0);
            j.add(1, 1, r3);
            j.add(2, 0, -1.0);
            j.add(2, 1, -r3);
        },
        hess: |x, s, _, h| {
            let k = s / (27.0 * 3f64.sqrt());
            h.add(0, 0, k * 2.0 * x[1].powi(3));
            h.add(1, 0, k * 6.0 * (x[0] - 3.0) * x[1] * x[1]);
            h.add(1, 1, k * 6.0 * ((x[0] - 3.0).powi(2) - 9.0) * x[1]);
        },
        optima: vec![Exact(-1.0)],
        note: "linear inequalities with bounds, nonconvex objective",
    }
}

pub fn hs030() -> Def {
    Def {
        name: "hs030",
        x0: vec![1.0; 3],
        xl: vec![1.0, -10.0, -10.0],
        xu: vec![10.0; 3],
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| x.iter().map(|v| v * v).sum(),
        grad: |x, g| {
            for i in 0..3 {
                g[i] = 2.0 * x[i];
            }
        },
        c: |x, c| c[0] = x[0] * x[0] + x[1] * x[1] - 1.0,
        jac: |x, j| {
            j.add(0, 0, 2.0 * x[0]);
            j.add(0, 1, 2.0 * x[1]);
        },
        hess: |_, s, l, h| {
            h.add(0, 0, 2.0 * s + 2.0 * l[0]);
            h.add(1, 1, 2.0 * s + 2.0 * l[0]);
            h.add(2, 2, 2.0 * s);
        },
        optima: vec![Exact(1.0)],
        note: "degenerate: constraint and bound both active at x* = (1, 0, 0)",
    }
}

pub fn hs034() -> Def {
    Def {
        name: "hs034",
        x0: vec![0.0, 1.05, 2.9],
        xl: vec![0.0; 3],
        xu: vec![100.0, 100.0, 10.0],
        gl: vec![0.0; 2],
        gu: vec![INF; 2],
        f: |x| -x[0],
        grad: |_, g| g[0] = -1.0,
        c: hs034_c,
        jac: hs034_jac,
        hess: hs034_hess,
        optima: vec![Exact(-(10f64.ln().ln()))],
        note: "exponential inequalities with bounds",
    }
}

fn hs034_c(x: &[f64], c: &mut [f64]) {
    c[0] = x[1] - x[0].exp();
    c[1] = x[2] - x[1].exp();
}

fn hs034_jac(x: &[f64], j: &mut Entries<'_>) {
    j.add(0, 0, -x[0].exp());
    j.add(0, 1, 1.0);
    j.add(1, 1, -x[1].exp());
    j.add(1, 2, 1.0);
}

fn hs034_hess(x: &[f64], _: f64, l: &[f64], h: &mut Entries<'_>) {
    h.add(0, 0, -x[0].exp() * l[0]);
    h.add(1, 1, -x[1].exp() * l[1]);
}

pub fn hs066() -> Def {
    Def {
        name: "hs066",
        x0: vec![0.0, 1.05, 2.9],
        xl: vec![0.0; 3],
        xu: vec![100.0, 100.0, 10.0],
        gl: vec![0.0; 2],
        gu: vec![INF; 2],
        f: |x| 0.2 * x[2] - 0.8 * x[0],
        grad: |_, g| {
            g[0] = -0.8;
            g[2] = 0.2;
        },
        c: hs034_c,
        jac: hs034_jac,
        hess: hs034_hess,
        optima: vec![Digits("0.5181632741")],
        note: "exponential inequalities with bounds, linear objective",
    }
}

pub fn hs035() -> Def {
    Def {
        name: "hs035",
        x0: vec![0.5; 3],
        xl: vec![0.0; 3],
        xu: vec![INF; 3],
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| {
            9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
                + 2.0 * x[0] * x[0]
                + 2.0 * x[1] * x[1]
                + x[2] * x[2]
                + 2.0 * x[0] * x[1]
                + 2.0 * x[0] * x[2]
        },
        grad: |x, g| {
            g[0] = -8.0 + 4.0 * x[0] + 2.0 * x[1] + 2.0 * x[2];
            g[1] = -6.0 + 4.0 * x[1] + 2.0 * x[0];
            g[2] = -4.0 + 2.0 * x[2] + 2.0 * x[0];
        },
        c: |x, c| c[0] = 3.0 - x[0] - x[1] - 2.0 * x[2],
        jac: |_, j| {
            j.add(0, 0, -1.0);
            j.add(0, 1, -1.0);
            j.add(0, 2, -2.0);
        },
        hess: |_, s, _, h| {
            h.add(0, 0, 4.0 * s);
            h.add(1, 0, 2.0 * s);
            h.add(1, 1, 4.0 * s);
            h.add(2, 0, 2.0 * s);
            h.add(2, 2, 2.0 * s);
        },
        optima: vec![Exact(1.0 / 9.0)],
        note: "convex quadratic program (Beale)",
    }
}

fn neg_prod3_grad(x: &[f64], g: &mut [f64]) {
    g[0] = -x[1] * x[2];
    g[1] = -x[0] * x[2];
    g[2] = -x[0] * x[1];
}

fn neg_prod3_hess(x: &[f64], s: f64, _: &[f64], h: &mut Entries<'_>) {
    h.add(1, 0, -s * x[2]);
    h.add(2, 0, -s * x[1]);
    h.add(2, 1, -s * x[0]);
}

pub fn hs036() -> Def {
    Def {
        name: "hs036",
        x0: vec![10.0; 3],
        xl: vec![0.0; 3],
        xu: vec![20.0, 11.0, 42.0],
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| -x[0] * x[1] * x[2],
        grad: neg_prod3_grad,
        c: |x, c| c[0] = 72.0 - x[0] - 2.0 * x[1] - 2.0 * x[2],
        jac: |_, j| {
            j.add(0, 0, -1.0);
            j.add(0, 1, -2.0);
            j.add(0, 2, -2.0);
        },
        hess: neg_prod3_hess,
        optima: vec![Exact(-3300.0)],
        note: "linear inequality with bounds, two upper bounds active",
    }
}

pub fn hs037() -> Def {
    Def {
        name: "hs037",
        x0: vec![10.0; 3],
        xl: vec![0.0; 3],
        xu: vec![42.0; 3],
        gl: vec![0.0; 2],
        gu: vec![INF; 2],
        f: |x| -x[0] * x[1] * x[2],
        grad: neg_prod3_grad,
        c: |x, c| {
            c[0] = 72.0 - x[0] - 2.0 * x[1] - 2.0 * x[2];
            c[1] = x[0] + 2.0 * x[1] + 2.0 * x[2];
        },
        jac: |_, j| {
            j.add(0, 0, -1.0);
            j.add(0, 1, -2.0);
            j.add(0, 2, -2.0);
            j.add(1, 0, 1.0);
            j.add(1, 1, 2.0);
            j.add(1, 2, 2.0);
        },
        hess: neg_prod3_hess,
        optima: vec![Exact(-3456.0)],
        note: "linear inequalities with bounds",
    }
}

pub fn hs044() -> Def {
    Def {
        name: "hs044",
        x0: vec![0.0; 4],
        xl: vec![0.0; 4],
        xu: vec![INF; 4],
        gl: vec![0.0; 6],
        gu: vec![INF; 6],
        f: |x| x[0] - x[1] - x[2] - x[0] * x[2] + x[0] * x[3] + x[1] * x[2] - x[1] * x[3],
        grad: |x, g| {
            g[0] = 1.0 - x[2] + x[3];
            g[1] = -1.0 + x[2] - x[3];
            g[2] = -1.0 - x[0] + x[1];
            g[3] = x[0] - x[1];
        },
        c: |x, c| {
            c[0] = 8.0 - x[0] - 2.0 * x[1];
            c[1] = 12.0 - 4.0 * x[0] - x[1];
            c[2] = 12.0 - 3.0 * x[0] - 4.0 * x[1];
            c[3] = 8.0 - 2.0 * x[2] - x[3];
            c[4] = 8.0 - x[2] - 2.0 * x[3];
            c[5] = 5.0 - x[2] - x[3];
        },
        jac: |_, j| {
            let rows = [[1.0, 2.0], [4.0, 1.0], [3.0, 4.0]];
            for (r, [a, b]) in rows.iter().enumerate() {
                j.add(r, 0, -a);
                j.add(r, 1, -b);
            }
            let rows = [[2.0, 1.0], [1.0, 2.0], [1.0, 1.0]];
            for (r, [a, b]) in rows.iter().enumerate() {
                j.add(r + 3, 2, -a);
                j.add(r + 3, 3, -b);
            }
        },
        hess: |_, s, _, h| {
            h.add(2, 0, -s);
            h.add(3, 0, s);
            h.add(2, 1, s);
            h.add(3, 1, -s);
        },
        optima: vec![Exact(-15.0), Exact(-13.0)],
        note: "linear inequalities, indefinite bilinear objective (a vertex solution); -13 is another local minimum",
    }
}

pub fn hs071() -> Def {
    Def {
        name: "hs071",
        x0: vec![1.0, 5.0, 5.0, 1.0],
        xl: vec![1.0; 4],
        xu: vec![5.0; 4],
        gl: vec![25.0, 40.0],
        gu: vec![INF, 40.0],
        f: |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
        grad: |x, g| {
            g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
            g[1] = x[0] * x[3];
            g[2] = x[0] * x[3] + 1.0;
            g[3] = x[0] * (x[0] + x[1] + x[2]);
        },
        c: |x, c| {
            c[0] = x.iter().product();
            c[1] = x.iter().map(|v| v * v).sum();
        },
        jac: |x, j| {
            for i in 0..4 {
                j.add(0, i, prod_except(x, &[i]));
            }
            for i in 0..4 {
                j.add(1, i, 2.0 * x[i]);
            }
        },
        hess: |x, s, l, h| {
            h.add(0, 0, 2.0 * s * x[3]);
            h.add(1, 0, s * x[3]);
            h.add(2, 0, s * x[3]);
            h.add(3, 0, s * (2.0 * x[0] + x[1] + x[2]));
            h.add(3, 1, s * x[0]);
            h.add(3, 2, s * x[0]);
            prod_hess(x, l[0], h);
            for i in 0..4 {
                h.add(i, i, 2.0 * l[1]);
            }
        },
        optima: vec![Digits("17.0140173")],
        note: "mixed: nonlinear inequality and equality with bounds",
    }
}

pub fn hs073() -> Def {
    Def {
        name: "hs073",
        x0: vec![1.0; 4],
        xl: vec![0.0; 4],
        xu: vec![INF; 4],
        gl: vec![0.0, 0.0, 1.0],
        gu: vec![INF, INF, 1.0],
        f: |x| 24.55 * x[0] + 26.75 * x[1] + 39.0 * x[2] + 40.50 * x[3],
        grad: |_, g| g.copy_from_slice(&[24.55, 26.75, 39.0, 40.50]),
        c: |x, c| {
            c[0] = 2.3 * x[0] + 5.6 * x[1] + 11.1 * x[2] + 1.3 * x[3] - 5.0;
            c[1] = 12.0 * x[0] + 11.9 * x[1] + 41.8 * x[2] + 52.1 * x[3] - 21.0 - 1.645 * hs073_q(x).sqrt();
            c[2] = x.iter().sum();
        },
        jac: |x, j| {
            for (i, a) in [2.3, 5.6, 11.1, 1.3].iter().enumerate() {
                j.add(0, i, *a);
            }
            let r = hs073_q(x).sqrt();
            for (i, a) in [12.0, 11.9, 41.8, 52.1].iter().enumerate() {
                j.add(1, i, a - 1.645 * HS073_A[i] * x[i] / r);
            }
            for i in 0..4 {
                j.add(2, i, 1.0);
            }
        },
        hess: |x, _, l, h| {
            let q = hs073_q(x);
            let r = q.sqrt();
            for i in 0..4 {
                for k in 0..=i {
                    let mut d = -HS073_A[i] * x[i] * HS073_A[k] * x[k] / (q * r);
                    if i == k {
                        d += HS073_A[i] / r;
                    }
                    h.add(i, k, -1.645 * d * l[1]);
                }
            }
        },
        optima: vec![Digits("29.894378")],
        note: "linear objective, chance constraint with a square root (cattle feed)",
    }
}

const HS073_A: [f64; 4] = [0.28, 0.19, 20.5, 0.62];

fn hs073_q(x: &[f64]) -> f64 {
    (0..4).map(|i| HS073_A[i] * x[i] * x[i]).sum()
}

pub fn hs076() -> Def {
    Def {
        name: "hs076",
        x0: vec![0.5; 4],
        xl: vec![0.0; 4],
        xu: vec![INF; 4],
        gl: vec![0.0; 3],
        gu: vec![INF; 3],
        f: |x| {
            x[0] * x[0] + 0.5 * x[1] * x[1] + x[2] * x[2] + 0.5 * x[3] * x[3] - x[0] * x[2] + x[2] * x[3]
                - x[0]
                - 3.0 * x[1]
                + x[2]
                - x[3]
        },
        grad: |x, g| {
            g[0] = 2.0 * x[0] - x[2] - 1.0;
            g[1] = x[1] - 3.0;
            g[2] = 2.0 * x[2] - x[0] + x[3] + 1.0;
            g[3] = x[3] + x[2] - 1.0;
        },
        c: |x, c| {
            c[0] = 5.0 - x[0] - 2.0 * x[1] - x[2] - x[3];
            c[1] = 4.0 - 3.0 * x[0] - x[1] - 2.0 * x[2] + x[3];
            c[2] = x[1] + 4.0 * x[2] - 1.5;
        },
        jac: |_, j| {
            for (i, a) in [-1.0, -2.0, -1.0, -1.0].iter().enumerate() {
                j.add(0, i, *a);
            }
            for (i, a) in [-3.0, -1.0, -2.0, 1.0].iter().enumerate() {
                j.add(1, i, *a);
            }
            j.add(2, 1, 1.0);
            j.add(2, 2, 4.0);
        },
        hess: |_, s, _, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 1, s);
            h.add(2, 0, -s);
            h.add(2, 2, 2.0 * s);
            h.add(3, 2, s);
            h.add(3, 3, s);
        },
        optima: vec![Digits("-4.681818181")],
        note: "convex quadratic program with linear inequalities",
    }
}

pub fn hs093() -> Def {
    Def {
        name: "hs093",
        x0: vec![5.54, 4.4, 12.02, 11.82, 0.702, 0.852],
        xl: vec![0.0; 6],
        xu: vec![INF; 6],
        gl: vec![0.0; 2],
        gu: vec![INF; 2],
        f: |x| hs093_t1(x, 0.0204, 0.0607) + hs093_t2(x, 0.0187, 0.0437),
        grad: |x, g| {
            hs093_t1_grad(x, 0.0204, 0.0607, 1.0, g);
            hs093_t2_grad(x, 0.0187, 0.0437, 1.0, g);
        },
        c: |x, c| {
            c[0] = 0.001 * x.iter().product::<f64>() - 2.07;
            c[1] = 1.0 - hs093_t1(x, 0.0, 0.00062) - hs093_t2(x, 0.0, 0.00058);
        },
        jac: |x, j| {
            let mut g = [0.0; 6];
            prod_grad(x, 0.001, &mut g);
            for (i, v) in g.iter().enumerate() {
                j.add(0, i, *v);
            }
            let mut g = [0.0; 6];
            hs093_t1_grad(x, 0.0, 0.00062, -1.0, &mut g);
            hs093_t2_grad(x, 0.0, 0.00058, -1.0, &mut g);
            for (i, v) in g.iter().enumerate() {
                j.add(1, i, *v);
            }
        },
        hess: |x, s, l, h| {
            let mut d = [[0.0; 6]; 6];
            hs093_t1_hess(x, 0.0204, 0.0607, s, &mut d);
            hs093_t2_hess(x, 0.0187, 0.0437, s, &mut d);
            hs093_t1_hess(x, 0.0, 0.00062, -l[1], &mut d);
            hs093_t2_hess(x, 0.0, 0.00058, -l[1], &mut d);
            for i in 0..6 {
                for k in 0..i {
                    d[i][k] += 0.001 * l[0] * prod_except(x, &[i, k]);
                }
            }
            for (i, row) in d.iter().enumerate() {
                for (k, v) in row.iter().enumerate().take(i + 1) {
                    h.add(i, k, *v);
                }
            }
        },
        optima: vec![Digits("135.075961")],
        note: "polynomial objective and constraints (transformer design), dense Hessian",
    }
}

/// `x1 x4 (x1 + x2 + x3) (α + β x5²)`.
fn hs093_t1(x: &[f64], alpha: f64, beta: f64) -> f64 {
    x[0] * x[3] * (x[0] + x[1] + x[2]) * (alpha + beta * x[4] * x[4])
}

fn hs093_t1_grad(x: &[f64], alpha: f64, beta: f64, w: f64, g: &mut [f64]) {
    let a = x[0] + x[1] + x[2];
    let u = alpha + beta * x[4] * x[4];
    g[0] += w * x[3] * u * (a + x[0]);
    g[1] += w * x[0] * x[3] * u;
    g[2] += w * x[0] * x[3] * u;
    g[3] += w * x[0] * a * u;
    g[4] += w * x[0] * x[3] * a * 2.0 * beta * x[4];
}

fn hs093_t1_hess(x: &[f64], alpha: f64, beta: f64, w: f64, d: &mut [[f64; 6]; 6]) {
    let a = x[0] + x[1] + x[2];
    let u = alpha + beta * x[4] * x[4];
    let du = 2.0 * beta * x[4];
    d[0][0] += w * 2.0 * x[3] * u;
    d[1][0] += w * x[3] * u;
    d[2][0] += w * x[3] * u;
    d[3][0] += w * u * (a + x[0]);
    d[4][0] += w * x[3] * (a + x[0]) * du;
    d[3][1] += w * x[0] * u;
    d[4][1] += w * x[0] * x[3] * du;
    d[3][2] += w * x[0] * u;
    d[4][2] += w * x[0] * x[3] * du;
    d[4][3] += w * x[0] * a * du;
    d[4][4] += w * x[0] * x[3] * a * 2.0 * beta;
}

/// `x2 x3 (x1 + 1.57 x2 + x4) (γ + δ x6²)`.
fn hs093_t2(x: &[f64], gamma: f64, delta: f64) -> f64 {
    x[1] * x[2] * (x[0] + 1.57 * x[1] + x[3]) * (gamma + delta * x[5] * x[5])
}

fn hs093_t2_grad(x: &[f64], gamma: f64, delta: f64, w: f64, g: &mut [f64]) {
    let b = x[0] + 1.57 * x[1] + x[3];
    let v = gamma + delta * x[5] * x[5];
    g[0] += w * x[1] * x[2] * v;
    g[1] += w * x[2] * v * (b + 1.57 * x[1]);
    g[2] += w * x[1] * b * v;
    g[3] += w * x[1] * x[2] * v;
    g[5] += w * x[1] * x[2] * b * 2.0 * delta * x[5];
}

fn hs093_t2_hess(x: &[f64], gamma: f64, delta: f64, w: f64, d: &mut [[f64; 6]; 6]) {
    let b = x[0] + 1.57 * x[1] + x[3];
    let v = gamma + delta * x[5] * x[5];
    let dv = 2.0 * delta * x[5];
    d[1][0] += w * x[2] * v;
    d[2][0] += w * x[1] * v;
    d[5][0] += w * x[1] * x[2] * dv;
    d[1][1] += w * 2.0 * 1.57 * x[2] * v;
    d[2][1] += w * v * (b + 1.57 * x[1]);
    d[3][1] += w * x[2] * v;
    d[5][1] += w * x[2] * (b + 1.57 * x[1]) * dv;
    d[3][2] += w * x[1] * v;
    d[5][2] += w * x[1] * b * dv;
    d[5][3] += w * x[1] * x[2] * dv;
    d[5][5] += w * x[1] * x[2] * b * 2.0 * delta;
}

pub fn hs104() -> Def {
    Def {
        name: "hs104",
        x0: vec![6.0, 3.0, 0.4, 0.2, 6.0, 6.0, 1.0, 0.5],
        xl: vec![0.1; 8],
        xu: vec![10.0; 8],
        gl: vec![0.0, 0.0, 0.0, 0.0, 1.0],
        gu: vec![INF, INF, INF, INF, 4.2],
        f: hs104_f,
        grad: |x, g| hs104_f_grad(x, 1.0, g),
        c: |x, c| {
            c[0] = 1.0 - 0.0588 * x[4] * x[6] - 0.1 * x[0];
            c[1] = 1.0 - 0.0588 * x[5] * x[7] - 0.1 * x[0] - 0.1 * x[1];
            for (r, (a, b, d)) in [(2, 4, 6), (3, 5, 7)].into_iter().enumerate() {
                c[2 + r] =
                    1.0 - 4.0 * x[a] / x[b] - 2.0 * x[a].powf(-0.71) / x[b] - 0.0588 * x[a].powf(-1.3) * x[d];
            }
            c[4] = hs104_f(x);
        },
        jac: |x, j| {
            j.add(0, 0, -0.1);
            j.add(0, 4, -0.0588 * x[6]);
            j.add(0, 6, -0.0588 * x[4]);
            j.add(1, 0, -0.1);
            j.add(1, 1, -0.1);
            j.add(1, 5, -0.0588 * x[7]);
            j.add(1, 7, -0.0588 * x[5]);
            for (r, (a, b, d)) in [(2, 4, 6), (3, 5, 7)].into_iter().enumerate() {
                let (_, g1, _) = pow2(x[a], x[b], 1.0, -1.0);
                let (_, g2, _) = pow2(x[a], x[b], -0.71, -1.0);
                let (_, g3, _) = pow2(x[a], x[d], -1.3, 1.0);
                j.add(2 + r, a, -4.0 * g1[0] - 2.0 * g2[0] - 0.0588 * g3[0]);
                j.add(2 + r, b, -4.0 * g1[1] - 2.0 * g2[1]);
                j.add(2 + r, d, -0.0588 * g3[1]);
            }
            let mut g = [0.0; 8];
            hs104_f_grad(x, 1.0, &mut g);
            for i in [0, 1, 6, 7] {
                j.add(4, i, g[i]);
            }
        },
        hess: |x, s, l, h| {
            hs104_f_hess(x, s + l[4], h);
            h.add(6, 4, -0.0588 * l[0]);
            h.add(7, 5, -0.0588 * l[1]);
            for (r, (a, b, d)) in [(2, 4, 6), (3, 5, 7)].into_iter().enumerate() {
                let w = l[2 + r];
                let (_, _, h1) = pow2(x[a], x[b], 1.0, -1.0);
                let (_, _, h2) = pow2(x[a], x[b], -0.71, -1.0);
                let (_, _, h3) = pow2(x[a], x[d], -1.3, 1.0);
                h.add(a, a, -w * (4.0 * h1[0] + 2.0 * h2[0] + 0.0588 * h3[0]));
                h.add(b, a, -w * (4.0 * h1[1] + 2.0 * h2[1]));
                h.add(b, b, -w * (4.0 * h1[2] + 2.0 * h2[2]));
                h.add(d, a, -w * 0.0588 * h3[1]);
                // ∂²(x_a^-1.3 x_d)/∂x_d² = 0: no (d, d) entry.
            }
        },
        optima: vec![Digits("3.9511634396")],
        note: "signomial objective and constraints (reactor design), negative powers",
    }
}

fn hs104_f(x: &[f64]) -> f64 {
    0.4 * pow2(x[0], x[6], 0.67, -0.67).0 + 0.4 * pow2(x[1], x[7], 0.67, -0.67).0 + 10.0 - x[0] - x[1]
}

fn hs104_f_grad(x: &[f64], w: f64, g: &mut [f64]) {
    let (_, a, _) = pow2(x[0], x[6], 0.67, -0.67);
    let (_, b, _) = pow2(x[1], x[7], 0.67, -0.67);
    g[0] += w * (0.4 * a[0] - 1.0);
    g[6] += w * 0.4 * a[1];
    g[1] += w * (0.4 * b[0] - 1.0);
    g[7] += w * 0.4 * b[1];
}

fn hs104_f_hess(x: &[f64], w: f64, h: &mut Entries<'_>) {
    for (p, q) in [(0, 6), (1, 7)] {
        let (_, _, d) = pow2(x[p], x[q], 0.67, -0.67);
        h.add(p, p, w * 0.4 * d[0]);
        h.add(q, p, w * 0.4 * d[1]);
        h.add(q, q, w * 0.4 * d[2]);
    }
}

pub fn hs106() -> Def {
    Def {
        name: "hs106",
        x0: vec![5000.0, 5000.0, 5000.0, 200.0, 350.0, 150.0, 225.0, 425.0],
        xl: vec![100.0, 1000.0, 1000.0, 10.0, 10.0, 10.0, 10.0, 10.0],
        xu: vec![10000.0, 10000.0, 10000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0],
        gl: vec![0.0; 6],
        gu: vec![INF; 6],
        f: |x| x[0] + x[1] + x[2],
        grad: |_, g| {
            g[0] = 1.0;
            g[1] = 1.0;
            g[2] = 1.0;
        },
        c: |x, c| {
            c[0] = 1.0 - 0.0025 * (x[3] + x[5]);
            c[1] = 1.0 - 0.0025 * (x[4] + x[6] - x[3]);
            c[2] = 1.0 - 0.01 * (x[7] - x[4]);
            c[3] = x[0] * x[5] - 833.33252 * x[3] - 100.0 * x[0] + 83333.333;
            c[4] = x[1] * x[6] - 1250.0 * x[4] - x[1] * x[3] + 1250.0 * x[3];
            c[5] = x[2] * x[7] - 1250000.0 - x[2] * x[4] + 2500.0 * x[4];
        },
        jac: |x, j| {
            j.add(0, 3, -0.0025);
            j.add(0, 5, -0.0025);
            j.add(1, 3, 0.0025);
            j.add(1, 4, -0.0025);
            j.add(1, 6, -0.0025);
            j.add(2, 4, 0.01);
            j.add(2, 7, -0.01);
            j.add(3, 0, x[5] - 100.0);
            j.add(3, 3, -833.33252);
            j.add(3, 5, x[0]);
            j.add(4, 1, x[6] - x[3]);
            j.add(4, 3, -x[1] + 1250.0);
            j.add(4, 4, -1250.0);
            j.add(4, 6, x[1]);
            j.add(5, 2, x[7] - x[4]);
            j.add(5, 4, -x[2] + 2500.0);
            j.add(5, 7, x[2]);
        },
        hess: |_, _, l, h| {
            h.add(5, 0, l[3]);
            h.add(6, 1, l[4]);
            h.add(3, 1, -l[4]);
            h.add(7, 2, l[5]);
            h.add(4, 2, -l[5]);
        },
        // The book's 7049.330923 belongs to an x* that is not quite optimal; the same problem is
        // g10 of the CEC 2006 benchmark (Liang et al., 2006), published as 7049.24802052867.
        optima: vec![Digits("7049.24802052867")],
        note: "badly scaled (heat exchanger design): variables from 10 to 10⁴, constraint terms up to 10⁷",
    }
}

pub fn hs116() -> Def {
    Def {
        name: "hs116",
        x0: vec![
            0.5, 0.8, 0.9, 0.1, 0.14, 0.5, 489.0, 80.0, 650.0, 450.0, 150.0, 150.0, 150.0,
        ],
        xl: vec![
            0.1, 0.1, 0.1, 0.0001, 0.1, 0.1, 0.1, 0.1, 500.0, 0.1, 1.0, 0.0001, 0.0001,
        ],
        xu: vec![
            1.0, 1.0, 1.0, 0.1, 0.9, 0.9, 1000.0, 1000.0, 1000.0, 500.0, 150.0, 150.0, 150.0,
        ],
        gl: vec![0.0; 15],
        gu: vec![INF; 15],
        f: |x| x[10] + x[11] + x[12],
        grad: |_, g| {
            g[10] = 1.0;
            g[11] = 1.0;
            g[12] = 1.0;
        },
        c: |x, c| {
            let (a, b, cc, d, e, ff) = (0.002, 1.262626, 1.231059, 0.03475, 0.975, 0.00975);
            c[0] = x[2] - x[1];
            c[1] = x[1] - x[0];
            c[2] = 1.0 - a * x[6] + a * x[7];
            c[3] = x[10] + x[11] + x[12] - 50.0;
            c[4] = 250.0 - x[10] - x[11] - x[12];
            c[5] = x[12] - b * x[9] + cc * x[2] * x[9];
            c[6] = x[4] - d * x[1] - e * x[1] * x[4] + ff * x[1] * x[1];
            c[7] = x[5] - d * x[2] - e * x[2] * x[5] + ff * x[2] * x[2];
            c[8] = x[3] - d * x[0] - e * x[0] * x[3] + ff * x[0] * x[0];
            c[9] = x[11] - b * x[8] + cc * x[1] * x[8];
            c[10] = x[10] - b * x[7] + cc * x[0] * x[7];
            c[11] = x[4] * x[6] - x[0] * x[7] - x[3] * x[6] + x[3] * x[7];
            c[12] = 1.0 - a * (x[1] * x[8] + x[4] * x[7] - x[0] * x[7] - x[5] * x[8]) - x[4] - x[5];
            c[13] = x[1] * x[8] - x[2] * x[9] - x[5] * x[8] - 500.0 * x[1] + 500.0 * x[5] + x[1] * x[9];
            c[14] = x[1] - 0.9 - a * (x[1] * x[9] - x[2] * x[9]);
        },
        jac: |x, j| {
            let (a, b, cc, d, e, ff) = (0.002, 1.262626, 1.231059, 0.03475, 0.975, 0.00975);
            j.add(0, 2, 1.0);
            j.add(0, 1, -1.0);
            j.add(1, 1, 1.0);
            j.add(1, 0, -1.0);
            j.add(2, 6, -a);
            j.add(2, 7, a);
            for k in 10..13 {
                j.add(3, k, 1.0);
                j.add(4, k, -1.0);
            }
            j.add(5, 12, 1.0);
            j.add(5, 9, -b + cc * x[2]);
            j.add(5, 2, cc * x[9]);
            // g7..g9: x_q − d x_p − e x_p x_q + f x_p².
            for (r, p, q) in [(6, 1, 4), (7, 2, 5), (8, 0, 3)] {
                j.add(r, q, 1.0 - e * x[p]);
                j.add(r, p, -d - e * x[q] + 2.0 * ff * x[p]);
            }
            // g10, g11: x_s − b x_q + c x_p x_q.
            for (r, p, q, sl) in [(9, 1, 8, 11), (10, 0, 7, 10)] {
                j.add(r, sl, 1.0);
                j.add(r, q, -b + cc * x[p]);
                j.add(r, p, cc * x[q]);
            }
            j.add(11, 4, x[6]);
            j.add(11, 6, x[4] - x[3]);
            j.add(11, 0, -x[7]);
            j.add(11, 7, -x[0] + x[3]);
            j.add(11, 3, -x[6] + x[7]);
            j.add(12, 1, -a * x[8]);
            j.add(12, 8, -a * (x[1] - x[5]));
            j.add(12, 4, -a * x[7] - 1.0);
            j.add(12, 7, -a * (x[4] - x[0]));
            j.add(12, 0, a * x[7]);
            j.add(12, 5, a * x[8] - 1.0);
            j.add(13, 1, x[8] - 500.0 + x[9]);
            j.add(13, 8, x[1] - x[5]);
            j.add(13, 2, -x[9]);
            j.add(13, 9, -x[2] + x[1]);
            j.add(13, 5, -x[8] + 500.0);
            j.add(14, 1, 1.0 - a * x[9]);
            j.add(14, 9, -a * (x[1] - x[2]));
            j.add(14, 2, a * x[9]);
        },
        hess: |_, _, l, h| {
            let (a, cc, e, ff) = (0.002, 1.231059, 0.975, 0.00975);
            h.add(9, 2, cc * l[5]);
            for (r, p, q) in [(6, 1, 4), (7, 2, 5), (8, 0, 3)] {
                h.add(q, p, -e * l[r]);
                h.add(p, p, 2.0 * ff * l[r]);
            }
            h.add(8, 1, cc * l[9]);
            h.add(7, 0, cc * l[10]);
            h.add(6, 4, l[11]);
            h.add(7, 0, -l[11]);
            h.add(6, 3, -l[11]);
            h.add(7, 3, l[11]);
            h.add(8, 1, -a * l[12]);
            h.add(7, 4, -a * l[12]);
            h.add(7, 0, a * l[12]);
            h.add(8, 5, a * l[12]);
            h.add(8, 1, l[13]);
            h.add(9, 2, -l[13]);
            h.add(8, 5, -l[13]);
            h.add(9, 1, l[13]);
            h.add(9, 1, -a * l[14]);
            h.add(9, 2, a * l[14]);
        },
        // The book's x* (f = 97.588409) violates a bound (x4 = 0.99999 > 0.1); TOMLAB's HS
        // collection (chs_prob, problem 84) publishes a feasible x* with f = 97.587509553650435.
        optima: vec![Digits("97.587509553650435")],
        note: "fifteen inequalities, badly scaled (membrane separation), start infeasible",
    }
}

pub fn hs118() -> Def {
    let mut xl = vec![0.0; 15];
    xl[..3].copy_from_slice(&[8.0, 43.0, 3.0]);
    let mut xu = [90.0, 120.0, 60.0].repeat(5);
    xu[..3].copy_from_slice(&[21.0, 57.0, 16.0]);
    let mut x0 = [20.0, 60.0, 20.0].repeat(5);
    x0[..3].copy_from_slice(&[20.0, 55.0, 15.0]);
    // Rate limits −7 ≤ x_{3j+i} − x_{3(j−1)+i} ≤ 6, 7, 6 (i = 1, 2, 3), then five demands.
    let mut gl = vec![-7.0; 12];
    let mut gu: Vec<f64> = (0..12).map(|r| if r % 3 == 1 { 7.0 } else { 6.0 }).collect();
    gl.extend_from_slice(&[60.0, 50.0, 70.0, 85.0, 100.0]);
    gu.extend_from_slice(&[INF; 5]);
    Def {
        name: "hs118",
        x0,
        xl,
        xu,
        gl,
        gu,
        f: |x| {
            (0..5)
                .map(|k| {
                    let (a, b, c) = (x[3 * k], x[3 * k + 1], x[3 * k + 2]);
                    2.3 * a + 1e-4 * a * a + 1.7 * b + 1e-4 * b * b + 2.2 * c + 1.5e-4 * c * c
                })
                .sum()
        },
        grad: |x, g| {
            for k in 0..5 {
                g[3 * k] = 2.3 + 2e-4 * x[3 * k];
                g[3 * k + 1] = 1.7 + 2e-4 * x[3 * k + 1];
                g[3 * k + 2] = 2.2 + 3e-4 * x[3 * k + 2];
            }
        },
        c: |x, c| {
            for r in 0..12 {
                c[r] = x[r + 3] - x[r];
            }
            for k in 0..5 {
                c[12 + k] = x[3 * k] + x[3 * k + 1] + x[3 * k + 2];
            }
        },
        jac: |_, j| {
            for r in 0..12 {
                j.add(r, r + 3, 1.0);
                j.add(r, r, -1.0);
            }
            for k in 0..5 {
                for i in 0..3 {
                    j.add(12 + k, 3 * k + i, 1.0);
                }
            }
        },
        hess: |_, s, _, h| {
            for k in 0..5 {
                h.add(3 * k, 3 * k, 2e-4 * s);
                h.add(3 * k + 1, 3 * k + 1, 2e-4 * s);
                h.add(3 * k + 2, 3 * k + 2, 3e-4 * s);
            }
        },
        optima: vec![Digits("664.820450")],
        note: "convex quadratic objective, seventeen linear two-sided inequalities (multi-period production)",
    }
}

// ---------------------------------------------------------------------------------------------
// Mixed equalities and inequalities.

pub fn hs032() -> Def {
    Def {
        name: "hs032",
        x0: vec![0.1, 0.7, 0.2],
        xl: vec![0.0; 3],
        xu: vec![INF; 3],
        gl: vec![0.0, 1.0],
        gu: vec![INF, 1.0],
        f: |x| (x[0] + 3.0 * x[1] + x[2]).powi(2) + 4.0 * (x[0] - x[1]).powi(2),
        grad: |x, g| {
            let (a, b) = (x[0] + 3.0 * x[1] + x[2], x[0] - x[1]);
            g[0] = 2.0 * a + 8.0 * b;
            g[1] = 6.0 * a - 8.0 * b;
            g[2] = 2.0 * a;
        },
        c: |x, c| {
            c[0] = 6.0 * x[1] + 4.0 * x[2] - x[0].powi(3) - 3.0;
            c[1] = x[0] + x[1] + x[2];
        },
        jac: |x, j| {
            j.add(0, 0, -3.0 * x[0] * x[0]);
            j.add(0, 1, 6.0);
            j.add(0, 2, 4.0);
            for i in 0..3 {
                j.add(1, i, 1.0);
            }
        },
        hess: |x, s, l, h| {
            h.add(0, 0, 10.0 * s - 6.0 * x[0] * l[0]);
            h.add(1, 0, -2.0 * s);
            h.add(1, 1, 26.0 * s);
            h.add(2, 0, 2.0 * s);
            h.add(2, 1, 6.0 * s);
            h.add(2, 2, 2.0 * s);
        },
        optima: vec![Exact(1.0)],
        note:
            "mixed: nonlinear inequality and linear equality with bounds, degenerate (several bounds active)",
    }
}
