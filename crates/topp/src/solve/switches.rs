//! Switch points: where the optimal profile touches the maximum velocity curve, and of what
//! kind (`docs/method.md` §7).

use super::{SwitchKind, SwitchPoint};
use crate::feasible::{u_bounds, X_CAP};
use crate::rows::RowTable;
use crate::stages::StageLines;

/// Points where the profile touches the maximum velocity curve that the rows with `a ≠ 0` set
/// (touching a pure `ṡ²` bound, such as a velocity limit, is not a switch point).
pub(super) fn classify(
    table: &RowTable,
    compiled: &StageLines,
    grid: &[f64],
    x: &[f64],
    mvc: &[f64],
    discontinuities: &[usize],
) -> Vec<SwitchPoint> {
    let n = grid.len() - 1;
    let mut out = Vec::new();
    let mut i = 1;
    while i < n {
        let touches = |k: usize| mvc[k] < X_CAP && x[k] > 0.0 && x[k] >= mvc[k] * (1.0 - 1e-9);
        if !touches(i) {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < n && touches(i + 1) {
            i += 1;
        }
        // One switch point per contact arc, at its middle.
        let k = (start + i) / 2;
        let rows = table.at(k);
        // A curve set by a bound on ṡ² alone (a velocity limit) is touched, not switched at.
        let direct = || {
            rows.iter().any(|r| {
                crate::feasible::bounds_x_only(r)
                    && r.b > 0.0
                    && (r.b * mvc[k] + r.c).abs() <= 1e-9 * r.c.abs().max(1e-12)
            })
        };
        let kind = if discontinuities
            .iter()
            .any(|&d| (start.saturating_sub(1)..=i + 1).contains(&d))
        {
            Some(SwitchKind::Discontinuous)
        } else if direct() {
            None
        } else {
            let b = u_bounds(&compiled.point(k), mvc[k]);
            let small = |r: Option<usize>| {
                r.is_some_and(|r| {
                    let row = &rows[r];
                    row.a.abs() <= 1e-3 * (row.b.abs() * mvc[k] + row.c.abs())
                })
            };
            Some(if small(b.lo_row) || small(b.hi_row) {
                SwitchKind::Singular
            } else {
                SwitchKind::Tangent
            })
        };
        if let Some(kind) = kind {
            out.push(SwitchPoint {
                index: k,
                s: grid[k],
                sd: x[k].sqrt(),
                kind,
            });
        }
        i += 1;
    }
    out
}
