use super::*;
use proptest::prelude::*;

#[test]
fn linear_scales_and_clips() {
    let m = ActionMapping::Linear { action_range: 2.0 };
    assert_eq!(m.to_displacement(&[0.5, -2.0]), vec![1.0, -2.0]);
    assert_eq!(m.to_action(&[1.0, -3.0]), vec![0.5, -1.0]);
}

#[test]
fn piecewise_is_continuous_at_omega() {
    let m = ActionMapping::Piecewise {
        omega: 0.5,
        eta: 0.1,
        action_range: 1.0,
    };
    let below = m.to_displacement(&[0.5 - 1e-9])[0];
    let above = m.to_displacement(&[0.5 + 1e-9])[0];
    assert!((below - 0.1).abs() < 1e-8 && (above - 0.1).abs() < 1e-8);
    assert_eq!(m.to_displacement(&[1.0]), vec![1.0]);
    assert_eq!(m.to_displacement(&[-1.0]), vec![-1.0]);
}

#[test]
fn bad_parameters_are_rejected() {
    assert!(ActionMapping::Linear { action_range: -1.0 }
        .validate()
        .is_err());
    let m = ActionMapping::Piecewise {
        omega: 1.5,
        eta: 0.1,
        action_range: 1.0,
    };
    assert!(m.validate().is_err());
    let m = ActionMapping::Piecewise {
        omega: 0.5,
        eta: 2.0,
        action_range: 1.0,
    };
    assert!(m.validate().is_err());
}

proptest! {
    #[test]
    fn to_action_inverts_to_displacement(a in -1.0f64..=1.0, omega in 0.1f64..0.9, eta in 0.01f64..0.5) {
        for m in [ActionMapping::Linear { action_range: 2.0 },
                  ActionMapping::Piecewise { omega, eta, action_range: 1.0 }] {
            let d = m.to_displacement(&[a]);
            let back = m.to_action(&d)[0];
            prop_assert!((back - a).abs() < 1e-9);
            prop_assert!(d[0].abs() <= m.action_range() + 1e-12);
        }
    }

    #[test]
    fn mappings_are_monotone(a in -1.0f64..1.0, b in -1.0f64..1.0) {
        let m = ActionMapping::Piecewise { omega: 0.5, eta: 0.1, action_range: 1.0 };
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        prop_assert!(m.to_displacement(&[lo])[0] <= m.to_displacement(&[hi])[0]);
    }
}
