//! The `[leaders]` table: parsing, defaults, unknown keys, validation naming the key.

use herd_leaders::{DamperKind, IntegratorKind, LeaderError, LeaderNetwork, LeadersConfig};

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
        "#,
    )
    .unwrap();
    let c = s.leaders;
    assert_eq!((c.count, c.spacing_m, c.damper, c.integrator), (12, 1.5, DamperKind::Axial, IntegratorKind::Rk4));
    assert_eq!(c.init_perturbation_m, 0.05);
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
    ] {
        assert!(text.contains(&format!("{key} = ")), "{key} missing from {text}");
    }
    assert!(text.contains("damper = \"isotropic\"") && text.contains("integrator = \"semi-implicit-euler\""), "{text}");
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
