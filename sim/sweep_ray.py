"""The Ray backend of a sweep: warm actors across a cluster, results shipped home in chunks.

One actor (``num_cpus=1``) per worker slot, each a :class:`sim.sweep_work.WorkerState` that
lives for the whole sweep (the simulator imported, each scenario built and LILY's model
calibrated once per actor). The driver gives each idle actor one task at a time. A finished
run returns its report and the list of its files, and the files themselves when they add up to
at most ``chunk_bytes`` (a typical run's report, map and frames: one object, one round trip);
larger files come home through Ray's object store as a stream of chunks of at most
``chunk_bytes`` (a streaming generator). The driver writes them under the output folder itself:
the worker nodes need no shared file system, and no path of the driver's is ever sent to them.
Each scenario is sent to the object store once (``ray.put``) and every actor reads it from
there, so no scenario file has to exist on a node.

A task whose actor dies (its worker process or its whole node) is *lost*: the driver retries
it on another actor; a replacement actor is asked for, and takes tasks once Ray has placed it.
Ray's own retries are off (``max_restarts=0``, ``max_task_retries=0``) so that every retry is
the driver's, and recorded.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from sim.sweep_events import Done, Event, Failed, Lost
from sim.sweep_ray_options import headless_env, init_kwargs
from sim.sweep_work import Runner, ScenarioSource, Task, WorkerState
from visplan.errors import VisplanError

__all__ = ["CHUNK_BYTES", "RAY_MISSING", "RayBackend", "import_ray"]

#: The largest piece [bytes] of a run's files sent through the object store at once: a run's
#: files up to this size come with its report; bigger ones in pieces of this size. A run of the
#: shipped scenarios writes about 0.3-0.6 MB (report, map, frames): it fits, so no run needs a
#: second call to its actor; and the driver holds at most this much of one run in transit.
CHUNK_BYTES = 8 * 1024 * 1024

RAY_MISSING = "the ray backend needs Ray: pip install 'visplan[ray]'"


def import_ray() -> Any:
    """``ray``, or a :class:`VisplanError` that says how to install it."""
    try:
        import ray
    except ImportError:
        raise VisplanError(RAY_MISSING) from None
    return ray


class SweepActor:
    """The body of a Ray actor (wrapped with ``ray.remote`` by :class:`RayBackend`)."""

    def __init__(self, runner: Runner | None, pictures: bool, chunk_bytes: int) -> None:
        self.state = WorkerState(runner, pictures=pictures)
        self.chunk = chunk_bytes
        self.files: tuple[tuple[str, bytes], ...] = ()

    def ready(self) -> str:
        """Where this actor runs: its node's id and its temporary folder (``id:folder``); the
        call returns once the actor is placed and built."""
        import tempfile

        import ray

        return f"{ray.get_runtime_context().get_node_id()}:{tempfile.gettempdir()}"

    def run(
        self, task: Task, source: ScenarioSource
    ) -> tuple[dict[str, Any], list[str], tuple[tuple[str, bytes], ...] | None]:
        """Run ``task`` into a temporary folder on this node: its report, its file names, and
        its files when they add up to at most one chunk (else None: they are kept for
        :meth:`stream`)."""
        out = self.state.run(task, source, None)
        names = [name for name, _ in out.files]
        if sum(len(data) for _, data in out.files) <= self.chunk:
            return out.report, names, out.files
        self.files = out.files
        return out.report, names, None

    def stream(self) -> Iterator[tuple[str, int, bytes]]:
        """The last run's files as ``(name, offset, piece)`` chunks (each file at least one)."""
        files, self.files = self.files, ()
        for name, data in files:
            for off in range(0, max(len(data), 1), self.chunk):
                yield name, off, data[off : off + self.chunk]


