//! Third-order retiming: the S-curve's closed form, the limit of large jerk, the jerk of the
//! output between grid points, and bad input.

mod common;

use common::splines::{retimer, retimer_on, spline};
use std::sync::Arc;
use topp::{
    BoundaryCondition, Check, JointAcceleration, JointVelocity, Method, RetimeError, Retimer,
    SplinePath, Timing,
};

/// The duration of the time-optimal rest-to-rest motion over `distance` of a double integrator
/// with `|v| ≤ v`, `|a| ≤ a`, `|j| ≤ j` that reaches its top speed (the seven-segment S-curve:
/// jerk up, constant acceleration, jerk down, cruise, and the mirror).
fn s_curve_duration(distance: f64, v: f64, a: f64, j: f64) -> f64 {
    let (t_j, t_a) = if v * j < a * a {
        ((v / j).sqrt(), 0.0)
    } else {
        (a / j, v / a - a / j)
    };
    let t_ramp = 2.0 * t_j + t_a;
    let d_ramp = 0.5 * v * t_ramp;
    assert!(2.0 * d_ramp <= distance, "the top speed is reached");
    2.0 * t_ramp + (distance - 2.0 * d_ramp) / v
}

fn line(distance: f64) -> Arc<SplinePath> {
    Arc::new(
        SplinePath::new(
            &[0.0, distance],
            &[0.0, distance],
            1,
            &BoundaryCondition::NotAKnot,
        )
        .unwrap(),
    )
}

#[test]
fn the_seven_segment_s_curve_is_reproduced() {
    // Reaching the acceleration limit or not; the jerk phases span 13 to 53 segments.
    for (v, a, j) in [(1.0, 2.0, 10.0), (1.0, 5.0, 10.0), (0.8, 1.5, 4.0)] {
        let mut retimer = retimer(line(1.0), v, a);
        retimer.set_joint_jerk_limits(vec![j]).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        let exact = s_curve_duration(1.0, v, a, j);
        let error = timing.duration() / exact - 1.0;
        assert!(
            (0.0..1e-4).contains(&error),
            "v {v}, a {a}, j {j}: {} s against {exact} s",
            timing.duration()
        );
        // The same with the limit on s⃛ (q = s).
        let mut retimer = self::retimer(line(1.0), v, a);
        retimer.set_path_jerk_limit(j).unwrap();
        let path_limited = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        assert!((path_limited.duration() / timing.duration() - 1.0).abs() < 1e-9);
    }
}

#[test]
fn a_large_jerk_limit_tends_to_the_second_order_optimum() {
    // Moving at both ends: from rest a phase of constant s⃛ spans a whole grid segment, which
    // a large limit cannot shorten (see the next test).
    let path = spline(6, 7);
    let second = retimer(path.clone(), 3.0, 8.0)
        .solve(0.04, 0.04, Method::Mvc)
        .unwrap()
        .duration();
    let mut gaps = Vec::new();
    for j in [40.0, 400.0, 4000.0, 40000.0] {
        let mut retimer = retimer(path.clone(), 3.0, 8.0);
        retimer.set_joint_jerk_limits(vec![j; 6]).unwrap();
        let duration = retimer.solve(0.04, 0.04, Method::Mvc).unwrap().duration();
        gaps.push(duration / second - 1.0);
    }
    assert!(gaps.windows(2).all(|g| g[1] < g[0] + 1e-9), "{gaps:?}");
    assert!(gaps[3] > -1e-3 && gaps[3] < 2e-3, "{gaps:?}");
}

#[test]
fn from_rest_a_large_jerk_limit_leaves_the_first_and_last_segments() {
    // The rest phases run at constant s⃛ over at least one segment: with an unbounded limit
    // each costs about the time of its segment at the second-order optimum.
    let path = spline(6, 7);
    let second = retimer(path.clone(), 3.0, 8.0)
        .solve(0.0, 0.0, Method::Mvc)
        .unwrap();
    let mut retimer = retimer(path.clone(), 3.0, 8.0);
    retimer.set_joint_jerk_limits(vec![1e6; 6]).unwrap();
    let third = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
    let n = second.t.len() - 1;
    let ends = second.t[1] + (second.t[n] - second.t[n - 1]);
    let gap = third.duration() - second.duration();
    assert!(gap > 0.0 && gap < 1.5 * ends, "{gap} s against {ends} s");
}

