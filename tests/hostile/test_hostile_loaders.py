"""Hostile scene files: alias bombs, oversized files and polygons, names that are attacks,
paths that lead elsewhere. Each is refused with a SceneError naming the file and the reason,
within a bound (no hang), and without echoing other files or raw control characters.

Hang guards: the cases that once hung run as a subprocess with a generous timeout (not a speed
limit: a bounded check finishes in well under a second, the old code never did).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from visplan import SceneError, load_scene, scene_from_dict
from visplan.scene import (
    MAX_FILE_BYTES,
    MAX_NAME_LENGTH,
    MAX_NODES,
    MAX_POLYGON_VERTICES,
    MAX_SCENE_VERTICES,
    brief,
    check_size,
    read_yaml,
)

GUARD_S = 300  # seconds: a hang guard only

ROOM = "boundary: [[0, 0], [10, 0], [10, 8], [0, 8]]\n"


def _bomb(levels: int = 9, anchor: str = "a") -> str:
    """YAML aliases that expand to 10**levels leaves in a few hundred bytes (10 deep only)."""
    lines = [f"x0: &{anchor}0 [1, 2]"]
    for i in range(1, levels + 1):
        lines.append(f"x{i}: &{anchor}{i} [" + ", ".join([f"*{anchor}{i - 1}"] * 10) + "]")
    return "\n".join(lines)


def _show(path: Path, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "visplan.cli", "show", str(path), "-o", str(tmp_path / "m.png")],
        capture_output=True,
        text=True,
        timeout=GUARD_S,
        check=False,
    )


@pytest.mark.parametrize(
    "where",
    [
        "name: *a9",
        "obstacles:\n  - {name: d, kind: *a9, polygon: [[1, 1], [2, 1], [2, 2]]}",
        "obstacles:\n  - {name: d, polygon: [[*a9, 1], [2, 1], [2, 2]]}",
        "regions:\n  goal: *a9",
        "poses:\n  start: [*a9, 1, 0]",
    ],
)
def test_alias_bombs_are_refused_not_expanded(tmp_path: Path, where: str) -> None:
    path = tmp_path / "bomb.yaml"
    body = f"{ROOM}{where}\n" if not where.startswith("name") else f"{where}\n{ROOM}"
    if not where.startswith("name"):
        body = "name: bomb\n" + body
    path.write_text("anchors:\n" + "\n".join("  " + x for x in _bomb().splitlines()) + "\n" + body)
    assert path.stat().st_size < 2000
    proc = _show(path, tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "bomb.yaml" in proc.stderr and f"more than {MAX_NODES} values" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr) < 500
    assert not (tmp_path / "m.png").exists()


def test_aliases_a_scene_may_use_still_work(tmp_path: Path) -> None:
    path = tmp_path / "anchors.yaml"
    path.write_text(
        "name: anchors\n" + ROOM + "defaults: &chair {kind: chair, height: 0.9}\n"
    )  # 'defaults' is no key of a scene:
    with pytest.raises(SceneError, match="unknown key 'defaults'"):
        load_scene(path)
    path.write_text(
        "name: anchors\n" + ROOM + "obstacles:\n"
        "  - &c1 {name: c1, kind: chair, height: 0.9, polygon: [[1, 1], [2, 1], [2, 2], [1, 2]]}\n"
        "  - {<<: *c1, name: c2, polygon: [[4, 1], [5, 1], [5, 2], [4, 2]]}\n"
        "regions:\n  goal: &sq [[7, 5], [8, 5], [8, 6], [7, 6]]\n  same: *sq\n"
    )
    scene = load_scene(path)
    assert [(o.name, o.kind, o.height) for o in scene.obstacles] == [
        ("c1", "chair", 0.9),
        ("c2", "chair", 0.9),
    ]
    assert scene.region("goal").equals(scene.region("same"))


def test_check_size_counts_shared_values_each_time() -> None:
    row = [0.0] * 1000
    assert check_size([row] * (MAX_NODES // 1001 - 1)) is not None  # just under the limit
    with pytest.raises(SceneError, match="once aliases are expanded"):
        check_size({"boundary": [row] * (MAX_NODES // 1000 + 1)})


def test_recursive_alias_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "loop.yaml"
    path.write_text("name: &n [*n]\n" + ROOM)
    with pytest.raises(SceneError, match=re.escape("loop.yaml: a list or mapping contains itself")):
        load_scene(path)
    loop: list[Any] = []
    loop.append(loop)
    with pytest.raises(SceneError, match="contains itself"):
        scene_from_dict({"name": loop, "boundary": [[0, 0], [1, 0], [1, 1]]})


def test_deep_nesting_is_refused_by_depth(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text("name: a\nboundary: " + "[" * 40 + "]" * 40 + "\n")
    with pytest.raises(
        SceneError, match=re.escape("deep.yaml: lists and mappings nested more than 32")
    ):
        load_scene(path)


def test_an_oversized_file_is_refused_before_parsing(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    with path.open("wb") as fh:  # a comment of 5 MB: cheap to write, slow to parse
        fh.write(b"name: big\n" + ROOM.encode() + b"#" + b"x" * (MAX_FILE_BYTES + 10) + b"\n")
    with pytest.raises(
        SceneError, match=f"big.yaml: .* bytes, more than the limit of {MAX_FILE_BYTES}"
    ):
        load_scene(path)


def test_special_files_are_refused(tmp_path: Path) -> None:
    link = tmp_path / "zero.yaml"
    link.symlink_to("/dev/zero")
    with pytest.raises(SceneError, match=re.escape("zero.yaml: not a regular file")):
        load_scene(link)
    with pytest.raises(SceneError, match="is a folder"):
        load_scene(tmp_path)
    with pytest.raises(SceneError, match=re.escape("must end in .yaml or .yml")):
        load_scene("/etc/hostname")


def test_a_polygon_over_the_vertex_limit_is_refused_before_the_work(tmp_path: Path) -> None:
    import math

    n = MAX_POLYGON_VERTICES + 1
    ring = [[5 + 3 * math.cos(2 * math.pi * i / n), 4 + 3 * math.sin(2 * math.pi * i / n)]
            for i in range(n)]  # fmt: skip
    data = {"name": "many", "boundary": [[0, 0], [10, 0], [10, 8], [0, 8]],
            "regions": {"goal": ring}}  # fmt: skip
    with pytest.raises(SceneError, match=f"{n} vertices, more than the limit of "
                       f"{MAX_POLYGON_VERTICES}"):  # fmt: skip
        scene_from_dict(data, "many.yaml")
    # Just under the limit the polygon is accepted: the limit is what refuses it.
    data["regions"] = {"goal": ring[:-2]}
    assert scene_from_dict(data, "many.yaml").region("goal").area > 20


def test_a_scene_over_the_total_vertex_limit_is_refused() -> None:
    per = 4000
    n_obstacles = MAX_SCENE_VERTICES // per + 1
    obstacles = []
    for k in range(n_obstacles):
        x0 = 1 + 3 * k
        # A comb of `per` vertices inside a 2 x 1 box: distinct, simple.
        top = [[x0 + 2 * i / (per // 2 - 1), 2.0 + (i % 2) * 0.5] for i in range(per // 2)]
        bottom = [[x0 + 2 - 2 * i / (per // 2 - 1), 1.0] for i in range(per // 2)]
        obstacles.append({"name": f"comb-{k}", "polygon": top + bottom})
    data = {"name": "combs", "boundary": [[0, 0], [3 * n_obstacles + 2, 0],
            [3 * n_obstacles + 2, 4], [0, 4]], "obstacles": obstacles}  # fmt: skip
    with pytest.raises(SceneError, match=f"more than {MAX_SCENE_VERTICES} vertices"):
        scene_from_dict(data, "combs.yaml")


def test_a_huge_name_is_refused_with_a_short_message(tmp_path: Path) -> None:
    path = tmp_path / "long.yaml"
    path.write_text("name: " + "n" * 100_000 + "\n" + ROOM)
    proc = _show(path, tmp_path)
    assert proc.returncode == 2
    assert f"a name of 100000 characters, more than the limit of {MAX_NAME_LENGTH}" in proc.stderr
    assert len(proc.stderr) < 400


@pytest.mark.parametrize(
    "name", ["desk\x1b[31m", "a\nb", "tab\there", "bell\x07", "\x9b2J", "nul\x00"]
)
def test_control_characters_in_names_are_refused(name: str) -> None:
    data = {
        "name": "ok",
        "boundary": [[0, 0], [10, 0], [10, 8], [0, 8]],
        "obstacles": [{"name": name, "polygon": [[1, 1], [2, 1], [2, 2]]}],
    }
    with pytest.raises(SceneError, match="control character") as info:
        scene_from_dict(data, "evil.yaml")
    message = str(info.value)
    assert message.startswith("evil.yaml: obstacles[0]")
    assert all(ch.isprintable() for ch in message)


def test_escape_sequences_never_reach_the_terminal(tmp_path: Path) -> None:
    path = tmp_path / "evil.yaml"
    path.write_text('name: "lab\\e[2J\\e[31m"\n' + ROOM)
    proc = _show(path, tmp_path)
    assert proc.returncode == 2
    assert "\x1b" not in proc.stderr and "\\x1b" in proc.stderr
    # A path given on the command line with an escape in it is shown escaped as well.
    proc = _show(tmp_path / "x\x1b[31m.yaml", tmp_path)
    assert proc.returncode == 2 and "\x1b" not in proc.stderr and "\\x1b[31m" in proc.stderr


def test_a_scenario_scene_pointing_elsewhere_echoes_nothing(tmp_path: Path) -> None:
    from visplan.scenario import load_scenario

    secret = tmp_path / "secret.yaml"
    secret.write_text("api_token: s3cr3t-value\nowner: someone-private\n")
    plain = tmp_path / "notes.txt"
    plain.write_text("the launch code is 0000\n")
    broken = tmp_path / "broken.yaml"
    broken.write_text("pass: [word: 'top-secret-thing'\n")
    for target in (secret, plain, broken, Path("/etc/passwd")):
        scenario = tmp_path / "s.yaml"
        scenario.write_text(
            f"name: s\nscene: {target}\ntommy: {{start: [1, 1, 0]}}\ngoal: doorway\n"
        )
        with pytest.raises(SceneError) as info:
            load_scenario(scenario)
        message = str(info.value)
        assert "scene" in message and str(target) in message
        contents = target.read_text(errors="replace")
        for token in contents.replace(":", " ").replace("'", " ").split():
            if len(token) >= 5 and token not in str(target):
                assert token not in message, (token, message)


def test_huge_integers_are_a_scene_error(tmp_path: Path) -> None:
    path = tmp_path / "int.yaml"
    path.write_text("name: a\nwall_height: " + "9" * 5000 + "\n" + ROOM)
    with pytest.raises(SceneError, match=re.escape("int.yaml")):
        load_scene(path)


def test_read_yaml_names_the_source_it_is_given(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("a: [1, 2\n")
    with pytest.raises(SceneError, match=r"^shown-name: line \d+: malformed YAML"):
        read_yaml(path, "shown-name")


def test_brief_is_cheap_on_values_whose_repr_is_not() -> None:
    bomb: Any = [1.0]
    for _ in range(80):
        bomb = [bomb, bomb]  # a repr of 2**80 numbers
    text = brief({"key": bomb, "other": "x" * 10**6}, limit=50)
    assert len(text) <= 60 and text.endswith("...")
    assert brief(10**5000).startswith("<int of")
    assert brief("\x1b[31m") == "'\\x1b[31m'"


def test_tiny_room_draws(tmp_path: Path) -> None:
    """A 1e-6 m room once made matplotlib ask for an 84-million-pixel-wide image."""
    from visplan.cli import main

    path = tmp_path / "tiny.yaml"
    path.write_text(
        "name: tiny\nboundary: [[0, 0], [1.0e-6, 0], [1.0e-6, 1.0e-6], [0, 1.0e-6]]\n"
        "doors:\n  - {name: d, at: [[1.0e-6, 0.4e-6], [1.0e-6, 0.6e-6]]}\n"
        "obstacles:\n  - {name: box, kind: desk, polygon: [[2.0e-7, 2.0e-7], [4.0e-7, 2.0e-7],"
        " [4.0e-7, 4.0e-7], [2.0e-7, 4.0e-7]]}\n"
        "regions:\n  r: [[6.0e-7, 6.0e-7], [8.0e-7, 6.0e-7], [8.0e-7, 8.0e-7], [6.0e-7, 8.0e-7]]\n"
        "poses:\n  p: [1.0e-7, 8.0e-7, 0]\n"
    )
    out = tmp_path / "tiny.png"
    assert main(["show", str(path), "-o", str(out)]) == 0
    import matplotlib.image

    height, width = matplotlib.image.imread(out).shape[:2]
    assert 300 < width < 3000 and 300 < height < 3000


def test_long_names_built_in_python_are_cut_when_drawn() -> None:
    """A Scene made directly (not through the loader) with a 100k-character name draws fast."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from visplan import Environment
    from visplan.drawing.scene import MAX_LABEL, MAX_TITLE, draw_scene, new_figure, title
    from visplan.scene import Obstacle, Scene

    env = Environment([[0, 0], [4, 0], [4, 3], [0, 3]], [[[1, 1], [3, 1], [3, 2], [1, 2]]])
    name = "n" * 100_000
    scene = Scene(
        name=name,
        environment=env,
        obstacles=(Obstacle(name, "desk", 0.75, env.obstacles[0]),),
        regions={name: env.obstacles[0].buffer(-0.2)},
        poses={name: (0.5, 0.5, 0.0)},
    )
    fig, ax = new_figure(env.bounds)
    draw_scene(ax, scene)
    ax.set_title(title(scene.name))
    fig.canvas.draw()
    texts = [t.get_text() for t in ax.texts]
    assert texts and all(len(t) <= MAX_LABEL for t in texts)
    assert len(ax.get_title()) <= MAX_TITLE
    plt.close(fig)