class RayBackend:
    """Tasks on a Ray cluster; see the module docstring.

    Parameters
    ----------
    workers : int or None
        Actors to start; None: one per CPU of the cluster.
    address : str or None
        The cluster's address (``"127.0.0.1:6379"``, ``"ray://head:10001"``, ``"auto"``); None:
        a local Ray instance with ``workers`` CPUs, stopped again by :meth:`close`.
    runner, pictures
        As for :class:`sim.sweep_work.WorkerState`.
    chunk_bytes : int
        See :data:`CHUNK_BYTES`.

    Raises
    ------
    VisplanError
        Ray is missing, or the cluster cannot be reached.
    """

    name = "ray"

    def __init__(
        self,
        workers: int | None,
        address: str | None,
        runner: Runner | None = None,
        *,
        pictures: bool = True,
        chunk_bytes: int = CHUNK_BYTES,
    ) -> None:
        ray = import_ray()
        self.ray = ray
        self._started = False
        if not ray.is_initialized():
            try:
                if address is not None:
                    ray.init(address=address, log_to_driver=False)
                else:  # headless: see sim.sweep_ray_options
                    with headless_env():
                        ray.init(**init_kwargs(workers or 1))
            except Exception as exc:  # a wrong address, an unreachable head
                where = address or "a local instance"
                lines = str(exc).strip().splitlines()
                raise VisplanError(
                    f"ray: cannot connect to {where}: {lines[0] if lines else type(exc).__name__}"
                ) from None
            self._started = True
        n = workers if workers is not None else max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._actor_cls = ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(SweepActor)
        self._actor_args = (runner, pictures, chunk_bytes)
        self._sources: dict[str, Any] = {}
        self._starting: dict[Any, Any] = {}  # ready ref -> actor
        self._idle: list[Any] = []
        self._running: dict[Any, tuple[Any, Task]] = {}  # run ref -> (actor, task)
        self.nodes: dict[int, str] = {}  # id(actor) -> node id
        self.workers = n  #: the actors asked for (replacements of lost ones keep the number)
        for _ in range(n):
            self._start_actor()

    def _start_actor(self) -> None:
        actor = self._actor_cls.remote(*self._actor_args)
        self._starting[actor.ready.remote()] = actor

    def free(self) -> int:
        """Idle actors."""
        return len(self._idle)

    def busy(self) -> list[Task]:
        """The tasks in flight."""
        return [task for _, task in self._running.values()]

    def alive(self) -> bool:
        """Some actor runs, idles or is being placed on a node that is still alive."""
        if self._idle or self._running:
            return True
        if not self._starting:
            return False
        with contextlib.suppress(Exception):
            nodes = self.ray.nodes()
            return any(n.get("Alive") and n.get("Resources", {}).get("CPU") for n in nodes)
        return True

    def retire_idle(self) -> None:
        """Let the idle actors go (there is nothing left for them), freeing their CPUs; a run
        lost after this is still retried (a lost actor is replaced)."""
        for actor in self._idle:
            with contextlib.suppress(Exception):
                self.ray.kill(actor, no_restart=True)
            self.nodes.pop(id(actor), None)
        self._idle.clear()

    def submit(self, task: Task, source: ScenarioSource) -> None:
        """Give ``task`` to an idle actor (its scenario put in the object store once)."""
        ref = self._sources.get(source.sha256)
        if ref is None:
            ref = self._sources[source.sha256] = self.ray.put(source)
        actor = self._idle.pop()
        self._running[actor.run.remote(task, ref)] = (actor, task)

    def wait(self, timeout: float) -> list[Event]:
        """Events of the runs that ended within ``timeout`` [s]; places new actors."""
        refs = [*self._starting, *self._running]
        if not refs:
            return []
        # One call a wake-up: it blocks until a run ends (its result already pulled to this
        # node) or ``timeout`` passes; a second finished run is the next call's, at once.
        ready, _ = self.ray.wait(refs, num_returns=1, timeout=timeout)
        events: list[Event] = []
        for ref in ready:
            if ref in self._starting:
                actor = self._starting.pop(ref)
                try:
                    self.nodes[id(actor)] = self.ray.get(ref)
                except Exception:  # the actor died before it was placed: forget it
                    continue
                self._idle.append(actor)
                continue
            actor, task = self._running.pop(ref)
            events.append(self._collect(ref, actor, task))
        return events

    def _collect(self, ref: Any, actor: Any, task: Task) -> Event:
        errors = self.ray.exceptions
        node = self.nodes.get(id(actor), "?")
        try:
            report, names, inline = self.ray.get(ref)
            pieces: dict[str, list[bytes]] = {name: [] for name in names}
            if inline is not None:  # the usual case: the files came with the report
                for name, data in inline:
                    pieces[name].append(data)
            else:
                for chunk_ref in actor.stream.options(num_returns="streaming").remote():
                    name, _off, piece = self.ray.get(chunk_ref)
                    pieces[name].append(piece)
        except errors.RayTaskError as exc:  # the run raised inside a healthy actor
            cause = getattr(exc, "cause", None) or exc
            lines = str(cause).strip().splitlines()
            self._idle.append(actor)
            return Failed(task, f"{type(cause).__name__}: {lines[0] if lines else ''}")
        except Exception as exc:  # the actor, its node or the objects are gone
            self._drop(actor)
            return Lost(task, f"ray worker lost on node {node[:12]} ({type(exc).__name__})")
        self._idle.append(actor)
        files = tuple((name, b"".join(pieces[name])) for name in names)
        return Done(task, report, files, node)

    def _drop(self, actor: Any) -> None:
        with contextlib.suppress(Exception):
            self.ray.kill(actor, no_restart=True)
        self.nodes.pop(id(actor), None)
        self._start_actor()  # a replacement, used once Ray has placed it somewhere alive

    def close(self, *, kill: bool) -> None:
        """Kill every actor; disconnect (and stop the local instance if it was started here)."""
        actors = [*self._idle, *self._starting.values(), *(a for a, _ in self._running.values())]
        for actor in actors:
            with contextlib.suppress(Exception):
                self.ray.kill(actor, no_restart=True)
        self._idle.clear()
        self._starting.clear()
        self._running.clear()
        if self._started:
            with contextlib.suppress(Exception):
                self.ray.shutdown()
