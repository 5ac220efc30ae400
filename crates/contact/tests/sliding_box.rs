//! Analytic checks of the contact constraints on a free-floating box standing on four corner
//! points, sliding along world `x` (`q(s) = [L s, 0, h, identity, ]`, `s ∈ [0, 1]`).
//!
//! The floor must supply the force `m (L s̈, 0, g)` at the centre of mass, height `h` above
//! the floor. With corners at `x = ±a`, the moment balance puts `F_front − F_back =
//! −h m L s̈ / a` on the two pairs of points, so `f_min` per point allows
//! `|s̈| ≤ a (m g − 4 f_min) / (h m L)`; the pyramid (faces `±f_x ± f_y ≤ μ f_z`) allows
//! `|s̈| ≤ μ g / L`. Nothing depends on `ṡ²` (no rotation), and the ZMP is
//! `c_x − h L s̈ / g`. Every bound is of the form `|s̈| ≤ u*`, so the rest-to-rest optimum
//! over the path is bang-bang, of duration `2 / sqrt(u*)`.

use contact::{
    polygon_at, Contact, ContactSchedule, ContactStability, Mode, Phase, StabilityOptions,
    Verifier, ZmpRegion, ZmpRows,
};
use nalgebra::Vector3;
use std::sync::Arc;
use topp::{Method, Path, Retimer};

const MASS: f64 = 10.0;
const HEIGHT: f64 = 0.5;
const HALF_LENGTH: f64 = 0.1;
const HALF_WIDTH: f64 = 0.08;
const TRAVEL: f64 = 1.0;
const G: f64 = 9.81;

fn model() -> Arc<rbd::Model> {
    let xml = format!(
        r#"<robot name="box"><link name="box"><inertial><mass value="{MASS}"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.08"/></inertial></link>
        </robot>"#
    );
    let options = rbd::UrdfOptions {
        floating_base: true,
        ..Default::default()
    };
    Arc::new(rbd::model_from_urdf_str(&xml, options).unwrap())
}

fn corners() -> Vec<Vector3<f64>> {
    [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .iter()
        .map(|&(x, y)| Vector3::new(x * HALF_LENGTH, y * HALF_WIDTH, -HEIGHT))
        .collect()
}

fn contact(model: &rbd::Model, mu: f64, f_min: f64) -> Contact {
    Contact::new(model, "box", corners(), mu, f_min).unwrap()
}

/// The box on its four corners (μ = 0.8, f_min = 10 N) along the whole slide.
fn standing(model: &rbd::Model) -> Arc<ContactSchedule> {
    let phase = Phase {
        s_start: 0.0,
        s_end: 1.0,
        contacts: vec![0],
    };
    Arc::new(ContactSchedule::new(vec![contact(model, 0.8, 10.0)], vec![phase]).unwrap())
}

/// `(q, q_s, q_ss)` of the sliding path at `s`.
fn state(s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = vec![TRAVEL * s, 0.0, HEIGHT, 0.0, 0.0, 0.0, 1.0];
    let mut qs = vec![0.0; 6];
    qs[0] = TRAVEL;
    (q, qs, vec![0.0; 6])
}

/// The slide as a path: free-flyer `q` (nq = 7), base velocity in the base frame (nv = 6).
struct Slide;

impl Path for Slide {
    fn nq(&self) -> usize {
        7
    }
    fn nv(&self) -> usize {
        6
    }
    fn s_start(&self) -> f64 {
        0.0
    }
    fn s_end(&self) -> f64 {
        1.0
    }
    fn eval(&self, s: f64, q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        let (at, at_s, at_ss) = state(s);
        q.copy_from_slice(&at);
        qs.copy_from_slice(&at_s);
        qss.copy_from_slice(&at_ss);
    }
}

/// The bound on `|s̈|` from `f_min` and from friction.
fn bound(mu: f64, f_min: f64) -> f64 {
    let moment = HALF_LENGTH * (MASS * G - 4.0 * f_min) / (HEIGHT * MASS * TRAVEL);
    moment.min(mu * G / TRAVEL)
}

#[test]
fn exact_polygon_is_the_analytic_band() {
    let model = model();
    let tau = vec![f64::INFINITY; model.nv()];
    let (q, qs, qss) = state(0.3);
    // f_min binds in the first case, friction in the second.
    for (mu, f_min) in [(0.8, 10.0), (0.1, 10.0)] {
        let vertices = polygon_at(
            &model,
            vec![contact(&model, mu, f_min)],
            &tau,
            &q,
            &qs,
            &qss,
        );
        let vertices = vertices.unwrap();
        let expected = bound(mu, f_min);
        let u_max = vertices
            .iter()
            .map(|v| v[0])
            .fold(f64::NEG_INFINITY, f64::max);
        let u_min = vertices.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min);
        assert!(
            (u_max / expected - 1.0).abs() < 1e-9,
            "{u_max} against {expected}"
        );
        assert!(
            (u_min / expected + 1.0).abs() < 1e-9,
            "{u_min} against {}",
            -expected
        );
        // ṡ² is free up to the projection's cap, from 0.
        let x_min = vertices.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min);
        let x_max = vertices
            .iter()
            .map(|v| v[1])
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(x_min, 0.0);
        assert!(
            (x_max / contact::exact::X_CAP - 1.0).abs() < 1e-9,
            "{x_max}"
        );
    }
}

