//! From a profile on the grid to time: `t(s)`, `s(t)` and the retimed trajectory, composed
//! exactly with the path (no re-fitting).
//!
//! On a segment `s̈ = u₀ + k σ` (`σ = s − s_i`, `u₀` its value at the start, `k` its slope), an
//! ODE linear in `σ`: `σ(τ) = u₀ τ² C(kτ²) + ṡ_i τ S(kτ²)` and `ṡ(τ) = ṡ_i K(kτ²) + u₀ τ S(kτ²)`,
//! with `K(z) = cosh √z`, `S(z) = sinh √z / √z`, `C(z) = (cosh √z − 1) / z` (their circular
//! versions for `z < 0`; Stumpff's functions), so `s(t)` is explicit and `t(s)` one Newton
//! solve from the constant-`s̈` value. A rest phase (third order: the first segments, from
//! rest with `s̈ = 0`) runs at constant `s⃛ = c`: `σ = c t³ / 6`, `ṡ = c t² / 2`, `s̈ = c t`,
//! reaching its last point `σ_K` at `t_K = 3 σ_K / ṡ_K`; one that ends at rest is its mirror.

use crate::error::RetimeError;
use crate::path::Path;
use crate::solve::Profile;

/// A profile with its timing: `t` at every grid point.
#[derive(Clone, Debug)]
pub struct Timing {
    pub profile: Profile,
    /// Time at each grid point, `t[0] = 0`.
    pub t: Vec<f64>,
    /// `ṡ` at each grid point.
    pub sd: Vec<f64>,
}

/// One retimed state of the path parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathState {
    pub s: f64,
    pub sd: f64,
    pub sdd: f64,
    /// `s⃛`: `ṡ ds̈/ds` (on a segment at rest at one end, its constant `s⃛`).
    pub sddd: f64,
}

/// How a segment is timed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Law {
    /// `s̈` linear in `s` (constant when the slope is zero).
    Linear,
    /// In the rest phase from the start, at constant `s⃛ = c`.
    FromRest(f64),
    /// In the rest phase to the end, at constant `s⃛ = c`.
    ToRest(f64),
}

/// How far, relative to a segment's larger `ṡ²`, the `ṡ²` its `s̈` reaches may differ from the
/// profile's next one.
const CONSISTENT: f64 = 1e-4;

impl Timing {
    /// Times the profile: `Δt_i = 2 Δs_i / (ṡ_i + ṡ_{i+1})` where `s̈` is constant, the exact
    /// time of the linear `s̈` otherwise.
    pub fn new(profile: Profile) -> Result<Timing, RetimeError> {
        if let Some(i) = profile.x.iter().position(|x| !x.is_finite()) {
            return Err(RetimeError::Infeasible {
                s: profile.grid[i],
                index: i,
                constraint: "the profile".into(),
                detail: ": ṡ² is not finite there".into(),
            });
        }
        let sd: Vec<f64> = profile.x.iter().map(|x| x.max(0.0).sqrt()).collect();
        let n = sd.len() - 1;
        let [from, to] = profile.rest_phases;
        let grid = &profile.grid;
        // A phase's points: t = t_K (σ / σ_K)^{1/3}, with t_K = 3 σ_K / ṡ_K.
        let phase_time = |anchor: usize, sigma: f64| -> Result<f64, RetimeError> {
            if sd[anchor] > 0.0 {
                Ok(3.0 * sigma / sd[anchor])
            } else {
                Err(stalled(&profile, anchor))
            }
        };
        let mut t = vec![0.0; sd.len()];
        let first = if from > 0 {
            let t_k = phase_time(from, grid[from] - grid[0])?;
            for p in 1..=from {
                t[p] = t_k * ((grid[p] - grid[0]) / (grid[from] - grid[0])).cbrt();
            }
            from
        } else {
            0
        };
        let last = n - to;
        let top = profile.x.iter().copied().fold(0.0, f64::max);
        for i in first..last {
            if sd[i] + sd[i + 1] <= 0.0 {
                return Err(stalled(&profile, i));
            }
            let delta = grid[i + 1] - grid[i];
            // The segment's s̈ must reach the profile's next ṡ²: solvers hold this to an
            // absolute tolerance, which where a profile crawls (ṡ² of 1e-10 where it reaches
            // 1e-3 elsewhere) can be all of the ṡ² there, and the times would be meaningless.
            let reached = profile.x[i] + delta * (profile.sdd_start(i) + profile.sdd_end(i));
            let scale = profile.x[i].max(profile.x[i + 1]);
            if (reached - profile.x[i + 1]).abs() > CONSISTENT * scale + 1e-15 * top {
                return Err(RetimeError::Solver {
                    s: Some(grid[i]),
                    detail: format!(
                        "the profile's s̈ on the segment from s = {} reaches ṡ² = {reached:e} \
                         where the profile has {:e}: the solver's tolerance does not resolve a \
                         ṡ² this small ({:.0e} of its largest; the motion crawls there)",
                        grid[i],
                        profile.x[i + 1],
                        scale / top
                    ),
                });
            }
            // ṡ² = x_i + 2 a σ + k σ² (a = s̈ at the start, k its slope): with k > 0 its least
            // value is x_i − a² / k at σ = −a / k, which must lie outside the segment or above 0.
            let (a, k) = (profile.sdd_start(i), profile.slope[i]);
            let stops = k > 0.0 && a < 0.0 && -a < k * delta && profile.x[i] - a * a / k <= 0.0;
            t[i + 1] = t[i]
                + time_to(
                    sd[i],
                    profile.sdd_start(i),
                    profile.slope[i],
                    delta,
                    sd[i + 1],
                );
            if stops || !t[i + 1].is_finite() || t[i + 1] <= t[i] {
                return Err(RetimeError::Infeasible {
                    s: grid[i],
                    index: i,
                    constraint: "the profile".into(),
                    detail: ": ṡ reaches zero inside the segment, so the motion never gets \
                             past it"
                        .into(),
                });
            }
        }
        if to > 0 {
            let t_m = phase_time(last, grid[n] - grid[last])?;
            for p in last + 1..=n {
                let left = t_m * ((grid[n] - grid[p]) / (grid[n] - grid[last])).cbrt();
                t[p] = t[last] + t_m - left;
            }
        }
        Ok(Timing { profile, t, sd })
    }

