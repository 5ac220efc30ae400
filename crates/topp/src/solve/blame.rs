//! Which row an infeasible problem is reported at: the first point whose own rows fail, if
//! any; otherwise the row that fails the stage, numbered as the stage's rows are (point `i`'s
//! `0..m`, `m` more per later point of the stage, then the middles', then `ṡ²` at its end,
//! then the points' inside its segments).

use crate::error::RetimeError;
use crate::feasible::Infeasible;
use crate::rows::RowTable;

/// Names the rows of the stages between `nodes` (see the module doc).
pub(super) struct Blame<'a> {
    pub table: &'a RowTable,
    pub grid: &'a [f64],
    pub nodes: &'a [usize],
}

impl Blame<'_> {
    /// Point `i`'s own rows fail (row `e.row` of the point, `None`: no row to name).
    pub fn point(&self, i: usize, e: Infeasible) -> RetimeError {
        let constraint = match e.row {
            Some(k) if k < self.table.m => self.table.label(k).to_string(),
            Some(_) => "reaching the rest of the path".to_string(),
            None => "the boundary velocity".to_string(),
        };
        self.error(i, constraint, String::new())
    }

    /// The boundary velocity at point `i` is outside what its rows allow (`why` says how).
    pub fn boundary(&self, i: usize, why: String) -> RetimeError {
        self.error(i, "the boundary velocity".to_string(), why)
    }

    /// The stage from node `i` fails on row `e.row` of the stage; where no row of its own
    /// does (its end bounds), a row that fails at rest here or at the next point is named.
    pub fn stage(&self, i: usize, e: Infeasible) -> RetimeError {
        let (table, m, m_mid) = (self.table, self.table.m, self.table.m_mid);
        let n = self.grid.len() - 1;
        // Segments from i to the next node.
        let span = self
            .nodes
            .iter()
            .position(|&j| j > i)
            .map_or(1, |p| self.nodes[p] - i);
        let constraint = match e.row {
            Some(k) if k < m => table.label(k).to_string(),
            Some(k) if k < (span + 1) * m => {
                format!("{} (at the next grid point)", table.label(k % m))
            }
            Some(k) if k < (span + 1) * m + span * m_mid => table
                .mid_label((k - (span + 1) * m) % m_mid.max(1))
                .to_string(),
            Some(k) if k >= (span + 1) * m + span * m_mid + 2 => {
                let inside = k - ((span + 1) * m + span * m_mid + 2);
                table.inside_label(inside % table.inside_m().max(1))
            }
            _ => match (
                self.violated_at_rest(i),
                self.violated_at_rest((i + 1).min(n)),
            ) {
                (Some(k), _) => format!("{} (even at rest)", table.label(k)),
                (None, Some(k)) => {
                    format!("{} (even at rest, at the next grid point)", table.label(k))
                }
                (None, None) => "reaching the rest of the path".to_string(),
            },
        };
        self.error(i, constraint, String::new())
    }

    /// The row of point `p` most violated at rest (`ṡ = s̈ = 0`: `c > 0`), if any.
    fn violated_at_rest(&self, p: usize) -> Option<usize> {
        self.table
            .at(p)
            .iter()
            .enumerate()
            .filter(|(_, r)| r.c > 0.0)
            .max_by(|a, b| a.1.c.total_cmp(&b.1.c))
            .map(|(k, _)| k)
    }

    fn error(&self, i: usize, constraint: String, detail: String) -> RetimeError {
        RetimeError::Infeasible {
            s: self.grid[i],
            index: i,
            constraint,
            detail,
        }
    }
}
