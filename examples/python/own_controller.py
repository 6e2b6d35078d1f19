"""Your own follower controller inside the scheme: a hand-written Lloyd step in NumPy.

    python examples/python/own_controller.py [--until-s 10]

Runs the paper scenario twice: once with the built-in coverage law (`followers.law`), once
with the law replaced, before every step, through `Simulation.set_follower_velocities`: each
follower moves towards the centroid of its Voronoi cell in the leaders' domain, estimated from
random points of the ladder's quadrilaterals, plus the mean leader velocity as feed-forward.
The speed limit and the obstacle safety filter still apply to our commands. Prints the
coverage error E_c (metrics.csv's `coverage_error`) of both every two seconds.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, List, Optional

import numpy as np

import swarm_herding as sh

REPO = Path(__file__).resolve().parents[2]


def domain_samples(leaders: Any, meshes: Any, count: int, rng: np.random.Generator) -> Any:
    """`count` points uniformly distributed over the union of the (convex) quadrilaterals."""
    quads = leaders[meshes]  # (H, 4, 2), counter-clockwise
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])  # (2H, 3, 2)
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    which = rng.choice(len(tris), size=count, p=area / area.sum())
    a, b = rng.random(count), rng.random(count)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    return tris[which, 0] + a[:, None] * e1[which] + b[:, None] * e2[which]


def lloyd_velocities(sim: sh.Simulation, gain: float, rng: np.random.Generator) -> Any:
    """k (C_i − p_i) + mean leader velocity, C_i the centroid of follower i's Voronoi cell."""
    p = sim.followers
    q = domain_samples(sim.leaders, sim.meshes, 4000, rng)
    nearest = np.argmin(((q[:, None, :] - p[None, :, :]) ** 2).sum(axis=2), axis=1)
    counts = np.bincount(nearest, minlength=len(p))
    sums = np.zeros_like(p)
    np.add.at(sums, nearest, q)
    centroids = np.where(counts[:, None] > 0, sums / np.maximum(counts, 1)[:, None], p)
    return gain * (centroids - p) + sim.leader_velocities.mean(axis=0)


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(REPO / "scenarios" / "paper.toml"))
    parser.add_argument("--until-s", type=float, default=None, help="stop at this time (default: the end)")
    parser.add_argument("--gain", type=float, default=2.0, help="k, 1/s")
    args = parser.parse_args(argv)

    scenario = sh.Scenario.from_file(args.scenario)
    builtin, ours = sh.Simulation(scenario), sh.Simulation(scenario)
    rng = np.random.default_rng(1)
    update = round(0.05 / ours.dt_s)  # recompute our command every 0.05 s, hold it in between
    until = args.until_s if args.until_s is not None else ours.t_max_s
    print(f"{'t [s]':>6} {'E_c built-in':>14} {'E_c ours':>10}")
    command = lloyd_velocities(ours, args.gain, rng)
    report = round(2.0 / ours.dt_s)
    while ours.status is None and ours.t < until - 1e-9:
        if ours.steps % update == 0:
            command = lloyd_velocities(ours, args.gain, rng)
        ours.set_follower_velocities(command)  # before every step: the law would take over again
        ours.step()
        if ours.steps % report == 0 or ours.status is not None:
            if builtin.status is None:
                builtin.run(until_s=ours.t)
            print(f"{ours.t:6.2f} {builtin.metrics['coverage_error']:14.4f} {ours.metrics['coverage_error']:10.4f}")
    print(f"built-in law: {builtin.status or 'running'}; ours: {ours.status or 'running'} at t = {ours.t:.2f} s")


if __name__ == "__main__":
    main()