    /// `s⃛` at the start and at the end of segment `i`.
    pub fn sddd_at_ends(&self, i: usize) -> (f64, f64) {
        match self.law(i) {
            Law::FromRest(c) | Law::ToRest(c) => (c, c),
            Law::Linear => {
                let slope = self.profile.slope[i];
                (slope * self.sd[i], slope * self.sd[i + 1])
            }
        }
    }

    /// The state at `s` on segment `i` (`s_i ≤ s ≤ s_{i+1}`), by the segment's law.
    pub fn state_in(&self, i: usize, s: f64) -> PathState {
        let grid = &self.profile.grid;
        let from_rest = |c: f64, sigma: f64| {
            let tau = (6.0 * sigma.max(0.0) / c).cbrt();
            (0.5 * c * tau * tau, c * tau)
        };
        match self.law(i) {
            Law::FromRest(c) => {
                let (sd, sdd) = from_rest(c, s - grid[0]);
                PathState {
                    s,
                    sd,
                    sdd,
                    sddd: c,
                }
            }
            Law::ToRest(c) => {
                let (sd, sdd) = from_rest(c, grid[grid.len() - 1] - s);
                PathState {
                    s,
                    sd,
                    sdd: -sdd,
                    sddd: c,
                }
            }
            Law::Linear => {
                let (start, slope) = (self.profile.sdd_start(i), self.profile.slope[i]);
                let sigma = s - grid[i];
                let x = self.profile.x[i] + 2.0 * start * sigma + slope * sigma * sigma;
                let sd = x.max(0.0).sqrt();
                PathState {
                    s,
                    sd,
                    sdd: start + slope * sigma,
                    sddd: slope * sd,
                }
            }
        }
    }

    /// How segment `i` is timed: in a phase, `s⃛ = 6 σ / t³` of the phase's span.
    fn law(&self, i: usize) -> Law {
        let n = self.sd.len() - 1;
        let [from, to] = self.profile.rest_phases;
        let grid = &self.profile.grid;
        if i < from {
            let tau = self.t[from] - self.t[0];
            Law::FromRest(6.0 * (grid[from] - grid[0]) / (tau * tau * tau))
        } else if i >= n - to {
            let tau = self.t[n] - self.t[n - to];
            Law::ToRest(6.0 * (grid[n] - grid[n - to]) / (tau * tau * tau))
        } else {
            Law::Linear
        }
    }

    /// Duration of the retimed motion (s).
    pub fn duration(&self) -> f64 {
        *self.t.last().expect("a timing has grid points")
    }

