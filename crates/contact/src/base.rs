//! The base equations `J_Cuᵀ f = w` of one phase at one point, solved once: a QR factorization
//! of `J_Cu` gives the minimum-norm solution `f = Q1 R11⁻ᵀ w` (`Q1`: the first 6 columns
//! of `Q`) and an orthonormal basis `N` of the nullspace of `J_Cuᵀ` (the other `3k − 6`), so
//! every solution is `f_p(w) + N z`, with `f_p ⟂ N`.

use crate::system::PhaseSystem;

#[derive(Clone, Default)]
pub struct BaseSolution {
    /// `3k`, and `3k − 6` (the nullspace dimension).
    pub cols: usize,
    pub free: usize,
    q1: Vec<f64>,
    r11: [[f64; 6]; 6],
    /// `N`, row-major `3k x (3k − 6)`.
    pub nullspace: Vec<f64>,
    /// Scratch: the matrix being factored (then `Q`), the Householder vectors, one row of
    /// `vᵀ Q`.
    work: Vec<f64>,
    reflectors: Vec<f64>,
    column: Vec<f64>,
}

impl BaseSolution {
    /// Factors the base equations of `sys`; false if `J_Cu` has rank < 6 (the contacts cannot
    /// carry an arbitrary wrench, e.g. fewer than three points). Householder QR of `J_Cu`
    /// (`3k x 6`) in the workspace's own buffers: `Q = H_0 ⋯ H_5`, whose first six columns are
    /// `Q1` and the others the nullspace basis.
    pub fn factor(&mut self, sys: &PhaseSystem) -> bool {
        let m = 3 * sys.k;
        if m < 6 {
            return false;
        }
        // A = J_Cu, column-major m x 6: column r of A is row r of J_Cuᵀ.
        let a = &mut self.work;
        a.clear();
        a.extend_from_slice(&sys.jut[..6 * m]);
        let v = &mut self.reflectors;
        v.clear();
        v.resize(6 * m, 0.0);
        let mut diag = [0.0f64; 6];
        for j in 0..6 {
            let col = j * m;
            let norm = a[col + j..col + m]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
            let alpha = if a[col + j] > 0.0 { -norm } else { norm };
            diag[j] = alpha;
            // v = x − α e_1, normalized; H = I − 2 v vᵀ maps x to α e_1.
            let vj = &mut v[j * m..(j + 1) * m];
            vj[j..].copy_from_slice(&a[col + j..col + m]);
            vj[j] -= alpha;
            let vnorm = vj[j..].iter().map(|x| x * x).sum::<f64>().sqrt();
            if vnorm > 0.0 {
                vj[j..].iter_mut().for_each(|x| *x /= vnorm);
            }
            for c in j..6 {
                let column = &mut a[c * m + j..(c + 1) * m];
                let dot: f64 = vj[j..].iter().zip(&*column).map(|(v, x)| v * x).sum();
                let twice = 2.0 * dot;
                column
                    .iter_mut()
                    .zip(&vj[j..])
                    .for_each(|(x, v)| *x -= twice * v);
            }
        }
        let diag_max = diag.iter().fold(0.0f64, |x, d| x.max(d.abs()));
        if diag.iter().any(|d| d.abs() <= 1e-10 * diag_max.max(1e-300)) {
            return false;
        }
        self.cols = m;
        self.free = m - 6;
        self.r11 = std::array::from_fn(|i| {
            std::array::from_fn(|j| if j >= i { a[j * m + i] } else { 0.0 })
        });
        // Q = H_0 (H_1 (⋯ (H_5 I))), row-major in `work`, the last reflector first. H_j
        // touches rows j.. only, and there only columns j.. differ from the identity's, so it
        // is a rank-one update of those rows: y = v_jᵀ Q, then Q −= 2 v_j y (sweeps along
        // rows, which vectorize; a reflector applied to each column of Q took 1.5 times as
        // long on G1's 24 rows, docs/performance.md).
        let q = &mut self.work;
        q.clear();
        q.resize(m * m, 0.0);
        (0..m).for_each(|i| q[i * m + i] = 1.0);
        let y = &mut self.column;
        for j in (0..6).rev() {
            let vj = &v[j * m..(j + 1) * m];
            y.clear();
            y.resize(m - j, 0.0);
            for r in j..m {
                let row = &q[r * m + j..(r + 1) * m];
                y.iter_mut().zip(row).for_each(|(y, q)| *y += vj[r] * q);
            }
            for r in j..m {
                let f = 2.0 * vj[r];
                let row = &mut q[r * m + j..(r + 1) * m];
                row.iter_mut().zip(y.iter()).for_each(|(q, y)| *q -= f * y);
            }
        }
        self.q1.clear();
        self.nullspace.clear();
        for row in q.chunks_exact(m) {
            self.q1.extend_from_slice(&row[..6]);
            self.nullspace.extend_from_slice(&row[6..]);
        }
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
        out.extend((0..self.cols).map(|r| {
            fp[r]
                + (0..self.free)
                    .map(|j| self.nullspace[r * self.free + j] * z[j])
                    .sum::<f64>()
        }));
    }

    /// `A N` into `out` (row-major `rows x free`) for `A` row-major `rows x 3k`.
    pub fn times_nullspace(&self, a: &[f64], rows: usize, out: &mut Vec<f64>) {
        let (cols, free) = (self.cols, self.free);
        out.clear();
        out.resize(rows * free, 0.0);
        for (l, out_l) in out.chunks_exact_mut(free.max(1)).take(rows).enumerate() {
            for (r, &a_lr) in a[l * cols..(l + 1) * cols].iter().enumerate() {
                if a_lr != 0.0 {
                    let n_r = &self.nullspace[r * free..(r + 1) * free];
                    out_l.iter_mut().zip(n_r).for_each(|(o, n)| *o += a_lr * n);
                }
            }
        }
    }
}
