"""Throughput of the gymnasium environments (sim.envs) against raw world stepping.

Prints environment steps per second (each step holds an action for 0.25 s of simulated time,
60 physics steps at 240 Hz) without and with the 80x60 camera observation, and the cost of a
reset (resetSimulation and a full rebuild of the lab). Baseline, measured in the same process:
a bare ``sim.World`` with TOMMY stepped the same number of physics steps with the same commands,
so the ratio is the environment's own overhead (reward geometry, observations, checks).

Run: ``python benchmarks/bench_envs.py``
"""

from __future__ import annotations

import time

import gymnasium
import numpy as np

import sim.envs  # noqa: F401  (registers the ids)
from sim.robots import TOMMY
from sim.world import World
from visplan import load_scene

N = 200


def _actions(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    return (rng.uniform(-1, 1, size=(n, 2)) * [0.3, 1.0]).astype(np.float32)


def bench_env(camera: bool) -> float:
    env = gymnasium.make("visplan/LabViewpoint-v0", camera=camera, terminate_on_bump=False)
    acts = _actions(N)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    dt = time.perf_counter() - t0
    env.close()
    return N / dt


def bench_world() -> float:
    acts = _actions(N)
    with World(load_scene("cornell_lab")) as w:
        tommy = w.add_robot(TOMMY, (1.8, 4.2, 0.0))
        t0 = time.perf_counter()
        for a in acts:
            tommy.command(float(a[0]), float(a[1]))
            w.step(60)
        return N / (time.perf_counter() - t0)


def bench_reset(n: int = 50) -> float:
    env = gymnasium.make("visplan/LabViewpointRandom-v0")
    t0 = time.perf_counter()
    for i in range(n):
        env.reset(seed=i)
    dt = time.perf_counter() - t0
    env.close()
    return 1e3 * dt / n


def main() -> None:
    bench_world()  # warm up PyBullet and the allocator before the measured runs
    base = bench_world()
    plain = bench_env(camera=False)
    cam = bench_env(camera=True)
    reset_ms = bench_reset()
    print(f"baseline: bare World, 60 physics steps per action  {base:8.1f} actions/s")
    print(
        f"LabViewpoint-v0, no camera                         {plain:8.1f} steps/s"
        f"  ({plain / base:.2f} x baseline)"
    )
    print(
        f"LabViewpoint-v0, camera 80x60                      {cam:8.1f} steps/s"
        f"  ({cam / base:.2f} x baseline)"
    )
    print(f"reset (resetSimulation + rebuild, random start)    {reset_ms:8.2f} ms")


if __name__ == "__main__":
    main()
