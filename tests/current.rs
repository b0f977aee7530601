//! The Gauss-Markov current speed: exact discretisation, statistics, determinism.

use auv_fmu::current::{CurrentParams, OceanCurrent};

#[test]
fn deterministic_current_follows_the_analytic_exponential() {
    let params = CurrentParams::paper_scenario();
    let mut c = OceanCurrent::new(params.clone()).unwrap();
    for k in 1..=1000 {
        c.advance(0.01);
        let t = f64::from(k) * 0.01;
        let exact = 0.25 + (0.5 - 0.25) * (-t).exp();
        assert!(
            (c.speed() - exact).abs() <= 1e-12,
            "t = {t}: {} vs {exact}",
            c.speed()
        );
        assert!((params.mean_speed_at(t) - exact).abs() <= 1e-15);
    }
}

#[test]
fn random_walk_when_zeta_is_zero() {
    let mut c = OceanCurrent::new(CurrentParams {
        U_c0: 0.1,
        mu_mean: 0.02,
        ..CurrentParams::default()
    })
    .unwrap();
    c.advance(5.0);
    assert!((c.speed() - 0.2).abs() < 1e-15);
}

#[test]
fn stochastic_current_has_the_stationary_mean_and_variance() {
    let (zeta, mu, sigma) = (0.5, 0.1, 0.08);
    let mean = mu / zeta;
    let var = sigma * sigma / (2.0 * zeta);
    let mut c = OceanCurrent::new(CurrentParams {
        U_c0: mean,
        zeta,
        mu_mean: mu,
        sigma,
        seed: 42,
        ..CurrentParams::default()
    })
    .unwrap();
    // Samples 20 time constants apart are independent (correlation e^-20).
    let n = 10_000;
    let samples: Vec<f64> = (0..n)
        .map(|_| {
            c.advance(20.0 / zeta);
            c.speed()
        })
        .collect();
    let m = samples.iter().sum::<f64>() / f64::from(n);
    let v = samples.iter().map(|s| (s - m).powi(2)).sum::<f64>() / f64::from(n - 1);
    let se_mean = (var / f64::from(n)).sqrt();
    let se_var = var * (2.0 / f64::from(n - 1)).sqrt();
    assert!(
        (m - mean).abs() <= 3.0 * se_mean,
        "mean {m} vs {mean} (se {se_mean})"
    );
    assert!(
        (v - var).abs() <= 3.0 * se_var,
        "variance {v} vs {var} (se {se_var})"
    );
}

#[test]
fn same_seed_same_sequence_other_seed_other_sequence() {
    let params = |seed| CurrentParams {
        zeta: 1.0,
        mu_mean: 0.25,
        sigma: 0.1,
        seed,
        ..CurrentParams::default()
    };
    let run = |seed| {
        let mut c = OceanCurrent::new(params(seed)).unwrap();
        (0..100)
            .map(|_| {
                c.advance(0.01);
                c.speed()
            })
            .collect::<Vec<f64>>()
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7), run(8));
}

#[test]
fn invalid_current_parameters_are_rejected_by_name() {
    let err = OceanCurrent::new(CurrentParams {
        zeta: -1.0,
        ..CurrentParams::default()
    })
    .unwrap_err();
    assert!(err.to_string().contains("current.zeta"), "{err}");
    let err = OceanCurrent::new(CurrentParams {
        sigma: f64::NAN,
        ..CurrentParams::default()
    })
    .unwrap_err();
    assert!(err.to_string().contains("current.sigma"), "{err}");
}
