"""A real multi-node Ray cluster on this machine, for sweep tests and the sweep benchmark.

Each node is its own ``ray start --block`` process (the head first, then workers joining it),
started in a new session so that the node and every process it starts form one process group,
with its own working folder, its own ``--temp-dir`` and ``TMPDIR`` (so a run's temporary files on
one node are never seen by another), and private ports on the loopback address only. Nodes are
stopped (or killed, to test a lost node) by the process groups of the pids started here, never by
a name.
"""

from __future__ import annotations

import contextlib
import os
import random
import secrets
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from sim.sweep_ray_options import HEADLESS_ENV, start_flags

__all__ = ["LocalRayCluster"]

#: The head's address: on loopback, but not 127.0.0.1, which Ray replaces by the machine's
#: outward address (its ``resolve_ip_for_localhost``). Workers get 127.0.0.3, .4, ...
_HOST = "127.0.0.2"


def _node_ip(i: int) -> str:
    """Node ``i``'s loopback address."""
    return f"127.0.0.{i + 2}"


#: Ports each node needs besides the worker port range.
_NODE_PORTS = (
    "--node-manager-port",
    "--object-manager-port",
    "--metrics-export-port",
    "--dashboard-agent-listen-port",
    "--dashboard-agent-grpc-port",
    "--runtime-env-agent-port",
)
_WORKER_PORTS = 24


def _free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((_HOST, port))
        except OSError:
            return False
    return True


def _free_block(n: int, taken: set[int]) -> int:
    """The first port of ``n`` consecutive free loopback ports, none in ``taken``."""
    rng = random.Random(os.getpid() ^ time.monotonic_ns())
    for _ in range(500):
        base = rng.randrange(20000, 60000 - n)
        block = range(base, base + n)
        if not taken.intersection(block) and all(_free(p) for p in block):
            taken.update(block)
            return base
    raise RuntimeError("no block of free loopback ports found")