#[test]
fn verification_margin_changes_sign_at_the_bound() {
    let model = model();
    let tau = vec![f64::INFINITY; model.nv()];
    let schedule = standing(&model);
    let mut verifier = Verifier::new(model.clone(), schedule, &tau).unwrap();
    let (q, qs, _) = state(0.5);
    let u = bound(0.8, 10.0);
    for (factor, feasible) in [(0.0, true), (0.99, true), (-0.99, true), (1.01, false)] {
        let a: Vec<f64> = qs.iter().map(|v| v * factor * u).collect();
        let v: Vec<f64> = qs.iter().map(|v| v * 2.0).collect();
        let margin = verifier.margin(&q, &v, &a, 0.5).unwrap();
        assert_eq!(
            margin >= 0.0,
            feasible,
            "s̈ = {} u*: margin {margin}",
            factor
        );
    }
}

#[test]
fn feedforward_forces_carry_the_box_with_the_analytic_margin() {
    let model = model();
    let tau = vec![f64::INFINITY; model.nv()];
    let schedule = standing(&model);
    let mut verifier = Verifier::new(model.clone(), schedule, &tau).unwrap();
    let (q, qs, _) = state(0.5);
    let weight = MASS * G;
    let u = bound(0.8, 10.0);
    for factor in [0.0, 0.5, -0.9, 1.2] {
        let a: Vec<f64> = qs.iter().map(|v| v * factor * u).collect();
        let v: Vec<f64> = qs.iter().map(|v| v * 2.0).collect();
        let ff = verifier.feedforward(&q, &v, &a, 0.5).unwrap();
        assert!(ff.tau.is_empty() && ff.forces.len() == 4);
        // The floor supplies m (L s̈, 0, g), and the forces meet the base equations.
        let total = ff
            .forces
            .iter()
            .fold([0.0; 3], |t, f| [t[0] + f[0], t[1] + f[1], t[2] + f[2]]);
        let want = [MASS * TRAVEL * factor * u, 0.0, weight];
        for d in 0..3 {
            assert!(
                (total[d] - want[d]).abs() <= 1e-9 * weight,
                "{total:?} vs {want:?}"
            );
        }
        assert!(ff.residual <= 1e-9 * weight, "{}", ff.residual);
        let margin = verifier.margin(&q, &v, &a, 0.5).unwrap();
        assert!(
            (ff.margin - margin).abs() <= 1e-12,
            "{} vs {margin}",
            ff.margin
        );
        assert_eq!(ff.margin >= 0.0, factor.abs() <= 1.0, "s̈ = {factor} u*");
    }
    // At rest each corner carries m g / 4 and the f_min rows bind: (m g / 4 − f_min) / (m g).
    let ff = verifier.feedforward(&q, &[0.0; 6], &[0.0; 6], 0.5).unwrap();
    let expected = 0.25 - 10.0 / weight;
    assert!(
        (ff.margin - expected).abs() <= 1e-12,
        "{} vs {expected}",
        ff.margin
    );
    for f in &ff.forces {
        assert!((f[2] - weight / 4.0).abs() <= 1e-9 * weight, "{f:?}");
    }
}

#[test]
fn paper_force_model_carries_the_base_equations() {
    let model = model();
    let (q, qs, qss) = state(0.5);
    let c = contact(&model, 0.8, 10.0);
    let forces = contact::force_model_at(&model, vec![c], &q, &qs, &qss, Default::default());
    let forces = forces.unwrap().expect("a force model exists");
    let total = |f: &[f64], axis: usize| f.iter().skip(axis).step_by(3).sum::<f64>();
    let weight = MASS * G;
    // F1 and F0 carry the weight; Fm the force per unit s̈, m L along x.
    for (f, x, z) in [
        (&forces.f1, 0.0, weight),
        (&forces.f0, 0.0, weight),
        (&forces.fm, MASS * TRAVEL, 0.0),
    ] {
        assert!((total(f, 0) - x).abs() < 1e-9 * weight, "{f:?}");
        assert!(total(f, 1).abs() < 1e-9 * weight, "{f:?}");
        assert!((total(f, 2) - z).abs() < 1e-9 * weight, "{f:?}");
    }
}

