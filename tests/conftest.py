"""Shared test set-up.

Helpers shared by several test modules live in plain modules beside the tests (``oracles.py``,
``oracles_motion.py``, ``oracles_partial.py``, ``oracles_edr.py``, ...), never in another test
module: this folder is put on ``sys.path`` here, so ``from oracles import sees_completely``
works from every test, ``tests/e2e`` included.
"""

from __future__ import annotations

import sys
from pathlib import Path

_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)