class LocalRayCluster:
    """``nodes`` Ray nodes of ``cpus`` CPUs each, under ``root`` (one folder per node).

    Attributes
    ----------
    address : str
        ``127.0.0.1:<port>`` of the head's GCS (what ``--ray-address`` takes).
    node_dirs : list of Path
        Each node's folder: ``work`` (its working directory), ``tmp`` (its TMPDIR) and ``ray``
        (its ``--temp-dir``).
    """

    def __init__(self, root: Path, nodes: int = 2, cpus: int = 1) -> None:
        self.root = Path(root)
        self.cpus = cpus
        self.count = nodes
        self.procs: list[subprocess.Popen[bytes] | None] = []
        self.node_dirs: list[Path] = []
        self._taken: set[int] = set()
        self.port = _free_block(1, self._taken)
        self.address = f"{_HOST}:{self.port}"
        self.ray = str(Path(sys.executable).with_name("ray"))
        self.token = secrets.token_hex(32)  # this cluster's own: nothing else may join it

    def env(self, node_dir: Path | None = None) -> dict[str, str]:
        """The environment of a node's processes, or (``node_dir`` None) of a driver."""
        env = dict(os.environ)
        env.update(HEADLESS_ENV)  # what a headless sweep does not need, off (as a user's)
        env.update(
            {
                "RAY_AUTH_MODE": "token",
                "RAY_AUTH_TOKEN": self.token,
                # a killed node is noticed in about a second, not half a minute
                "RAY_health_check_period_ms": "500",
                "RAY_health_check_timeout_ms": "500",
                "RAY_health_check_failure_threshold": "2",
            }
        )
        if node_dir is not None:
            env["TMPDIR"] = str(node_dir / "tmp")
        env.pop("RAY_ADDRESS", None)
        return env

    def node_args(self, i: int, node_dir: Path) -> list[str]:
        """The ``ray start`` command line of node ``i`` (0: the head)."""
        args = [self.ray, "start", "--block", f"--node-ip-address={_node_ip(i)}"]
        args += [f"--num-cpus={self.cpus}", f"--temp-dir={node_dir / 'ray'}"]
        args += start_flags(head=i == 0)  # headless: no dashboard, log monitor, usage stats
        if i == 0:
            args += ["--head", f"--port={self.port}"]
            args += [f"--dashboard-host={_HOST}", f"--dashboard-port={_free_block(1, self._taken)}"]
        else:
            args += [f"--address={self.address}"]
        for flag in _NODE_PORTS:
            args.append(f"{flag}={_free_block(1, self._taken)}")
        low = _free_block(_WORKER_PORTS, self._taken)
        args += [f"--min-worker-port={low}", f"--max-worker-port={low + _WORKER_PORTS - 1}"]
        return args

    def _start_node(self, i: int) -> None:
        node_dir = self.root / f"node-{i}"
        for sub in ("work", "tmp", "ray"):
            (node_dir / sub).mkdir(parents=True, exist_ok=True)
        args = self.node_args(i, node_dir)
        env = self.env(node_dir)
        log = (node_dir / "ray-start.log").open("wb")
        proc = subprocess.Popen(
            args,
            cwd=node_dir / "work",
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        log.close()
        self.procs.append(proc)
        self.node_dirs.append(node_dir)

    def start(self, timeout: float = 300.0) -> LocalRayCluster:
        """Start the head, wait for it, start the workers, wait until every node is alive."""
        self._start_node(0)
        self._wait(1, timeout)
        for i in range(1, self.count):
            self._start_node(i)
        self._wait(self.count, timeout)
        return self

    def alive_nodes(self) -> int:
        """Nodes the head counts as alive (asked from a separate driver process)."""
        code = (
            "import ray, sys\n"
            f"ray.init(address={self.address!r}, log_to_driver=False)\n"
            "print(sum(1 for n in ray.nodes() if n['Alive']))\n"
        )
        try:
            out = subprocess.run(
                [sys.executable, "-c", code],
                env=self.env(),
                capture_output=True,
                timeout=90,
                check=False,
            )
        except subprocess.TimeoutExpired:  # the head is still starting: ask again
            return 0
        try:
            return int(out.stdout.decode().strip().splitlines()[-1])
        except (ValueError, IndexError):
            return 0

    def _gcs_up(self) -> bool:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.settimeout(1.0)
            return s.connect_ex((_HOST, self.port)) == 0

    def _wait(self, n: int, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for i, p in enumerate(self.procs):
                if p is not None and p.poll() is not None:
                    log = (self.node_dirs[i] / "ray-start.log").read_text(errors="replace")
                    raise RuntimeError(f"ray node {i} exited ({p.returncode}):\n{log[-3000:]}")
            # ray.init against a head whose GCS is not listening yet retries for minutes
            if self._gcs_up() and self.alive_nodes() >= n:
                return
            time.sleep(0.5)
        raise RuntimeError(f"the local Ray cluster did not reach {n} nodes in {timeout} s")

    def session(self, i: int) -> list[int]:
        """The pids of node ``i``'s session (``ray start`` and all it started: Ray's worker
        processes make process groups of their own, but stay in the session)."""
        proc = self.procs[i]
        if proc is None:
            return []
        pids = []
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rfind(")") + 2 :].split()
            if len(fields) > 3 and int(fields[3]) == proc.pid:  # field 6 of stat: the session
                pids.append(int(entry.name))
        return pids

    def _kill_session(self, i: int, sig: int) -> None:
        for pid in self.session(i):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, sig)

    def kill_node(self, i: int) -> None:
        """SIGKILL every process of node ``i``'s session (a node lost: no goodbye)."""
        proc = self.procs[i]
        if proc is None:
            return
        self._kill_session(i, signal.SIGKILL)
        proc.wait(30)
        self.procs[i] = None

    def stop(self) -> None:
        """Stop every node: SIGTERM to the sessions started here, then SIGKILL what is left."""
        for i in reversed(range(len(self.procs))):
            self._kill_session(i, signal.SIGTERM)
        for i, proc in enumerate(self.procs):
            if proc is None:
                continue
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(5)
            for _ in range(50):
                self._kill_session(i, signal.SIGKILL)
                if proc.poll() is not None and not self.session(i):
                    break
                time.sleep(0.1)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(10)
            self.procs[i] = None
