//! Quasi-static walks by whole-body IK ([`walk`]): over footholds of any height and
//! orientation, with hands leaning on surfaces, the stance soles and held hands exactly in
//! place at every sample. The paper's stepping sequence (Caron et al., Section 4;
//! [`stepping_sequence`]) is one of them: centre of mass over the left foot; the right foot
//! lifted, moved forward and lowered; centre of mass over the right foot; the same for the
//! left foot; centre of mass to the middle of the support area. Each of these nine moves takes
//! one chunk (5.9 s in the paper, 53.1 s in all), with targets interpolated by
//! `(1 − cos πτ) / 2` (zero velocity, non-zero acceleration at keyframes).

use crate::ik::{FootTask, Ik, IkError, IkSettings, IkTargets, PointTask};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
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
    /// `(t_start, t_end, contacts)`: 0 the left foot, 1 the right foot, `2 + j` the hand
    /// support `j` of [`Walk::hands`].
    pub phases: Vec<(f64, f64, Vec<usize>)>,
    /// Centre-of-mass target at each sample (world).
    pub com: Vec<[f64; 3]>,
    /// Worst foot (and hand point) and centre-of-mass errors of the IK over all samples.
    pub foot_error: f64,
    pub com_error: f64,
}

/// A foot of [`Walk`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Foot {
    Left,
    Right,
}

impl Foot {
    fn index(self) -> usize {
        self as usize
    }
}

/// Where a sole is put: the pose (world) of the surface under it, its origin on the surface
/// below the sole frame's origin and its z axis the surface normal. The sole frame stands
/// `sole_height` above it along that normal, with the surface's orientation.
#[derive(Clone, Debug)]
pub struct Foothold {
    pub foot: Foot,
    pub surface: SE3,
}

/// A hand (any frame) leaning on a surface for part of a [`Walk`]: it reaches `target` during
/// one move in double support before the weight shift of foothold `steps.0`, bears on the
/// surface until foothold `steps.1 − 1` has landed, then leaves along `normal` by
/// [`Walk::hand_clearance`] during one move. Its chain from the base (the joints supporting
/// `frame` up to the first branching, e.g. the arm up to its shoulder) joins the IK tasks while
/// the hand is held, and keeps its angles at release afterwards; before the reach it follows
/// `q0`.
#[derive(Clone, Debug)]
pub struct HandSupport {
    pub frame: usize,
    /// The contact point in the hand frame (m).
    pub point: Vector3<f64>,
    /// Where it touches the surface (world, m).
    pub target: Vector3<f64>,
    /// The surface's outward normal (world, unit).
    pub normal: Vector3<f64>,
    pub steps: (usize, usize),
}

/// A quasi-static walk over footholds (SI units, world z up): from the start stance, for each
/// foothold the centre of mass moves over the other (stance) sole, then the foot lifts
/// vertically to `step_height` above the higher of its start and end surfaces, moves there
/// (orientation interpolated), and lowers; at the end the centre of mass moves to the middle
/// of the soles. Hand supports add a reach and a release move each. Every move takes `chunk`
/// seconds with targets on `(1 − cos πτ) / 2` (the swing height on `swing_exponent`), IK
/// every `dt`.
#[derive(Clone, Debug)]
pub struct Walk {
    /// Frames of the left and right soles (their origin on the sole plane).
    pub left_foot: usize,
    pub right_foot: usize,
    /// The sole centre in the sole frame (the point the centre of mass is brought over).
    pub sole_center: Vector3<f64>,
    /// Height of the sole frames' origins above their surface.
    pub sole_height: f64,
    /// The start surfaces of the left and right soles.
    pub start: [SE3; 2],
    pub footholds: Vec<Foothold>,
    pub hands: Vec<HandSupport>,
    /// How far from the stance sole's centre, along the sole's lateral axis toward the other
    /// foot, the centre of mass stands in single support.
    pub com_inset: f64,
    /// Centre-of-mass height above the surface of the sole it stands over (at the start and
    /// the end, above the mean of the two soles' surfaces).
    pub com_height: f64,
    pub step_height: f64,
    /// See [`SequenceSettings::swing_exponent`].
    pub swing_exponent: Option<u32>,
    /// How far a hand leaves its surface at release (m).
    pub hand_clearance: f64,
    pub chunk: f64,
    pub dt: f64,
    /// Only the first `moves` moves (`None`: all).
    pub moves: Option<usize>,
    /// The IK's weights and tolerances.
    pub ik: IkSettings,
}

