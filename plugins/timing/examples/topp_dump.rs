//! Temporary: dumps grid and b.
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let f = waymaker_timing::bench::read_paths(std::path::Path::new(&a[1])).unwrap();
    let i: usize = a[2].parse().unwrap();
    let n: usize = a[3].parse().unwrap();
    let limits = waymaker::MotionLimits { velocity: f.vel_limit.clone(), acceleration: f.acc_limit.clone(), jerk: None };
    let c = waymaker_timing::PathCurve::not_a_knot(&f.paths[i]).unwrap();
    let s = waymaker_timing::topp::ToppSettings { grid_points: n, ..Default::default() };
    let (t, _) = waymaker_timing::topp::solve(&c, &limits, &s).unwrap();
    let out = serde_json::json!({"grid": t.grid(), "b": t.path_speed_squared(), "t": t.grid_times(), "knots": c.knots()});
    println!("{out}");
}
