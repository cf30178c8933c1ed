"""Train PPO (or SAC) on the viewpoint environments and measure it against the planner's expert.

A *run* trains one model on one scene and evaluates it on every registered id of that scene
(:data:`RUNS`): ``lab`` trains on the lab with random starts and is evaluated on
``LabViewpoint-v0`` and ``LabViewpointRandom-v0``; ``office`` on ``OfficeViewpoint-v0``;
``lab-cnn`` is ``lab`` with TOMMY's 80x60 camera image beside the vector and a CNN policy.

Training: Stable-Baselines3 on :func:`sim.envs.wrappers.learning_env` (actions in [-1, 1],
observations as a vector in [-1, 1]), ``--n-envs`` environments in one vector environment
(``DummyVecEnv`` in this process, or ``--vec subproc``), seeded with ``--seed``. What makes
the tasks learnable, each kept honest:

- random starts with a curriculum on their distance from the viewpoint region: within 1 m at
  first, the band widening to 8 m over the first 60 % of the steps, then anywhere (the
  environment's ``start_distance``; a fixed-start id is one of these starts);
- the progress reward measured along the shortest collision-free path (``shaping="path"``), a
  potential-based term like the registered straight-line one, so what is optimal is unchanged;
- actions normalised to [-1, 1].

Every evaluation, during training (the learning curve, every ``--eval-every`` steps on
``--curve-episodes`` seeded episodes) and at the end (100 seeded episodes per id, the same
episodes as the expert's), runs the task *as registered*: its own starts, its own reward
(:func:`sim.envs.evaluation.evaluate`: success rate, mean return, mean episode length, bumps).
Everything goes under ``--out``: ``<run>/model.zip`` and ``<run>/results.json``; ``--plot``
draws every ``results.json`` found there into one picture and prints the README table.

The budget is a number of environment steps (``--timesteps``), so a run is reproducible; the
CPU time it took is recorded beside it (this process and its children).

Every run at the default budgets (two runs at a time, ``nice``, one torch thread each)::

    nice -n 10 python benchmarks/train_viewpoint.py --run all --jobs 2 --out runs/rl \\
        --plot docs/img/learning_curve.png

The README's table (the two vector-policy runs side by side at 300,000 steps each)::

    nice -n 10 python benchmarks/train_viewpoint.py --run mlp --jobs 2 --timesteps 300000 \
        --out runs/rl --plot docs/img/learning_curve.png

``--algo bc`` clones the expert instead (no reward used): ``--demos`` expert episodes of the
run's train id (:func:`sim.envs.demonstrations.collect`, seeds from :data:`DEMO_SEED`), an MLP
of the PPO policy's shape fitted by mean-squared error on the normalised actions for
``--epochs`` epochs; ``--dagger R`` then runs R rounds of DAgger (the network drives
``--dagger-episodes`` episodes, the expert labels each state by a fresh plan, the network is
refitted on everything). Written to ``<run>-bc/`` or ``<run>-dagger/``, read by ``--plot``::

    nice -n 10 python benchmarks/train_viewpoint.py --run lab --algo bc --dagger 4 --out runs/rl

Needs the ``rl`` extra: ``pip install -e '.[rl]'`` (torch and stable-baselines3).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import sim.envs
from sim.envs.demonstrations import Demonstrations, collect, rollout
from sim.envs.evaluation import Evaluation, evaluate
from sim.envs.expert import ViewpointExpert
from sim.envs.viewpoint import env_config
from sim.envs.wrappers import FEATURES, LearnedPolicy, learning_env
from visplan import atomic

try:
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
except ImportError as exc:  # the optional extra is missing
    raise SystemExit(
        f"train_viewpoint.py needs the rl extra ({exc.name} is missing): "
        "pip install -e '.[rl]'  (on a machine without a GPU: pip install torch==2.13.0 first)"
    ) from None


@dataclass(frozen=True)
class Run:
    """One model: trained on ``train_id`` with ``train_kwargs``, evaluated on ``eval_ids``."""

    train_id: str
    eval_ids: tuple[str, ...]
    train_kwargs: dict[str, Any] = field(default_factory=dict)
    camera: bool = False
    net_arch: tuple[int, ...] | None = None  # hidden layers (None: Stable-Baselines3's)
    label: str = ""  # what sets it apart, for the table


RUNS: dict[str, Run] = {
    "lab": Run(
        "visplan/LabViewpointRandom-v0",
        ("visplan/LabViewpoint-v0", "visplan/LabViewpointRandom-v0"),
    ),
    "office": Run("visplan/OfficeViewpoint-v0", ("visplan/OfficeViewpoint-v0",), {"start": None}),
    "lab-cnn": Run(
        "visplan/LabViewpointRandom-v0",
        ("visplan/LabViewpoint-v0", "visplan/LabViewpointRandom-v0"),
        camera=True,
    ),
    # The lab again with a wider margin in the shaping potential (the path keeps 0.1 m from
    # the furniture, so it leads the long way round rather than through the 0.6 m gap west of
    # the coffee table) and a larger network. Not in "all": the README's one-CPU-hour run.
    "lab-clear": Run(
        "visplan/LabViewpointRandom-v0",
        ("visplan/LabViewpoint-v0", "visplan/LabViewpointRandom-v0"),
        {"shaping_clearance": 0.1},
        net_arch=(256, 256),
        label="path 0.1 m clear, 256x256",
    ),
    # Not in "all": the task exactly as registered (its fixed start; add --shaping distance
    # --no-curriculum for its reward too), to show what the measures above are for.
    "lab-fixed": Run("visplan/LabViewpoint-v0", ("visplan/LabViewpoint-v0",)),
}

#: What ``--run all`` trains: the README table.
ALL = ("lab", "office", "lab-cnn")

#: Names of several runs for ``--run``: ``mlp`` is the README table's two vector-policy runs.
SETS: dict[str, tuple[str, ...]] = {"all": ALL, "mlp": ("lab", "office")}


#: Set by SIGINT or SIGTERM: training stops at the next step, then saves and evaluates.
_STOP: dict[str, float] = {"signal": 0, "at": 0.0}


def _request_stop(signum: int, frame: Any) -> None:
    # A second signal, later than a moment after the first (a terminal's Ctrl-C reaches the
    # parent of --jobs 2, which forwards it, and the children): stop at once.
    if _STOP["signal"] and time.monotonic() - _STOP["at"] > 2.0:
        raise KeyboardInterrupt
    if not _STOP["signal"]:
        _STOP["signal"], _STOP["at"] = signum, time.monotonic()
        print(f"signal {signum}: stopping training; the model is saved and evaluated", flush=True)


def cpu_seconds() -> float:
    """CPU time of this process and its finished children [s] (user + system)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def deterministic(env_id: str, **kwargs: Any) -> bool:
    """Whether every episode of an id is the same (a fixed start and no odometry noise)."""
    config = env_config(env_id, **kwargs)
    return config["start"] is not None and config["odometry_slip"] == 0.0


