//! Small dense LPs and QPs on Clarabel, with the solver kept between calls of one shape.
//!
//! `min ½ zᵀ diag(p) z + qᵀ z  s.t.  A_eq z = b_eq,  A_in z ≤ b_in`, `A` row-major with the
//! equality rows first. The first call builds a Clarabel solver with a dense sparsity pattern
//! (presolve off, zeros kept); later calls of the same shape only update `A`, `b` and `q`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// The outcome of one solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Solved,
    Infeasible,
    Unbounded,
    Failed,
}

/// A reusable dense problem of fixed shape.
pub struct DenseProblem {
    n: usize,
    m_eq: usize,
    m_in: usize,
    p_diag: Option<Vec<f64>>,
    solver: Option<DefaultSolver<f64>>,
    /// Column-major values of `A` (the dense pattern).
    values: Vec<f64>,
    /// The last solution.
    pub z: Vec<f64>,
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_iter(100)
        .build()
        .expect("valid Clarabel settings")
}

impl DenseProblem {
    /// A problem with `n` variables, `m_eq` equality and `m_in` inequality rows; `p_diag` the
    /// diagonal of the quadratic cost (`None` for an LP).
    pub fn new(n: usize, m_eq: usize, m_in: usize, p_diag: Option<Vec<f64>>) -> DenseProblem {
        DenseProblem {
            n,
            m_eq,
            m_in,
            p_diag,
            solver: None,
            values: vec![0.0; n * (m_eq + m_in)],
            z: vec![0.0; n],
        }
    }

    pub fn shape(&self) -> (usize, usize, usize) {
        (self.n, self.m_eq, self.m_in)
    }

    /// Solves with cost `q`, constraint matrix `a` (row-major, `(m_eq + m_in) x n`) and right
    /// side `b`; the solution is in `self.z` when the outcome is [`Outcome::Solved`].
    pub fn solve(&mut self, q: &[f64], a: &[f64], b: &[f64]) -> Outcome {
        let (n, m) = (self.n, self.m_eq + self.m_in);
        debug_assert_eq!(a.len(), m * n);
        for c in 0..n {
            for r in 0..m {
                self.values[c * m + r] = a[r * n + c];
            }
        }
        let updated = match self.solver.as_mut() {
            Some(s) => {
                s.update_A(&self.values).is_ok()
                    && s.update_b(&b.to_vec()).is_ok()
                    && s.update_q(&q.to_vec()).is_ok()
            }
            None => false,
        };
        if !updated {
            let colptr = (0..=n).map(|c| c * m).collect();
            let rowval = (0..n).flat_map(|_| 0..m).collect();
            let a_csc = CscMatrix::new(m, n, colptr, rowval, self.values.clone());
            let p = match &self.p_diag {
                Some(d) => CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), d.clone()),
                None => CscMatrix::zeros((n, n)),
            };
            let mut cones = Vec::with_capacity(2);
            if self.m_eq > 0 {
                cones.push(SupportedConeT::ZeroConeT(self.m_eq));
            }
            if self.m_in > 0 {
                cones.push(SupportedConeT::NonnegativeConeT(self.m_in));
            }
            match DefaultSolver::new(&p, q, &a_csc, b, &cones, settings()) {
                Ok(s) => self.solver = Some(s),
                Err(_) => return Outcome::Failed,
            }
        }
        self.finish()
    }

    fn finish(&mut self) -> Outcome {
        let solver = self.solver.as_mut().expect("a solver was built");
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                self.z.copy_from_slice(&solver.solution.x);
                Outcome::Solved
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Outcome::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Outcome::Unbounded,
            _ => Outcome::Failed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lp_and_qp_with_reuse() {
        // max x + y s.t. x + 2y ≤ 4, 3x + y ≤ 6, x, y ≥ 0: optimum (1.6, 1.2).
        let mut lp = DenseProblem::new(2, 0, 4, None);
        let a = [1.0, 2.0, 3.0, 1.0, -1.0, 0.0, 0.0, -1.0];
        assert_eq!(
            lp.solve(&[-1.0, -1.0], &a, &[4.0, 6.0, 0.0, 0.0]),
            Outcome::Solved
        );
        assert!(
            (lp.z[0] - 1.6).abs() < 1e-8 && (lp.z[1] - 1.2).abs() < 1e-8,
            "{:?}",
            lp.z
        );
        // Same shape, new data: max x.
        assert_eq!(
            lp.solve(&[-1.0, 0.0], &a, &[4.0, 6.0, 0.0, 0.0]),
            Outcome::Solved
        );
        assert!((lp.z[0] - 2.0).abs() < 1e-8);
        // Infeasible: x + 2y ≤ −1 with x, y ≥ 0.
        let b = [-1.0, 6.0, 0.0, 0.0];
        assert_eq!(lp.solve(&[-1.0, 0.0], &a, &b), Outcome::Infeasible);
        // Unbounded: max x with only x ≥ 0, y ≥ 0.
        let mut free = DenseProblem::new(2, 0, 2, None);
        assert_eq!(
            free.solve(&[-1.0, 0.0], &[-1.0, 0.0, 0.0, -1.0], &[0.0, 0.0]),
            Outcome::Unbounded
        );
        // QP: min ½|z|² s.t. z0 + z1 = 2, z0 ≤ 0.5: (0.5, 1.5).
        let mut qp = DenseProblem::new(2, 1, 1, Some(vec![1.0, 1.0]));
        assert_eq!(
            qp.solve(&[0.0, 0.0], &[1.0, 1.0, 1.0, 0.0], &[2.0, 0.5]),
            Outcome::Solved
        );
        assert!(
            (qp.z[0] - 0.5).abs() < 1e-8 && (qp.z[1] - 1.5).abs() < 1e-8,
            "{:?}",
            qp.z
        );
    }
}
