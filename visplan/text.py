"""Showing values that came from a file or a user: bounded in size, never raw control codes.

Error messages quote what was wrong (a name, a kind, a coordinate), but such a value may be
anything YAML can build: a string of megabytes, a list of lists sharing their items through
aliases whose ``repr()`` is exponential in the nesting, a name carrying terminal escape
sequences. :func:`brief` formats any value in time proportional to its limit, whatever the
value's size; :func:`printable` shows control characters as escapes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["brief", "printable"]


def printable(text: str) -> str:
    """``text`` with control characters and escape sequences shown, never sent raw.

    A name from a file or an argument could carry ``ESC [ ...`` sequences that recolour or
    rewrite the terminal; they are shown as Python escapes instead. Newlines and tabs stay.

    Examples
    --------
    >>> printable("desk\\x1b[31m red")
    'desk\\\\x1b[31m red'
    >>> printable("plain")
    'plain'
    """
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() or ch in "\n\t" else repr(ch)[1:-1] for ch in text)


def brief(value: Any, limit: int = 60) -> str:
    """A ``repr``-like text of ``value`` of at most about ``limit`` characters, cheaply.

    Unlike ``f"{value!r:.60}"``, which builds the whole ``repr`` before cutting it, this walks
    ``value`` only as far as the text needs, so a structure built from YAML aliases (shared
    items, exponential when expanded) costs no more than a small one. Strings are cut before
    they are quoted; control characters come out escaped (``repr`` does that).

    Parameters
    ----------
    value
        Anything.
    limit
        Characters to aim for; the text ends with ``...`` when it was cut.

    Examples
    --------
    >>> brief("desk-1")
    "'desk-1'"
    >>> brief("x" * 1000, limit=10)
    "'xxxxxxxxx..."
    >>> bomb = [[0, 1]]
    >>> for _ in range(60):
    ...     bomb = [bomb, bomb]          # 2**60 leaves if printed in full
    >>> brief(bomb, limit=30)
    '[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[...'
    """
    out: list[str] = []
    budget = [max(int(limit), 4)]

    def emit(text: str) -> bool:
        if budget[0] <= 0:
            return False
        out.append(text[: budget[0]])
        budget[0] -= len(text)
        return budget[0] > 0

    def walk(v: Any) -> bool:
        if isinstance(v, str):
            return emit(repr(v[: budget[0] + 1]))
        if isinstance(v, (bytes, bytearray)):
            return emit(repr(bytes(v[: budget[0] + 1])))
        if isinstance(v, Mapping):
            if not emit("{"):
                return False
            for i, (k, item) in enumerate(v.items()):
                if (i and not emit(", ")) or not walk(k) or not emit(": ") or not walk(item):
                    return False
            return emit("}")
        if isinstance(v, (list, tuple, set, frozenset)):
            opening, closing = ("[", "]") if isinstance(v, list) else ("(", ")")
            if not emit(opening):
                return False
            for i, item in enumerate(v):
                if (i and not emit(", ")) or not walk(item):
                    return False
            return emit(closing)
        if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 128:
            return emit(f"<int of {v.bit_length()} bits>")  # repr is quadratic, then refused
        if isinstance(v, (int, float, complex, bool)) or v is None:
            text = repr(v)
            return emit(text if len(text) <= 40 else text[:40] + "...")
        return emit(f"<{type(v).__name__}>")

    if walk(value) and budget[0] >= 0:
        return "".join(out)
    return "".join(out) + "..."
