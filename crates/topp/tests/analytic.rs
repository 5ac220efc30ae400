//! Cases with known answers: the double integrator (bang-bang and trapezoid), a path with a
//! rest point inside, and the 1-DoF dynamic singularity; each with constant `s̈` per segment
//! (first order) and with linear `s̈` (second order).

use std::sync::Arc;
use topp::{
    BoundaryCondition, GridRows, JointAcceleration, JointVelocity, Method, Retimer, Scheme,
    SplinePath, SwitchKind,
};

const SCHEMES: [Scheme; 2] = [Scheme::ConstantSdd, Scheme::LinearSdd];

fn line(length: f64) -> Arc<SplinePath> {
    Arc::new(
        SplinePath::new(
            &[0.0, length],
            &[0.0, length],
            1,
            &BoundaryCondition::NotAKnot,
        )
        .unwrap(),
    )
}

fn names(n: usize) -> Vec<String> {
    (0..n).map(|j| format!("j{j}")).collect()
}

fn solve(
    path: Arc<SplinePath>,
    n: usize,
    vmax: Option<f64>,
    amax: f64,
    method: Method,
    scheme: Scheme,
) -> topp::Timing {
    let mut r = Retimer::uniform(path, n).unwrap();
    r.set_scheme(scheme);
    if let Some(v) = vmax {
        r.add(Box::new(JointVelocity::new(vec![v], names(1)).unwrap()))
            .unwrap();
    }
    r.add(Box::new(
        JointAcceleration::new(vec![amax], names(1)).unwrap(),
    ))
    .unwrap();
    r.solve(0.0, 0.0, method).unwrap()
}

#[test]
fn double_integrator_bang_bang() {
    for (method, scheme) in [Method::Mvc, Method::Reachability]
        .into_iter()
        .flat_map(|m| SCHEMES.map(|s| (m, s)))
    {
        for (length, amax) in [(1.0, 1.0), (2.5, 3.0)] {
            let t = solve(line(length), 1000, None, amax, method, scheme);
            let exact = 2.0 * (length / amax).sqrt();
            assert!(
                (t.duration() - exact).abs() < 1e-9 * exact,
                "{method:?} {scheme:?}: {} vs {exact}",
                t.duration()
            );
        }
    }
}

#[test]
fn double_integrator_trapezoid() {
    let (length, vmax, amax) = (2.0, 0.8, 1.5);
    let exact = length / vmax + vmax / amax;
    for (method, scheme) in [Method::Mvc, Method::Reachability]
        .into_iter()
        .flat_map(|m| SCHEMES.map(|s| (m, s)))
    {
        let t = solve(line(length), 1000, Some(vmax), amax, method, scheme);
        assert!(
            (t.duration() - exact).abs() < 1e-6 * exact,
            "{method:?} {scheme:?}: {} vs {exact}",
            t.duration()
        );
        assert!(t.sd.iter().all(|&sd| sd <= vmax * (1.0 + 1e-12)));
    }
}

/// Relative duration errors on `q(s) = s (2 − s)` over `[0, 2]` (out to q = 1 and back, a rest
/// point `q_s = 0` at s = 1) under `|q̈| ≤ 2`, at N = 250, 1000, 4000, each checked to stay
/// within `1 + over` of the limit at 1 kHz. In joint space two rest-to-rest legs of length 1:
/// T = 4 / sqrt(2).
fn rest_point_errors(method: Method, scheme: Scheme, over: f64) -> Vec<f64> {
    let path = Arc::new(
        SplinePath::new(
            &[0.0, 1.0, 2.0],
            &[0.0, 1.0, 0.0],
            1,
            &BoundaryCondition::NotAKnot,
        )
        .unwrap(),
    );
    let amax: f64 = 2.0;
    let exact = 4.0 / amax.sqrt();
    [250, 1000, 4000]
        .iter()
        .map(|&n| {
            let mut r = Retimer::uniform(path.clone(), n).unwrap();
            r.set_scheme(scheme);
            r.add(Box::new(
                JointAcceleration::new(vec![amax], names(1)).unwrap(),
            ))
            .unwrap();
            let t = r.solve(0.0, 0.0, method).unwrap();
            for report in r.verify(&t, 1e-3).unwrap() {
                assert!(
                    matches!(report.check, topp::Check::Ratio(x) if x <= 1.0 + over),
                    "{scheme:?} N = {n}: {report:?}"
                );
            }
            (t.duration() - exact) / exact
        })
        .collect()
}

