//! Dynamic singularities: where a row's `a` changes sign and its `ṡ²` cap binds, the
//! time-optimal `s̈` grows without bound next to the singular point. The solver holds `s̈`
//! constant on a window around each such point (`active_windows` finds them).

use crate::rows::RowTable;
use crate::stages::StageLines;

/// Half-width of the window around an active dynamic singularity on which `s̈` is held
/// constant, as a fraction of the path length.
pub const SINGULAR_WINDOW: f64 = 0.01;

/// Windows `(first, last)` of grid indices around each dynamic singularity that binds the
/// profile `x`: a row whose `a` changes sign between grid points (or vanishes at one between
/// neighbours of opposite signs), whose value there caps `ṡ²` at `x*`, with `x` within a
/// factor 2 of `x*` at that point and `s̈` next to it more than twice its size half a window
/// away (the blow-up).
///
/// Only rows continuous in `s` are examined, and no window may contain a discontinuity of the
/// rows (grid indices `discontinuities`): a jump of the rows is not a singularity.
pub(crate) fn active_windows(
    table: &RowTable,
    compiled: &StageLines,
    grid: &[f64],
    x: &[f64],
    u: &[f64],
    discontinuities: &[usize],
) -> Vec<(usize, usize)> {
    let n = grid.len() - 1;
    let half = SINGULAR_WINDOW * (grid[n] - grid[0]);
    let mut windows: Vec<(usize, usize)> = Vec::new();
    let a_of = |i: usize, k: usize| {
        let r = &table.at(i)[k];
        if crate::feasible::bounds_x_only(r) {
            0.0
        } else {
            r.a
        }
    };
    // Point-major, as the table is stored.
    let mut same_before = true;
    for i in 0..n {
        // Both tests below need a row whose a (zero for an x-only row) has opposite signs at i
        // and i + 1, or at i − 1 and i + 1: then the points do not all file the row alike.
        let same = compiled.same_signs_as_next(i);
        if std::mem::replace(&mut same_before, same) && same {
            continue;
        }
        let (before, here, after) = (table.at(i.saturating_sub(1)), table.at(i), table.at(i + 1));
        // Of those, the rows whose raw a changes sign.
        let changes = before
            .iter()
            .zip(here)
            .zip(after)
            .zip(&table.continuous)
            .enumerate()
            .filter(|(_, (((b, h), a), &continuous))| {
                continuous && (h.a * a.a < 0.0 || (i > 0 && b.a * a.a < 0.0))
            });
        for (k, _) in changes {
            let (a0, a1) = (a_of(i, k), a_of(i + 1, k));
            // The singular point s* within [s_i, s_i+1] and the row's cap there.
            let t = if a0 * a1 < 0.0 {
                a0 / (a0 - a1)
            } else if a0 == 0.0 && i > 0 && a_of(i - 1, k) * a1 < 0.0 {
                0.0
            } else {
                continue;
            };
            let (r0, r1) = (&table.at(i)[k], &table.at(i + 1)[k]);
            let (b, c) = (r0.b + t * (r1.b - r0.b), r0.c + t * (r1.c - r0.c));
            if b <= 0.0 || -c / b <= 0.0 {
                continue;
            }
            let cap = -c / b;
            let profile = x[i] + t * (x[i + 1] - x[i]);
            if profile < 0.5 * cap {
                continue;
            }
            let s_star = grid[i] + t * (grid[i + 1] - grid[i]);
            // Binding means s̈ blows up towards s*: much larger next to it than half a window
            // away.
            // Only segments whose middle is within half a window of s* count as far ones (a
            // middle ≥ s* − half needs s_{k+1} > s* − half; one ≤ s* + half needs
            // s_k < s* + half), and the near ones are i − 2..=i + 2.
            let from = grid
                .partition_point(|&g| g < s_star - half)
                .saturating_sub(1)
                .min(i.saturating_sub(2));
            let to = grid
                .partition_point(|&g| g <= s_star + half)
                .max(i + 3)
                .min(n);
            let (near, far) = (from..to).fold((0.0f64, 0.0f64), |(near, far), k| {
                let d = (0.5 * (grid[k] + grid[k + 1]) - s_star).abs();
                let near = if k + 2 >= i && k <= i + 2 {
                    near.max(u[k].abs())
                } else {
                    near
                };
                let far = if d >= 0.5 * half && d <= half {
                    far.max(u[k].abs())
                } else {
                    far
                };
                (near, far)
            });
            if near <= 2.0 * far + 1e-9 {
                continue;
            }
            let first = grid
                .partition_point(|&g| g <= s_star - half)
                .saturating_sub(1);
            let last = grid.partition_point(|&g| g < s_star + half).min(n);
            if last > first + 1 && !discontinuities.iter().any(|&d| first <= d && d <= last) {
                windows.push((first, last));
            }
        }
    }
    windows.sort_unstable();
    // Merge overlapping windows.
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for w in windows {
        match merged.last_mut() {
            Some(last) if w.0 <= last.1 => last.1 = last.1.max(w.1),
            _ => merged.push(w),
        }
    }
    merged
}
