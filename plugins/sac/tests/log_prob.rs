//! The tanh change-of-variables correction against numerical checks.

use waymaker_sac::squashed_gaussian::squashed_sample;

const RANGE: (f64, f64) = (-10.0, 2.0);

fn gauss_log_pdf(u: f64, mean: f64, std: f64) -> f64 {
    let z = (u - mean) / std;
    -0.5 * z * z - std.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln()
}

#[test]
fn log_prob_matches_finite_difference_jacobian() {
    // (mean, log_std, eps) per dimension, two dimensions per sample; u up to ~9,
    // where tanh(u) rounds to 1 in float32.
    let cases: [[(f32, f32, f32); 2]; 5] = [
        [(0.0, 0.0, 0.5), (0.3, -1.0, -1.2)],
        [(1.5, -0.5, 2.0), (-2.0, 0.2, 0.1)],
        [(4.0, -2.0, 1.0), (-3.0, 0.5, -1.5)],
        [(8.0, -3.0, 0.5), (-0.2, -5.0, 0.3)],
        [(0.1, 1.0, 0.0), (9.0, -4.0, -0.2)],
    ];
    for case in cases {
        let mean: Vec<f32> = case.iter().map(|c| c.0).collect();
        let log_std: Vec<f32> = case.iter().map(|c| c.1).collect();
        let eps: Vec<f32> = case.iter().map(|c| c.2).collect();
        let (actions, log_probs) = squashed_sample(&mean, &log_std, &eps, 2, RANGE);
        let mut numerical = 0.0;
        for (j, &(m, ls, e)) in case.iter().enumerate() {
            let (m, ls, e) = (f64::from(m), f64::from(ls), f64::from(e));
            let std = ls.exp();
            let u = m + std * e;
            let h = 1e-5;
            let jac = ((u + h).tanh() - (u - h).tanh()) / (2.0 * h);
            numerical += gauss_log_pdf(u, m, std) - jac.ln();
            assert!((f64::from(actions[j]) - u.tanh()).abs() < 1e-6);
        }
        let got = f64::from(log_probs[0]);
        assert!(got.is_finite(), "{case:?}: log-prob not finite");
        assert!(
            (got - numerical).abs() < 2e-3 * (1.0 + numerical.abs()),
            "{case:?}: log-prob {got} vs numerical {numerical}"
        );
    }
}

#[test]
fn squashed_density_integrates_to_one() {
    for (mean, log_std) in [(0.0f32, 0.0f32), (1.2, -0.7), (-0.5, 0.3)] {
        let n = 40_000;
        let da = 2.0 / n as f64;
        let grid: Vec<f64> = (0..n).map(|k| -1.0 + (k as f64 + 0.5) * da).collect();
        let std = f64::from(log_std).exp();
        let eps: Vec<f32> = grid
            .iter()
            .map(|a| ((a.atanh() - f64::from(mean)) / std) as f32)
            .collect();
        let (_, log_probs) = squashed_sample(&vec![mean; n], &vec![log_std; n], &eps, 1, RANGE);
        let total: f64 = log_probs.iter().map(|&lp| f64::from(lp).exp() * da).sum();
        assert!(
            (total - 1.0).abs() < 5e-3,
            "mean {mean} log_std {log_std}: integral {total}"
        );
    }
}

#[test]
fn log_std_is_clamped() {
    let (_, wide) = squashed_sample(&[0.0], &[-30.0], &[0.5], 1, (-20.0, 2.0));
    let (_, narrow) = squashed_sample(&[0.0], &[-30.0], &[0.5], 1, RANGE);
    // density of N(0, e^-10) at u ~ 0: about -log_std - 0.92 - 0.125
    assert!(
        (f64::from(narrow[0]) - (10.0 - 0.919 - 0.125)).abs() < 1e-2,
        "{}",
        narrow[0]
    );
    assert!(wide[0] > narrow[0] + 9.0);
}
