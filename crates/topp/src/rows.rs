//! The row table: every family's rows at every grid point, contiguous per point.

use crate::constraints::ConstraintFamily;
use crate::feasible::Row;
use crate::path::SampledPath;

/// Rows of all families on a grid of `N + 1` points: `rows[i * m .. (i + 1) * m]` at point `i`.
pub struct RowTable {
    pub m: usize,
    pub rows: Vec<Row>,
    /// For each family: its name and its first row within a point.
    pub families: Vec<(String, usize)>,
    labels: Vec<String>,
}

impl RowTable {
    /// Evaluates every family at every grid point of `path`.
    pub fn build(path: &SampledPath, families: &mut [Box<dyn ConstraintFamily>]) -> RowTable {
        let m: usize = families.iter().map(|f| f.rows_per_point()).sum();
        let n = path.s.len();
        let mut rows = vec![Row::default(); n * m];
        let mut names = Vec::with_capacity(families.len());
        let mut labels = Vec::with_capacity(m);
        let mut start = 0;
        for f in families.iter() {
            names.push((f.name().to_string(), start));
            labels.extend((0..f.rows_per_point()).map(|k| f.row_label(k)));
            start += f.rows_per_point();
        }
        for i in 0..n {
            let point = path.point(i);
            let mut offset = i * m;
            for f in families.iter_mut() {
                let k = f.rows_per_point();
                f.rows(&point, &mut rows[offset..offset + k]);
                offset += k;
            }
        }
        RowTable { m, rows, families: names, labels }
    }

    /// The rows at grid point `i`.
    #[inline]
    pub fn at(&self, i: usize) -> &[Row] {
        &self.rows[i * self.m..(i + 1) * self.m]
    }

    /// The label of row `k` of a point (`"torque[left_knee] (upper)"`, …).
    pub fn label(&self, k: usize) -> &str {
        &self.labels[k]
    }

    /// The first non-finite entry, as (grid index, row).
    pub fn first_non_finite(&self) -> Option<(usize, usize)> {
        let k = self.rows.iter().position(|r| !(r.a.is_finite() && r.b.is_finite() && r.c.is_finite()))?;
        Some((k / self.m.max(1), k % self.m.max(1)))
    }
}