class StartDistanceCurriculum(BaseCallback):  # type: ignore[misc]
    """Random starts within ``d`` metres of the region, ``d`` growing linearly from ``d0`` to
    ``d1`` over the first ``fraction`` of training, then anywhere."""

    def __init__(self, total: int, d0: float, d1: float, fraction: float = 0.6) -> None:
        super().__init__()
        self.total, self.d0, self.d1, self.fraction = total, d0, d1, fraction
        self.band: float | None = -1.0

    def _on_step(self) -> bool:
        progress = self.num_timesteps / max(1, self.total * self.fraction)
        # In 0.1 m steps, so that the environments are told only when the band changes.
        band = None if progress >= 1.0 else round(self.d0 + (self.d1 - self.d0) * progress, 1)
        if band != self.band:
            self.training_env.env_method(
                "set_start_distance", None if band is None else (0.0, band)
            )
            self.band = band
        return True


class Curve(BaseCallback):  # type: ignore[misc]
    """Evaluate the deterministic policy on every id every ``every`` steps; keep the points."""

    def __init__(self, run: Run, every: int, episodes: int) -> None:
        super().__init__()
        self.run, self.every, self.episodes = run, every, episodes
        self.points: dict[str, list[dict[str, Any]]] = {i: [] for i in run.eval_ids}
        self.training: list[dict[str, Any]] = []
        self._next = 0
        self._cpu0 = cpu_seconds()

    def measure(self) -> None:
        kwargs = {"camera": True} if self.run.camera else {}
        line = [f"  {self.num_timesteps:>8d} steps"]
        for env_id in self.run.eval_ids:
            n = 1 if deterministic(env_id) else self.episodes
            ev = evaluate(
                LearnedPolicy(self.model, env_id, **kwargs),
                env_id,
                episodes=n,
                seed=1_000_000,  # curve episodes: other seeds than the final evaluation's
                **kwargs,
            )
            d = ev.to_dict()
            self.points[env_id].append(
                {
                    "timesteps": int(self.num_timesteps),
                    "cpu_s": cpu_seconds() - self._cpu0,
                    **{k: v for k, v in d.items() if k not in ("env_id", "seed")},
                }
            )
            line.append(
                f"{env_id.split('/')[-1]}: success {d['success_rate']:.2f} "
                f"length {d['mean_length']:5.1f} return {d['mean_return']:6.2f}"
            )
        # The training episodes (their curriculum's starts, the shaped reward), the last 100.
        recent = list(self.model.ep_info_buffer or [])
        if recent:
            train = float(np.mean([e.get("success", 0.0) for e in recent]))
            self.training.append({"timesteps": int(self.num_timesteps), "success_rate": train})
            line.append(f"training episodes: success {train:.2f}")
        line.append(f"cpu {(cpu_seconds() - self._cpu0) / 60:5.1f} min")
        print(" | ".join(line), flush=True)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self.measure()
            self._next += self.every
        return not _STOP["signal"]


