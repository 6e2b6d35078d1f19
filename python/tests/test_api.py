"""The Python API: scenarios, overrides, stepping, commands, every error path, copies."""

from __future__ import annotations

import numpy as np
import pytest

import swarm_herding as sh
from conftest import SCENARIOS

SMALL = """
name = "small"
[world]
bounds = [[-2.0, -3.0], [14.0, 3.0]]
[start]
position = [0.0, 0.0]
[goal]
position = [10.0, 0.0]
[followers]
count = 6
[sim]
t_max_s = 2.0
"""


@pytest.fixture
def paper() -> sh.Scenario:
    return sh.Scenario.from_file(SCENARIOS / "paper.toml")


def test_from_toml_and_from_file_resolve_every_default(paper: sh.Scenario) -> None:
    s = sh.Scenario.from_toml(SMALL)
    assert s.name == "small"
    text = s.to_toml()
    assert "stiffness" in text and "dt_s" in text
    assert paper.name == "paper" and paper.origin.endswith("paper.toml")
    assert "Scenario(" in repr(paper)


def test_resolved_toml_round_trips(paper: sh.Scenario) -> None:
    text = paper.to_toml()
    again = sh.Scenario.from_toml(text, origin="again.toml")
    assert again.to_toml() == text
    a, b = sh.Simulation(paper), sh.Simulation(again)
    a.run(until_s=1.0)
    b.run(until_s=1.0)
    assert np.array_equal(a.followers, b.followers)


def test_overrides_set_values_by_dotted_keys(paper: sh.Scenario) -> None:
    s = paper.with_overrides({"leaders.stiffness": 20, "followers.law": "lloyd", "sim.seed": 7,
                              "output.figures": False})
    text = s.to_toml()
    assert "stiffness = 20.0" in text  # an int into a float key, as batch sweeps
    assert 'law = "lloyd"' in text and "seed = 7" in text and "figures = false" in text
    assert "stiffness = 20.0" not in paper.to_toml()  # the original is unchanged
    sim_a, sim_b = sh.Simulation(paper), sh.Simulation(s)
    sim_a.run(until_s=1.0)
    sim_b.run(until_s=1.0)
    assert not np.array_equal(sim_a.leaders, sim_b.leaders)


def test_overrides_match_a_file_with_the_same_values(paper: sh.Scenario) -> None:
    edited = paper.to_toml().replace("seed = 1\n", "seed = 3\n")
    assert edited != paper.to_toml()
    assert paper.with_overrides({"sim.seed": 3}).to_toml() == sh.Scenario.from_toml(edited).to_toml()


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({"leaders.stifness": 3.0}, ["override `leaders.stifness`", "unknown field `stifness`"]),
        ({"leaders.stiffness": -3.0}, ["override `leaders.stiffness`", "must be > 0, got -3"]),
        ({"leaders..stiffness": 1.0}, ["not a dotted key path"]),
        ({"leaders.stiffness.x": 1.0}, ["`leaders.stiffness` is not a table"]),
        ({"world.obstacles[99].radius": 1.0}, ["world.obstacles", "no [99]"]),
        ({"followers.count": "many"}, ["followers.count"]),
        ({"leaders.stiffness": object()}, ["cannot write a value of type object"]),
    ],
)
def test_bad_overrides_raise_scenario_error_naming_the_key(
    paper: sh.Scenario, overrides: dict[str, object], words: list[str]
) -> None:
    with pytest.raises(sh.ScenarioError) as e:
        paper.with_overrides(overrides)
    for w in words:
        assert w in str(e.value)
    assert isinstance(e.value, ValueError)


