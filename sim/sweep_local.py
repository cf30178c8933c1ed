"""The local backend of a sweep: warm worker processes on this machine.

Each worker is a ``spawn``-ed process (no PyBullet client or OpenGL state inherited from the
driver) that lives for the whole sweep and runs one task at a time
(:class:`sim.sweep_work.WorkerState`: the simulator imported, each scenario built and LILY's
model calibrated once per worker). The driver talks to each worker over its own pipe, so it
always knows which run a worker holds: when a worker process dies (a segfault in a native
library, ``os._exit``, the kernel's OOM killer), exactly that run is lost, and a fresh worker
takes the slot. Workers ignore SIGINT (a terminal's Ctrl-C reaches the whole process group):
the driver decides when to stop, and kills them by their process ids.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from sim.sweep_events import Done, Event, Failed, Lost
from sim.sweep_work import Runner, ScenarioSource, Task, WorkerState

__all__ = ["LocalBackend"]


def _exit() -> None:
    """End the worker at once: everything it wrote is closed and renamed and every answer
    sent, so the interpreter's teardown (0.1-0.3 s of finalizing the simulator's modules, what
    a forked worker skips too) would only delay the end of the sweep."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _worker_main(conn: Connection, runner: Runner | None, pictures: bool, staging: str) -> None:
    """A worker's loop: receive ``(task, source)``, send back the run's output, until ``None``
    or the driver's end of the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    state = WorkerState(runner, pictures=pictures)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            _exit()
        task, source = msg
        try:
            out = state.run(task, source, staging)
        except Exception as exc:  # run_scenario reports its own faults; this is the rest
            lines = str(exc).strip().splitlines()
            conn.send(("failed", task.index, f"{type(exc).__name__}: {lines[0] if lines else ''}"))
        else:
            conn.send(("done", task.index, out))


class _Slot:
    def __init__(self, ctx: Any, runner: Runner | None, pictures: bool, staging: str) -> None:
        here, there = ctx.Pipe()
        self.conn: Connection = here
        self.proc = ctx.Process(
            target=_worker_main, args=(there, runner, pictures, staging), daemon=True
        )
        self.proc.start()
        there.close()
        self.task: Task | None = None


class LocalBackend:
    """``workers`` warm processes; see the module docstring.

    Parameters
    ----------
    workers : int
        Number of worker processes (>= 1).
    staging : Path
        Where workers make their temporary run folders (under the output folder).
    runner : callable, optional
        Stand-in for :func:`sim.runner.run_scenario` (tests); must be importable by name.
    pictures : bool
        Ship pictures back too.
    """

    name = "local"

    def __init__(
        self, workers: int, staging: Path, runner: Runner | None = None, *, pictures: bool = True
    ) -> None:
        self._ctx = multiprocessing.get_context("spawn")
        self._args = (runner, pictures, str(staging))
        self._slots = [_Slot(self._ctx, *self._args) for _ in range(workers)]
        self._retired: list[_Slot] = []

    @property
    def workers(self) -> int:
        """How many worker processes the sweep has (not counting retired ones)."""
        return len(self._slots)

    def free(self) -> int:
        """How many tasks can be submitted now."""
        return sum(s.task is None for s in self._slots)

    def busy(self) -> list[Task]:
        """The tasks in flight."""
        return [s.task for s in self._slots if s.task is not None]

    def alive(self) -> bool:
        """A dead worker is replaced at once, so there is always somewhere to run."""
        return True

    def retire_idle(self) -> None:
        """Let the idle workers go (there is nothing left for them): they exit while the others
        finish their last runs, so the sweep's end does not wait for them. A run lost after this
        is still retried: a dead worker's slot gets a fresh worker."""
        for slot in [s for s in self._slots if s.task is None]:
            with contextlib.suppress(BrokenPipeError, OSError):
                slot.conn.send(None)
            self._slots.remove(slot)
            self._retired.append(slot)

    def submit(self, task: Task, source: ScenarioSource) -> None:
        """Give ``task`` to an idle worker."""
        slot = next(s for s in self._slots if s.task is None)
        slot.task = task
        # A worker that died already: its sentinel reports the loss at the next wait.
        with contextlib.suppress(BrokenPipeError, OSError):
            slot.conn.send((task, source))

    def wait(self, timeout: float) -> list[Event]:
        """Events of the runs that ended within ``timeout`` [s] (or fewer, sooner)."""
        busy = [s for s in self._slots if s.task is not None]
        if not busy:
            return []
        handles: list[Any] = [s.conn for s in busy] + [s.proc.sentinel for s in busy]
        ready = set(wait(handles, timeout))
        events: list[Event] = []
        for i, slot in enumerate(self._slots):
            task = slot.task
            if task is None or (slot.conn not in ready and slot.proc.sentinel not in ready):
                continue
            msg = None
            with contextlib.suppress(EOFError, OSError):
                if slot.conn.poll():
                    msg = slot.conn.recv()
            if msg is None:  # the process died without an answer
                slot.proc.join(1.0)
                code = slot.proc.exitcode
                events.append(Lost(task, f"worker process died (exit code {code})"))
                slot.conn.close()
                self._slots[i] = _Slot(self._ctx, *self._args)
                continue
            slot.task = None
            kind, index, payload = msg
            assert index == task.index
            if kind == "done":
                events.append(Done(task, payload.report, payload.files, "local"))
            else:
                events.append(Failed(task, payload))
        return events

    def close(self, *, kill: bool) -> None:
        """End every worker: ask them to stop (``kill=False``) or kill them at once."""
        for slot in self._retired:  # already asked to stop
            if kill:
                with contextlib.suppress(OSError, ValueError):
                    slot.proc.kill()
        for slot in self._slots:
            if kill:
                with contextlib.suppress(OSError, ValueError):
                    slot.proc.kill()
            else:
                with contextlib.suppress(OSError, ValueError):
                    slot.conn.send(None)
        for slot in [*self._retired, *self._slots]:
            slot.proc.join(5.0)
            if slot.proc.is_alive():
                slot.proc.kill()
                slot.proc.join(5.0)
            slot.conn.close()