#[test]
fn the_jerk_holds_between_grid_points() {
    for seed in [1, 2, 3] {
        let path = spline(6, seed);
        let mut retimer = retimer(path.clone(), 3.0, 8.0);
        retimer.set_joint_jerk_limits(vec![40.0; 6]).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        let jerk = within_limits(&mut retimer, &timing, &format!("seed {seed}"));
        assert!(jerk > 0.999, "the jerk binds: {jerk}");
        // The sampled q⃛ against finite differences of the sampled q̈ (at 0.1 ms): q⃛ jumps at
        // grid points (with k), so a difference lies between its two ends' q⃛.
        let dt = 1e-4;
        let times = timing.sample_times(dt).unwrap();
        let (_, _, qdd) = timing.sample(path.as_ref(), &times);
        let qddd = timing.sample_jerk(path.as_ref(), &times).unwrap();
        let mut worst = 0.0f64;
        for k in 0..times.len() - 2 {
            for j in 0..6 {
                let difference =
                    (qdd[(k + 1) * 6 + j] - qdd[k * 6 + j]) / (times[k + 1] - times[k]);
                let (a, b) = (qddd[k * 6 + j], qddd[(k + 1) * 6 + j]);
                worst = worst.max((a.min(b) - difference).max(difference - a.max(b)));
            }
        }
        assert!(
            worst < 0.04,
            "seed {seed}: finite differences off by {worst} rad/s³"
        );
    }
}

/// With the spline's knots inside segments (N = 777, 999, 1001 on knots at s = 0.25, 0.5,
/// 0.75), `q_sss` jumps between grid points; the rows at each knot from both sides hold the
/// jerk there (without them it reached 1.021, 1.014 and 1.014 times the limit on this seed).
#[test]
fn the_jerk_holds_at_knots_inside_segments() {
    for segments in [777, 999, 1001] {
        let path = spline(6, 9);
        let knots = path.knots().to_vec();
        let inside = &knots[1..knots.len() - 1];
        assert!(inside.iter().all(|k| (k * segments as f64).fract() != 0.0));
        let mut retimer = retimer_on(path, 3.0, 8.0, segments);
        retimer.set_joint_jerk_limits(vec![40.0; 6]).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        let reports = retimer.verify(&timing, 0.001).unwrap();
        let jerk = reports.iter().find(|r| r.family == "jerk").unwrap();
        let Check::Ratio(ratio) = jerk.check else {
            panic!("{jerk:?}");
        };
        assert!((0.999..=1.001).contains(&ratio), "N = {segments}: {jerk:?}");
        // The second-order rows at the knots too, where the accelerations kink: to round-off
        // (0.28 % over their limit at N = 777 before the rows at the knots).
        let times: Vec<f64> = inside.iter().map(|&s| timing.time_at(s)).collect();
        let (_, qd, qdd) = timing.sample(retimer.path().as_ref(), &times);
        let speed = qd.iter().fold(0.0f64, |a, v| a.max(v.abs() / 3.0));
        let acceleration = qdd.iter().fold(0.0f64, |a, v| a.max(v.abs() / 8.0));
        assert!(
            speed.max(acceleration) <= 1.0 + 1e-12,
            "N = {segments}: {acceleration}"
        );
    }
}

/// `Timing::state_in` (the state at `s` by its segment's law, as the checks inside segments
/// read it) is the state at the time `s` is passed, in the rest phases and between them.
#[test]
fn the_state_in_a_segment_is_the_state_at_its_time() {
    let mut retimer = retimer_on(spline(6, 2), 3.0, 8.0, 50);
    retimer.set_joint_jerk_limits(vec![40.0; 6]).unwrap();
    let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
    assert!(timing.profile.rest_phases.iter().all(|&p| p > 0));
    let grid = retimer.grid().to_vec();
    let mut worst = 0.0f64;
    for (i, w) in grid.windows(2).enumerate() {
        for k in 1..8 {
            let s = w[0] + (w[1] - w[0]) * k as f64 / 8.0;
            let (by_s, by_t) = (timing.state_in(i, s), timing.state_at(timing.time_at(s)));
            for (a, b) in [
                (by_s.s, by_t.s),
                (by_s.sd, by_t.sd),
                (by_s.sdd, by_t.sdd),
                (by_s.sddd, by_t.sddd),
            ] {
                worst = worst.max((a - b).abs() / (1.0 + b.abs()));
            }
        }
    }
    assert!(worst < 1e-12, "{worst:e}");
}