fn blend(a: f64, b: f64, tau: f64) -> f64 {
    let w = 0.5 * (1.0 - (std::f64::consts::PI * tau.clamp(0.0, 1.0)).cos());
    a + (b - a) * w
}

fn blend3(a: &Vector3<f64>, b: &Vector3<f64>, tau: f64) -> Vector3<f64> {
    Vector3::new(
        blend(a.x, b.x, tau),
        blend(a.y, b.y, tau),
        blend(a.z, b.z, tau),
    )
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

/// What a sole does during a move (poses of its surface).
#[derive(Clone, Debug)]
enum Sole {
    Still(SE3),
    /// Rises from the surface to height `top`.
    Lift(SE3, f64),
    /// Moves at height `top` from above one surface to above the other.
    Carry(SE3, SE3, f64),
    /// Lowers from `top` onto the surface.
    Lower(SE3, f64),
}

/// What a hand does during a move.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hand {
    Free,
    Reach,
    Hold,
    Release,
    /// Released: its joints keep their angles.
    Released,
}

#[derive(Clone, Debug)]
struct Move {
    soles: [Sole; 2],
    com: (Vector3<f64>, Vector3<f64>),
    hands: Vec<Hand>,
    contacts: Vec<usize>,
}

impl Sole {
    /// The surface pose at `tau` of the move.
    fn at(&self, tau: f64, exponent: Option<u32>) -> SE3 {
        let lifted = |p: &SE3, z: f64| {
            let t = p.translation;
            SE3::new(p.rotation, Vector3::new(t.x, t.y, z))
        };
        match self {
            Sole::Still(p) => *p,
            Sole::Lift(p, top) => {
                let z = p.translation.z;
                lifted(p, z + rise(top - z, tau, exponent))
            }
            Sole::Carry(a, b, top) => {
                let rotation = if a.rotation == b.rotation {
                    a.rotation
                } else {
                    let qa = UnitQuaternion::from_matrix(&a.rotation);
                    let qb = UnitQuaternion::from_matrix(&b.rotation);
                    let w = blend(0.0, 1.0, tau);
                    *qa.slerp(&qb, w).to_rotation_matrix().matrix()
                };
                let mut p = blend3(&a.translation, &b.translation, tau);
                p.z = *top;
                SE3::new(rotation, p)
            }
            Sole::Lower(p, top) => {
                let z = p.translation.z;
                lifted(p, z + rise(top - z, 1.0 - tau, exponent))
            }
        }
    }
}

impl Walk {
    /// The world point the centre of mass is brought over on `surface` (the sole centre, moved
    /// `inset` along the sole's lateral axis, `side` = +1 toward its left).
    fn over(&self, surface: &SE3, inset: f64, side: f64) -> Vector3<f64> {
        let c = self.sole_center;
        let centre = surface.translation + surface.rotation * Vector3::new(c.x, c.y, 0.0);
        let mut p = centre + surface.rotation * Vector3::new(0.0, side * inset, 0.0);
        p.z = surface.translation.z + self.com_height;
        p
    }