#[test]
fn rest_point_inside_the_path() {
    // The rest point is a singular point of the acceleration rows (a = q_s = 0), and the grid
    // profile is exact there (ṡ² = a/2 on the whole deceleration, s̈ = 0). With constant s̈
    // the duration converges at first order (3.1e-3 at N = 250, 8.2e-4 at N = 1000), from
    // above, never over the limits: the error sits in the accelerations (largest at s ≈ 0.29,
    // their end), where the optimal s̈ grows along each segment and a constant s̈ held at both
    // segment ends must take the smaller bound at its start, an explicit Euler step.
    for method in [Method::Mvc, Method::Reachability] {
        let errors = rest_point_errors(method, Scheme::ConstantSdd, 1e-9);
        assert!(errors.iter().all(|&e| e > 0.0), "{method:?}: {errors:?}");
        assert!(
            errors[1] < errors[0] / 3.0 && errors[2] < errors[1] / 3.0 && errors[2] < 3e-4,
            "{method:?}: {errors:?}"
        );
    }
}

#[test]
fn rest_point_inside_the_path_at_second_order() {
    // With s̈ linear in s on each segment the accelerations, where the optimal s̈ grows along
    // each segment, are followed to second order (2.3e-5 at N = 250, 1.5e-6 at N = 1000,
    // 7.9e-8 at N = 4000), within 1e-4 of the rows' terms between grid points.
    for method in [Method::Mvc, Method::Reachability] {
        let errors = rest_point_errors(method, Scheme::LinearSdd, 1e-4);
        assert!(
            errors[0].abs() < 1e-4 && errors[1].abs() < 1e-5,
            "{method:?}: {errors:?}"
        );
        assert!(
            errors[1].abs() < errors[0].abs() / 10.0 && errors[2].abs() < errors[1].abs() / 10.0,
            "{method:?}: not second order: {errors:?}"
        );
    }
}

/// The rows `|cos(π s) u + 0.5 x + 0.3 sin(2π s)| ≤ 1` on `[0, 1]`, singular at `s = 0.5`.
fn singular_problem(n: usize) -> Retimer {
    let path = line(1.0);
    let mut r = Retimer::uniform(path, n).unwrap();
    let grid = r.grid().to_vec();
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    for &s in &grid {
        let (ca, cb, cc) = (
            (std::f64::consts::PI * s).cos(),
            0.5,
            0.3 * (2.0 * std::f64::consts::PI * s).sin(),
        );
        a.extend([ca, -ca]);
        b.extend([cb, -cb]);
        c.extend([cc - 1.0, -cc - 1.0]);
    }
    r.add(Box::new(
        GridRows::new("singular".into(), &grid, a, b, c).unwrap(),
    ))
    .unwrap();
    r
}