    /// `(s, ṡ, s̈)` at time `t` (clamped to `[0, duration]`).
    pub fn state_at(&self, t: f64) -> PathState {
        let t = t.clamp(0.0, self.duration());
        let n = self.t.len() - 1;
        let i = match self
            .t
            .binary_search_by(|x| x.partial_cmp(&t).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i.min(n - 1),
            Err(i) => i.saturating_sub(1).min(n - 1),
        };
        let delta = self.profile.grid[i + 1] - self.profile.grid[i];
        match self.law(i) {
            Law::FromRest(c) => {
                let tau = t - self.t[0];
                let reach = self.profile.grid[i + 1] - self.profile.grid[0];
                PathState {
                    s: self.profile.grid[0] + (c * tau * tau * tau / 6.0).min(reach),
                    sd: 0.5 * c * tau * tau,
                    sdd: c * tau,
                    sddd: c,
                }
            }
            Law::ToRest(c) => {
                let n = self.sd.len() - 1;
                let tau = self.t[n] - t;
                let reach = self.profile.grid[n] - self.profile.grid[i];
                PathState {
                    s: self.profile.grid[n] - (c * tau * tau * tau / 6.0).min(reach),
                    sd: 0.5 * c * tau * tau,
                    sdd: -c * tau,
                    sddd: c,
                }
            }
            Law::Linear => {
                let (start, slope) = (self.profile.sdd_start(i), self.profile.slope[i]);
                let (sigma, sd) = advance(self.sd[i], start, slope, t - self.t[i]);
                let sigma = sigma.min(delta);
                let sd = sd.max(0.0);
                PathState {
                    s: self.profile.grid[i] + sigma,
                    sd,
                    sdd: start + slope * sigma,
                    sddd: slope * sd,
                }
            }
        }
    }

    /// `t(s)`: the time at which the retimed motion passes path parameter `s`.
    pub fn time_at(&self, s: f64) -> f64 {
        let grid = &self.profile.grid;
        let n = grid.len() - 1;
        let s = s.clamp(grid[0], grid[n]);
        let i = match grid
            .binary_search_by(|x| x.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i.min(n - 1),
            Err(i) => i.saturating_sub(1).min(n - 1),
        };
        let sigma = s - grid[i];
        match self.law(i) {
            Law::FromRest(c) => return self.t[0] + (6.0 * (s - grid[0]) / c).cbrt(),
            Law::ToRest(c) => return self.t[n] - (6.0 * (grid[n] - s) / c).cbrt(),
            Law::Linear => {}
        }
        let (start, slope) = (self.profile.sdd_start(i), self.profile.slope[i]);
        let x = (self.profile.x[i] + 2.0 * start * sigma + slope * sigma * sigma).max(0.0);
        self.t[i] + time_to(self.sd[i], start, slope, sigma, x.sqrt())
    }

    /// Sampling times `0, dt, 2 dt, …` and the end.
    pub fn sample_times(&self, dt: f64) -> Result<Vec<f64>, RetimeError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(RetimeError::Input(format!(
                "dt must be positive and finite, got {dt}"
            )));
        }
        let duration = self.duration();
        let count = (duration / dt).floor() as usize;
        if count > 100_000_000 {
            return Err(RetimeError::Input(format!(
                "dt = {dt} gives more than 1e8 samples over {duration} s"
            )));
        }
        let mut times: Vec<f64> = (0..=count).map(|k| k as f64 * dt).collect();
        if duration - times[count] > 1e-12 * duration.max(1.0) {
            times.push(duration);
        }
        Ok(times)
    }

    /// The retimed trajectory at `times`: `q` (nq per row), `q̇` and `q̈` (nv per row), with
    /// `q̇ = ṡ q_s` and `q̈ = s̈ q_s + ṡ² q_ss`.
    pub fn sample(&self, path: &dyn Path, times: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (nq, nv) = (path.nq(), path.nv());
        let (mut q, mut qd, mut qdd) = (
            vec![0.0; times.len() * nq],
            vec![0.0; times.len() * nv],
            vec![0.0; times.len() * nv],
        );
        let mut qs = vec![0.0; nv];
        let mut qss = vec![0.0; nv];
        for (k, &t) in times.iter().enumerate() {
            let st = self.state_at(t);
            path.eval(st.s, &mut q[k * nq..(k + 1) * nq], &mut qs, &mut qss);
            for j in 0..nv {
                qd[k * nv + j] = st.sd * qs[j];
                qdd[k * nv + j] = st.sdd * qs[j] + st.sd * st.sd * qss[j];
            }
        }
        (q, qd, qdd)
    }

    /// The joint jerks `q⃛` at `times` (nv per row), or `None` if the path has no third
    /// derivative.
    pub fn sample_jerk(&self, path: &dyn Path, times: &[f64]) -> Option<Vec<f64>> {
        let (nq, nv) = (path.nq(), path.nv());
        let mut work = [vec![0.0; nq], vec![0.0; nv], vec![0.0; nv], vec![0.0; nv]];
        let mut out = vec![0.0; times.len() * nv];
        let end = path.s_end();
        for (k, &t) in times.iter().enumerate() {
            let st = self.state_at(t);
            let toward = if st.s < end { end } else { path.s_start() };
            if !joint_jerk(path, &st, toward, &mut work, &mut out[k * nv..(k + 1) * nv]) {
                return None;
            }
        }
        Some(out)
    }
}