def _make(env_id: str, kwargs: dict[str, Any]) -> Any:
    def thunk() -> Any:
        return Monitor(learning_env(env_id, **kwargs), info_keywords=("success",))

    return thunk


def _model(args: argparse.Namespace, policy: str, venv: Any, run: Run) -> Any:
    common: dict[str, Any] = {
        "gamma": args.gamma,
        "learning_rate": args.learning_rate,
        "seed": args.seed,
    }
    if run.net_arch is not None:
        common["policy_kwargs"] = {"net_arch": list(run.net_arch)}
    if args.algo == "ppo":
        return PPO(
            policy,
            venv,
            n_steps=args.n_steps,
            batch_size=args.batch_size,
            ent_coef=args.ent_coef,
            device="cpu",
            **common,
        )
    return SAC(
        policy,
        venv,
        buffer_size=min(args.timesteps, 300_000),
        learning_starts=5_000,
        train_freq=1,  # every vector step (n_envs transitions) ...
        gradient_steps=max(1, args.n_envs // 2),  # ... half as many gradient steps
        device="cpu",
        **common,
    )


def train(args: argparse.Namespace, name: str) -> dict[str, Any]:
    """Train, save and evaluate one run; returns (and writes) its results."""
    torch.set_num_threads(1)
    if args.algo == "bc":
        return train_bc(args, name)
    run = RUNS[name]
    timesteps = args.cnn_timesteps if run.camera else args.timesteps
    eval_kwargs = {"camera": True} if run.camera else {}
    out = atomic.inside(args.out, f"{name}-{args.algo}")
    out.mkdir(parents=True, exist_ok=True)
    print(
        f"{name}: {args.algo} {timesteps} steps, {args.n_envs} envs, seed {args.seed}", flush=True
    )

    train_kwargs = {**run.train_kwargs, **eval_kwargs, "shaping": args.shaping}
    fns = [_make(run.train_id, train_kwargs) for _ in range(args.n_envs)]
    venv = SubprocVecEnv(fns) if args.vec == "subproc" else DummyVecEnv(fns)
    venv.seed(args.seed)
    policy = "MultiInputPolicy" if run.camera else "MlpPolicy"
    model = _model(argparse.Namespace(**{**vars(args), "timesteps": timesteps}), policy, venv, run)
    curve = Curve(run, args.eval_every, args.curve_episodes)
    callbacks: list[Any] = [curve]
    # The curriculum moves random starts only: a fixed start stays where it is.
    curriculum = args.curriculum and env_config(run.train_id, **train_kwargs)["start"] is None
    if curriculum:
        callbacks.insert(0, StartDistanceCurriculum(timesteps, 1.0, 8.0))
    cpu0, wall0 = cpu_seconds(), time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=callbacks)
    cpu_s, wall_s = cpu_seconds() - cpu0, time.perf_counter() - wall0
    done = int(model.num_timesteps)
    curve.measure()
    venv.close()

    buffer = io.BytesIO()
    model.save(buffer)
    atomic.write_bytes(out / "model.zip", buffer.getvalue())

    evaluations = {}
    for env_id in run.eval_ids:
        learned = evaluate(
            LearnedPolicy(model, env_id, **eval_kwargs),
            env_id,
            episodes=args.eval_episodes,
            **eval_kwargs,
        )
        expert = evaluate(
            ViewpointExpert.for_id(env_id, **eval_kwargs),
            env_id,
            episodes=args.eval_episodes,
            **eval_kwargs,
        )
        evaluations[env_id] = {
            "learned": learned.to_dict(),
            "expert": expert.to_dict(),
            "curve": curve.points[env_id],
        }
        _print_pair(env_id, learned, expert)
    results = {
        "run": name,
        "train_id": run.train_id,
        "train_kwargs": train_kwargs,
        "camera": run.camera,
        "label": run.label,
        "net_arch": list(run.net_arch) if run.net_arch else None,
        "algo": args.algo,
        "policy": policy,
        "seed": args.seed,
        "n_envs": args.n_envs,
        "vec": args.vec,
        "curriculum": bool(curriculum),
        "budget": {
            "timesteps": done,
            "planned_timesteps": timesteps,
            "stopped_by_signal": bool(_STOP["signal"]),
            "cpu_s": cpu_s,
            "wall_s": wall_s,
        },
        "hyperparameters": {
            k: getattr(args, k)
            for k in ("n_steps", "batch_size", "gamma", "learning_rate", "ent_coef")
        },
        "evaluations": evaluations,
        "training_success": curve.training,
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
    }
    atomic.write_text(out / "results.json", json.dumps(results, indent=2) + "\n")
    return results


