//! Cubic splines through `(s_i, y_i)` with vector values, equal to
//! `scipy.interpolate.CubicSpline` for the same boundary conditions.

use crate::error::PathError;

/// Boundary condition at both ends of a cubic spline.
#[derive(Clone, Debug, PartialEq)]
pub enum BoundaryCondition {
    /// Third derivative continuous at the second and the second-to-last knots (scipy's
    /// default). Two knots give a line, three a parabola.
    NotAKnot,
    /// Given first derivatives at the start and the end (one value per coordinate).
    Clamped { start: Vec<f64>, end: Vec<f64> },
    /// Zero second derivative at both ends.
    Natural,
}

/// A piecewise-cubic `y(s)` in `R^n`, twice continuously differentiable.
#[derive(Clone, Debug)]
pub struct CubicSpline {
    knots: Vec<f64>,
    dim: usize,
    /// Per segment the coefficients `c0, c1, c2, c3` of `y = c0 + c1 d + c2 d² + c3 d³`,
    /// `d = s - s_i`, each for every coordinate in turn: `c_p` of coordinate `j` at index
    /// `(segment * 4 + p) * dim + j` (so that an evaluation runs over the coordinates).
    coeffs: Vec<f64>,
}

impl CubicSpline {
    /// Fits the spline. `values` holds `knots.len()` rows of `dim` values, row-major.
    pub fn new(
        knots: &[f64],
        values: &[f64],
        dim: usize,
        bc: &BoundaryCondition,
    ) -> Result<CubicSpline, PathError> {
        let n = knots.len();
        if n < 2 {
            return Err(PathError::TooFewPoints(n));
        }
        if dim == 0 || values.len() != n * dim {
            return Err(PathError::Shape(format!(
                "{} values for {n} knots of dimension {dim}",
                values.len()
            )));
        }
        if let Some(i) = knots.iter().chain(values).position(|x| !x.is_finite()) {
            return Err(PathError::NonFinite(if i < n {
                format!("s[{i}]")
            } else {
                format!("waypoint value {}", i - n)
            }));
        }
        if let Some(i) = knots.windows(2).position(|w| w[1] <= w[0]) {
            return Err(PathError::NotIncreasing {
                index: i + 1,
                previous: knots[i],
                value: knots[i + 1],
            });
        }
        if let BoundaryCondition::Clamped { start, end } = bc {
            if start.len() != dim || end.len() != dim {
                return Err(PathError::Shape(format!(
                    "clamped derivatives need {dim} values at each end"
                )));
            }
            if start.iter().chain(end).any(|x| !x.is_finite()) {
                return Err(PathError::NonFinite("clamped end derivative".into()));
            }
        }
        let mut coeffs = vec![0.0; (n - 1) * dim * 4];
        let mut column = vec![0.0; n];
        let mut slopes = vec![0.0; n];
        let mut work = Tridiagonal::new(n);
        for j in 0..dim {
            for i in 0..n {
                column[i] = values[i * dim + j];
            }
            let bc_j = match bc {
                BoundaryCondition::NotAKnot => Bc::NotAKnot,
                BoundaryCondition::Natural => Bc::Natural,
                BoundaryCondition::Clamped { start, end } => Bc::Clamped(start[j], end[j]),
            };
            solve_slopes(knots, &column, bc_j, &mut work, &mut slopes);
            for i in 0..n - 1 {
                let h = knots[i + 1] - knots[i];
                let d = (column[i + 1] - column[i]) / h;
                let (m0, m1) = (slopes[i], slopes[i + 1]);
                let k = i * 4 * dim + j;
                coeffs[k] = column[i];
                coeffs[k + dim] = m0;
                coeffs[k + 2 * dim] = (3.0 * d - 2.0 * m0 - m1) / h;
                coeffs[k + 3 * dim] = (m0 + m1 - 2.0 * d) / (h * h);
            }
        }
        Ok(CubicSpline {
            knots: knots.to_vec(),
            dim,
            coeffs,
        })
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The segment holding `s` (clamped to the ends: the end cubics extrapolate).
    #[inline]
    pub fn segment(&self, s: f64) -> usize {
        let n = self.knots.len();
        match self.knots[1..n - 1]
            .binary_search_by(|k| k.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i + 1,
            Err(i) => i,
        }
    }

    /// `y(s)`, `y'(s)` and `y''(s)` into the three slices (length `dim`).
    #[inline]
    pub fn eval(&self, s: f64, y: &mut [f64], dy: &mut [f64], ddy: &mut [f64]) {
        self.eval_on(self.segment(s), s, y, dy, ddy);
    }

    /// [`CubicSpline::eval`] at every `s` of `ss` into the slices (`ss.len()` rows of `dim`,
    /// row-major), finding the segments in one sweep where `ss` ascends. `y` or `ddy` may be
    /// empty: then they are not evaluated.
    pub fn eval_many(&self, ss: &[f64], y: &mut [f64], dy: &mut [f64], ddy: &mut [f64]) {
        match (y.is_empty(), ddy.is_empty()) {
            (false, false) => self.eval_many_of::<true, true>(ss, y, dy, ddy),
            (false, true) => self.eval_many_of::<true, false>(ss, y, dy, ddy),
            (true, false) => self.eval_many_of::<false, true>(ss, y, dy, ddy),
            (true, true) => self.eval_many_of::<false, false>(ss, y, dy, ddy),
        }
    }

    /// [`CubicSpline::eval_many`] of `y` if `Y`, `y'`, and `y''` if `DDY`.
    fn eval_many_of<const Y: bool, const DDY: bool>(
        &self,
        ss: &[f64],
        y: &mut [f64],
        dy: &mut [f64],
        ddy: &mut [f64],
    ) {
        let dim = self.dim;
        let (mut i, mut start) = (0, 0);
        while start < ss.len() {
            // The run of points from `start` in one segment.
            i = self.sweep(i, ss[start]);
            let end = start
                + 1
                + ss[start + 1..]
                    .iter()
                    .take_while(|&&s| self.sweep(i, s) == i)
                    .count();
            let powers = self.powers(i);
            for (k, (&s, dy)) in ss[start..end]
                .iter()
                .zip(dy[start * dim..end * dim].chunks_exact_mut(dim))
                .enumerate()
            {
                let at = (start + k) * dim;
                let y = if Y { &mut y[at..at + dim] } else { &mut [] };
                let ddy = if DDY { &mut ddy[at..at + dim] } else { &mut [] };
                cubics::<Y, DDY>(powers, s - self.knots[i], y, dy, ddy);
            }
            start = end;
        }
    }

    /// The segment of `s` in a sweep that was at segment `i`: onwards while `s` ascends.
    #[inline]
    fn sweep(&self, i: usize, s: f64) -> usize {
        let last = self.knots.len() - 2;
        let mut i = if s < self.knots[i] {
            self.segment(s)
        } else {
            i
        };
        while i < last && self.knots[i + 1] <= s {
            i += 1;
        }
        i
    }

    /// Segment `i`'s cubics at `s`.
    #[inline(always)]
    fn eval_on(&self, i: usize, s: f64, y: &mut [f64], dy: &mut [f64], ddy: &mut [f64]) {
        let dim = self.dim;
        cubics::<true, true>(
            self.powers(i),
            s - self.knots[i],
            &mut y[..dim],
            &mut dy[..dim],
            &mut ddy[..dim],
        );
    }

    /// `[y, y', y'', y''']` at `s` of the first `out.len()` coordinates, on the segment of
    /// [`CubicSpline::third`] (at a knot, `y'''` is the limit from `toward`'s side).
    pub fn jets(&self, s: f64, toward: f64, out: &mut [[f64; 4]]) {
        let i = self.segment(s + 1e-9 * (toward - s));
        let d = s - self.knots[i];
        let [c0, c1, c2, c3] = self.powers(i);
        let count = self.dim.min(out.len());
        for (j, jet) in out[..count].iter_mut().enumerate() {
            *jet = [
                c0[j] + d * (c1[j] + d * (c2[j] + d * c3[j])),
                c1[j] + d * (2.0 * c2[j] + 3.0 * d * c3[j]),
                2.0 * c2[j] + 6.0 * d * c3[j],
                6.0 * c3[j],
            ];
        }
    }

    /// `y'''(s)` into `dddy` (length `dim`): constant on each segment, taken on the segment
    /// that holds `s + 1e-9 (toward − s)`, so at a knot it is the limit from `toward`'s side.
    pub fn third(&self, s: f64, toward: f64, dddy: &mut [f64]) {
        let i = self.segment(s + 1e-9 * (toward - s));
        for (out, c3) in dddy[..self.dim].iter_mut().zip(self.powers(i)[3]) {
            *out = 6.0 * c3;
        }
    }

    /// Segment `i`'s coefficients of `d⁰, d¹, d², d³`, each for every coordinate.
    #[inline(always)]
    fn powers(&self, i: usize) -> [&[f64]; 4] {
        let dim = self.dim;
        let coeffs = &self.coeffs[i * 4 * dim..(i + 1) * 4 * dim];
        [
            &coeffs[..dim],
            &coeffs[dim..2 * dim],
            &coeffs[2 * dim..3 * dim],
            &coeffs[3 * dim..],
        ]
    }
}

/// The cubics with coefficients `c` (see [`CubicSpline::powers`]) at `d` from their knot (into
/// `y` if `Y`), with their first derivatives and (into `ddy` if `DDY`) their second, over the
/// coordinates (two at a time where they vectorise).
#[inline(always)]
fn cubics<const Y: bool, const DDY: bool>(
    c: [&[f64]; 4],
    d: f64,
    y: &mut [f64],
    dy: &mut [f64],
    ddy: &mut [f64],
) {
    let [c0, c1, c2, c3] = c;
    for j in 0..c0.len() {
        if Y {
            y[j] = c0[j] + d * (c1[j] + d * (c2[j] + d * c3[j]));
        }
        dy[j] = c1[j] + d * (2.0 * c2[j] + 3.0 * d * c3[j]);
        if DDY {
            ddy[j] = 2.0 * c2[j] + 6.0 * d * c3[j];
        }
    }
}

#[derive(Clone, Copy)]
enum Bc {
    NotAKnot,
    Natural,
    Clamped(f64, f64),
}

/// Scratch for the tridiagonal solve (sub, main, super diagonals and right-hand side).
struct Tridiagonal {
    lower: Vec<f64>,
    main: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
}

impl Tridiagonal {
    fn new(n: usize) -> Self {
        Tridiagonal {
            lower: vec![0.0; n],
            main: vec![0.0; n],
            upper: vec![0.0; n],
            rhs: vec![0.0; n],
        }
    }