/// On 100 segments the limits, held at each segment's ends and middle, were exceeded inside
/// segments (the acceleration by 4.0 % on the first of these splines): the result is checked inside
/// them and solved again with rows where it exceeds a limit.
#[test]
fn every_limit_holds_between_grid_points_on_a_coarse_grid() {
    for seed in 0..5 {
        let mut retimer = retimer_on(spline(6, seed), 3.0, 8.0, 100);
        retimer.set_joint_jerk_limits(vec![40.0; 6]).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        within_limits(&mut retimer, &timing, &format!("seed {seed}"));
    }
}

/// Asserts that every family's check at 1 kHz is a ratio within 1e-3 of its limit (`what`
/// names the case); the jerk's.
fn within_limits(retimer: &mut Retimer, timing: &Timing, what: &str) -> f64 {
    let mut jerk = f64::NAN;
    for report in retimer.verify(timing, 0.001).unwrap() {
        let Check::Ratio(ratio) = report.check else {
            panic!("{what}: {report:?}");
        };
        assert!(ratio <= 1.001, "{what}: {report:?}");
        if report.family == "jerk" {
            jerk = ratio;
        }
    }
    jerk
}

/// The LPs of the sequence are solved to 1e-6; from and to rest the result's LP is solved
/// again and scaled towards rest until every row holds: at the grid points the joints' speeds
/// and accelerations are within their limits to round-off (the profile of the sequence's last
/// LP exceeded one by 3e-9).
#[test]
fn the_result_meets_the_second_order_rows_from_rest_to_round_off() {
    let mut worst = f64::NEG_INFINITY;
    for seed in [1, 2, 3, 4] {
        let path = spline(6, seed);
        let mut retimer = retimer(path.clone(), 3.0, 8.0);
        retimer.set_joint_jerk_limits(vec![40.0; 6]).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        let times: Vec<f64> = retimer.grid().iter().map(|&s| timing.time_at(s)).collect();
        let (_, qd, qdd) = timing.sample(path.as_ref(), &times);
        let speed = qd.iter().fold(0.0f64, |a, v| a.max(v.abs() / 3.0));
        let acceleration = qdd.iter().fold(0.0f64, |a, v| a.max(v.abs() / 8.0));
        worst = worst.max(speed.max(acceleration) - 1.0);
    }
    assert!(worst <= 1e-14, "a limit exceeded by {worst:e} of it");
    assert!(worst > -1e-6, "no limit binds: {worst:e}");
}

#[test]
fn a_call_leaves_nothing_in_the_next_one_on_its_thread() {
    // The LPs' buffers stay on the thread for the next call: a problem solved after others
    // there (one with the same rows, another with other rows and grid) comes out the same bits
    // as on a fresh thread.
    let solve = |seed: u64, jerk: f64, n: usize| {
        let path = spline(6, seed);
        let dof = 6;
        let names: Vec<String> = (0..dof).map(|j| format!("q{j}")).collect();
        let mut retimer = Retimer::uniform(path, n).unwrap();
        let velocity = JointVelocity::new(vec![3.0; dof], names.clone()).unwrap();
        let acceleration = JointAcceleration::new(vec![8.0; dof], names).unwrap();
        retimer.add(Box::new(velocity)).unwrap();
        retimer.add(Box::new(acceleration)).unwrap();
        retimer.set_joint_jerk_limits(vec![jerk; dof]).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        (timing.duration(), timing.t.clone())
    };
    let fresh = std::thread::spawn(move || solve(4, 40.0, 1000))
        .join()
        .unwrap();
    let after = std::thread::spawn(move || {
        solve(4, 60.0, 1000);
        solve(5, 40.0, 600);
        solve(4, 40.0, 1000)
    })
    .join()
    .unwrap();
    assert_eq!(fresh.0.to_bits(), after.0.to_bits());
    assert!(fresh.1 == after.1, "the same timing at every grid point");
}

#[test]
fn the_timing_of_a_rest_phase_is_exact() {
    let mut retimer = retimer(line(1.0), 1.0, 2.0);
    retimer.set_path_jerk_limit(10.0).unwrap();
    let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
    let [from, to] = timing.profile.rest_phases;
    assert!(from > 1 && to > 1, "{from} {to}");
    // s(t) of a constant s⃛ from rest, and back t(s), inside both phases.
    for t in [0.01, 0.05, 0.1, timing.duration() - 0.05] {
        let state = timing.state_at(t);
        assert!((state.sddd - 10.0).abs() < 1e-6, "{t}: {state:?}");
        assert!((timing.time_at(state.s) - t).abs() < 1e-12);
    }
    let start = timing.state_at(0.05);
    let c = start.sddd;
    assert!((start.s - c * 0.05f64.powi(3) / 6.0).abs() < 1e-15);
    assert!(
        (start.sd - c * 0.05 * 0.05 / 2.0).abs() < 1e-14 && (start.sdd - c * 0.05).abs() < 1e-12
    );
}

