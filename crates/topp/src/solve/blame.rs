//! Which row an infeasible problem is reported at: the first point whose own rows fail, if
//! any; otherwise the row that fails the stage, numbered as the stage's rows are (point `i`'s
//! `0..m`, `m` more per later point of the stage, then the middles', then the two bounds of
//! `ṡ²` at its end (of the slope, in a linear-`s̈` step), then the rows of the points inside its
//! segments; a linear-`s̈` stage's own rows after them are not named).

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
        let base = (span + 1) * m + span * m_mid;
        let inside: usize = (i..i + span).map(|k| table.inside_of(k).count()).sum();
        let constraint = match e.row {
            Some(k) if k < m => table.label(k).to_string(),
            Some(k) if k < (span + 1) * m => {
                format!("{} (at the next grid point)", table.label(k % m))
            }
            Some(k) if k < base => table
                .mid_label((k - (span + 1) * m) % m_mid.max(1))
                .to_string(),
            // The rows at points inside the stage's segments, after the end's two.
            Some(k) if (base + 2..base + 2 + inside * table.inside_m()).contains(&k) => {
                table.inside_label((k - base - 2) % table.inside_m())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasible::Row;
    use crate::rows::PointRows;

    fn named(e: RetimeError) -> String {
        match e {
            RetimeError::Infeasible { constraint, .. } => constraint,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_stage_names_its_rows_inside_segments_and_only_those() {
        // Two rows a point, one a middle: a stage's rows 0..2, 2..4, 4, then the end's 5 and 6.
        let rows = vec![Row::new(1.0, 1.0, -1.0); 6];
        let mut table = RowTable::of_rows(2, rows, 1, vec![Row::new(0.0, 1.0, -1.0); 2]);
        let grid = [0.0, 0.5, 1.0];
        let nodes = [0, 1, 2];
        let stage = |table: &RowTable, row| {
            let blame = Blame {
                table,
                grid: &grid,
                nodes: &nodes,
            };
            named(blame.stage(0, Infeasible { row: Some(row) }))
        };
        assert_eq!(stage(&table, 3), "r1 (at the next grid point)");
        assert_eq!(stage(&table, 4), "mid0");
        // Past the end's rows, without rows inside segments (a linear-s̈ stage's own rows):
        // no row of the table to name, and no panic.
        assert_eq!(stage(&table, 9), "reaching the rest of the path");
        let inside = PointRows::of_rows(2, vec![Row::new(0.0, 1.0, -1.0); 4]);
        table.set_inside(&grid, &[(0, 0.2), (0, 0.3)], inside);
        assert_eq!(stage(&table, 7), "p0 (between grid points)");
        assert_eq!(stage(&table, 10), "p1 (between grid points)");
    }
}