/// The rest-to-rest retiming of the slide under each family: `2 / sqrt(u*)`.
#[test]
fn retiming_the_slide_is_bang_bang_at_the_analytic_bound() {
    let model = model();
    let tau = vec![f64::INFINITY; model.nv()];
    let path = Arc::new(Slide);
    let schedule = standing(&model);
    let duration = |u: f64| 2.0 / u.sqrt();
    for mode in [Mode::Exact, Mode::Paper] {
        let mut retimer = Retimer::uniform(path.clone(), 200).unwrap();
        let options = StabilityOptions {
            mode,
            ..Default::default()
        };
        let grid = retimer.grid().to_vec();
        let family = ContactStability::new(
            model.clone(),
            schedule.clone(),
            &tau,
            path.as_ref(),
            &grid,
            options,
        );
        retimer.add(Box::new(family.unwrap())).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        let expected = duration(bound(0.8, 10.0));
        // Paper mode's fixed force model is conservative: never faster than exact.
        let error = timing.duration() / expected - 1.0;
        match mode {
            Mode::Exact => assert!(error.abs() < 1e-9, "{mode:?}: {}", timing.duration()),
            Mode::Paper => assert!(error > -1e-9, "{mode:?}: {}", timing.duration()),
        }
    }
    // ZMP in a band of half-width d around the centre of mass: |s̈| ≤ d g / (h L).
    let d = 0.05;
    let mut retimer = Retimer::uniform(path.clone(), 200).unwrap();
    let grid = retimer.grid().to_vec();
    let disc = ZmpRegion::Disc {
        radius: d,
        edges: 4,
    };
    let rows = ZmpRows::new(model.clone(), disc, Mode::Exact, 0.0, path.as_ref(), &grid).unwrap();
    retimer.add(Box::new(rows)).unwrap();
    let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
    // A square inscribed in the disc, with a vertex on +x: its reach along x is d.
    let expected = duration(d * G / (HEIGHT * TRAVEL));
    assert!(
        (timing.duration() / expected - 1.0).abs() < 1e-9,
        "{} against {expected}",
        timing.duration()
    );
}

/// Exact mode computes its rows at a point off the grid (and between the segment middles) on
/// the spot: there they are the analytic band `|s̈| ≤ u*`; a point handed without the path's
/// values gets rows the solver reports (NaN), not a panic. Paper mode's rows are the grid's.
#[test]
fn exact_rows_off_the_grid_are_the_analytic_band() {
    use topp::{ConstraintFamily, PathPoint};
    let model = model();
    let tau = vec![f64::INFINITY; model.nv()];
    let grid: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
    let family = |mode| {
        let options = StabilityOptions {
            mode,
            ..Default::default()
        };
        ContactStability::new(
            model.clone(),
            standing(&model),
            &tau,
            &Slide,
            &grid,
            options,
        )
        .unwrap()
    };
    let mut exact = family(Mode::Exact);
    assert!(exact.evaluates_anywhere() && !exact.held_at_knots());
    assert!(!family(Mode::Paper).evaluates_anywhere());
    let expected = bound(0.8, 10.0);
    let mut out = vec![topp::Row::new(0.0, 0.0, 0.0); exact.rows_per_point()];
    for s in [0.337, 0.512, 0.9999] {
        let (q, qs, qss) = state(s);
        let point = PathPoint {
            index: None,
            s,
            q: &q,
            qs: &qs,
            qss: &qss,
        };
        exact.rows(&point, &mut out);
        let worst = |u: f64, x: f64| {
            out.iter()
                .map(|r| r.a * u + r.b * x + r.c)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        for sign in [1.0, -1.0] {
            assert!(worst(sign * 0.999 * expected, 1.0) <= 0.0, "s = {s}");
            assert!(worst(sign * 1.001 * expected, 1.0) > 0.0, "s = {s}");
        }
        let bad = PathPoint { q: &[], ..point };
        exact.rows(&bad, &mut out);
        assert!(out.iter().all(|r| r.c.is_nan()), "s = {s}");
    }
}