/// The error for a profile that stops at grid point `i`.
fn stalled(profile: &Profile, i: usize) -> RetimeError {
    RetimeError::Infeasible {
        s: profile.grid[i],
        index: i,
        constraint: "the profile".into(),
        detail: ": ṡ is zero on a whole segment, so the motion never ends (the profile on this \
                 grid stops there: a finer grid may pass)"
            .into(),
    }
}

/// `q⃛ = s⃛ q_s + 3 ṡ s̈ q_ss + ṡ³ q_sss` of `state` into `out` (length nv), with `q_sss` taken
/// toward `toward` (see [`Path::third`]); `false` if the path has no third derivative.
pub fn joint_jerk(
    path: &dyn Path,
    state: &PathState,
    toward: f64,
    work: &mut [Vec<f64>; 4],
    out: &mut [f64],
) -> bool {
    let [q, qs, qss, qsss] = work;
    path.eval(state.s, q, qs, qss);
    if !path.third(state.s, toward, qsss) {
        return false;
    }
    jerk_of(state, qs, qss, qsss, out);
    true
}

/// `q⃛ = s⃛ q_s + 3 ṡ s̈ q_ss + ṡ³ q_sss` of `state` into `out` from the path's derivatives
/// there (each of length nv).
pub fn jerk_of(state: &PathState, qs: &[f64], qss: &[f64], qsss: &[f64], out: &mut [f64]) {
    let sd = state.sd;
    for j in 0..out.len() {
        out[j] = state.sddd * qs[j] + 3.0 * sd * state.sdd * qss[j] + sd * sd * sd * qsss[j];
    }
}

/// `(σ, ṡ)` after time `tau` on a segment entered with `ṡ = sd` and `s̈ = start + slope σ`.
fn advance(sd: f64, start: f64, slope: f64, tau: f64) -> (f64, f64) {
    let (k, s, c) = stumpff(slope * tau * tau);
    (
        start * tau * tau * c + sd * tau * s,
        sd * k + start * tau * s,
    )
}

/// The time to advance by `sigma` on a segment entered with `ṡ = sd` and `s̈ = start + slope σ`,
/// where `ṡ` has become `sd_there`: `2 σ / (ṡ + ṡ_there)` for constant `s̈`, refined by Newton's
/// method on `σ(τ)` otherwise (`ṡ > 0` inside the segment, which the solver ensures).
pub(crate) fn time_to(sd: f64, start: f64, slope: f64, sigma: f64, sd_there: f64) -> f64 {
    let speed = sd + sd_there;
    if sigma <= 0.0 || speed <= 0.0 {
        return 0.0;
    }
    let mut tau = 2.0 * sigma / speed;
    if slope == 0.0 {
        return tau;
    }
    for _ in 0..50 {
        let (reached, v) = advance(sd, start, slope, tau);
        if v <= 0.0 {
            break;
        }
        let step = (reached - sigma) / v;
        tau -= step;
        if step.abs() <= 1e-15 * tau {
            break;
        }
    }
    tau
}