# -- behaviour cloning (and DAgger) from the expert -------------------------------------------

#: Seeds of the demonstration episodes: far from the evaluation's (0-99) and the curve's
#: (1,000,000 on), so no evaluated start was demonstrated. DAgger round r uses DAGGER_SEED + r *
#: 10,000.
DEMO_SEED = 100_000
DAGGER_SEED = 200_000


def mlp(hidden: tuple[int, ...]) -> Any:
    """The network of Stable-Baselines3's ``MlpPolicy`` actor: tanh hidden layers, a linear
    output (the Gaussian's mean, 2 normalised actions) from the 8 features."""
    layers: list[Any] = []
    width = len(FEATURES)
    for h in hidden:
        layers += [torch.nn.Linear(width, h), torch.nn.Tanh()]
        width = h
    layers.append(torch.nn.Linear(width, 2))
    return torch.nn.Sequential(*layers)


class ClonedPolicy:
    """A fitted network with Stable-Baselines3's ``predict``, for :class:`LearnedPolicy`."""

    def __init__(self, net: Any) -> None:
        self.net = net

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """The normalised action (the network's output; deterministic either way)."""
        x = np.asarray(observation, dtype=np.float32)
        with torch.no_grad():
            a = self.net(torch.from_numpy(x.reshape(-1, x.shape[-1]))).numpy()
        return (a[0] if x.ndim == 1 else a), None