    fn middle(&self, soles: &[SE3; 2]) -> Vector3<f64> {
        let (a, b) = (
            self.over(&soles[0], 0.0, 0.0),
            self.over(&soles[1], 0.0, 0.0),
        );
        Vector3::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y), 0.5 * (a.z + b.z))
    }

    /// The moves, in order.
    fn plan(&self) -> Vec<Move> {
        let mut soles = self.start;
        let mut com = self.middle(&soles);
        let mut hands = vec![Hand::Free; self.hands.len()];
        let mut moves = Vec::new();
        let still = |soles: &[SE3; 2]| [Sole::Still(soles[0]), Sole::Still(soles[1])];
        for (i, step) in self.footholds.iter().enumerate() {
            for j in 0..hands.len() {
                if self.hands[j].steps.0 == i {
                    hands[j] = Hand::Reach;
                    moves.push(Move::new(still(&soles), (com, com), &hands, &[0, 1]));
                    hands[j] = Hand::Hold;
                }
            }
            let (f, g) = (step.foot.index(), 1 - step.foot.index());
            // Over the stance sole, inset toward the swing foot's side.
            let over = self.over(&soles[g], self.com_inset, if g == 0 { -1.0 } else { 1.0 });
            moves.push(Move::new(still(&soles), (com, over), &hands, &[0, 1]));
            com = over;
            let top = soles[f].translation.z.max(step.surface.translation.z) + self.step_height;
            for sole in [
                Sole::Lift(soles[f], top),
                Sole::Carry(soles[f], step.surface, top),
                Sole::Lower(step.surface, top),
            ] {
                let mut both = still(&soles);
                both[f] = sole;
                moves.push(Move::new(both, (com, com), &hands, &[g]));
            }
            soles[f] = step.surface;
            for j in 0..hands.len() {
                if self.hands[j].steps.1 == i + 1 {
                    hands[j] = Hand::Release;
                    moves.push(Move::new(still(&soles), (com, com), &hands, &[0, 1]));
                    hands[j] = Hand::Released;
                }
            }
        }
        moves.push(Move::new(
            still(&soles),
            (com, self.middle(&soles)),
            &hands,
            &[0, 1],
        ));
        moves
    }

    fn check(&self, model: &Model) -> Result<(), IkError> {
        let bad = |m: String| Err(IkError::Input(m));
        let times = [self.dt, self.chunk];
        if !times.iter().all(|t| t.is_finite() && *t > 0.0) {
            return bad(format!(
                "dt = {} and chunk = {} must be finite and > 0",
                self.dt, self.chunk
            ));
        }
        let ratio = self.chunk / self.dt;
        if (ratio - ratio.round()).abs() >= 1e-9 {
            return bad(format!(
                "dt = {} must divide the chunk duration {}",
                self.dt, self.chunk
            ));
        }
        let lengths = [
            ("com_inset", self.com_inset),
            ("com_height", self.com_height),
            ("step_height", self.step_height),
            ("sole_height", self.sole_height),
        ];
        if let Some((name, v)) = lengths.iter().find(|(_, v)| !v.is_finite()) {
            return bad(format!("{name} = {v} must be finite"));
        }
        if !self.sole_center.iter().all(|x| x.is_finite()) {
            return bad(format!(
                "sole_center = {:?} must be finite",
                self.sole_center.as_slice()
            ));
        }
        if self.com_height <= 0.0 {
            return bad(format!(
                "com_height = {} must be > 0 (above the support surface)",
                self.com_height
            ));
        }
        if self.step_height < 0.0 {
            return bad(format!(
                "step_height = {} must be ≥ 0 (the swing's height above the higher of its \
                 surfaces)",
                self.step_height
            ));
        }
        if let Some(n) = self.swing_exponent.filter(|&n| n < 2) {
            return bad(format!(
                "swing_exponent = {n} must be at least 2 (zero velocity at lift-off and \
                 touch-down)"
            ));
        }
        if self.footholds.is_empty() {
            return bad("a walk needs at least one foothold".into());
        }
        let surfaces = self
            .start
            .iter()
            .chain(self.footholds.iter().map(|f| &f.surface));
        for (k, surface) in surfaces.enumerate() {
            let r = surface.rotation;
            let orthonormal = (r.transpose() * r - Matrix3::identity()).amax() <= 1e-9;
            if !(orthonormal
                && r.determinant() > 0.0
                && surface.translation.iter().all(|x| x.is_finite()))
            {
                let what = match k {
                    0 => "the left start surface".to_string(),
                    1 => "the right start surface".to_string(),
                    _ => format!("foothold {}", k - 2),
                };
                return bad(format!(
                    "{what}: the pose must be finite with a rotation matrix"
                ));
            }
        }
        let frames = model.frames().len();
        for (j, hand) in self.hands.iter().enumerate() {
            let (a, b) = hand.steps;
            if !(a < b && b <= self.footholds.len()) {
                return bad(format!(
                    "hand support {j}: steps = ({a}, {b}) must satisfy steps.0 < steps.1 <= {} \
                     (the number of footholds)",
                    self.footholds.len()
                ));
            }
            if hand.frame >= frames || [self.left_foot, self.right_foot].contains(&hand.frame) {
                return bad(format!(
                    "hand support {j}: frame {} is not a hand",
                    hand.frame
                ));
            }
            let finite = hand
                .point
                .iter()
                .chain(hand.target.iter())
                .all(|x| x.is_finite());
            if !(finite && (hand.normal.norm() - 1.0).abs() <= 1e-9) {
                return bad(format!(
                    "hand support {j}: point and target must be finite and the normal a unit \
                     vector"
                ));
            }
        }
        let planned = self.plan().len();
        if let Some(m) = self.moves.filter(|&m| m == 0 || m > planned) {
            return bad(format!("moves = {m} must be between 1 and {planned}"));
        }
        if self.ik.max_posture_step.is_nan() || self.ik.max_posture_step <= 0.0 {
            return bad(format!(
                "max_posture_step = {} must be > 0",
                self.ik.max_posture_step
            ));
        }
        if !(self.hand_clearance.is_finite() && self.hand_clearance >= 0.0) {
            return bad(format!(
                "hand_clearance = {} must be ≥ 0",
                self.hand_clearance
            ));
        }
        Ok(())
    }
}

