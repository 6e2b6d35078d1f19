"""Type stubs of the extension module swarm_herding._native (crates/herd-py)."""

import os
from typing import Any, Dict, Optional, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Scenario",
    "Simulation",
    "run",
    "ScenarioError",
    "SimulationError",
    "RunEndedError",
    "__version__",
]

__version__: str

_Path = Union[str, "os.PathLike[str]"]
_Floats = npt.NDArray[np.float64]
_Ints = npt.NDArray[np.int64]

class ScenarioError(ValueError):
    """A scenario that does not parse or validate, or an override that does not apply."""

class SimulationError(RuntimeError):
    """A run that failed after its scenario loaded (no path, output, internal error)."""

class RunEndedError(SimulationError):
    """Stepping or commanding a Simulation whose run has already ended."""

@final
class Scenario:
    """A scenario, parsed, resolved and validated, as `herd run` reads it."""

    @staticmethod
    def from_file(path: _Path) -> Scenario:
        """Reads, parses, resolves and validates the scenario file at `path`."""
    @staticmethod
    def from_toml(text: str, origin: Optional[_Path] = None) -> Scenario:
        """Parses, resolves and validates scenario TOML text (origin default "<string>.toml")."""
    def with_overrides(self, overrides: Dict[str, Any]) -> Scenario:
        """A new Scenario with values replaced by dotted keys (as batch sweeps)."""
    def to_toml(self) -> str:
        """The resolved scenario as TOML text, every default filled in."""
    @property
    def name(self) -> str:
        """The run name."""
    @property
    def origin(self) -> str:
        """Where the scenario came from."""

@final
class Simulation:
    """The whole scheme as `herd run` runs it, stepped from Python."""

    def __new__(cls, scenario: Scenario) -> Simulation:
        """Plans, builds both layers and evaluates t = 0."""
    def step(self, n: int = 1) -> bool:
        """Advances `n` steps; True when the run has ended."""
    def run(self, until_s: Optional[float] = None) -> Optional[str]:
        """Steps until `until_s` or the end; returns the status."""
    def set_follower_velocities(self, v: npt.ArrayLike) -> None:
        """Replaces the coverage law's commands for the next step (N x 2, m/s)."""
    def set_leader_forces(self, f: npt.ArrayLike) -> None:
        """Adds external forces to the leaders for the next step (M x 2, N)."""
    @property
    def scenario(self) -> Scenario:
        """The scenario as run."""
    @property
    def t(self) -> float:
        """Simulated time, seconds."""
    @property
    def steps(self) -> int:
        """Integration steps taken."""
    @property
    def dt_s(self) -> float:
        """The integration step, seconds."""
    @property
    def t_max_s(self) -> float:
        """The time limit, seconds."""
    @property
    def status(self) -> Optional[str]:
        """None while running, else how the run ended."""
    @property
    def reason(self) -> Optional[str]:
        """None while running, else why the run ended."""
    @property
    def leaders(self) -> _Floats:
        """Leader positions, (M, 2)."""
    @property
    def leader_velocities(self) -> _Floats:
        """Leader velocities, (M, 2)."""
    @property
    def followers(self) -> _Floats:
        """Follower positions, (N, 2)."""
    @property
    def follower_velocities(self) -> _Floats:
        """Velocities the followers moved with over the last step, (N, 2)."""
    @property
    def follower_commands(self) -> _Floats:
        """Velocity commands held for the next step, (N, 2)."""
    @property
    def follower_mesh(self) -> _Ints:
        """Each follower's mesh (0 outside), (N,)."""
    @property
    def follower_virtual(self) -> _Floats:
        """Each follower's virtual coordinates (u, v), (N, 2)."""
    @property
    def reference(self) -> Dict[str, Any]:
        """The reference now: t, sigma, position, velocity."""
    @property
    def metrics(self) -> Dict[str, Any]:
        """The metrics at the latest recorded time (metrics.csv's names)."""
    @property
    def meshes(self) -> _Ints:
        """The quadrilateral meshes, (M/2 - 1, 4) leader indices."""

def run(
    scenario: Union[_Path, Scenario],
    out_dir: _Path,
    overrides: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]:
    """Runs a scenario to the end as `herd run` and writes the same files."""
