//! Problem 71 of Hock & Schittkowski, solved with `nlp`:
//!
//! ```text
//!   min  x1 x4 (x1 + x2 + x3) + x3
//!   s.t. x1 x2 x3 x4 ≥ 25,   x1² + x2² + x3² + x4² = 40,   1 ≤ x ≤ 5,   x0 = (1, 5, 5, 1)
//! ```
//!
//! Run with `cargo run -p aaslip-nlp --example hs071`.

use nlp::check::{check_derivatives, CheckSettings};
use nlp::{EvalResult, Options, Problem, Solver, Status};

struct Hs071;

impl Problem for Hs071 {
    fn num_variables(&self) -> usize {
        4
    }

    fn num_constraints(&self) -> usize {
        2
    }

    fn bounds(&self, x_lower: &mut [f64], x_upper: &mut [f64], g_lower: &mut [f64], g_upper: &mut [f64]) {
        x_lower.fill(1.0);
        x_upper.fill(5.0);
        g_lower.copy_from_slice(&[25.0, 40.0]);
        g_upper.copy_from_slice(&[f64::INFINITY, 40.0]);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[1.0, 5.0, 5.0, 1.0]);
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        // Both constraints depend on every variable: a dense 2 × 4 Jacobian, row by row.
        (0..2).flat_map(|row| (0..4).map(move |col| (row, col))).collect()
    }

    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        // The whole lower triangle, row by row: (0,0), (1,0), (1,1), (2,0), ...
        (0..4)
            .flat_map(|row| (0..=row).map(move |col| (row, col)))
            .collect()
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        grad[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
        grad[1] = x[0] * x[3];
        grad[2] = x[0] * x[3] + 1.0;
        grad[3] = x[0] * (x[0] + x[1] + x[2]);
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = x[0] * x[1] * x[2] * x[3];
        g[1] = x.iter().map(|v| v * v).sum();
        Ok(())
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        values.copy_from_slice(&[
            x[1] * x[2] * x[3],
            x[0] * x[2] * x[3],
            x[0] * x[1] * x[3],
            x[0] * x[1] * x[2],
            2.0 * x[0],
            2.0 * x[1],
            2.0 * x[2],
            2.0 * x[3],
        ]);
        Ok(())
    }

    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        let (s, l0, l1) = (obj_factor, lambda[0], lambda[1]);
        values.copy_from_slice(&[
            s * 2.0 * x[3] + l1 * 2.0,                         // (0,0)
            s * x[3] + l0 * x[2] * x[3],                       // (1,0)
            l1 * 2.0,                                          // (1,1)
            s * x[3] + l0 * x[1] * x[3],                       // (2,0)
            l0 * x[0] * x[3],                                  // (2,1)
            l1 * 2.0,                                          // (2,2)
            s * (2.0 * x[0] + x[1] + x[2]) + l0 * x[1] * x[2], // (3,0)
            s * x[0] + l0 * x[0] * x[2],                       // (3,1)
            s * x[0] + l0 * x[0] * x[1],                       // (3,2)
            l1 * 2.0,                                          // (3,3)
        ]);
        Ok(())
    }
}

fn main() {
    let mut problem = Hs071;

    // Compare the hand-written derivatives with finite differences before solving.
    match check_derivatives(&mut problem, &[1.0, 5.0, 5.0, 1.0], &CheckSettings::default()) {
        Ok(report) => print!("{report}"),
        Err(e) => {
            eprintln!("derivative check: {e}");
            std::process::exit(1);
        }
    }

    let options = Options {
        print_log: true,
        ..Options::default()
    };
    let solution = match Solver::new(options) {
        Ok(mut solver) => solver.solve(&mut problem),
        Err(e) => {
            eprintln!("options: {e}");
            std::process::exit(1);
        }
    };

    println!("status:     {}", solution.status);
    println!("objective:  {:.10}", solution.objective);
    println!("x:          {:.8?}", solution.x);
    println!("lambda:     {:.8?}", solution.lambda);
    println!("iterations: {}", solution.stats.iterations);
    if solution.status != Status::Optimal {
        std::process::exit(1);
    }
}
