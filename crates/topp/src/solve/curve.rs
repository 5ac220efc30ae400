//! The maximum velocity curve: at each grid point the largest `ṡ²` for which some `s̈`
//! satisfies the point's own rows (`docs/method.md` §7).

use crate::feasible::{x_upper, Infeasible};
use crate::stages::StageLines;

/// The curve's values as far as known. A point's value comes from its own LP when a pass
/// first needs it, or from the constant-`s̈` backward pass, whose stage LP finds it wherever
/// the stage holds at the point's own bound on `ṡ²` (one LP fewer at most points).
pub(super) struct Curve {
    x: Vec<Option<f64>>,
}

impl Curve {
    /// Nothing known yet on a grid of `points` points.
    pub fn new(points: usize) -> Curve {
        Curve {
            x: vec![None; points],
        }
    }

    pub fn known(&self, i: usize) -> bool {
        self.x[i].is_some()
    }

    /// The curve at point `i` is `x`, if it was not known.
    pub fn note(&mut self, i: usize, x: f64) {
        self.x[i].get_or_insert(x);
    }

    /// The curve at point `i`: known, or point `i`'s LP.
    pub fn at(&mut self, i: usize, compiled: &StageLines) -> Result<f64, Infeasible> {
        if let Some(x) = self.x[i] {
            return Ok(x);
        }
        let x = own_top(compiled, i)?;
        self.x[i] = Some(x);
        Ok(x)
    }

    /// Every point's value, with the LPs of those not yet known.
    pub fn complete(mut self, compiled: &StageLines) -> Result<Vec<f64>, (usize, Infeasible)> {
        for i in 0..self.x.len() {
            self.at(i, compiled).map_err(|e| (i, e))?;
        }
        Ok(self.x.into_iter().flatten().collect())
    }
}

/// The first of the points `0..points` whose own rows have no feasible `ṡ²`, and their row.
pub(super) fn first_failing(compiled: &StageLines, points: usize) -> Option<(usize, Infeasible)> {
    (0..points).find_map(|i| own_top(compiled, i).err().map(|e| (i, e)))
}

/// The largest `ṡ²` that point `i`'s own rows allow.
fn own_top(compiled: &StageLines, i: usize) -> Result<f64, Infeasible> {
    x_upper(&compiled.point(i), 0.0, f64::INFINITY)
}