#[test]
fn bad_jerk_limits_are_refused() {
    let mut retimer = retimer(spline(2, 1), 3.0, 8.0);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        // An infinite joint limit leaves that joint free; every one infinite is refused.
        if bad.is_finite() || bad.is_nan() {
            let e = retimer.set_joint_jerk_limits(vec![bad, 1.0]).unwrap_err();
            assert!(
                matches!(&e, RetimeError::Input(m) if m.contains("joint jerk limit 0")),
                "{e}"
            );
        } else {
            retimer.set_joint_jerk_limits(vec![bad, 1.0]).unwrap();
            let e = retimer.set_joint_jerk_limits(vec![bad, bad]).unwrap_err();
            assert!(e.to_string().contains("every one is infinite"), "{e}");
        }
        let e = retimer.set_path_jerk_limit(bad).unwrap_err();
        assert!(
            matches!(&e, RetimeError::Input(m) if m.contains("path jerk")),
            "{e}"
        );
    }
    let e = retimer.set_joint_jerk_limits(vec![1.0]).unwrap_err();
    assert!(e.to_string().contains("1 values for 2 joints"), "{e}");
    let mut short = Retimer::uniform(line(1.0), 2).unwrap();
    let names = vec!["q".to_string()];
    let velocity = JointVelocity::new(vec![1.0], names).unwrap();
    short.add(Box::new(velocity)).unwrap();
    short.set_path_jerk_limit(1.0).unwrap();
    let e = short.solve(0.0, 0.0, Method::Mvc).unwrap_err();
    assert!(e.to_string().contains("at least 3 segments"), "{e}");
}

/// On 5 segments of a 6-joint spline (python/tests/test_jerk.py's third case) the solver's
/// dynamic-singularity windows, each much wider than the grid can resolve, merged over the
/// whole path, and holding one `s̈` over it from rest to rest left the second-order profile at
/// rest everywhere: the jerk-limited solve, linearised there, did not converge at any limit.
/// The windowed profile is now kept only where it still moves (`solve::stops_where`).
#[test]
fn a_grid_coarser_than_the_singular_windows_keeps_moving() {
    let waypoints = [
        [-0.9535514630027344, -0.8060354263435068, 1.2569029623771213],
        [-1.6323362314596124, 0.400402103862616, 0.9142421072471785],
        [
            -1.2483957065335862,
            -1.7794134906677272,
            -0.9001225283758476,
        ],
        [0.6297320595023703, 0.249062651121712, -1.3997509467786555],
        [-0.2694768367808513, 0.677189194298081, -0.30886130691948877],
        [0.5327375970964656, 1.8697438099747066, 0.7322592892385011],
        [
            -0.43350066767989537,
            -1.2509897211196077,
            -0.6161573377130676,
        ],
        [0.044263894278308236, 1.5648376380023166, 1.1022557698907578],
        [
            -0.7274135975385025,
            1.6968675860272966,
            -0.11636045833696995,
        ],
        [0.7750353688089202, -1.5711707661856478, -1.581825766268234],
    ];
    let values: Vec<f64> = waypoints.iter().flatten().copied().collect();
    let ss = [0.0, 0.25, 0.5, 0.75, 1.0];
    let path = SplinePath::new(&ss, &values, 6, &BoundaryCondition::NotAKnot).unwrap();
    let path = Arc::new(path);
    let second = retimer_on(path.clone(), 3.0, 8.0, 5)
        .solve(0.0, 0.0, Method::default())
        .unwrap();
    let mut jerk = retimer_on(path, 3.0, 8.0, 5);
    jerk.set_path_jerk_limit(1e6).unwrap();
    let smooth = jerk.solve(0.0, 0.0, Method::default()).unwrap();
    // 7.72 s and 8.03 s.
    assert!(smooth.profile.x[1..5].iter().all(|&x| x > 0.0));
    assert!(smooth.duration() < 1.1 * second.duration() && second.duration() < 8.0);
}
