//! The extension points: coverage laws from a registry or the caller, follower motion models,
//! and commands set by the caller.
mod common;

use common::{open_world, rest_domain};
use herd_core::Vec2;
use herd_core::rng::{Stream, seeded_stream};
use herd_followers::{
    Coverage, CoverageLaw, FollowerError, FollowerModel, FollowersConfig, LawOutcome, LawRegistry, Lloyd,
    SingleIntegrator, VoronoiCells,
};

/// Lloyd, under another name.
#[derive(Debug)]
struct Renamed(Lloyd);

impl CoverageLaw for Renamed {
    fn name(&self) -> &str {
        "renamed-lloyd"
    }
    fn needs_jacobian(&self) -> bool {
        false
    }
    fn velocities(&mut self, gain: f64, cells: &VoronoiCells, v_virtual: &mut [Vec2]) -> LawOutcome {
        self.0.velocities(gain, cells, v_virtual)
    }
}

/// A single integrator that counts its calls.
#[derive(Debug, Default)]
struct Counting {
    inner: SingleIntegrator,
    robots: usize,
    commands: usize,
    advances: usize,
}

impl FollowerModel for Counting {
    fn name(&self) -> &str {
        "counting"
    }
    fn init(&mut self, positions_world: &[Vec2]) -> Result<(), FollowerError> {
        self.robots = positions_world.len();
        Ok(())
    }
    fn command(&mut self, positions_world: &[Vec2], desired_world: &[Vec2], velocities_world: &mut [Vec2]) -> usize {
        self.commands += 1;
        self.inner.command(positions_world, desired_world, velocities_world)
    }
    fn advance(&mut self, positions_world: &mut [Vec2], velocities_world: &mut [Vec2], dt_s: f64) {
        self.advances += 1;
        self.inner.advance(positions_world, velocities_world, dt_s);
    }
}

fn trajectory(cov: &mut Coverage, d: &common::OwnedDomain) -> Vec<Vec2> {
    for _ in 0..40 {
        cov.update(d).unwrap();
        cov.advance(0.005, open_world()).unwrap();
    }
    cov.positions_world().to_vec()
}

#[test]
fn a_caller_supplied_law_and_model_reproduce_the_built_ins_bit_for_bit() {
    let d = rest_domain(8, Vec2::new(1.0, 2.0), 0.4, 1.0);
    let cfg = FollowersConfig { count: 30, law: "lloyd".into(), max_speed_mps: 0.05, ..FollowersConfig::default() };
    let mut built_in = Coverage::new(&cfg, &d, &mut seeded_stream(3, Stream::FollowerInit)).unwrap();
    let model = Counting { inner: SingleIntegrator::from_config(&cfg), ..Counting::default() };
    let mut own = Coverage::with_parts(
        &FollowersConfig { law: "not-a-built-in".into(), ..cfg.clone() },
        &d,
        &mut seeded_stream(3, Stream::FollowerInit),
        Box::new(Renamed(Lloyd)),
        Box::new(model),
    )
    .unwrap();
    assert_eq!((built_in.law_name(), built_in.model_name()), ("lloyd", "single-integrator"));
    assert_eq!((own.law_name(), own.model_name()), ("renamed-lloyd", "counting"));
    assert_eq!(trajectory(&mut built_in, &d), trajectory(&mut own, &d));
    assert!(built_in.last_report().saturated > 0, "the speed limit is exercised");
    assert_eq!(built_in.last_report(), own.last_report());
}

#[test]
fn a_registered_law_is_built_by_name_and_unknown_names_list_the_registered_ones() {
    let mut laws = LawRegistry::default();
    assert!(laws.contains("tvd-c") && !laws.contains("renamed-lloyd"));
    laws.register("renamed-lloyd", |_: &FollowersConfig| Ok(Box::new(Renamed(Lloyd)) as Box<dyn CoverageLaw>));
    let cfg = FollowersConfig { law: "renamed-lloyd".into(), count: 5, ..FollowersConfig::default() };
    cfg.validate_with(&laws).unwrap();
    assert_eq!(laws.build(&cfg).unwrap().name(), "renamed-lloyd");
    let d = rest_domain(6, Vec2::zeros(), 0.0, 1.0);
    let rng = &mut seeded_stream(1, Stream::FollowerInit);
    let law = laws.build(&cfg).unwrap();
    let cov = Coverage::with_parts(&cfg, &d, rng, law, Box::new(SingleIntegrator::from_config(&cfg))).unwrap();
    assert_eq!(cov.law_name(), "renamed-lloyd");
    // Coverage::new knows the built-ins only.
    let Err(FollowerError::Config(e)) = Coverage::new(&cfg, &d, rng) else { panic!("an unknown law must fail") };
    assert_eq!(e.key, "law");
    assert!(e.message.contains("\"renamed-lloyd\"") && e.message.ends_with("lloyd, tvd-d1, tvd-c, block-jacobi"));
    let magic = FollowersConfig { law: "magic".into(), ..cfg };
    let Err(FollowerError::Config(e)) = laws.build(&magic) else { panic!("an unknown law must fail") };
    assert_eq!(
        e.message,
        "unknown coverage law \"magic\"; registered laws: lloyd, tvd-d1, tvd-c, block-jacobi, renamed-lloyd"
    );
    let d = format!("{laws:?}");
    assert!(d.contains("renamed-lloyd"), "{d}");
}

#[test]
fn commands_set_by_the_caller_are_held_and_speed_limited() {
    let d = rest_domain(6, Vec2::zeros(), 0.0, 1.0);
    // barrier_rate · dt ≤ 1 for the 0.1 s step below.
    let cfg = FollowersConfig { count: 3, max_speed_mps: 1.0, barrier_rate: 10.0, ..FollowersConfig::default() };
    let mut cov = Coverage::new(&cfg, &d, &mut seeded_stream(2, Stream::FollowerInit)).unwrap();
    let start = cov.positions_world().to_vec();
    let cmds = [Vec2::new(0.5, 0.0), Vec2::new(0.0, -3.0), Vec2::new(0.0, 0.0)];
    cov.set_commands(&cmds).unwrap();
    assert_eq!(cov.velocities_world(), &[Vec2::new(0.5, 0.0), Vec2::new(0.0, -1.0), Vec2::zeros()]);
    cov.advance(0.1, open_world()).unwrap();
    assert_eq!(cov.positions_world()[1], start[1] + Vec2::new(0.0, -1.0) * 0.1);
    assert!(matches!(cov.set_commands(&cmds[..2]), Err(FollowerError::CommandCount { given: 2, expected: 3 })));
    let bad = [cmds[0], Vec2::new(f64::NAN, 0.0), cmds[2]];
    assert!(matches!(cov.set_commands(&bad), Err(FollowerError::NonFiniteCommand { index: 1, .. })));
    assert_eq!(cov.velocities_world()[1], Vec2::new(0.0, -1.0), "unchanged after an error");
}
