"""Quick start: step the paper's scenario from Python, read its state, plot it.

    pip install ./python matplotlib        # matplotlib (and pillow, for the GIF) optional
    python examples/python/quickstart.py [--until-s 10] [--out out/quickstart]

Prints the state every second; with matplotlib writes OUT/quickstart.png (the paths of the
leaders and followers), and OUT/quickstart.gif (an animation) when pillow is there too.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, List, Optional

import numpy as np

import swarm_herding as sh

REPO = Path(__file__).resolve().parents[2]


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(REPO / "scenarios" / "paper.toml"))
    parser.add_argument("--until-s", type=float, default=None, help="stop at this time (default: the end)")
    parser.add_argument("--out", default="out/quickstart", help="folder for the figures")
    args = parser.parse_args(argv)

    scenario = sh.Scenario.from_file(args.scenario)
    sim = sh.Simulation(scenario)
    frames_leaders, frames_followers = [sim.leaders], [sim.followers]
    every = round(0.1 / sim.dt_s)  # a frame every 0.1 s
    until = args.until_s if args.until_s is not None else sim.t_max_s
    while sim.status is None and sim.t < until - 1e-9:
        sim.step(every)
        frames_leaders.append(sim.leaders)
        frames_followers.append(sim.followers)
        if round(sim.t / sim.dt_s) % round(1.0 / sim.dt_s) == 0:
            m = sim.metrics
            print(f"t = {sim.t:5.2f} s  head at {sim.leaders[:2].mean(axis=0).round(3)}  "
                  f"E_Γ = {m['tracking_error']:.4f} m  E_c = {m['coverage_error']:.4f}  "
                  f"followers outside: {m['followers_outside']}")
    print(f"{scenario.name}: {sim.status or 'still running'} at t = {sim.t:.3f} s ({sim.reason or '-'})")
    plot(sim, np.array(frames_leaders), np.array(frames_followers), Path(args.out))


def plot(sim: sh.Simulation, leaders: Any, followers: Any, out: Path) -> None:
    """The paths of every robot and the ladder at the end; an animated GIF if pillow is there."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib import animation
    except ImportError:
        print("matplotlib is not installed: no figures (pip install matplotlib)")
        return
    out.mkdir(parents=True, exist_ok=True)
    meshes = sim.meshes

    def ladder(ax: Any, x: Any, **style: Any) -> List[Any]:
        return [ax.fill(*x[m].T, fill=False, **style)[0] for m in meshes]

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(leaders[:, :, 0], leaders[:, :, 1], color="tab:blue", lw=0.6)
    ax.plot(followers[:, :, 0], followers[:, :, 1], color="tab:orange", lw=0.4)
    ladder(ax, leaders[-1], color="tab:blue")
    ax.scatter(*followers[-1].T, s=8, color="tab:orange", zorder=3)
    ax.set_aspect("equal")
    ax.set_title(f"{sim.scenario.name}: leaders (blue), followers (orange), t = {sim.t:.2f} s")
    fig.savefig(out / "quickstart.png", dpi=120, bbox_inches="tight")
    print(f"wrote {out / 'quickstart.png'}")
    if not animation.writers.is_available("pillow"):
        print("pillow is not installed: no GIF (pip install pillow)")
        return
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.set_xlim(np.min(leaders[..., 0]) - 1, np.max(leaders[..., 0]) + 1)
    ax.set_ylim(np.min(leaders[..., 1]) - 1, np.max(leaders[..., 1]) + 1)
    ax.set_aspect("equal")
    quads = ladder(ax, leaders[0], color="tab:blue")
    dots = ax.scatter(*followers[0].T, s=8, color="tab:orange")

    def frame(k: int) -> List[Any]:
        for q, m in zip(quads, meshes):
            q.set_xy(leaders[k][m])
        dots.set_offsets(followers[k])
        return [*quads, dots]

    anim = animation.FuncAnimation(fig, frame, frames=len(leaders), interval=100, blit=True)
    anim.save(str(out / "quickstart.gif"), writer=animation.PillowWriter(fps=10))
    print(f"wrote {out / 'quickstart.gif'}")


if __name__ == "__main__":
    main()
