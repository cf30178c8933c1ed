"""Throughput of the gymnasium environments (sim.envs) against bare world stepping.

Prints environment steps per second (each step holds an action for 0.25 s of simulated time,
60 physics steps at 240 Hz) without and with the 80x60 camera observation, and the cost of a
reset (resetSimulation and a full rebuild of the lab). Baseline, measured in the same process:
a bare ``sim.World`` with TOMMY given the same commands and stepped the same 60 physics steps
per action (the same trajectory, bit for bit), so the ratio is the environment's own overhead
(reward geometry, observations, checks, gymnasium's wrappers).

The two run side by side in alternating blocks of 25 actions, each timed by the CPU time of
this process (``time.process_time``): on a machine that other jobs share, wall time swings by
tens of per cent from one block to the next, CPU time much less. Three repetitions; the goal is
a ratio of at least 0.95 without the camera.

Run: ``python benchmarks/bench_envs.py`` (``--profile`` prints the environment's top
functions by own time instead).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import gymnasium
import numpy as np

import sim.envs  # noqa: F401  (registers the ids)
from sim.robots import TOMMY
from sim.world import World
from visplan import load_scene

N = 300
REPETITIONS = 3


def _actions(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    return (rng.uniform(-1, 1, size=(n, 2)) * [0.3, 1.0]).astype(np.float32)


def paired(camera: bool, n: int = N, block: int = 25) -> tuple[float, float]:
    """(bare World actions/s, ``LabViewpoint-v0`` steps/s), in CPU time, interleaved blocks."""
    acts = _actions(n)
    env = gymnasium.make("visplan/LabViewpoint-v0", camera=camera, terminate_on_bump=False)
    env.reset(seed=0)
    world = World(load_scene("cornell_lab"))
    tommy = world.add_robot(TOMMY, (1.8, 4.2, 0.0))
    t_world = t_env = 0.0
    try:
        for i in range(0, n, block):
            c0 = time.process_time()
            for a in acts[i : i + block]:
                tommy.command(float(a[0]), float(a[1]))
                world.step(60)
            c1 = time.process_time()
            for a in acts[i : i + block]:
                env.step(a)  # 300 steps < 400: no truncation, no reset inside
            c2 = time.process_time()
            t_world += c1 - c0
            t_env += c2 - c1
        assert env.unwrapped.world.robots["tommy"].true_pose() == tommy.true_pose()
    finally:
        env.close()
        world.close()
    return n / t_world, n / t_env


def bench_reset(n: int = 50) -> float:
    """Milliseconds a reset takes (random start)."""
    env = gymnasium.make("visplan/LabViewpointRandom-v0")
    t0 = time.perf_counter()
    for i in range(n):
        env.reset(seed=i)
    dt = time.perf_counter() - t0
    env.close()
    return 1e3 * dt / n


def profile() -> None:
    """The environment's own cost: the top functions by own time over N steps."""
    env = gymnasium.make("visplan/LabViewpoint-v0", terminate_on_bump=False)
    env.reset(seed=0)
    prof = cProfile.Profile()
    prof.enable()
    for a in _actions(N):
        env.step(a)
    prof.disable()
    env.close()
    pstats.Stats(prof).sort_stats("tottime").print_stats(12)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--profile", action="store_true", help="print a profile instead")
    if parser.parse_args().profile:
        profile()
        return
    paired(camera=False, n=50)  # warm up PyBullet and the allocator before the measured runs
    plain_ratios, cam_ratios = [], []
    for rep in range(1, REPETITIONS + 1):
        base, plain = paired(camera=False)
        base_c, cam = paired(camera=True)
        plain_ratios.append(plain / base)
        cam_ratios.append(cam / base_c)
        print(
            f"run {rep}: bare World {base:7.1f} actions/s | LabViewpoint-v0 {plain:7.1f} steps/s "
            f"({plain / base:.3f} x) | camera 80x60 {cam:6.1f} steps/s against {base_c:6.1f} "
            f"({cam / base_c:.3f} x)   [CPU time]"
        )
    print(
        f"no camera: {min(plain_ratios):.3f} to {max(plain_ratios):.3f} x bare World "
        f"(goal >= 0.95); camera 80x60: {min(cam_ratios):.3f} to {max(cam_ratios):.3f} x"
    )
    print(f"reset (resetSimulation + rebuild, random start): {bench_reset():.2f} ms wall")


if __name__ == "__main__":
    main()
