//! The row table: every family's rows at every grid point, contiguous per point.

use crate::constraints::ConstraintFamily;
use crate::feasible::Row;
use crate::path::SampledPath;

/// Rows of all families on a grid of `N + 1` points: `rows[i * m .. (i + 1) * m]` at point `i`;
/// and the rows of the families that ask for it at the middle of each segment:
/// `mid[i * m_mid .. (i + 1) * m_mid]` on segment `i`.
pub struct RowTable {
    pub m: usize,
    pub rows: Vec<Row>,
    pub m_mid: usize,
    pub mid: Vec<Row>,
    mid_labels: Vec<String>,
    /// For each family: its name and its first row within a point.
    pub families: Vec<(String, usize)>,
    labels: Vec<String>,
    /// Per row of a point: whether it is continuous in `s` ([`ConstraintFamily::rows_continuous`]).
    pub continuous: Vec<bool>,
}

impl RowTable {
    /// Evaluates every family at every grid point of `path`.
    pub fn build(path: &SampledPath, midpoints: &SampledPath, families: &mut [Box<dyn ConstraintFamily>]) -> RowTable {
        let m: usize = families.iter().map(|f| f.rows_per_point()).sum();
        let n = path.s.len();
        let mut rows = vec![Row::default(); n * m];
        let mut names = Vec::with_capacity(families.len());
        let mut labels = Vec::with_capacity(m);
        let mut continuous = Vec::with_capacity(m);
        let mut start = 0;
        for f in families.iter() {
            names.push((f.name().to_string(), start));
            labels.extend((0..f.rows_per_point()).map(|k| f.row_label(k)));
            continuous.extend(std::iter::repeat_n(f.rows_continuous(), f.rows_per_point()));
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
        let m_mid: usize = families.iter().filter(|f| f.on_segment_midpoints()).map(|f| f.rows_per_point()).sum();
        let segments = midpoints.s.len();
        let mut mid = vec![Row::default(); segments * m_mid];
        let mut mid_labels = Vec::with_capacity(m_mid);
        for f in families.iter().filter(|f| f.on_segment_midpoints()) {
            mid_labels.extend((0..f.rows_per_point()).map(|k| format!("{} (between grid points)", f.row_label(k))));
        }
        for i in 0..segments {
            let mut point = midpoints.point(i);
            point.index = None;
            let mut offset = i * m_mid;
            for f in families.iter_mut().filter(|f| f.on_segment_midpoints()) {
                let k = f.rows_per_point();
                f.rows(&point, &mut mid[offset..offset + k]);
                offset += k;
            }
        }
        RowTable { m, rows, m_mid, mid, mid_labels, families: names, labels, continuous }
    }

    /// The midpoint rows of segment `i`, in `(s̈, ṡ²)` at the segment's middle.
    #[inline]
    pub fn mid_at(&self, i: usize) -> &[Row] {
        &self.mid[i * self.m_mid..(i + 1) * self.m_mid]
    }

    /// The label of midpoint row `k`.
    pub fn mid_label(&self, k: usize) -> &str {
        &self.mid_labels[k]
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
        let finite = |r: &Row| r.a.is_finite() && r.b.is_finite() && r.c.is_finite();
        let k = self.rows.iter().position(|r| !finite(r))?;
        Some((k / self.m.max(1), k % self.m.max(1)))
    }

    /// The first non-finite midpoint row, as (segment, midpoint row).
    pub fn first_non_finite_mid(&self) -> Option<(usize, usize)> {
        let finite = |r: &Row| r.a.is_finite() && r.b.is_finite() && r.c.is_finite();
        let k = self.mid.iter().position(|r| !finite(r))?;
        Some((k / self.m_mid.max(1), k % self.m_mid.max(1)))
    }
}
