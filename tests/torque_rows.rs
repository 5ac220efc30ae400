//! The torque rows are the identity τ = A s̈ + B ṡ² + G of docs/method.md §2: for any (s̈, ṡ²) the
//! row values equal ±RNEA(q, ṡ q_s, s̈ q_s + ṡ² q_ss) ∓ τ_max.

use kinoretime::TorqueLimits;
use std::sync::Arc;
use topp::{ConstraintFamily, PathPoint, Row};

fn arm() -> rbd::Model {
    let link = |name: &str, m: f64, z: f64| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0.05 0.02 {z}" rpy="0.1 0.2 0.3"/>
                <mass value="{m}"/>
               <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.025"/>
               </inertial></link>"#
        )
    };
    let joint = |name: &str, parent: &str, child: &str, axis: &str, z: f64| {
        format!(
            r#"<joint name="{name}" type="revolute"><origin xyz="0 0.1 {z}" rpy="0.3 0 0.2"/>
                <parent link="{parent}"/>
               <child link="{child}"/><axis xyz="{axis}"/>
               <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>"#
        )
    };
    let xml = format!(
        "<robot name='arm'><link name='base'/>{}{}{}{}{}{}</robot>",
        link("l1", 2.0, 0.2),
        link("l2", 1.5, 0.25),
        link("l3", 0.7, 0.1),
        joint("j1", "base", "l1", "0 0 1", 0.1),
        joint("j2", "l1", "l2", "0 1 0", 0.4),
        joint("j3", "l2", "l3", "1 0.5 0", 0.3)
    );
    rbd::model_from_urdf_str(&xml, Default::default()).unwrap()
}

#[test]
fn rows_reproduce_inverse_dynamics() {
    let model = Arc::new(arm());
    let tau_max = vec![50.0, 40.0, 30.0];
    let mut family = TorqueLimits::new(model.clone(), tau_max.clone()).unwrap();
    let mut data = rbd::Data::new(&model);
    let (q, qs, qss) = ([0.3, -0.7, 1.1], [0.5, -1.2, 0.8], [-0.4, 0.9, 2.0]);
    let point = PathPoint {
        index: Some(0),
        s: 0.0,
        q: &q,
        qs: &qs,
        qss: &qss,
    };
    let mut rows = vec![Row::default(); family.rows_per_point()];
    family.rows(&point, &mut rows);
    for (u, x) in [(0.0, 0.0), (1.3, 0.4), (-2.0, 3.0)] {
        let sd: f64 = f64::sqrt(x);
        let v: Vec<f64> = qs.iter().map(|a| sd * a).collect();
        let a: Vec<f64> = qs.iter().zip(&qss).map(|(a, b)| u * a + x * b).collect();
        let tau = rbd::rnea(&model, &mut data, &q, &v, &a).unwrap();
        for j in 0..3 {
            assert!((rows[2 * j].value(u, x) - (tau[j] - tau_max[j])).abs() < 1e-12);
            assert!((rows[2 * j + 1].value(u, x) - (-tau[j] - tau_max[j])).abs() < 1e-12);
        }
    }
    assert_eq!(family.row_label(3), "torque[j2] (lower)");
}

