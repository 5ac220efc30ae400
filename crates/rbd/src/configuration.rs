//! Reference configurations: neutral and seeded random.

use crate::joint::JointKind;
use crate::model::Model;
use nalgebra::DVector;

/// The neutral configuration: zero joint positions, the free-flyer at the origin with the
/// identity quaternion `(0, 0, 0, 1)`.
pub fn neutral(model: &Model) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq());
    for j in model.joints() {
        if j.kind == JointKind::FreeFlyer {
            q[j.idx_q + 6] = 1.0;
        }
    }
    q
}

/// A configuration drawn from a seeded generator (same seed, same result on every platform):
/// uniform within finite position limits; in `[-π, π]` for unbounded revolute joints, in
/// `[-1, 1]` m for unbounded prismatic joints and free-flyer positions; a uniformly
/// distributed unit quaternion for a free-flyer.
pub fn random_configuration(model: &Model, seed: u64) -> DVector<f64> {
    let mut rng = SplitMix64(seed);
    let mut q = neutral(model);
    let (lo, hi) = (model.lower_position_limit(), model.upper_position_limit());
    for j in &model.joints()[1..] {
        let i = j.idx_q;
        match j.kind {
            JointKind::Universe => {}
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
                let default = if matches!(j.kind, JointKind::Revolute { .. }) {
                    std::f64::consts::PI
                } else {
                    1.0
                };
                let (l, h) = if lo[i].is_finite() && hi[i].is_finite() {
                    (lo[i], hi[i])
                } else {
                    (-default, default)
                };
                q[i] = l + (h - l) * rng.uniform();
            }
            JointKind::FreeFlyer => {
                for k in 0..3 {
                    q[i + k] = 2.0 * rng.uniform() - 1.0;
                }
                // Shoemake's uniform random rotation.
                let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
                let tau = 2.0 * std::f64::consts::PI;
                let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
                q[i + 3] = a * (tau * u2).sin();
                q[i + 4] = a * (tau * u2).cos();
                q[i + 5] = b * (tau * u3).sin();
                q[i + 6] = b * (tau * u3).cos();
            }
        }
    }
    q
}

/// Steele, Lea and Flood's SplitMix64: small, fast and good enough for test configurations.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}