    /// Thomas algorithm, in place; the solution ends in `out`.
    fn solve(&mut self, out: &mut [f64]) {
        let n = out.len();
        for i in 1..n {
            let w = self.lower[i] / self.main[i - 1];
            self.main[i] -= w * self.upper[i - 1];
            self.rhs[i] -= w * self.rhs[i - 1];
        }
        out[n - 1] = self.rhs[n - 1] / self.main[n - 1];
        for i in (0..n - 1).rev() {
            out[i] = (self.rhs[i] - self.upper[i] * out[i + 1]) / self.main[i];
        }
    }
}

/// The knot slopes of the interpolating cubic, as scipy computes them: continuity of the
/// second derivative at interior knots, one boundary equation at each end.
fn solve_slopes(x: &[f64], y: &[f64], bc: Bc, t: &mut Tridiagonal, slopes: &mut [f64]) {
    let n = x.len();
    let h = |i: usize| x[i + 1] - x[i];
    let d = |i: usize| (y[i + 1] - y[i]) / h(i);
    if n == 2 {
        // A line, except clamped ends: the Hermite cubic with both slopes given.
        match bc {
            Bc::Clamped(a, b) => {
                slopes[0] = a;
                slopes[1] = b;
            }
            Bc::NotAKnot => slopes.iter_mut().for_each(|m| *m = d(0)),
            Bc::Natural => slopes.iter_mut().for_each(|m| *m = d(0)),
        }
        return;
    }
    if n == 3 && matches!(bc, Bc::NotAKnot) {
        // The parabola through the three points.
        let (h0, h1) = (h(0), h(1));
        let c2 = (d(1) - d(0)) / (h0 + h1);
        slopes[0] = d(0) - c2 * h0;
        slopes[1] = d(0) + c2 * h0;
        slopes[2] = d(1) + c2 * h1;
        return;
    }
    // Interior rows: h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i d_{i-1} +
    // h_{i-1} d_i).
    for i in 1..n - 1 {
        let (hp, hi) = (h(i - 1), h(i));
        t.lower[i] = hi;
        t.main[i] = 2.0 * (hp + hi);
        t.upper[i] = hp;
        t.rhs[i] = 3.0 * (hi * d(i - 1) + hp * d(i));
    }
    match bc {
        Bc::Natural => {
            t.main[0] = 2.0;
            t.upper[0] = 1.0;
            t.rhs[0] = 3.0 * d(0);
            t.lower[n - 1] = 1.0;
            t.main[n - 1] = 2.0;
            t.rhs[n - 1] = 3.0 * d(n - 2);
        }
        Bc::Clamped(a, b) => {
            t.main[0] = 1.0;
            t.upper[0] = 0.0;
            t.rhs[0] = a;
            t.lower[n - 1] = 0.0;
            t.main[n - 1] = 1.0;
            t.rhs[n - 1] = b;
        }
        Bc::NotAKnot => {
            // scipy's not-a-knot end rows (already eliminated to two unknowns each).
            let (h0, h1) = (h(0), h(1));
            t.main[0] = h1;
            t.upper[0] = h0 + h1;
            t.rhs[0] = ((h0 + 2.0 * (h0 + h1)) * h1 * d(0) + h0 * h0 * d(1)) / (h0 + h1);
            let (hn2, hn3) = (h(n - 2), h(n - 3));
            t.lower[n - 1] = hn2 + hn3;
            t.main[n - 1] = hn3;
            t.rhs[n - 1] =
                (hn2 * hn2 * d(n - 3) + (2.0 * (hn3 + hn2) + hn2) * hn3 * d(n - 2)) / (hn3 + hn2);
        }
    }
    t.solve(slopes);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fit(x: &[f64], y: &[f64], bc: BoundaryCondition) -> CubicSpline {
        CubicSpline::new(x, y, 1, &bc).unwrap()
    }

    #[test]
    fn reproduces_a_cubic_exactly_with_not_a_knot() {
        let f = |s: f64| 1.0 - 2.0 * s + 0.5 * s * s + 0.3 * s * s * s;
        let x = [0.0, 0.4, 1.1, 1.5, 2.7, 3.0];
        let y: Vec<f64> = x.iter().map(|&s| f(s)).collect();
        let sp = fit(&x, &y, BoundaryCondition::NotAKnot);
        let (mut a, mut b, mut c) = ([0.0], [0.0], [0.0]);
        for s in [0.1, 0.9, 2.0, 2.95] {
            sp.eval(s, &mut a, &mut b, &mut c);
            assert!((a[0] - f(s)).abs() < 1e-12);
            assert!((b[0] - (-2.0 + s + 0.9 * s * s)).abs() < 1e-11);
            assert!((c[0] - (1.0 + 1.8 * s)).abs() < 1e-10);
        }
    }

    #[test]
    fn eval_many_equals_eval_in_any_order() {
        let x = [0.0, 0.4, 1.1, 1.5, 2.7, 3.0];
        let y: Vec<f64> = x.iter().flat_map(|&s: &f64| [s.sin(), s * s, -s]).collect();
        let spline = CubicSpline::new(&x, &y, 3, &BoundaryCondition::NotAKnot).unwrap();
        // Ascending with the knots themselves and both ends extrapolated, then shuffled.
        let mut ss: Vec<f64> = (-3..=33).map(|k| k as f64 * 0.1).chain(x).collect();
        ss.sort_by(f64::total_cmp);
        let shuffled: Vec<f64> = (0..ss.len()).map(|k| ss[(k * 17) % ss.len()]).collect();
        for ss in [ss, shuffled] {
            let (mut q, mut qs, mut qss) = (
                vec![0.0; 3 * ss.len()],
                vec![0.0; 3 * ss.len()],
                vec![0.0; 3 * ss.len()],
            );
            spline.eval_many(&ss, &mut q, &mut qs, &mut qss);
            for (i, &s) in ss.iter().enumerate() {
                let (mut a, mut b, mut c) = ([0.0; 3], [0.0; 3], [0.0; 3]);
                spline.eval(s, &mut a, &mut b, &mut c);
                assert_eq!(
                    (
                        &q[3 * i..3 * i + 3],
                        &qs[3 * i..3 * i + 3],
                        &qss[3 * i..3 * i + 3]
                    ),
                    (&a[..], &b[..], &c[..]),
                    "s = {s}"
                );
            }
            // Without y, or y'', or both: the same y' (and y'').
            for (with_y, with_ddy) in [(false, true), (true, false), (false, false)] {
                let (mut y, mut dy, mut ddy) = (
                    vec![0.0; if with_y { q.len() } else { 0 }],
                    vec![0.0; qs.len()],
                    vec![0.0; if with_ddy { qss.len() } else { 0 }],
                );
                spline.eval_many(&ss, &mut y, &mut dy, &mut ddy);
                assert_eq!(dy, qs);
                assert!(
                    if with_y { y == q } else { y.is_empty() }
                        && if with_ddy { ddy == qss } else { ddy.is_empty() }
                );
            }
        }
    }

    #[test]
    fn natural_and_clamped_ends() {
        let x = [0.0, 1.0, 2.5, 3.0];
        let y = [0.0, 1.0, -1.0, 0.5];
        let (mut a, mut b, mut c) = ([0.0], [0.0], [0.0]);
        let nat = fit(&x, &y, BoundaryCondition::Natural);
        for s in [0.0, 3.0] {
            nat.eval(s, &mut a, &mut b, &mut c);
            assert!(c[0].abs() < 1e-12);
        }
        let cl = fit(
            &x,
            &y,
            BoundaryCondition::Clamped {
                start: vec![0.5],
                end: vec![-2.0],
            },
        );
        cl.eval(0.0, &mut a, &mut b, &mut c);
        assert!((b[0] - 0.5).abs() < 1e-12);
        cl.eval(3.0, &mut a, &mut b, &mut c);
        assert!((b[0] + 2.0).abs() < 1e-12);
        // Interpolation and C2 continuity at a knot.
        let (mut l, mut r) = (([0.0], [0.0], [0.0]), ([0.0], [0.0], [0.0]));
        cl.eval(2.5 - 1e-9, &mut l.0, &mut l.1, &mut l.2);
        cl.eval(2.5, &mut r.0, &mut r.1, &mut r.2);
        assert!((r.0[0] + 1.0).abs() < 1e-14);
        assert!((l.2[0] - r.2[0]).abs() < 1e-6);
    }

    #[test]
    fn bad_knots_are_errors() {
        assert!(matches!(
            CubicSpline::new(&[0.0], &[1.0], 1, &BoundaryCondition::NotAKnot),
            Err(PathError::TooFewPoints(1))
        ));
        assert!(matches!(
            CubicSpline::new(
                &[0.0, 1.0, 1.0],
                &[1.0, 2.0, 3.0],
                1,
                &BoundaryCondition::NotAKnot
            ),
            Err(PathError::NotIncreasing { index: 2, .. })
        ));
        assert!(matches!(
            CubicSpline::new(
                &[0.0, 1.0],
                &[1.0, f64::NAN],
                1,
                &BoundaryCondition::NotAKnot
            ),
            Err(PathError::NonFinite(_))
        ));
    }
}
