//! The paper's quasi-static stepping sequence (Caron et al., Section 4): centre of mass over
//! the left foot; the right foot lifted, moved forward and lowered; centre of mass over the
//! right foot; the same for the left foot; centre of mass to the middle of the support area.
//! Each of these nine moves takes one chunk (5.9 s in the paper, 53.1 s in all), with targets
//! interpolated by `(1 − cos πτ) / 2` (zero velocity, non-zero acceleration at keyframes) and
//! whole-body IK at every sample, so the stance feet stay exactly in place.

use crate::ik::{FootTask, Ik, IkError, IkTargets};
use nalgebra::{Matrix3, Vector3};
use rbd::{Model, SE3};
use std::sync::Arc;

/// Parameters of the sequence (SI units; world z up, x forward).
#[derive(Clone, Debug)]
pub struct SequenceSettings {
    /// Frames of the left and right soles (their origin on the sole plane).
    pub left_foot: usize,
    pub right_foot: usize,
    /// The sole centre in the sole frame (the point the centre of mass is brought over).
    pub sole_center: Vector3<f64>,
    /// Height of the sole frames' origins above the floor when the soles are flat on it.
    pub sole_height: f64,
    /// Lateral distance between the sole centres.
    pub stance_width: f64,
    /// How far from the stance sole's centre, toward the other foot, the centre of mass
    /// stands in single support (keeps double support feasible with `f_min` at the switch).
    pub com_inset: f64,
    /// Centre-of-mass height above the floor (m).
    pub com_height: f64,
    pub step_length: f64,
    pub step_height: f64,
    /// How the swing sole rises and lowers: `Some(n)` (n ≥ 2) for the height
    /// `h (1 − (1 − τ)ⁿ (1 + n τ))` over the lift move (mirrored over the lowering), which
    /// leaves and reaches the floor with zero velocity, initial acceleration `n (n + 1) h`
    /// per move² and `n − 1` vanishing derivatives at the top: the larger `n`, the sooner the
    /// sole clears the floor. `None` is the paper's `(1 − cos πτ) / 2` of the other targets.
    pub swing_exponent: Option<u32>,
    /// Duration of each of the nine moves, and the IK sampling step (divides it).
    pub chunk: f64,
    pub dt: f64,
    /// Number of moves to generate (9 for the whole sequence; fewer for short tests).
    pub moves: usize,
}

/// A generated motion: samples `(t, q)` and its contact phases.
#[derive(Clone, Debug)]
pub struct SteppingMotion {
    pub t: Vec<f64>,
    /// Row-major `(len(t), nq)`.
    pub q: Vec<f64>,
    /// `(t_start, t_end, contacts)` with 0 the left foot and 1 the right foot.
    pub phases: Vec<(f64, f64, Vec<usize>)>,
    /// Centre-of-mass target at each sample (world).
    pub com: Vec<[f64; 3]>,
    /// Worst foot and centre-of-mass errors of the IK over all samples.
    pub foot_error: f64,
    pub com_error: f64,
}

/// Targets of the sequence at time `t`: (left sole pose, right sole pose, centre of mass) and
/// the contacts in force.
struct Keyframes<'a> {
    s: &'a SequenceSettings,
}

fn blend(a: f64, b: f64, tau: f64) -> f64 {
    let w = 0.5 * (1.0 - (std::f64::consts::PI * tau.clamp(0.0, 1.0)).cos());
    a + (b - a) * w
}

/// The swing sole's height at `tau` of its lift move (see `SequenceSettings::swing_exponent`).
fn rise(h: f64, tau: f64, exponent: Option<u32>) -> f64 {
    match exponent {
        None => blend(0.0, h, tau),
        Some(n) => {
            let (tau, n) = (tau.clamp(0.0, 1.0), f64::from(n));
            h * (1.0 - (1.0 - tau).powf(n) * (1.0 + n * tau))
        }
    }
}