def fit(
    data: Demonstrations, hidden: tuple[int, ...], epochs: int, batch: int, lr: float, seed: int
) -> tuple[ClonedPolicy, float]:
    """A freshly initialised :func:`mlp` fitted by mean-squared error on the normalised actions
    (Adam, shuffled mini-batches, all seeded); returns it and the last epoch's mean loss."""
    torch.manual_seed(seed)
    net = mlp(hidden)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    x = torch.from_numpy(data.features)
    y = torch.from_numpy(data.actions)
    gen = torch.Generator().manual_seed(seed)
    loss_sum = 0.0
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=gen)
        loss_sum = 0.0
        for k in range(0, len(x), batch):
            idx = order[k : k + batch]
            loss = torch.nn.functional.mse_loss(net(x[idx]), y[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            loss_sum += float(loss) * len(idx)
    net.eval()
    return ClonedPolicy(net), loss_sum / len(x)


def train_bc(args: argparse.Namespace, name: str) -> dict[str, Any]:
    """Behaviour cloning of the expert on a run's train id, then ``--dagger`` rounds of DAgger;
    evaluated, written and returned as :func:`train` does for PPO."""
    run = RUNS[name]
    if run.camera:
        raise SystemExit(
            f"{name}: --algo bc clones the feature vector; camera runs are not supported"
        )
    algo = "dagger" if args.dagger else "bc"  # separate folders, so that the table shows both
    out = atomic.inside(args.out, f"{name}-{algo}")
    out.mkdir(parents=True, exist_ok=True)
    hidden = run.net_arch or (64, 64)  # Stable-Baselines3's MlpPolicy default for PPO
    kwargs = dict(run.train_kwargs)
    print(
        f"{name}: bc on {args.demos} expert episodes, {args.epochs} epochs, "
        f"{args.dagger} DAgger rounds, seed {args.seed}",
        flush=True,
    )
    cpu0, wall0 = cpu_seconds(), time.perf_counter()
    data = collect(run.train_id, args.demos, seed=DEMO_SEED + args.seed, **kwargs)
    expert_steps = len(data)
    print(
        f"  demonstrations: {args.demos} episodes, {len(data)} steps, "
        f"expert success {data.success.mean():.2f}",
        flush=True,
    )

    def refit() -> tuple[ClonedPolicy, float]:
        return fit(data, hidden, args.epochs, args.bc_batch, args.bc_learning_rate, args.seed)

    model, loss = refit()
    rounds: list[dict[str, Any]] = [
        {"round": 0, "samples": len(data), "loss": loss, "driver": "expert"}
    ]
    curve: dict[str, list[dict[str, Any]]] = {i: [] for i in run.eval_ids}
    learner_steps = 0

    def measure(r: int) -> None:
        line = [f"  round {r}: {len(data)} samples, loss {rounds[-1]['loss']:.4f}"]
        for env_id in run.eval_ids:
            n = 1 if deterministic(env_id) else args.curve_episodes
            ev = evaluate(LearnedPolicy(model, env_id), env_id, episodes=n, seed=1_000_000)
            d = ev.to_dict()
            curve[env_id].append(
                {
                    "timesteps": expert_steps + learner_steps,
                    "round": r,
                    "cpu_s": cpu_seconds() - cpu0,
                    **{k: v for k, v in d.items() if k not in ("env_id", "seed")},
                }
            )
            line.append(f"{env_id.split('/')[-1]}: success {d['success_rate']:.2f}")
        line.append(f"cpu {(cpu_seconds() - cpu0) / 60:5.1f} min")
        print(" | ".join(line), flush=True)

    measure(0)
    for r in range(1, args.dagger + 1):
        if _STOP["signal"]:
            break
        # The learner drives (deterministic), the expert labels every state it visits.
        driver = LearnedPolicy(model, run.train_id, **kwargs)
        visited = rollout(
            run.train_id,
            args.dagger_episodes,
            lambda obs, features, drive=driver: drive(obs),
            seed=DAGGER_SEED + r * 10_000 + args.seed,
            **kwargs,
        )
        learner_steps += len(visited)
        data = Demonstrations.concatenate([data, visited])
        model, loss = refit()
        rounds.append(
            {
                "round": r,
                "samples": len(data),
                "loss": loss,
                "driver": "learner",
                "learner_success": float(visited.success.mean()),
            }
        )
        measure(r)
    cpu_s, wall_s = cpu_seconds() - cpu0, time.perf_counter() - wall0

    buffer = io.BytesIO()
    torch.save({"hidden": list(hidden), "state_dict": model.net.state_dict()}, buffer)
    atomic.write_bytes(out / "model.pt", buffer.getvalue())

    evaluations = {}
    for env_id in run.eval_ids:
        learned = evaluate(LearnedPolicy(model, env_id), env_id, episodes=args.eval_episodes)
        expert = evaluate(ViewpointExpert.for_id(env_id), env_id, episodes=args.eval_episodes)
        evaluations[env_id] = {
            "learned": learned.to_dict(),
            "expert": expert.to_dict(),
            "curve": curve[env_id],
        }
        _print_pair(env_id, learned, expert)
    results = {
        "run": name,
        "train_id": run.train_id,
        "train_kwargs": kwargs,
        "camera": False,
        "label": run.label,
        "net_arch": list(hidden),
        "algo": algo,
        "policy": "MLP " + "x".join(map(str, hidden)) + " (tanh), MSE on normalised actions",
        "seed": args.seed,
        "budget": {
            "demonstrations": args.demos,
            "demo_seed": DEMO_SEED + args.seed,
            "expert_steps": expert_steps,
            "learner_steps": learner_steps,
            "samples": len(data),
            "epochs": args.epochs,
            "dagger_rounds": len(rounds) - 1,
            "dagger_episodes": args.dagger_episodes if args.dagger else 0,
            "timesteps": expert_steps + learner_steps,
            "planned_timesteps": expert_steps + learner_steps,
            "stopped_by_signal": bool(_STOP["signal"]),
            "cpu_s": cpu_s,
            "wall_s": wall_s,
        },
        "hyperparameters": {
            "epochs": args.epochs,
            "batch_size": args.bc_batch,
            "learning_rate": args.bc_learning_rate,
            "optimiser": "Adam",
        },
        "rounds": rounds,
        "evaluations": evaluations,
        "training_success": [],
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
    }
    atomic.write_text(out / "results.json", json.dumps(results, indent=2) + "\n")
    return results


def _print_pair(env_id: str, learned: Evaluation, expert: Evaluation) -> None:
    for who, ev in (("learned", learned), ("expert", expert)):
        d = ev.to_dict()
        print(
            f"{env_id} {who:8s} success {d['success_rate']:.2f}  return {d['mean_return']:7.2f}"
            f"  length {d['mean_length']:6.1f}  bumps {d['bumps']}",
            flush=True,
        )


# -- the picture and the table ----------------------------------------------------------------


def load_results(out: str | Path) -> list[dict[str, Any]]:
    """Every ``results.json`` under ``out``, in :data:`RUNS` order."""
    found = [json.loads(p.read_text()) for p in sorted(Path(out).glob("*/results.json"))]
    order = list(RUNS)
    return sorted(
        found, key=lambda r: (order.index(r["run"]) if r["run"] in order else 99, r["algo"])
    )


def _label(r: dict[str, Any]) -> str:
    if r["algo"] in ("bc", "dagger"):
        name = {"bc": "behaviour cloning", "dagger": "DAgger"}[r["algo"]]
        return name + (f" ({r['label']})" if r.get("label") else "")
    extra = [x for x in ("camera, CNN" if r["camera"] else "", r.get("label", "")) if x]
    return r["algo"].upper() + (f" ({'; '.join(extra)})" if extra else "")


def _budget(r: dict[str, Any]) -> str:
    b = r["budget"]
    on = r["train_id"].split("/")[-1]
    if r["algo"] in ("bc", "dagger"):
        text = f"{b['demonstrations']} expert episodes ({b['expert_steps']:,} steps) on {on}"
        if b["dagger_rounds"]:
            text += (
                f" + {b['dagger_rounds']} DAgger rounds of {b['dagger_episodes']} episodes "
                f"({b['learner_steps']:,} steps)"
            )
        return f"{text}, {b['samples']:,} samples, {b['epochs']} epochs, {b['cpu_s']:.0f} CPU s"
    return f"{b['timesteps']:,} steps on {on}, {b['cpu_s'] / 60:.0f} CPU min"


def table(results: list[dict[str, Any]]) -> str:
    """The README table: per id, the expert and each learned policy."""
    rows = [
        "| id | policy | success rate | mean length [steps] | mean return | bumps | budget |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]

    def length(d: dict[str, Any]) -> str:
        msl = d["mean_success_length"]
        if msl is None or abs(msl - d["mean_length"]) < 0.05:
            return f"{d['mean_length']:.1f}"
        return f"{d['mean_length']:.1f} ({msl:.1f} when successful)"

    def row(env_id: str, who: str, d: dict[str, Any], budget: str) -> str:
        return (
            f"| `{env_id}` | {who} | {d['success_rate']:.2f} | {length(d)} | "
            f"{d['mean_return']:.2f} | {d['bumps']} | {budget} |"
        )

    ids = [i for i in sim.envs.ENV_IDS if any(i in r["evaluations"] for r in results)]
    for env_id in ids:
        expert_done = False
        for r in results:
            if env_id not in r["evaluations"]:
                continue
            ev = r["evaluations"][env_id]
            if not expert_done:
                rows.append(row(env_id, "expert (planner + follower)", ev["expert"], "-"))
                expert_done = True
            budget = _budget(r)
            rows.append(row(env_id, _label(r), ev["learned"], budget))
    return "\n".join(rows)


def plot(results: list[dict[str, Any]], path: str | Path) -> Path:
    """Success rate and episode length against training steps; the expert's as dashed lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ids = [i for i in sim.envs.ENV_IDS if any(i in r["evaluations"] for r in results)]
    fig, axes = plt.subplots(2, len(ids), figsize=(4.0 * len(ids), 5.6), squeeze=False)
    colours = ["#1f77b4", "#2ca02c", "#9467bd", "#8c564b"]
    for j, env_id in enumerate(ids):
        top, bottom = axes[0][j], axes[1][j]
        expert = None
        for k, r in enumerate(x for x in results if env_id in x["evaluations"]):
            ev = r["evaluations"][env_id]
            expert = ev["expert"]
            steps = np.array([p["timesteps"] for p in ev["curve"]], dtype=float) / 1e6
            c = colours[k % len(colours)]
            top.plot(
                steps, [p["success_rate"] for p in ev["curve"]], "o-", ms=3, c=c, label=_label(r)
            )
            bottom.plot(
                steps, [p["mean_length"] for p in ev["curve"]], "o-", ms=3, c=c, label=_label(r)
            )
        if expert is not None:
            top.axhline(expert["success_rate"], color="#d62728", ls="--", label="expert")
            bottom.axhline(expert["mean_length"], color="#d62728", ls="--", label="expert")
        top.set_ylim(-0.05, 1.05)
        top.set_title(env_id.split("/")[-1], fontsize=10)
        bottom.set_xlabel("training steps [millions]")
        top.legend(fontsize=7, loc="best")
    axes[0][0].set_ylabel("success rate (curve episodes)")
    axes[1][0].set_ylabel("mean episode length [steps]")
    fig.tight_layout()
    saved = atomic.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return saved


# -- command line -----------------------------------------------------------------------------


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    p.add_argument("--run", choices=[*RUNS, *SETS], help="what to train (see RUNS and SETS)")
    p.add_argument(
        "--algo",
        choices=("ppo", "sac", "bc"),
        default="ppo",
        help="bc: behaviour cloning of the expert (with --dagger R: R rounds of DAgger after)",
    )
    p.add_argument("--demos", type=int, default=200, help="bc: expert episodes")
    p.add_argument("--epochs", type=int, default=100, help="bc: passes over the data, per fit")
    p.add_argument("--bc-batch", type=int, default=256, help="bc: mini-batch")
    p.add_argument("--bc-learning-rate", type=float, default=1e-3, help="bc: Adam's step")
    p.add_argument("--dagger", type=int, default=0, help="bc: DAgger rounds after cloning")
    p.add_argument(
        "--dagger-episodes", type=int, default=50, help="bc: learner-driven episodes per round"
    )
    p.add_argument("--timesteps", type=int, default=600_000, help="environment steps")
    p.add_argument("--cnn-timesteps", type=int, default=200_000, help="steps of a camera run")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--vec", choices=("dummy", "subproc"), default="dummy")
    p.add_argument("--n-steps", type=int, default=256, help="PPO: steps per env per update")
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--learning-rate", type=float, default=3e-4)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument(
        "--curriculum",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="random starts near the region first",
    )
    p.add_argument(
        "--shaping",
        choices=("distance", "path"),
        default="path",
        help="the progress reward's distance while training (evaluation: as registered)",
    )
    p.add_argument("--eval-every", type=int, default=50_000, help="steps between curve points")
    p.add_argument("--curve-episodes", type=int, default=20)
    p.add_argument("--eval-episodes", type=int, default=100, help="final evaluation, per id")
    p.add_argument(
        "--jobs", type=int, default=1, choices=(1, 2), help="with --run all or mlp: processes"
    )
    p.add_argument("--runs", nargs="+", choices=list(RUNS), help=argparse.SUPPRESS)  # --jobs 2
    p.add_argument("--out", default="runs/rl", help="output folder")
    p.add_argument("--plot", metavar="PNG", help="draw every results.json under --out here")
    args = p.parse_args(argv)
    positive = ("timesteps", "cnn_timesteps", "n_envs", "n_steps", "eval_every", "eval_episodes")
    bc = ("demos", "epochs", "bc_batch", "dagger_episodes")
    for name in (*positive, *bc, "curve_episodes"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.dagger < 0:
        p.error("--dagger must be >= 0")
    if not args.bc_learning_rate > 0:
        p.error("--bc-learning-rate must be > 0")
    if args.run is None and args.runs is None and args.plot is None:
        p.error("nothing to do: give --run and/or --plot")
    return args


def _child_options(argv: list[str]) -> list[str]:
    """The command line without ``--run``, ``--runs``, ``--plot`` and ``--jobs`` (and values)."""
    keep, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in ("--run", "--plot", "--jobs"):
            i += 2
        elif a == "--runs":
            i += 1
            while i < len(argv) and not argv[i].startswith("--"):
                i += 1
        elif a.startswith(("--run=", "--plot=", "--jobs=")):
            i += 1
        else:
            keep.append(a)
            i += 1
    return keep


def main(argv: list[str] | None = None) -> None:
    args = parse(argv)
    signal.signal(signal.SIGINT, _request_stop)
    signal.signal(signal.SIGTERM, _request_stop)
    names = args.runs or (
        list(SETS[args.run]) if args.run in SETS else [args.run] if args.run else []
    )
    if len(names) > 1 and args.jobs == 2 and not args.runs:
        # Two child processes, each training every other run in turn; this one waits, then
        # plots.
        options = _child_options(sys.argv[1:] if argv is None else list(argv))
        procs = [
            subprocess.Popen([sys.executable, __file__, *options, "--runs", *group])
            for group in (names[0::2], names[1::2])
            if group
        ]

        def forward(signum: int, frame: Any) -> None:
            for proc in procs:
                if proc.poll() is None:
                    proc.send_signal(signum)

        signal.signal(signal.SIGINT, forward)
        signal.signal(signal.SIGTERM, forward)
        codes = [proc.wait() for proc in procs]
        if any(codes):
            raise SystemExit(f"a training process failed: exit codes {codes}")
        names = []
    for name in names:
        train(args, name)
    if args.plot:
        results = load_results(args.out)
        if not results:
            raise SystemExit(f"no results.json under {args.out}")
        print(f"wrote {plot(results, args.plot)}")
        print(table(results))


if __name__ == "__main__":
    main()