#[test]
fn floating_base_and_bad_limits_are_refused() {
    let floating = rbd::model_from_urdf_str(
        "<robot name='b'><link name='a'/></robot>",
        rbd::UrdfOptions {
            floating_base: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(TorqueLimits::new(Arc::new(floating), vec![1.0; 6]).is_err());
    let model = Arc::new(arm());
    assert!(TorqueLimits::new(model.clone(), vec![1.0, 2.0]).is_err());
    assert!(TorqueLimits::new(model, vec![1.0, f64::NAN, 1.0]).is_err());
}

#[test]
fn rows_made_on_the_grid_are_the_rows_of_each_point() {
    let model = Arc::new(arm());
    let tau_max = vec![50.0, 40.0, 30.0];
    let waypoints = [
        0.3, -0.7, 1.1, -0.2, 0.4, 0.6, 0.9, 0.1, -0.5, 0.0, 1.2, 0.3,
    ];
    let path = topp::SplinePath::new(
        &[0.0, 0.4, 0.7, 1.0],
        &waypoints,
        3,
        &topp::BoundaryCondition::NotAKnot,
    )
    .unwrap();
    let grid: Vec<f64> = (0..=50).map(|i| i as f64 / 50.0).collect();
    let mut lazy = TorqueLimits::new(model.clone(), tau_max.clone()).unwrap();
    let mut tables: Vec<TorqueLimits> = [1, 3]
        .iter()
        .map(|&threads| {
            TorqueLimits::on_grid(model.clone(), tau_max.clone(), &path, &grid, threads).unwrap()
        })
        .collect();
    assert_eq!(tables[0].grid(), Some(&grid[..]));
    let per_point = lazy.rows_per_point();
    let (mut q, mut qs, mut qss) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for (i, &s) in grid.iter().enumerate() {
        topp::Path::eval(&path, s, &mut q, &mut qs, &mut qss);
        let point = PathPoint {
            index: Some(i),
            s,
            q: &q,
            qs: &qs,
            qss: &qss,
        };
        let mut expected = vec![Row::default(); per_point];
        lazy.rows(&point, &mut expected);
        let made: Vec<Vec<Row>> = tables
            .iter_mut()
            .map(|table| {
                let mut rows = vec![Row::default(); per_point];
                table.rows(&point, &mut rows);
                rows
            })
            .collect();
        // The same bits whatever the threads that made them; the one-point recursion's rows
        // to round-off (the table's come four points at a time,
        // `rbd::path_inverse_dynamics_lanes`).
        assert_eq!(made[0], made[1], "s = {s}");
        let scale = expected
            .iter()
            .map(|r| r.a.abs().max(r.b.abs()).max(r.c.abs()))
            .fold(0.0, f64::max);
        for (got, want) in made[0].iter().zip(&expected) {
            let error = (got.a - want.a)
                .abs()
                .max((got.b - want.b).abs())
                .max((got.c - want.c).abs());
            assert!(error <= 1e-14 * scale, "s = {s}: {got:?} against {want:?}");
        }
    }
    // Another grid's rows are refused.
    let other: Vec<f64> = (0..=40).map(|i| i as f64 / 40.0).collect();
    let mut retimer = topp::Retimer::new(Arc::new(path), other).unwrap();
    assert!(retimer.add(Box::new(tables.pop().unwrap())).is_err());
}

/// A path whose configuration is not finite beyond `s = 0.37`.
struct BrokenAfter;

impl topp::Path for BrokenAfter {
    fn nq(&self) -> usize {
        3
    }
    fn nv(&self) -> usize {
        3
    }
    fn s_start(&self) -> f64 {
        0.0
    }
    fn s_end(&self) -> f64 {
        1.0
    }
    fn eval(&self, s: f64, q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        let bad = if s > 0.37 { f64::NAN } else { 0.0 };
        q.iter_mut().for_each(|v| *v = 0.1 + bad);
        qs.fill(1.0);
        qss.fill(0.0);
    }
}

/// The first grid point whose configuration the model refuses is named, on any thread count
/// (the threads take blocks of points in turn; the least `s` refused is the one reported).
#[test]
fn the_first_refused_configuration_is_named_on_any_threads() {
    let model = Arc::new(arm());
    let grid: Vec<f64> = (0..=1000).map(|i| i as f64 / 1000.0).collect();
    for threads in [1, 2, 3] {
        let e = TorqueLimits::on_grid(model.clone(), vec![50.0; 3], &BrokenAfter, &grid, threads)
            .err()
            .expect("a non-finite configuration is refused");
        assert!(
            e.to_string().contains("at s = 0.371 "),
            "{threads} threads: {e}"
        );
    }
}
