//! Every bit of the solver's output on 3000 seeded problems, one line per solve, for
//! comparing two versions of the solver: `cargo run --release -p kinoretime-topp --example
//! fingerprint > before.txt`, change the solver, run again and `cmp` the files. A restructure
//! that keeps the output leaves them identical (see `docs/method.md` §7).
//!
//! The problems: a 3-DoF spline through 5 random waypoints, velocity and acceleration limits
//! (one joint's velocity unlimited in some), random user rows whose `s̈` coefficient changes sign
//! in some (dynamic singularities), fixed-velocity windows in some (jumps of the rows), uniform
//! and uneven grids of 10–119 segments, rest and moving ends; each solved with both methods and
//! both schemes. A line holds every value of `x`, `u`, the slope, the curve and the duration as
//! bits, and the switch points, or the error message.

use std::fmt::Write;
use std::sync::Arc;
use topp::{
    BoundaryCondition, FixedVelocity, GridRows, JointAcceleration, JointVelocity, Method, Retimer,
    Scheme, SplinePath,
};

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn below(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next() % (hi - lo) as u64) as usize
    }
}

fn grid(rng: &mut Rng, n: usize) -> Vec<f64> {
    if rng.uniform(0.0, 1.0) < 0.5 {
        return (0..=n).map(|i| i as f64 / n as f64).collect();
    }
    let steps: Vec<f64> = (0..n).map(|_| rng.uniform(0.3, 1.7)).collect();
    let total: f64 = steps.iter().sum();
    let mut grid = vec![0.0];
    for step in &steps {
        grid.push(grid[grid.len() - 1] + step / total);
    }
    grid[n] = 1.0;
    grid
}

/// The retimer of problem `seed`, and its end values of `ṡ²`.
fn problem(seed: u64) -> (Retimer, f64, f64) {
    let mut rng = Rng(seed);
    let (dof, knots) = (3, 5);
    let s: Vec<f64> = (0..knots).map(|i| i as f64 / (knots - 1) as f64).collect();
    let w: Vec<f64> = (0..knots * dof).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let path = SplinePath::new(&s, &w, dof, &BoundaryCondition::NotAKnot).expect("a spline");
    let n = rng.below(10, 120);
    let grid = grid(&mut rng, n);
    let names: Vec<String> = (0..dof).map(|j| format!("j{j}")).collect();
    let kind = rng.below(0, 4);
    let mut end = || {
        if rng.uniform(0.0, 1.0) < 0.7 {
            0.0
        } else {
            rng.uniform(0.0, 0.03)
        }
    };
    let (x_start, x_end) = (end(), end());
    let m = rng.below(1, 4);
    let waves: Vec<[f64; 4]> = (0..m)
        .map(|_| {
            let f = rng.uniform(0.5, 3.0);
            [
                f,
                rng.uniform(0.0, 6.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(0.5, 3.0),
            ]
        })
        .collect();
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    for &s in &grid {
        for &[f, phase, scale_b, scale_c] in &waves {
            let offset = if kind == 1 { 0.0 } else { 1.5 };
            a.push((f * std::f64::consts::TAU * s + phase).sin() + offset);
            b.push(scale_b * (1.0 + 0.5 * (f * s).cos()));
            c.push(-3.0 * scale_c);
        }
    }
    let mut retimer = Retimer::new(Arc::new(path), grid.clone()).expect("a grid");
    let third = if kind == 2 { f64::INFINITY } else { 2.0 };
    let velocity = JointVelocity::new(vec![1.0, 1.5, third], names.clone());
    let acceleration = JointAcceleration::new(vec![3.0, 4.0, 5.0], names);
    retimer
        .add(Box::new(velocity.expect("limits")))
        .expect("added");
    retimer
        .add(Box::new(acceleration.expect("limits")))
        .expect("added");
    if kind != 3 {
        let rows = GridRows::new("g".into(), &grid, a, b, c).expect("rows");
        retimer.add(Box::new(rows)).expect("added");
    }
    if kind == 3 || seed.is_multiple_of(5) {
        let k = rng.below(1, n - 1);
        let k2 = (k + rng.below(1, 6)).min(n);
        let window = FixedVelocity::new(vec![(grid[k], grid[k2], rng.uniform(0.1, 0.8))]);
        retimer
            .add(Box::new(window.expect("a window")))
            .expect("added");
    }
    (retimer, x_start, x_end)
}

fn main() {
    let bits = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{:x}", x.to_bits()))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut out = String::new();
    for seed in 0..3000 {
        let (mut retimer, x_start, x_end) = problem(seed);
        for scheme in [Scheme::ConstantSdd, Scheme::LinearSdd] {
            retimer.set_scheme(scheme);
            for method in [Method::Mvc, Method::Reachability] {
                let _ = write!(out, "{seed} {scheme:?} {method:?}: ");
                let _ = match retimer.solve(x_start.sqrt(), x_end.sqrt(), method) {
                    Err(e) => writeln!(out, "error {e}"),
                    Ok(timing) => {
                        let p = &timing.profile;
                        writeln!(
                            out,
                            "x={} u={} slope={} mvc={} switches={:?} duration={:x}",
                            bits(&p.x),
                            bits(&p.u),
                            bits(&p.slope),
                            bits(&p.mvc),
                            p.switch_points,
                            timing.duration().to_bits()
                        )
                    }
                };
            }
        }
    }
    print!("{out}");
}
