//! [`crate::path_inverse_dynamics`] at [`LANES`] path points at once, for fixed-base trees of
//! revolute and prismatic joints (manipulators): every scalar of the recursion holds one value
//! per point, so each arithmetic instruction serves all of them (AVX2 where the CPU has it).
//! The recursion and its formulas are those of `path_inverse_dynamics` (`docs/method.md` §2),
//! which stays the reference it is tested against; a manipulator's torque rows go through
//! this one, in half the instructions (`docs/performance.md`).

use crate::check::check_state;
use crate::error::InputError;
use crate::joint::JointKind;
use crate::model::Model;
use crate::spatial::Inertia;
use nalgebra::{Matrix3, Vector3};
use std::ops::{Add, Mul, Sub};

/// Path points per call of [`path_inverse_dynamics_lanes`].
pub const LANES: usize = 4;

/// One value per point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct X([f64; LANES]);

impl X {
    #[inline(always)]
    fn splat(v: f64) -> X {
        X([v; LANES])
    }
}

impl Add for X {
    type Output = X;
    #[inline(always)]
    fn add(self, o: X) -> X {
        X(std::array::from_fn(|k| self.0[k] + o.0[k]))
    }
}

impl Sub for X {
    type Output = X;
    #[inline(always)]
    fn sub(self, o: X) -> X {
        X(std::array::from_fn(|k| self.0[k] - o.0[k]))
    }
}

impl Mul for X {
    type Output = X;
    #[inline(always)]
    fn mul(self, o: X) -> X {
        X(std::array::from_fn(|k| self.0[k] * o.0[k]))
    }
}

impl Mul<f64> for X {
    type Output = X;
    #[inline(always)]
    fn mul(self, o: f64) -> X {
        X(std::array::from_fn(|k| self.0[k] * o))
    }
}

/// `x` beyond which [`sin_cos`] leaves a group of points to `f64::sin_cos`.
const REDUCED_UP_TO: f64 = 1e5;

/// `(sin x, cos x)` of each point, within two units in the last place of `f64::sin_cos`
/// (`tests`), for `|x| ≤ 1e5` at every point (otherwise `f64::sin_cos` point by point).
///
/// `x = k π/2 + r` with `k` the nearest integer to `2x/π` and `|r| ≤ π/4`; `r` is taken off in
/// three parts of `π/2` (the first two of 33 bits, so that `k` times them is exact), then
/// `sin r` and `cos r` are the minimax polynomials of fdlibm's kernels, and `k mod 4` swaps
/// and negates them. Four points in one pass cost a fifth of four calls to the library's
/// `sin_cos` (`docs/performance.md`).
#[inline(always)]
fn sin_cos(x: X) -> (X, X) {
    if !x.0.iter().all(|v| v.abs() <= REDUCED_UP_TO) {
        let turns: [(f64, f64); LANES] = std::array::from_fn(|k| x.0[k].sin_cos());
        return (
            X(std::array::from_fn(|k| turns[k].0)),
            X(std::array::from_fn(|k| turns[k].1)),
        );
    }
    // π/2 = P1 + P2 + P3.
    const P1: f64 = 1.5707963267341256;
    const P2: f64 = 6.077100506303966e-11;
    const P3: f64 = 2.0222662487959506e-21;
    // Adding 1.5 × 2⁵² rounds to an integer, which the low bits of the sum then hold.
    const ROUND: f64 = 6755399441055744.0;
    const S: [f64; 6] = [
        -0.16666666666666632,
        0.00833333333332249,
        -0.0001984126982985795,
        2.7557313707070068e-06,
        -2.5050760253406863e-08,
        1.58969099521155e-10,
    ];
    const C: [f64; 6] = [
        0.0416666666666666,
        -0.001388888888887411,
        2.480158728947673e-05,
        -2.7557314351390663e-07,
        2.087572321298175e-09,
        -1.1359647557788195e-11,
    ];
    let shifted = x * std::f64::consts::FRAC_2_PI + X::splat(ROUND);
    let k = shifted - X::splat(ROUND);
    let r = x - k * P1 - k * P2 - k * P3;
    let z = r * r;
    let horner = |c: &[f64; 6]| {
        c.iter()
            .rev()
            .skip(1)
            .fold(X::splat(c[5]), |acc, &ci| acc * z + X::splat(ci))
    };
    let sin = r + r * z * horner(&S);
    let half = z * 0.5;
    let w = X::splat(1.0) - half;
    let cos = w + ((X::splat(1.0) - w - half) + z * z * horner(&C));
    // k mod 4: odd swaps sine and cosine; 2 and 3 negate the sine, 1 and 2 the cosine.
    let turn = |k: usize| {
        let quarter = shifted.0[k].to_bits();
        let odd = (quarter & 1).wrapping_neg();
        let (s, c) = (sin.0[k].to_bits(), cos.0[k].to_bits());
        let (s, c) = ((s & !odd) | (c & odd), (c & !odd) | (s & odd));
        (
            f64::from_bits(s ^ ((quarter & 2) << 62)),
            f64::from_bits(c ^ ((quarter.wrapping_add(1) & 2) << 62)),
        )
    };
    let turns: [(f64, f64); LANES] = std::array::from_fn(turn);
    (
        X(std::array::from_fn(|k| turns[k].0)),
        X(std::array::from_fn(|k| turns[k].1)),
    )
}

