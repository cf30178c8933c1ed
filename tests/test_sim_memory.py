"""Process memory stays flat over many lab worlds built and closed (sim.world, sim.bullet).

Oracle: the resident set size from /proc/self/statm. A leaked PyBullet client with the lab in
it holds tens of MB (measured), so leaking even one in twenty cycles would show.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import math
import os

import pytest

from sim.robots import LILY, TOMMY
from sim.world import World
from visplan import load_scene

LAB = load_scene("cornell_lab")


def _rss_mb() -> float:
    """Resident memory [MB], after handing free heap pages back to the system (so that the
    figure tracks live memory, not the allocator's caching)."""
    gc.collect()
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def _cycle() -> None:
    with World(LAB) as w:
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        w.add_robot(LILY, (12.0, 6.0, math.pi))
        tommy.command(0.2, 0.1)
        w.step(8)
        tommy.camera.capture()


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs /proc")
@pytest.mark.slow
def test_200_build_and_close_cycles_leave_memory_flat():
    for _ in range(20):  # warm up allocator pools and caches
        _cycle()
    gc.collect()
    before = _rss_mb()
    for _ in range(180):
        _cycle()
    gc.collect()
    growth = _rss_mb() - before
    assert growth < 10.0, f"RSS grew by {growth:.1f} MB over 180 cycles"


def test_a_world_that_is_not_closed_is_released_when_dropped():
    w = World(LAB)
    client = w.bullet.client
    bullet = w.bullet
    del w
    gc.collect()
    assert not bullet.connected and client >= 0
