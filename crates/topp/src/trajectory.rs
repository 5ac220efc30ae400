//! From a profile on the grid to time: `t(s)`, `s(t)` and the retimed trajectory, composed
//! exactly with the path (constant `s̈` per segment, no re-fitting).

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
}

impl Timing {
    /// Times the profile: `Δt_i = 2 Δs_i / (ṡ_i + ṡ_{i+1})`.
    pub fn new(profile: Profile) -> Result<Timing, RetimeError> {
        let sd: Vec<f64> = profile.x.iter().map(|x| x.max(0.0).sqrt()).collect();
        let mut t = vec![0.0; sd.len()];
        for i in 0..sd.len() - 1 {
            let speed = sd[i] + sd[i + 1];
            if speed <= 0.0 {
                return Err(RetimeError::Infeasible {
                    s: profile.grid[i],
                    index: i,
                    constraint: "the profile".into(),
                    detail: ": ṡ is zero on a whole segment, so the motion never ends".into(),
                });
            }
            t[i + 1] = t[i] + 2.0 * (profile.grid[i + 1] - profile.grid[i]) / speed;
        }
        Ok(Timing { profile, t, sd })
    }

    /// Duration of the retimed motion (s).
    pub fn duration(&self) -> f64 {
        *self.t.last().expect("a timing has grid points")
    }

    /// `(s, ṡ, s̈)` at time `t` (clamped to `[0, duration]`).
    pub fn state_at(&self, t: f64) -> PathState {
        let t = t.clamp(0.0, self.duration());
        let n = self.t.len() - 1;
        let i = match self.t.binary_search_by(|x| x.partial_cmp(&t).unwrap_or(std::cmp::Ordering::Less)) {
            Ok(i) => i.min(n - 1),
            Err(i) => i.saturating_sub(1).min(n - 1),
        };
        let tau = t - self.t[i];
        let u = self.profile.u[i];
        let s = (self.profile.grid[i] + self.sd[i] * tau + 0.5 * u * tau * tau).min(self.profile.grid[i + 1]);
        PathState { s, sd: (self.sd[i] + u * tau).max(0.0), sdd: u }
    }

    /// `t(s)`: the time at which the retimed motion passes path parameter `s`.
    pub fn time_at(&self, s: f64) -> f64 {
        let grid = &self.profile.grid;
        let n = grid.len() - 1;
        let s = s.clamp(grid[0], grid[n]);
        let i = match grid.binary_search_by(|x| x.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less)) {
            Ok(i) => i.min(n - 1),
            Err(i) => i.saturating_sub(1).min(n - 1),
        };
        // Within the segment ds = ṡ_i τ + u τ² / 2, so τ = 2 ds / (ṡ_i + ṡ(s)).
        let ds = s - grid[i];
        let x = (self.profile.x[i] + 2.0 * self.profile.u[i] * ds).max(0.0);
        let speed = self.sd[i] + x.sqrt();
        self.t[i] + if speed > 0.0 { 2.0 * ds / speed } else { 0.0 }
    }

    /// Sampling times `0, dt, 2 dt, …` and the end.
    pub fn sample_times(&self, dt: f64) -> Result<Vec<f64>, RetimeError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(RetimeError::Input(format!("dt must be positive and finite, got {dt}")));
        }
        let duration = self.duration();
        let count = (duration / dt).floor() as usize;
        if count > 100_000_000 {
            return Err(RetimeError::Input(format!("dt = {dt} gives more than 1e8 samples over {duration} s")));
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
        let (mut q, mut qd, mut qdd) = (vec![0.0; times.len() * nq], vec![0.0; times.len() * nv], vec![0.0; times.len() * nv]);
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
}