#[test]
fn dynamic_singularity_keeps_sdd_bounded() {
    // Without the singular window, s̈ grows like |s − 0.5|^(1/π − 1) next to the singularity:
    // its largest jump between segments went 53 → 137 → 354 for N = 1000, 4000, 16000. With
    // it, s̈ is held constant on [0.49, 0.51] and stays bounded. With constant s̈ per segment
    // the duration converges at first order (4.9e-4 from the N = 100000 value at N = 1000),
    // with linear s̈ at second order (5.7e-7 at N = 1000, 3.5e-8 at N = 4000). Rows hold
    // between grid points exactly
    // with constant s̈ (they are linear in s there), up to O(Δ²) with linear s̈.
    for scheme in SCHEMES {
        let reference = {
            let mut r = singular_problem(100_000);
            r.set_scheme(scheme);
            r.solve(0.0, 0.0, Method::Mvc).unwrap().duration()
        };
        let (tolerance, between) = if scheme == Scheme::LinearSdd {
            (1e-4, 1e-7)
        } else {
            (1e-3, 1e-9)
        };
        let mut largest = Vec::new();
        for n in [1000, 4000, 16000] {
            for method in [Method::Mvc, Method::Reachability] {
                let mut r = singular_problem(n);
                r.set_scheme(scheme);
                let t = r.solve(0.0, 0.0, method).unwrap();
                let rel = (t.duration() - reference).abs() / reference;
                assert!(
                    rel < tolerance,
                    "{method:?} {scheme:?} N = {n}: {} vs {reference} ({rel:.2e})",
                    t.duration()
                );
                assert!(
                    t.profile
                        .switch_points
                        .iter()
                        .any(|p| p.kind == SwitchKind::Singular && (p.s - 0.5).abs() < 0.02),
                    "{:?}",
                    t.profile.switch_points
                );
                for report in r.verify(&t, 1e-3).unwrap() {
                    assert!(
                        matches!(report.check, topp::Check::Residual(v) if v <= between),
                        "{scheme:?} N = {n}: {report:?}"
                    );
                }
                let p = &t.profile;
                let jump = (0..p.u.len() - 1)
                    .map(|i| (p.sdd_start(i + 1) - p.sdd_end(i)).abs())
                    .fold(0.0, f64::max);
                let peak = (0..p.u.len())
                    .map(|i| p.sdd_start(i).abs().max(p.sdd_end(i).abs()))
                    .fold(0.0, f64::max);
                largest.push((n, jump, peak));
            }
        }
        let (first, last) = (largest[0], largest[largest.len() - 1]);
        assert!(
            last.1 <= 1.05 * first.1 && last.2 <= 1.1 * first.2,
            "{scheme:?}: s̈ grows with N: {largest:?}"
        );
        assert!(last.2 < 20.0, "{largest:?}");
    }
}

#[test]
fn rows_that_jump_are_retimed_straight_through() {
    // |s̈| ≤ 1 before s = 0.5 and ≤ 0.25 after, on a unit line, rest to rest: accelerate to
    // s = 0.3125 (ṡ² = 0.625), brake at 1 to s = 0.5 (ṡ² = 0.25), brake at 0.25 to the end:
    // T = √0.625 + (√0.625 − 0.5) + 0.5 / 0.25. The grid point at the jump holds its rows on
    // both neighbouring segments, so the grid solution is longer by about one segment's worth
    // (2.2e-4 at N = 800; 1.3e-4 with linear s̈), never shorter.
    let exact = 0.625f64.sqrt() + (0.625f64.sqrt() - 0.5) + 2.0;
    for (n, tol) in [(800, 5e-4), (1000, 5e-4)] {
        let mut r = Retimer::uniform(line(1.0), n).unwrap();
        let grid = r.grid().to_vec();
        let limit = |s: f64| if s < 0.5 { 1.0 } else { 0.25 };
        let a: Vec<f64> = grid.iter().flat_map(|_| [1.0, -1.0]).collect();
        let b = vec![0.0; 2 * grid.len()];
        let c: Vec<f64> = grid.iter().flat_map(|&s| [-limit(s), -limit(s)]).collect();
        r.add(Box::new(
            GridRows::new("jump".into(), &grid, a, b, c).unwrap(),
        ))
        .unwrap();
        for (method, scheme) in [Method::Mvc, Method::Reachability]
            .into_iter()
            .flat_map(|m| SCHEMES.map(|s| (m, s)))
        {
            r.set_scheme(scheme);
            let t = r.solve(0.0, 0.0, method).unwrap();
            assert!(
                t.duration() >= exact && t.duration() - exact <= tol * exact,
                "N = {n} {method:?} {scheme:?}: {} vs {exact}",
                t.duration()
            );
        }
    }
}