impl Move {
    fn new(
        soles: [Sole; 2],
        com: (Vector3<f64>, Vector3<f64>),
        hands: &[Hand],
        feet: &[usize],
    ) -> Move {
        let mut contacts = feet.to_vec();
        contacts.extend(
            (0..hands.len())
                .filter(|&j| hands[j] == Hand::Hold)
                .map(|j| 2 + j),
        );
        Move {
            soles,
            com,
            hands: hands.to_vec(),
            contacts,
        }
    }
}

/// The paper's sequence as a [`Walk`]: the soles `stance_width` apart on the floor, the right
/// foot then the left one a step length ahead.
pub fn paper_walk(s: &SequenceSettings) -> Walk {
    let (w, l) = (0.5 * s.stance_width, s.step_length);
    let floor = |x: f64, y: f64| SE3::new(Matrix3::identity(), Vector3::new(x, y, 0.0));
    Walk {
        left_foot: s.left_foot,
        right_foot: s.right_foot,
        sole_center: s.sole_center,
        sole_height: s.sole_height,
        start: [floor(0.0, w), floor(0.0, -w)],
        footholds: vec![
            Foothold {
                foot: Foot::Right,
                surface: floor(l, -w),
            },
            Foothold {
                foot: Foot::Left,
                surface: floor(l, w),
            },
        ],
        hands: Vec::new(),
        com_inset: s.com_inset,
        com_height: s.com_height,
        step_height: s.step_height,
        swing_exponent: s.swing_exponent,
        hand_clearance: 0.05,
        chunk: s.chunk,
        dt: s.dt,
        moves: Some(s.moves),
        ik: IkSettings::default(),
    }
}

/// A hand's own chain (size nv): from the joint that moves `frame` up to the first joint whose
/// parent branches (an arm up to its shoulder, not the waist).
fn arm(model: &Model, frame: usize) -> Vec<bool> {
    let joints = model.joints();
    let children = |p: usize| joints.iter().filter(|j| j.parent == p).count();
    let mut dofs = vec![false; model.nv()];
    let mut j = model.frames()[frame].joint;
    while j > 1 || (j == 1 && !model.is_floating()) {
        let v = joints[j].idx_v;
        dofs[v..v + joints[j].nv()]
            .iter_mut()
            .for_each(|d| *d = true);
        let parent = joints[j].parent;
        if parent == 0 || children(parent) > 1 {
            break;
        }
        j = parent;
    }
    dofs
}

/// Generates the paper's sequence from the initial configuration `q0` (see [`walk`]).
pub fn stepping_sequence(
    model: Arc<Model>,
    q0: &[f64],
    settings: &SequenceSettings,
) -> Result<SteppingMotion, IkError> {
    if !(1..=9).contains(&settings.moves) {
        return Err(IkError::Input(format!(
            "moves = {} must be between 1 and 9",
            settings.moves
        )));
    }
    walk(model, q0, &paper_walk(settings))
}

