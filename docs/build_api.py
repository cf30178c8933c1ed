"""Build the API reference (``docs/api``) from the docstrings with pdoc; a warning is an error.

Run: ``python docs/build_api.py`` (needs ``pip install 'visplan[docs]'``), then open
``docs/api/index.html``. ``tests/test_api_docs.py`` builds the pages into a temporary folder
and fails on any warning pdoc gives (an unresolvable annotation, a broken docstring).

Every module of ``visplan`` and ``sim`` is listed explicitly: pdoc follows a package's
``__all__``, which names the public functions and classes, not the submodules.
"""

from __future__ import annotations

import os
import pkgutil
import sys
import tempfile
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "api"


def modules() -> list[str]:
    """The modules to name to pdoc: every module of both packages but the data packages.

    pdoc walks into a package's submodules by itself unless the package's ``__all__`` leaves
    them out; a module it reaches that way must not be named again (pdoc warns).
    """
    import importlib

    import sim
    import visplan

    names = []
    for package in (visplan, sim):
        names.append(package.__name__)
        for m in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if m.name.startswith("visplan._"):
                continue
            parent_name, _, child = m.name.rpartition(".")
            listed = getattr(importlib.import_module(parent_name), "__all__", None)
            if listed is not None and child not in listed:
                names.append(m.name)  # hidden from pdoc's walk by the parent's __all__
    return sorted(set(names))


def build(out: Path = OUT) -> list[str]:
    """Render the pages into ``out``; return pdoc's warnings (none is the goal)."""
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="numpy", footer_text="visplan", search=True)
    out = Path(out).resolve()
    names = modules()
    here = Path.cwd()
    # pdoc takes a name that is also a folder in the working directory for that folder, and
    # warns when the installed package is another copy (a checkout with a non-editable
    # install, as in CI): document the importable packages, from a folder that holds neither.
    with tempfile.TemporaryDirectory() as neutral, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        os.chdir(neutral)
        try:
            pdoc.pdoc(*names, output_directory=out)
        finally:
            os.chdir(here)
    return [f"{w.category.__name__}: {w.message}" for w in caught]


def main() -> int:
    problems = build()
    for p in problems:
        print(p, file=sys.stderr)
    print(f"{len(modules())} modules -> {OUT / 'index.html'}, {len(problems)} warnings")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