/// Stumpff's functions `(cosh √z, sinh √z / √z, (cosh √z − 1) / z)`, circular for `z < 0`, by
/// their series near zero (to round-off for `|z| < 0.05`).
fn stumpff(z: f64) -> (f64, f64, f64) {
    if z.abs() < 0.05 {
        let k = 1.0
            + z / 2.0 * (1.0 + z / 12.0 * (1.0 + z / 30.0 * (1.0 + z / 56.0 * (1.0 + z / 90.0))));
        let s = 1.0
            + z / 6.0 * (1.0 + z / 20.0 * (1.0 + z / 42.0 * (1.0 + z / 72.0 * (1.0 + z / 110.0))));
        let c = 0.5
            * (1.0
                + z / 12.0
                    * (1.0 + z / 30.0 * (1.0 + z / 56.0 * (1.0 + z / 90.0 * (1.0 + z / 132.0)))));
        (k, s, c)
    } else if z > 0.0 {
        let r = z.sqrt();
        let half = (0.5 * r).sinh();
        (r.cosh(), r.sinh() / r, 2.0 * half * half / z)
    } else {
        let r = (-z).sqrt();
        let half = (0.5 * r).sin();
        (r.cos(), r.sin() / r, -2.0 * half * half / z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stumpff_series_meets_the_closed_forms() {
        for z in [-0.0499999, -0.01, -1e-6, 0.0, 1e-6, 0.01, 0.0499999] {
            let (k, s, c) = stumpff(z);
            let (ek, es, ec) = if z > 0.0 {
                let r = z.sqrt();
                (r.cosh(), r.sinh() / r, 2.0 * (0.5 * r).sinh().powi(2) / z)
            } else if z < 0.0 {
                let r = (-z).sqrt();
                (r.cos(), r.sin() / r, -2.0 * (0.5 * r).sin().powi(2) / z)
            } else {
                (1.0, 1.0, 0.5)
            };
            assert!(
                (k - ek).abs() < 5e-16 && (s - es).abs() < 5e-16 && (c - ec).abs() < 5e-16,
                "{z}: {k} {s} {c} vs {ek} {es} {ec}"
            );
        }
    }

    #[test]
    fn a_profile_that_stops_inside_a_segment_is_refused() {
        // ṡ² = 1 at both ends of [0, 1] and s̈ = k (σ − 1/2): ṡ² = 1 − k σ (1 − σ), whose
        // least value 1 − k/4 is 0.5 for k = 2 and below zero for k = 5.
        let profile = |k: f64| Profile {
            grid: vec![0.0, 1.0],
            x: vec![1.0, 1.0],
            u: vec![0.0],
            slope: vec![k],
            mvc: vec![10.0, 10.0],
            switch_points: Vec::new(),
            rest_phases: [0, 0],
            steep: false,
            optimum: false,
        };
        let through = Timing::new(profile(2.0)).expect("ṡ stays positive");
        assert!(through.duration().is_finite() && through.duration() > 1.0);
        match Timing::new(profile(5.0)) {
            Err(RetimeError::Infeasible { index, detail, .. }) => {
                assert_eq!(index, 0);
                assert!(detail.contains("reaches zero"), "{detail}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_profile_whose_sdd_misses_its_next_sd_is_refused() {
        // ṡ² = 1 → 1 on [0, 1] needs a mean s̈ of 0; one of 1e-3 would reach ṡ² = 1.002.
        let profile = |u: f64| Profile {
            grid: vec![0.0, 1.0, 2.0],
            x: vec![1.0, 1.0, 1.0],
            u: vec![0.0, u],
            slope: vec![0.0, 1e-3],
            mvc: vec![10.0; 3],
            switch_points: Vec::new(),
            rest_phases: [0, 0],
            steep: false,
            optimum: false,
        };
        assert!(Timing::new(profile(1e-5)).is_ok());
        match Timing::new(profile(1e-3)) {
            Err(RetimeError::Solver { s, detail }) => {
                assert_eq!(s, Some(1.0));
                assert!(detail.contains("reaches ṡ² = 1.002"), "{detail}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_linear_sdd_is_integrated_exactly() {
        // s̈ = u0 + k σ from ṡ = v: compare with a fine RK4 integration of (σ, ṡ).
        for (v, u0, k) in [
            (0.7, 0.3, 2.0),
            (0.7, 0.3, -2.0),
            (0.0, 1.0, 5.0),
            (1.2, -0.4, 0.01),
            (0.5, 0.0, -30.0),
        ] {
            let tau = 0.2;
            let (mut s, mut sd) = (0.0f64, v);
            let h = tau / 20000.0;
            let f = |s: f64, sd: f64| (sd, u0 + k * s);
            for _ in 0..20000 {
                let (a1, b1) = f(s, sd);
                let (a2, b2) = f(s + 0.5 * h * a1, sd + 0.5 * h * b1);
                let (a3, b3) = f(s + 0.5 * h * a2, sd + 0.5 * h * b2);
                let (a4, b4) = f(s + h * a3, sd + h * b3);
                s += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
                sd += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
            }
            let (sigma, speed) = advance(v, u0, k, tau);
            assert!(
                (sigma - s).abs() < 1e-13 && (speed - sd).abs() < 1e-13,
                "{sigma} {speed} vs {s} {sd}"
            );
            // And back: the time to reach σ.
            let x = v * v + 2.0 * u0 * sigma + k * sigma * sigma;
            assert!((time_to(v, u0, k, sigma, x.sqrt()) - tau).abs() < 1e-13);
        }
    }
}
