//! Per-query trace of PRM on a scene (diagnostic).
use rand::SeedableRng;
use std::sync::Arc;
use std::time::Instant;
use waymaker::rng::derive_seed;
use waymaker::{
    DiscreteMotionValidator, Planner, PlanningBudget, PlanningProblem, SeededRng,
    StateValidityChecker,
};
use waymaker_planners::counting::CountingChecker;
use waymaker_planners::{Prm, PrmConfig};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = waymaker_robot::PlanningScene::from_json_file(args[0].as_ref()).unwrap();
    let counter = Arc::new(CountingChecker::new(Arc::new(scene.validity_checker())));
    let validator = DiscreteMotionValidator::new(
        counter.clone() as Arc<dyn StateValidityChecker>,
        scene.motion_resolution,
    );
    let cfg = PrmConfig::default();
    let n = cfg.roadmap_milestones;
    let mut prm = Prm::new(cfg).unwrap();
    let mut rng = SeededRng::seed_from_u64(derive_seed(0, u64::MAX));
    let r = prm.grow_to(
        &validator,
        n,
        &PlanningBudget {
            time_limit_s: 60.0,
            max_iterations: None,
        },
        &mut rng,
    );
    println!("build {:?} comps {}", r, prm.components());
    let budget = PlanningBudget {
        time_limit_s: scene.time_limit_s,
        max_iterations: None,
    };
    for (k, q) in scene.queries.iter().enumerate() {
        let mut rng = SeededRng::seed_from_u64(derive_seed(0, k as u64));
        let problem = PlanningProblem {
            start: &q.start,
            goal: &q.goal,
            validator: &validator,
        };
        counter.take();
        let t = Instant::now();
        let o = prm.plan(&problem, &budget, &mut rng);
        println!(
            "{k} {:?} {:.3}ms checks {} milestones {} comps {}",
            o.status,
            t.elapsed().as_secs_f64() * 1e3,
            counter.take(),
            prm.milestones(),
            prm.components()
        );
    }
}