/// A 3-vector, one per point.
type V3 = [X; 3];
/// A rotation, one per point, row-major.
type M3 = [[X; 3]; 3];

#[inline(always)]
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn scale(a: V3, k: X) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

#[inline(always)]
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a × c` with `c` the same at every point.
#[inline(always)]
fn cross_fixed(a: V3, c: &Vector3<f64>) -> V3 {
    [
        a[1] * c.z - a[2] * c.y,
        a[2] * c.x - a[0] * c.z,
        a[0] * c.y - a[1] * c.x,
    ]
}

/// `c × a` with `c` the same at every point.
#[inline(always)]
fn fixed_cross(c: &Vector3<f64>, a: V3) -> V3 {
    [
        a[2] * c.y - a[1] * c.z,
        a[0] * c.z - a[2] * c.x,
        a[1] * c.x - a[0] * c.y,
    ]
}

/// `c` at every point.
#[inline(always)]
fn splat3(c: &Vector3<f64>) -> V3 {
    [X::splat(c.x), X::splat(c.y), X::splat(c.z)]
}

/// `c v` with `c` the same at every point.
#[inline(always)]
fn fixed_scaled(c: &Vector3<f64>, v: X) -> V3 {
    [v * c.x, v * c.y, v * c.z]
}

#[inline(always)]
fn rotate(r: &M3, v: V3) -> V3 {
    std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

#[inline(always)]
fn rotate_back(r: &M3, v: V3) -> V3 {
    std::array::from_fn(|i| r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2])
}

/// `m v` with `m` the same at every point.
#[inline(always)]
fn fixed_times(m: &Matrix3<f64>, v: V3) -> V3 {
    std::array::from_fn(|i| v[0] * m[(i, 0)] + v[1] * m[(i, 1)] + v[2] * m[(i, 2)])
}

#[inline(always)]
fn dot_fixed(c: &Vector3<f64>, v: V3) -> X {
    v[0] * c.x + v[1] * c.y + v[2] * c.z
}

/// A spatial vector `[linear; angular]` (a twist or a wrench), one per point.
#[derive(Clone, Copy, Debug, Default)]
struct Spatial {
    linear: V3,
    angular: V3,
}

impl Spatial {
    #[inline(always)]
    fn add(&self, o: &Spatial) -> Spatial {
        Spatial {
            linear: add(self.linear, o.linear),
            angular: add(self.angular, o.angular),
        }
    }
}

/// The placements `parentMi` of one joint, one per point.
#[derive(Clone, Copy, Debug, Default)]
struct Placement {
    rotation: M3,
    translation: V3,
}

impl Placement {
    /// [`crate::SE3::act_inv_motion`].
    #[inline(always)]
    fn act_inv_motion(&self, m: &Spatial) -> Spatial {
        let lever = sub(m.linear, cross(self.translation, m.angular));
        Spatial {
            linear: rotate_back(&self.rotation, lever),
            angular: rotate_back(&self.rotation, m.angular),
        }
    }

    /// [`crate::SE3::act_force`].
    #[inline(always)]
    fn act_force(&self, f: &Spatial) -> Spatial {
        let linear = rotate(&self.rotation, f.linear);
        Spatial {
            linear,
            angular: add(
                rotate(&self.rotation, f.angular),
                cross(self.translation, linear),
            ),
        }
    }
}

/// [`crate::Motion::cross_motion`]: `v × m`.
#[inline(always)]
fn cross_motion(v: &Spatial, m: &Spatial) -> Spatial {
    Spatial {
        linear: add(cross(v.angular, m.linear), cross(v.linear, m.angular)),
        angular: cross(v.angular, m.angular),
    }
}

/// [`crate::Motion::cross_force`]: `v ×* f`.
#[inline(always)]
fn cross_force(v: &Spatial, f: &Spatial) -> Spatial {
    Spatial {
        linear: cross(v.angular, f.linear),
        angular: add(cross(v.angular, f.angular), cross(v.linear, f.linear)),
    }
}

/// [`crate::Inertia::apply`]: the momentum of the twist `m`.
#[inline(always)]
fn apply(inertia: &Inertia, m: &Spatial) -> Spatial {
    Spatial {
        linear: add(
            scale(m.linear, X::splat(inertia.mass)),
            cross_fixed(m.angular, &inertia.lever),
        ),
        angular: add(
            fixed_times(&inertia.rotational, m.angular),
            fixed_cross(&inertia.lever, m.linear),
        ),
    }
}

/// Entry `index` of each point's values (`stride` a point).
#[inline(always)]
fn lane(values: &[f64], stride: usize, index: usize) -> X {
    X(std::array::from_fn(|k| values[k * stride + index]))
}

/// The joint's axis and whether it turns (revolute) or slides (prismatic).
#[derive(Clone, Copy, Debug)]
struct Axis {
    axis: Vector3<f64>,
    revolute: bool,
}

impl Axis {
    /// [`JointKind::motion`] of the rates `v`.
    #[inline(always)]
    fn motion(&self, v: X) -> Spatial {
        let along = fixed_scaled(&self.axis, v);
        let zero = [X::default(); 3];
        if self.revolute {
            Spatial {
                linear: zero,
                angular: along,
            }
        } else {
            Spatial {
                linear: along,
                angular: zero,
            }
        }
    }

    /// [`JointKind::project_force`]: `Sᵀ f`.
    #[inline(always)]
    fn project(&self, f: &Spatial) -> X {
        dot_fixed(&self.axis, if self.revolute { f.angular } else { f.linear })
    }
}

/// The workspace of [`path_inverse_dynamics_lanes`] for one model, per joint.
#[derive(Clone, Debug, Default)]
pub struct PathLanes {
    axes: Vec<Axis>,
    placements: Vec<Placement>,
    /// Twists of `q_s`, and `B`'s accelerations (gravity apart).
    v: Vec<Spatial>,
    a: Vec<Spatial>,
    /// `A`'s and `B`'s wrenches, gravity and the subtrees' first moments, in each joint's
    /// frame; the subtrees' masses (the same at every point).
    f_a: Vec<Spatial>,
    f_b: Vec<Spatial>,
    gravity: Vec<V3>,
    lever: Vec<V3>,
    mass: Vec<f64>,
}

impl PathLanes {
    /// The workspace for `model`, or `None` if the model has a joint other than revolute and
    /// prismatic ones (a free-flyer).
    pub fn new(model: &Model) -> Option<PathLanes> {
        let mut axes = vec![Axis {
            axis: Vector3::zeros(),
            revolute: true,
        }];
        for j in &model.joints[1..] {
            axes.push(match j.kind {
                JointKind::Revolute { axis } => Axis {
                    axis,
                    revolute: true,
                },
                JointKind::Prismatic { axis } => Axis {
                    axis,
                    revolute: false,
                },
                _ => return None,
            });
        }
        let joints = model.joints.len();
        Some(PathLanes {
            axes,
            placements: vec![Placement::default(); joints],
            v: vec![Spatial::default(); joints],
            a: vec![Spatial::default(); joints],
            f_a: vec![Spatial::default(); joints],
            f_b: vec![Spatial::default(); joints],
            gravity: vec![[X::default(); 3]; joints],
            lever: vec![[X::default(); 3]; joints],
            mass: vec![0.0; joints],
        })
    }
}

/// [`crate::path_inverse_dynamics`] at [`LANES`] path points: `q` (`LANES × nq`), `qs` and
/// `qss` (`LANES × nv`) point after point, and `out` (`LANES × 3 nv`) each point's `A`, `B`,
/// `G` in turn. `work` must have been made for `model`. The same formulas in the same
/// order, with each `3 × 3` product summed in a fixed order: equal to the reference to
/// round-off (`tests`).
pub fn path_inverse_dynamics_lanes(
    model: &Model,
    work: &mut PathLanes,
    q: &[f64],
    qs: &[f64],
    qss: &[f64],
    out: &mut [f64],
) -> Result<(), InputError> {
    let (nq, nv) = (model.nq(), model.nv());
    let sizes = [
        ("q", q.len(), LANES * nq),
        ("q_s", qs.len(), LANES * nv),
        ("q_ss", qss.len(), LANES * nv),
        ("coefficients", out.len(), LANES * 3 * nv),
        (
            "the workspace's joints",
            work.axes.len(),
            model.joints.len(),
        ),
    ];
    for (what, got, expected) in sizes {
        if got != expected {
            return Err(InputError::Length {
                what,
                got,
                expected,
            });
        }
    }
    for k in 0..LANES {
        let (at, point) = (k * nq..(k + 1) * nq, k * nv..(k + 1) * nv);
        check_state(model, &q[at], &qs[point.clone()], &qss[point])?;
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { recursion_avx2(model, work, q, qs, qss, out) };
        return Ok(());
    }
    recursion(model, work, q, qs, qss, out);
    Ok(())
}

/// [`recursion`] compiled for AVX2: four points an instruction instead of two (SSE2). The
/// same operations, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn recursion_avx2(
    model: &Model,
    work: &mut PathLanes,
    q: &[f64],
    qs: &[f64],
    qss: &[f64],
    out: &mut [f64],
) {
    recursion(model, work, q, qs, qss, out)
}

/// The recursion of [`path_inverse_dynamics_lanes`], its input checked.
#[inline(always)]
fn recursion(
    model: &Model,
    work: &mut PathLanes,
    q: &[f64],
    qs: &[f64],
    qss: &[f64],
    out: &mut [f64],
) {
    let (nq, nv) = (model.nq(), model.nv());
    work.gravity[0] = splat3(&-model.gravity);
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let p = j.parent;
        let placement = &mut work.placements[i];
        let (sin, cos) = if work.axes[i].revolute {
            sin_cos(lane(q, nq, j.idx_q))
        } else {
            (X::default(), X::default())
        };
        for k in 0..LANES {
            let li = j.local_placement_turned(&q[k * nq + j.idx_q..], (sin.0[k], cos.0[k]));
            // Column-major arrays: fixed sizes, no index checks.
            let (columns, t): ([[f64; 3]; 3], [f64; 3]) =
                (li.rotation.into(), li.translation.into());
            for (r, row) in placement.rotation.iter_mut().enumerate() {
                for (c, lane) in row.iter_mut().enumerate() {
                    lane.0[k] = columns[c][r];
                }
            }
            for (lane, value) in placement.translation.iter_mut().zip(t) {
                lane.0[k] = value;
            }
        }
        let li = *placement;
        let axis = work.axes[i];
        let sj = axis.motion(lane(qs, nv, j.idx_v));
        // A's acceleration and B's velocity: the twist of q_s.
        let vi = li.act_inv_motion(&work.v[p]).add(&sj);
        let ai = li
            .act_inv_motion(&work.a[p])
            .add(&axis.motion(lane(qss, nv, j.idx_v)))
            .add(&cross_motion(&vi, &sj));
        // Gravity has no angular part: rotated only.
        work.gravity[i] = rotate_back(&li.rotation, work.gravity[p]);
        let inertia = &model.inertias[i];
        let momentum = apply(inertia, &vi);
        work.f_b[i] = apply(inertia, &ai).add(&cross_force(&vi, &momentum));
        work.f_a[i] = momentum;
        work.mass[i] = inertia.mass;
        work.lever[i] = splat3(&inertia.lever);
        work.v[i] = vi;
        work.a[i] = ai;
    }
    for i in (1..model.joints.len()).rev() {
        let j = &model.joints[i];
        let (fa, fb) = (work.f_a[i], work.f_b[i]);
        let (mass, lever, gi) = (work.mass[i], work.lever[i], work.gravity[i]);
        let fg = Spatial {
            linear: scale(gi, X::splat(mass)),
            angular: cross(lever, gi),
        };
        let axis = work.axes[i];
        for (part, f) in [fa, fb, fg].iter().enumerate() {
            let value = axis.project(f);
            for k in 0..LANES {
                out[k * 3 * nv + part * nv + j.idx_v] = value.0[k];
            }
        }
        if j.parent > 0 {
            let (p, li) = (j.parent, work.placements[i]);
            work.f_a[p] = work.f_a[p].add(&li.act_force(&fa));
            work.f_b[p] = work.f_b[p].add(&li.act_force(&fb));
            // The subtree's first moment about the parent's origin, in the parent's frame.
            work.mass[p] += mass;
            let moved = add(
                rotate(&li.rotation, lever),
                scale(li.translation, X::splat(mass)),
            );
            work.lever[p] = add(work.lever[p], moved);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units in the last place between `a` and the library's `b` (at least that of 2⁻¹⁰²²).
    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    /// The lanes' sine and cosine against `f64::sin_cos`: seeded angles up to the reduction's
    /// range, angles within round-off of multiples of `π/4`, and the fall-back beyond.
    #[test]
    fn sin_cos_is_the_library_s_to_two_units_in_the_last_place() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut angles = vec![0.0, -0.0, 1e-300, -1e-8, REDUCED_UP_TO, -REDUCED_UP_TO, 3e5];
        for k in -400..=400 {
            let at = k as f64 * std::f64::consts::FRAC_PI_4;
            angles.extend([at, at.next_up(), at.next_down(), at + 1e-9]);
        }
        for scale in [1.0, 10.0, 1e3, REDUCED_UP_TO] {
            angles.extend((0..20_000).map(|_| scale * (2.0 * uniform() - 1.0)));
        }
        let mut worst: f64 = 0.0;
        for group in angles.chunks_exact(LANES) {
            let (sin, cos) = sin_cos(X(group.try_into().unwrap()));
            for (k, &x) in group.iter().enumerate() {
                let (s, c) = x.sin_cos();
                let error = ulps(sin.0[k], s).max(ulps(cos.0[k], c));
                assert!(error <= 2.0, "sin_cos({x:e}): {error} ulps");
                worst = worst.max(error);
            }
        }
        assert!(
            worst > 0.0,
            "the polynomial and the library never differ: not exercised"
        );
    }

    /// The AVX2 build of the recursion and the portable one give the same bits (the same IEEE
    /// operations, four points or two an instruction).
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx2_and_the_portable_recursion_are_the_same_bits() {
        if !std::is_x86_feature_detected!("avx2") {
            return;
        }
        let urdf = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../python/kinoretime/data/kino4.urdf"
        );
        let model = crate::model_from_urdf_file(urdf, Default::default()).unwrap();
        let (nq, nv) = (model.nq(), model.nv());
        let mut work = PathLanes::new(&model).unwrap();
        let wave = |n: usize, phase: f64| -> Vec<f64> {
            (0..n).map(|k| (0.7 * k as f64 + phase).sin()).collect()
        };
        let (q, qs, qss) = (
            wave(LANES * nq, 0.1),
            wave(LANES * nv, 0.2),
            wave(LANES * nv, 0.3),
        );
        let (mut portable, mut avx2) = (vec![0.0; LANES * 3 * nv], vec![1.0; LANES * 3 * nv]);
        recursion(&model, &mut work, &q, &qs, &qss, &mut portable);
        // SAFETY: the CPU has AVX2, checked above.
        unsafe { recursion_avx2(&model, &mut work, &q, &qs, &qss, &mut avx2) };
        assert!(portable.iter().any(|v| *v != 0.0));
        assert_eq!(portable, avx2);
    }
}