impl Keyframes<'_> {
    /// `(left sole position, right sole position, com)` at time `t`, and the contacts.
    fn at(&self, t: f64) -> ([f64; 3], [f64; 3], [f64; 3], Vec<usize>) {
        let s = self.s;
        let (w, l, h) = (0.5 * s.stance_width, s.step_length, s.step_height);
        let c = s.sole_center;
        let k = ((t / s.chunk).floor() as usize).min(8);
        let tau = t / s.chunk - k as f64;
        let (mut left, mut right) = ([0.0, w, 0.0], [0.0, -w, 0.0]);
        let over_left = [c.x, w - s.com_inset, s.com_height];
        let over_right = [l + c.x, -w + s.com_inset, s.com_height];
        let middle0 = [c.x, 0.0, s.com_height];
        let middle1 = [l + c.x, 0.0, s.com_height];
        let lerp = |a: [f64; 3], b: [f64; 3]| {
            [
                blend(a[0], b[0], tau),
                blend(a[1], b[1], tau),
                blend(a[2], b[2], tau),
            ]
        };
        let both = vec![0, 1];
        match k {
            0 => (left, right, lerp(middle0, over_left), both),
            1 => {
                right[2] = rise(h, tau, s.swing_exponent);
                (left, right, over_left, vec![0])
            }
            2 => {
                right = [blend(0.0, l, tau), -w, h];
                (left, right, over_left, vec![0])
            }
            3 => {
                right = [l, -w, rise(h, 1.0 - tau, s.swing_exponent)];
                (left, right, over_left, vec![0])
            }
            4 => (left, [l, -w, 0.0], lerp(over_left, over_right), both),
            5 => {
                right = [l, -w, 0.0];
                left[2] = rise(h, tau, s.swing_exponent);
                (left, right, over_right, vec![1])
            }
            6 => {
                right = [l, -w, 0.0];
                left = [blend(0.0, l, tau), w, h];
                (left, right, over_right, vec![1])
            }
            7 => {
                right = [l, -w, 0.0];
                left = [l, w, rise(h, 1.0 - tau, s.swing_exponent)];
                (left, right, over_right, vec![1])
            }
            _ => ([l, w, 0.0], [l, -w, 0.0], lerp(over_right, middle1), both),
        }
    }
}

/// Generates the sequence from the initial configuration `q0` (its feet are first brought to
/// the stance, flat on the floor at z = 0, the base upright, the centre of mass between them).
pub fn stepping_sequence(
    model: Arc<Model>,
    q0: &[f64],
    settings: &SequenceSettings,
) -> Result<SteppingMotion, IkError> {
    let s = settings;
    if !(s.dt > 0.0 && s.chunk > 0.0 && (s.chunk / s.dt - (s.chunk / s.dt).round()).abs() < 1e-9) {
        return Err(IkError::Input(format!(
            "dt = {} must divide the chunk duration {}",
            s.dt, s.chunk
        )));
    }
    if s.swing_exponent.is_some_and(|n| n < 2) {
        return Err(IkError::Input(format!(
            "swing_exponent = {} must be at least 2 (zero velocity at lift-off and touch-down)",
            s.swing_exponent.unwrap_or_default()
        )));
    }
    if !(1..=9).contains(&s.moves) {
        return Err(IkError::Input(format!(
            "moves = {} must be between 1 and 9",
            s.moves
        )));
    }
    let nq = model.nq();
    // Balance with the legs and the base only: the waist, arms and head keep their posture.
    let mut mask = vec![false; model.nv()];
    mask[..6].iter_mut().for_each(|m| *m = true);
    for frame in [s.left_foot, s.right_foot] {
        for &k in model.supports(model.frames()[frame].joint) {
            mask[k] = true;
        }
    }
    let mut ik = Ik::new(model, q0.to_vec())?;
    ik.task_dofs = Some(mask);
    let keys = Keyframes { s };
    let mut q = q0.to_vec();
    let steps = (s.moves as f64 * s.chunk / s.dt).round() as usize;
    let mut out = SteppingMotion {
        t: Vec::new(),
        q: Vec::new(),
        phases: Vec::new(),
        com: Vec::new(),
        foot_error: 0.0,
        com_error: 0.0,
    };
    for i in 0..=steps {
        let t = i as f64 * s.dt;
        let (left, right, com, contacts) = keys.at(t.min(s.moves as f64 * s.chunk - 1e-12));
        let pose = |p: [f64; 3]| {
            SE3::new(
                Matrix3::identity(),
                Vector3::new(p[0], p[1], p[2] + s.sole_height),
            )
        };
        let targets = IkTargets {
            feet: vec![
                FootTask {
                    frame: s.left_foot,
                    target: pose(left),
                },
                FootTask {
                    frame: s.right_foot,
                    target: pose(right),
                },
            ],
            com: Vector3::new(com[0], com[1], com[2]),
            base_rotation: Matrix3::identity(),
        };
        let report = ik
            .solve(&mut q, &targets)
            .map_err(|e| IkError::NotConverged(format!("at t = {t:.2}: {e}")))?;
        out.foot_error = out.foot_error.max(report.foot_error);
        out.com_error = out.com_error.max(report.com_error);
        out.t.push(t);
        out.q.extend_from_slice(&q);
        out.com.push(com);
        // Contact phases, merged while the set is unchanged.
        match out.phases.last_mut() {
            Some(last) if last.2 == contacts => last.1 = t,
            _ => {
                let start = out.phases.last().map_or(0.0, |p| p.1);
                out.phases.push((start, t, contacts));
            }
        }
    }
    debug_assert_eq!(out.q.len(), nq * out.t.len());
    // A phase change found at sample t means the switch happened at the chunk boundary before.
    for k in 1..out.phases.len() {
        let boundary = (out.phases[k].0 / s.chunk).round() * s.chunk;
        out.phases[k - 1].1 = boundary;
        out.phases[k].0 = boundary;
    }
    if let Some(last) = out.phases.last_mut() {
        last.1 = *out.t.last().expect("at least one sample");
    }
    Ok(out)
}
