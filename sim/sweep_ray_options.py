"""Ray settings for a headless sweep: what a sweep does not need, turned off.

A sweep uses Ray for actors, tasks and the object store only. Everything Ray runs besides them
costs CPU that the actors would otherwise get (on two cores with two actors, every cycle counts):
the dashboard and its metrics export, the per-node log monitor (which streams worker output to
a driver that does not print it: ``log_to_driver=False``), usage statistics, the per-call event
statistics of Ray's event loops, and the task events every worker reports to the GCS for the
state API (``ray list tasks``). The settings here are all documented options of ``ray start``
and Ray's system configuration (``RAY_<name>`` environment variables); none changes what a run
computes.

The same settings are used in three places:

- :class:`sim.sweep_ray.RayBackend`, when it starts a local Ray instance itself (``visplan
  sweep --backend ray`` without ``--ray-address``): :func:`init_kwargs` and :data:`HEADLESS_ENV`;
- ``tests/ray_cluster.py`` (the tests' and the benchmark's two-node cluster):
  :func:`start_flags` and :data:`HEADLESS_ENV`;
- a user's own cluster: start every node with these flags and this environment (see
  :func:`start_command`), e.g.::

      RAY_enable_metrics_collection=0 RAY_event_stats=0 RAY_enable_task_events=0 \\
      RAY_USAGE_STATS_ENABLED=0 ray start --head --include-dashboard=false \\
          --include-log-monitor=false --disable-usage-stats --num-cpus=N
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

__all__ = ["HEADLESS_ENV", "headless_env", "init_kwargs", "start_command", "start_flags"]

#: Ray's system configuration for a sweep (each read by every Ray process from its environment).
HEADLESS_ENV: dict[str, str] = {
    # no usage statistics (nothing leaves the machine; the reporter thread is not started)
    "RAY_USAGE_STATS_ENABLED": "0",
    # no metrics recorded and exported by the raylets, the GCS and the workers
    "RAY_enable_metrics_collection": "0",
    # no timing statistics kept for every handler call of Ray's event loops
    "RAY_event_stats": "0",
    # no task state events sent to the GCS each second (they feed the dashboard's state API)
    "RAY_enable_task_events": "0",
}


def start_flags(*, head: bool) -> list[str]:
    """``ray start`` flags of a headless node (the dashboard is the head's only).

    Parameters
    ----------
    head : bool
        The flags for the head node (``--head``; the dashboard lives there) or a worker node.
    """
    flags = ["--disable-usage-stats", "--include-log-monitor=false"]
    if head:
        flags.append("--include-dashboard=false")
    return flags


def init_kwargs(cpus: int) -> dict[str, object]:
    """Keyword arguments of ``ray.init`` for a local headless instance of ``cpus`` CPUs.

    ``ray.init`` has no option for the log monitor (only ``ray start`` has): a local instance
    keeps it, idle, since no worker output is sent to the driver."""
    return {
        "num_cpus": cpus,
        "include_dashboard": False,
        "log_to_driver": False,
    }


def start_command(*, head: bool, cpus: int) -> str:
    """The shell command that starts one headless node of ``cpus`` CPUs (for the README)."""
    env = " ".join(f"{k}={v}" for k, v in HEADLESS_ENV.items())
    where = "--head" if head else "--address=HEAD:PORT"
    return f"{env} ray start {where} {' '.join(start_flags(head=head))} --num-cpus={cpus}"


@contextlib.contextmanager
def headless_env() -> Iterator[None]:
    """:data:`HEADLESS_ENV` in ``os.environ`` while Ray starts its processes (they inherit it);
    every variable the caller had set is left as it was, the rest removed again."""
    added = {k: v for k, v in HEADLESS_ENV.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)
