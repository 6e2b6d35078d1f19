//! The `[leaders]` table: parsing, defaults, unknown keys, validation naming the key.

use herd_leaders::{DamperKind, IntegratorKind, LeaderError, LeaderNetwork, LeadersConfig, ObstacleResponse};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Scenario {
    #[serde(default)]
    leaders: LeadersConfig,
}

#[test]
fn config_parses_every_key_and_defaults_missing_ones() {
    let s: Scenario = toml::from_str(
        r#"
        [leaders]
        count = 12
        spacing_m = 1.5
        damper = "axial"
        integrator = "rk4"
        init_perturbation_m = 0.05
        obstacle_response = "capped"
        min_clearance_m = 0.1
        barrier_rate = 5.0
        "#,
    )
    .unwrap();
    let c = s.leaders;
    assert_eq!((c.count, c.spacing_m, c.damper, c.integrator), (12, 1.5, DamperKind::Axial, IntegratorKind::Rk4));
    assert_eq!(c.init_perturbation_m, 0.05);
    assert_eq!((c.obstacle_response, c.min_clearance_m, c.barrier_rate), (ObstacleResponse::Capped, 0.1, 5.0));
    assert_eq!(c.stiffness, 200.0);
    c.validate().unwrap();
    // A missing table is the default; the default round-trips through TOML.
    let empty: Scenario = toml::from_str("").unwrap();
    assert_eq!(empty.leaders, LeadersConfig::default());
    let text = toml::to_string(&LeadersConfig::default()).unwrap();
    for key in [
        "count",
        "spacing_m",
        "mass_kg",
        "stiffness",
        "damping",
        "damper",
        "friction",
        "tracking_servo",
        "tracking_gain",
        "orienting_gain",
        "sensing_gain",
        "safe_distance_m",
        "sensing_range_m",
        "max_sensing_force",
        "integrator",
        "init_perturbation_m",
        "obstacle_response",
        "min_clearance_m",
        "barrier_rate",
    ] {
        assert!(text.contains(&format!("{key} = ")), "{key} missing from {text}");
    }
    assert!(text.contains("damper = \"isotropic\"") && text.contains("integrator = \"semi-implicit-euler\""), "{text}");
    assert!(text.contains("obstacle_response = \"barrier\""), "{text}");
    let back: LeadersConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, LeadersConfig::default());
}

#[test]
fn config_unknown_key_and_bad_enum_are_errors() {
    let err = toml::from_str::<Scenario>("[leaders]\nstifness = 3.0\n").err().unwrap();
    assert!(err.to_string().contains("stifness"), "{err}");
    let err = toml::from_str::<Scenario>("[leaders]\ndamper = \"viscous\"\n").err().unwrap();
    assert!(err.to_string().contains("viscous"), "{err}");
    let err = toml::from_str::<Scenario>("[leaders]\nintegrator = \"euler\"\n").err().unwrap();
    assert!(err.to_string().contains("euler"), "{err}");
    let err = toml::from_str::<Scenario>("[leaders]\nobstacle_response = \"wall\"\n").err().unwrap();
    assert!(err.to_string().contains("wall"), "{err}");
}

#[test]
fn config_bad_values_give_invalid_key_naming_the_key() {
    let s: Scenario = toml::from_str("[leaders]\ncount = 7\n").unwrap();
    let err = s.leaders.validate().unwrap_err();
    assert_eq!(err.key, "count");
    assert_eq!(err.message, "must be even and >= 4, got 7");
    assert_eq!(err.clone().within("leaders").key, "leaders.count");
    // The network constructor reports it as LeaderError::Config.
    let mut rng = herd_core::rng::seeded_stream(0, herd_core::rng::Stream::LeaderInit);
    let start = herd_core::Pose2 { position: herd_core::Vec2::zeros(), heading_rad: 0.0 };
    match LeaderNetwork::new(&s.leaders, start, &mut rng) {
        Err(LeaderError::Config(k)) => assert_eq!(k.key, "count"),
        other => panic!("expected a config error, got {other:?}"),
    }
    let s: Scenario = toml::from_str("[leaders]\nsafe_distance_m = 1.0\nsensing_range_m = 0.8\n").unwrap();
    let err = s.leaders.validate().unwrap_err();
    assert_eq!(err.key, "safe_distance_m");
    assert!(err.message.contains("must be < sensing_range_m (0.8), got 1"), "{}", err.message);
}

/// The keys that enter the stability limit are bounded so that it is a finite positive
/// number: values beyond the bounds name their key (short numbers), values at them give a
/// finite limit, and the largest ladder starts promptly.
#[test]
fn config_values_that_would_overflow_the_stability_limit_name_their_key() {
    let start = herd_core::Pose2 { position: herd_core::Vec2::zeros(), heading_rad: 0.0 };
    let build = |cfg: &LeadersConfig| {
        let mut rng = herd_core::rng::seeded_stream(0, herd_core::rng::Stream::LeaderInit);
        LeaderNetwork::new(cfg, start, &mut rng)
    };
    let d = LeadersConfig::default();
    for (cfg, key, message) in [
        (LeadersConfig { mass_kg: 1e-308, ..d }, "mass_kg", "or the stability limit overflows, got 1e-308"),
        (LeadersConfig { stiffness: 1e308, ..d }, "stiffness", "must be <= 1e12 N/m, got 1e308"),
        (LeadersConfig { damping: 1e308, ..d }, "damping", "must be <= 1e12 N·s/m, got 1e308"),
        (LeadersConfig { spacing_m: 1e308, ..d }, "spacing_m", "must be <= 10000 m, got 1e308"),
    ] {
        match build(&cfg) {
            Err(LeaderError::Config(k)) => {
                assert_eq!(k.key, key, "{k}");
                assert!(k.message.contains(message), "{k}");
            }
            other => panic!("{key}: expected a config error, got {other:?}"),
        }
    }
    for cfg in [
        LeadersConfig { mass_kg: 1e-6, stiffness: 1e12, damping: 1e12, friction: 1e12, orienting_gain: 1e12, ..d },
        LeadersConfig { mass_kg: 1e-6, tracking_servo: 1e6, tracking_gain: 1e6, ..d },
        LeadersConfig { mass_kg: 1e6, stiffness: 1e-6, damping: 0.0, friction: 0.0, tracking_servo: 0.0, ..d },
        LeadersConfig { spacing_m: 1e4, ..d },
        LeadersConfig { count: herd_leaders::config::MAX_LEADERS, ..d },
    ] {
        let net = build(&cfg).unwrap();
        for integrator in [IntegratorKind::SemiImplicitEuler, IntegratorKind::Rk4] {
            let limit = net.stability_limits().limit_s(integrator);
            assert!(limit.is_finite() && limit > 0.0, "{cfg:?}: {:?}", net.stability_limits());
        }
    }
}
