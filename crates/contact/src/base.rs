//! The base equations `J_Cuᵀ f = w` of one phase at one point, solved once: a QR factorization
//! of `[J_Cu | I]` gives the minimum-norm solution `f = Q1 R11⁻ᵀ w` (`Q1`: the first 6 columns
//! of `Q`) and an orthonormal basis `N` of the nullspace of `J_Cuᵀ` (the other `3k − 6`), so
//! every solution is `f_p(w) + N z`, with `f_p ⟂ N`.

use crate::system::PhaseSystem;
use nalgebra::DMatrix;

#[derive(Default)]
pub struct BaseSolution {
    /// `3k`, and `3k − 6` (the nullspace dimension).
    pub cols: usize,
    pub free: usize,
    q1: Vec<f64>,
    r11: [[f64; 6]; 6],
    /// `N`, row-major `3k x (3k − 6)`.
    pub nullspace: Vec<f64>,
}

impl BaseSolution {
    /// Factors the base equations of `sys`; false if `J_Cu` has rank < 6 (the contacts cannot
    /// carry an arbitrary wrench, e.g. fewer than three points).
    pub fn factor(&mut self, sys: &PhaseSystem) -> bool {
        let cols = 3 * sys.k;
        if cols < 6 {
            return false;
        }
        let aug = DMatrix::from_fn(cols, 6 + cols, |r, c| if c < 6 { sys.jut[c * cols + r] } else if c - 6 == r { 1.0 } else { 0.0 });
        let qr = aug.qr();
        let (q, r) = (qr.q(), qr.r());
        let diag_max = (0..6).map(|i| r[(i, i)].abs()).fold(0.0, f64::max);
        if (0..6).any(|i| r[(i, i)].abs() <= 1e-10 * diag_max.max(1e-300)) {
            return false;
        }
        self.cols = cols;
        self.free = cols - 6;
        self.r11 = std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]));
        self.q1.clear();
        self.q1.extend((0..cols).flat_map(|i| (0..6).map(move |j| (i, j))).map(|(i, j)| q[(i, j)]));
        self.nullspace.clear();
        self.nullspace.extend((0..cols).flat_map(|i| (6..cols).map(move |j| (i, j))).map(|(i, j)| q[(i, j)]));
        true
    }

    /// The minimum-norm solution of `J_Cuᵀ f = w` into `out` (`3k`).
    pub fn min_norm(&self, w: &[f64], out: &mut Vec<f64>) {
        let mut y = [0.0; 6];
        for i in 0..6 {
            let s: f64 = (0..i).map(|j| self.r11[j][i] * y[j]).sum();
            y[i] = (w[i] - s) / self.r11[i][i];
        }
        out.clear();
        out.extend((0..self.cols).map(|r| (0..6).map(|j| self.q1[r * 6 + j] * y[j]).sum::<f64>()));
    }

    /// `f_p + N z` into `out`.
    pub fn with_nullspace(&self, fp: &[f64], z: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.cols).map(|r| fp[r] + (0..self.free).map(|j| self.nullspace[r * self.free + j] * z[j]).sum::<f64>()));
    }

    /// Column `j` of `N` into `out`.
    pub fn nullspace_column(&self, j: usize, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.cols).map(|r| self.nullspace[r * self.free + j]));
    }
}