/// Generates `w` from the initial configuration `q0`: whole-body IK at every sample, the soles
/// (and held hands) exactly on their targets, the base upright, the centre of mass on its
/// target, the legs and base balancing while the waist, arms and head keep `q0`'s posture
/// (a hand support's arm apart, see [`HandSupport`]).
pub fn walk(model: Arc<Model>, q0: &[f64], w: &Walk) -> Result<SteppingMotion, IkError> {
    w.check(&model)?;
    let mut plan = w.plan();
    plan.truncate(w.moves.unwrap_or(plan.len()));
    let nv = model.nv();
    if !w.hands.is_empty() && model.nq() != nv + 1 {
        return Err(IkError::Input(
            "hand supports need joints of one coordinate each".into(),
        ));
    }
    // Balance with the legs and the base only: the waist, arms and head keep their posture.
    let mut mask = vec![false; nv];
    mask[..6].iter_mut().for_each(|m| *m = true);
    for frame in [w.left_foot, w.right_foot] {
        for &k in model.supports(model.frames()[frame].joint) {
            mask[k] = true;
        }
    }
    let hand_dofs: Vec<Vec<bool>> = w.hands.iter().map(|h| arm(&model, h.frame)).collect();
    let mut ik = Ik::new(model.clone(), q0.to_vec())?;
    ik.task_dofs = Some(mask);
    ik.settings = w.ik.clone();
    let mut q = q0.to_vec();
    let duration = plan.len() as f64 * w.chunk;
    let steps = (duration / w.dt).round() as usize;
    let mut out = SteppingMotion {
        t: Vec::new(),
        q: Vec::new(),
        phases: Vec::new(),
        com: Vec::new(),
        foot_error: 0.0,
        com_error: 0.0,
    };
    // Where each reaching hand started (captured at the reach's first sample).
    let mut reach_from: Vec<Option<Vector3<f64>>> = vec![None; w.hands.len()];
    let mut released = vec![false; w.hands.len()];
    let sole_pose = |p: SE3| {
        let offset = p.rotation * Vector3::new(0.0, 0.0, w.sole_height);
        SE3::new(p.rotation, p.translation + offset)
    };
    for i in 0..=steps {
        let t = i as f64 * w.dt;
        let at = t.min(duration - 1e-12);
        let k = ((at / w.chunk).floor() as usize).min(plan.len() - 1);
        let tau = at / w.chunk - k as f64;
        let step = &plan[k];
        let feet = [w.left_foot, w.right_foot]
            .iter()
            .zip(&step.soles)
            .map(|(&frame, sole)| FootTask {
                frame,
                target: sole_pose(sole.at(tau, w.swing_exponent)),
            })
            .collect();
        let c = blend3(&step.com.0, &step.com.1, tau);
        let mut targets = IkTargets {
            feet,
            points: Vec::new(),
            com: c,
            base_rotation: Matrix3::identity(),
        };
        let solve = |ik: &mut Ik, q: &mut [f64], targets: &IkTargets| {
            ik.solve(q, targets).map_err(|e| match e {
                IkError::NotConverged(m) => IkError::NotConverged(format!("at t = {t:.2}: {m}")),
                other => other,
            })
        };
        for (j, hand) in w.hands.iter().enumerate() {
            let away = hand.target + hand.normal * w.hand_clearance;
            let target = match step.hands[j] {
                Hand::Free => continue,
                Hand::Released if released[j] => continue,
                // The first sample after the release still holds the hand (then frozen).
                Hand::Released => away,
                Hand::Reach => {
                    if reach_from[j].is_none() {
                        // The hand's position with its arm still on the posture.
                        solve(&mut ik, &mut q, &targets)?;
                        let placed = ik.frame_placement(&q, hand.frame)?;
                        reach_from[j] = Some(placed.translation + placed.rotation * hand.point);
                    }
                    blend3(&reach_from[j].expect("captured"), &hand.target, tau)
                }
                Hand::Hold => hand.target,
                Hand::Release => blend3(&hand.target, &away, tau),
            };
            targets.points.push(PointTask {
                frame: hand.frame,
                point: hand.point,
                target,
                dofs: hand_dofs[j].clone(),
            });
        }
        let report = solve(&mut ik, &mut q, &targets)?;
        // A released hand's chain keeps its angles from here on.
        for (j, dofs) in hand_dofs.iter().enumerate() {
            if step.hands[j] == Hand::Released && !released[j] {
                released[j] = true;
                for v in (0..nv).filter(|&v| dofs[v]) {
                    ik.posture[v + 1] = q[v + 1];
                }
            }
        }
        out.foot_error = out.foot_error.max(report.foot_error);
        out.com_error = out.com_error.max(report.com_error);
        out.t.push(t);
        out.q.extend_from_slice(&q);
        out.com.push([c.x, c.y, c.z]);
        // Contact phases, merged while the set is unchanged.
        match out.phases.last_mut() {
            Some(last) if last.2 == step.contacts => last.1 = t,
            _ => {
                let start = out.phases.last().map_or(0.0, |p| p.1);
                out.phases.push((start, t, step.contacts.clone()));
            }
        }
    }
    debug_assert_eq!(out.q.len(), model.nq() * out.t.len());
    // A phase change found at sample t means the switch happened at the chunk boundary before.
    for k in 1..out.phases.len() {
        let boundary = (out.phases[k].0 / w.chunk).round() * w.chunk;
        out.phases[k - 1].1 = boundary;
        out.phases[k].0 = boundary;
    }
    if let Some(last) = out.phases.last_mut() {
        last.1 = *out.t.last().expect("at least one sample");
    }
    Ok(out)
}
