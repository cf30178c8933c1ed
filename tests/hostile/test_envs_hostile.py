"""Hostile input to the gymnasium environments: every bad value is a clear, short error.

What a careless user or an attacker hands ``ViewpointEnv``: actions that are strings, objects,
ragged lists, other shapes, other dtypes, huge arrays; image sizes that would need gigabytes;
huge names and numbers in the arguments. Each must raise the documented error (``ActionError``
for actions, a ``ValueError`` and gymnasium's ``InvalidAction``; ``SceneError`` for arguments)
with a message that names what is wrong and stays short, quickly, without allocating, and leave
the environment usable. A hypothesis fuzz over actions allows nothing else.
"""

from __future__ import annotations

import tracemalloc

import gymnasium
import numpy as np
import pybullet
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sim.envs  # noqa: F401  (registers the ids)
from sim.envs.viewpoint import ActionError, ViewpointEnv
from sim.envs.viewpoint_arguments import MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE
from visplan import SceneError

pytestmark = pytest.mark.filterwarnings("ignore:.*symmetric and normalized space")

SPACE = "Box([-0.6 -2. ], [0.6 2. ], (2,), float32)"

BAD_ACTIONS = [
    "go",
    b"go",
    None,
    {},
    {"v": 0.1, "omega": 0.0},
    object(),
    [0.1],
    [0.1, 0.2, 0.3],
    [[0.1], 0.2],  # ragged
    [[0.1, 0.2]],
    np.zeros((1, 2)),
    np.zeros((2, 1)),
    np.zeros((2, 2)),
    np.float64(0.3),
    np.array(["a", "b"]),
    np.array([0.1, 0.2], dtype=object),
    np.array([True, False]),
    np.array([1 + 2j, 0]),
    np.array([np.datetime64("2020-01-01"), np.datetime64("2020-01-02")]),
    [float("inf"), 0.0],
    [0.0, float("-inf")],
    [float("nan"), 0.0],
    list(range(1_000_000)),
    np.zeros(10_000_000),
    "x" * 1_000_000,
]


@pytest.fixture(scope="module")
def env():
    e = ViewpointEnv()
    e.reset(seed=0)
    yield e
    e.close()


def _usable(e: ViewpointEnv) -> None:
    obs, *_ = e.step(np.zeros(2, dtype=np.float32))
    assert obs["odometry"].shape == (3,)


@pytest.mark.parametrize("action", BAD_ACTIONS, ids=lambda a: type(a).__name__)
def test_a_bad_action_is_an_action_error_naming_the_action_space(env, action):
    with pytest.raises(ActionError) as info:
        env.step(action)
    err = info.value
    assert isinstance(err, ValueError) and isinstance(err, gymnasium.error.InvalidAction)
    message = str(err)
    assert SPACE in message or "not finite" in message
    assert len(message) < 400, message[:500]
    _usable(env)


def test_the_same_through_gymnasium_make_and_its_wrappers():
    e = gymnasium.make("visplan/LabViewpoint-v0")
    try:
        e.reset(seed=0)
        for action in ("go", np.array([0.1, 0.2], dtype=object), [1.0, 2.0, 3.0]):
            with pytest.raises(ActionError, match=r"an action is \(v \[m/s\], omega"):
                e.step(action)
        e.step([0.1, 0.0])  # a plain list of two numbers is an action
    finally:
        e.close()


_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.complex_numbers(),
    st.text(max_size=5),
    st.binary(max_size=5),
)
_values = st.recursive(
    _scalars, lambda inner: st.lists(inner, max_size=4) | st.tuples(inner, inner), max_leaves=8
)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(action=_values)
def test_fuzz_any_value_steps_or_is_an_action_error(env, action):
    try:
        a = np.asarray(action)
        valid = a.shape == (2,) and a.dtype.kind in "iuf" and np.all(np.isfinite(a.astype(float)))
    except (TypeError, ValueError, OverflowError):
        valid = False
    try:
        env.step(action)
    except ActionError as exc:
        assert not valid, f"a valid action {action!r} was refused: {exc}"
    else:
        assert valid, f"{action!r} was taken as an action"
    env.reset(seed=0)  # keep TOMMY near the start, whatever was commanded


@pytest.mark.parametrize(
    "size",
    [
        (100_000, 100_000),
        (10**18, 10**18),
        (2**63, 1),
        (MAX_IMAGE_SIDE + 1, 10),
        (10, MAX_IMAGE_SIDE + 1),
        (MAX_IMAGE_SIDE, MAX_IMAGE_PIXELS // MAX_IMAGE_SIDE + 1),
    ],
)
def test_a_huge_image_size_is_refused_before_anything_is_allocated(size):
    tracemalloc.start()
    try:
        with pytest.raises(SceneError, match="too large: at most 2048 px a side"):
            gymnasium.make("visplan/LabViewpoint-v0", camera=True, image_size=size)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 20 * 2**20, f"{peak / 2**20:.1f} MiB allocated before refusing"


def test_no_simulator_is_started_for_a_refused_configuration():
    # PyBullet hands out the lowest free client id: a client created and leaked by a refused
    # constructor would show as a connected id.
    probe = ViewpointEnv()
    cid = probe.world.bullet.client
    probe.close()
    with pytest.raises(SceneError):
        ViewpointEnv(camera=True, image_size=(10**6, 10**6))
    assert not pybullet.getConnectionInfo(physicsClientId=cid)["isConnected"]


def test_the_largest_allowed_image_size_is_accepted():
    # Only the limits are checked here, not a render: a 2048 x 1536 frame takes seconds.
    e = ViewpointEnv(camera=True, image_size=(MAX_IMAGE_SIDE, MAX_IMAGE_PIXELS // MAX_IMAGE_SIDE))
    try:
        assert e.observation_space["image"].shape == (1536, 2048, 3)
    finally:
        e.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"image_size": (80.0, 60)}, "two integers"),
        ({"image_size": ("80", 60)}, "two integers"),
        ({"image_size": (True, 60)}, "two integers"),
        ({"image_size": (80, 60, 3)}, "two integers"),
        ({"image_size": "80x60"}, "two integers"),
        ({"goal": "g" * 1_000_000}, "is not a region"),
        ({"start": "s" * 1_000_000}, "is not a pose"),
        ({"start": (10**400, 1.0, 0.0)}, "start"),
        ({"start": range(10**12)}, "start"),
        ({"facing_tolerance": 10**400}, "facing_tolerance"),
        ({"control_period": 10**5000}, "control_period"),
        ({"render_view": ["map"] * 10**6}, "render_view"),
        ({"max_steps": 10**5000}, None),
    ],
)
def test_bad_arguments_give_short_clear_errors(kwargs, match):
    if match is None:  # a huge step limit is allowed: it is only an upper bound
        e = gymnasium.make("visplan/LabViewpoint-v0", **kwargs)
        e.close()
        return
    with pytest.raises(SceneError, match=match) as info:
        gymnasium.make("visplan/LabViewpoint-v0", **kwargs)
    assert len(str(info.value)) < 400


def test_unknown_reset_options_are_named_briefly():
    e = ViewpointEnv()
    try:
        with pytest.raises(SceneError, match="unknown reset options") as info:
            e.reset(options={f"key{i}": i for i in range(100_000)})
        assert len(str(info.value)) < 400
    finally:
        e.close()