def test_scenario_errors_name_file_line_column_and_key(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "x.toml"
    bad.write_text(SMALL.replace("count = 6", "count = 6\nradius = -1"))
    with pytest.raises(sh.ScenarioError, match=r"x\.toml:\d+:\d+: key `followers.radius`"):
        sh.Scenario.from_file(bad)
    with pytest.raises(sh.ScenarioError, match="cannot read scenario"):
        sh.Scenario.from_file(tmp_path / "missing.toml")
    with pytest.raises(sh.ScenarioError, match=r"<string>\.toml:3:10: key `world.bounds`"):
        sh.Scenario.from_toml('[world]\n\nbounds = 1\n')


def test_start_up_errors_are_located_like_the_cli() -> None:
    s = sh.Scenario.from_toml(SMALL).with_overrides({"sim.dt_s": 0.05, "output.every_s": 0.05,
                                                     "followers.update_period_s": 0.05})
    with pytest.raises(sh.ScenarioError, match="sim.dt_s"):
        sh.Simulation(s)


def test_state_arrays_have_their_shapes_and_types(paper: sh.Scenario) -> None:
    sim = sh.Simulation(paper)
    assert sim.t == 0.0 and sim.steps == 0 and sim.status is None and sim.reason is None
    assert sim.leaders.shape == (10, 2) and sim.leaders.dtype == np.float64
    assert sim.leader_velocities.shape == (10, 2)
    assert sim.followers.shape == (20, 2) and sim.follower_velocities.shape == (20, 2)
    assert sim.follower_commands.shape == (20, 2)
    assert sim.follower_mesh.shape == (20,) and sim.follower_mesh.dtype == np.int64
    assert sim.follower_virtual.shape == (20, 2)
    assert sim.meshes.tolist() == [[0, 1, 3, 2], [2, 3, 5, 4], [4, 5, 7, 6], [6, 7, 9, 8]]
    ref = sim.reference
    assert set(ref) == {"t", "sigma", "position", "velocity"} and ref["position"].shape == (2,)
    m = sim.metrics
    assert m["t"] == 0.0 and m["coverage_error"] > 0
    assert sim.step() is False and sim.steps == 1 and sim.t == pytest.approx(sim.dt_s)
    assert sim.step(99) is False and sim.steps == 100
    assert sim.run(until_s=0.5) is None and sim.t == pytest.approx(0.5)
    assert sim.metrics["t"] == pytest.approx(0.5)
    assert "Simulation(" in repr(sim)


def test_arrays_are_copies(paper: sh.Scenario) -> None:
    a, b = sh.Simulation(paper), sh.Simulation(paper)
    for arr in (a.leaders, a.followers, a.leader_velocities, a.follower_velocities, a.meshes, a.follower_mesh):
        arr[...] = 0
    a.reference["position"][:] = 99.0
    a.run(until_s=1.0)
    b.run(until_s=1.0)
    assert np.array_equal(a.followers, b.followers) and np.array_equal(a.leaders, b.leaders)
    assert not np.array_equal(a.followers, np.zeros((20, 2)))


def test_stepping_after_the_end_raises_run_ended_error() -> None:
    sim = sh.Simulation(sh.Scenario.from_toml(SMALL))
    assert sim.run() == "time_limit"
    assert sim.t == pytest.approx(2.0) and sim.reason
    for call in (lambda: sim.step(), lambda: sim.step(10), lambda: sim.run(),
                 lambda: sim.set_follower_velocities(np.zeros((6, 2))),
                 lambda: sim.set_leader_forces(np.zeros((sim.leaders.shape[0], 2)))):
        with pytest.raises(sh.RunEndedError, match="already ended"):
            call()
    assert issubclass(sh.RunEndedError, sh.SimulationError) and issubclass(sh.SimulationError, RuntimeError)


def test_bad_command_arrays_raise_value_error(paper: sh.Scenario) -> None:
    sim = sh.Simulation(paper)
    with pytest.raises(ValueError, match=r"shape \(20, 2\), got shape \(3, 2\)"):
        sim.set_follower_velocities(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"got shape \(40,\)"):
        sim.set_follower_velocities(np.zeros(40))
    v = np.zeros((20, 2))
    v[3, 1] = np.nan
    with pytest.raises(ValueError, match="row 3 .* finite"):
        sim.set_follower_velocities(v)
    v[3, 1] = np.inf
    with pytest.raises(ValueError, match="finite"):
        sim.set_follower_velocities(v)
    with pytest.raises(ValueError, match="numbers"):
        sim.set_follower_velocities([["a", "b"]] * 20)
    with pytest.raises(ValueError, match=r"shape \(10, 2\)"):
        sim.set_leader_forces(np.zeros((20, 2)))
    f = np.zeros((10, 2))
    f[0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        sim.set_leader_forces(f)
    with pytest.raises(ValueError, match="until_s"):
        sim.run(until_s=float("nan"))
    assert sim.steps == 0  # nothing changed


def test_follower_commands_drive_the_followers(paper: sh.Scenario) -> None:
    sim = sh.Simulation(paper)
    sim.run(until_s=1.0)
    before = sim.followers
    sim.set_follower_velocities(np.zeros((20, 2)))  # a list of lists works too
    assert np.array_equal(sim.follower_commands, np.zeros((20, 2)))
    sim.step()
    assert np.array_equal(sim.followers, before)  # held still for one step
    sim.set_follower_velocities([[0.1, 0.0]] * 20)
    sim.step()
    assert np.allclose(sim.followers[:, 0] - before[:, 0], 0.1 * sim.dt_s)


def test_leader_forces_push_the_leaders(paper: sh.Scenario) -> None:
    a, b = sh.Simulation(paper), sh.Simulation(paper)
    force = np.zeros((10, 2))
    force[:, 1] = 5.0
    for _ in range(100):
        a.set_leader_forces(force)
        a.step()
    b.step(100)
    assert (a.leaders[:, 1] > b.leaders[:, 1]).all()


def test_simulation_error_types_are_exported() -> None:
    assert issubclass(sh.ScenarioError, ValueError)
    for name in sh.__all__:
        assert getattr(sh, name).__doc__, name
