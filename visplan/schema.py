"""File sections as frozen dataclasses: keys, types, units, defaults and ranges in one place.

A section of a data file (a scenario's ``lily:``, ``noise:``, ...) is a frozen dataclass whose
fields are declared with :func:`key`: the field's default is the file's default, and its
metadata holds the unit, the range, the kind of value and one line of documentation. From that
one declaration come

- :func:`load_section`: reading a mapping into the dataclass, refusing unknown keys and wrong
  types, checking every number against its range with the one numeric validator
  :func:`number`, and naming the key in every message;
- :func:`describe`: the rows of the file format's reference (``docs/scenario-format.md``).

Values that a seed may vary are :class:`Span` s: a file gives either a number or ``[low,
high]``, drawn uniformly from the run's seed (:meth:`Span.draw`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from visplan.errors import SceneError
from visplan.text import brief

__all__ = ["Span", "describe", "key", "load_section", "mapping", "number"]


def number(
    value: Any,
    what: str,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    open_low: bool = False,
    integer: bool = False,
) -> float:
    """The numeric validator of scene and scenario file entries: a finite number (not a bool)
    in ``[low, high]`` (or ``(low, high]`` with ``open_low``); with ``integer``, an int. (Keyword
    arguments of the geometry functions, which carry units, use
    :func:`visplan.geometry.real_number`.)

    Raises
    ------
    SceneError
        Naming ``what`` and the reason.

    Examples
    --------
    >>> number(0.5, "speed", low=0, high=0.6, open_low=True)
    0.5
    >>> number(2, "speed", low=0, high=0.6)
    Traceback (most recent call last):
    ...
    visplan.errors.SceneError: speed: 2 is not in [0, 0.6]
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        kind = "an integer" if integer else "a number"
        raise SceneError(f"{what}: expected {kind}, got {type(value).__name__}")
    if integer and not isinstance(value, int):
        raise SceneError(f"{what}: expected an integer, got {brief(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise SceneError(f"{what}: expected a finite number, got {brief(value)}")
    if (x <= low if open_low else x < low) or x > high:
        if integer and math.isinf(high):
            raise SceneError(f"{what}: expected an integer >= {low:g}, got {value}")
        lo = "(" if open_low else "["
        raise SceneError(f"{what}: {brief(value)} is not in {lo}{low:g}, {high:g}]")
    return x


@dataclass(frozen=True)
class Span:
    """A value the run's seed draws uniformly from ``[lo, hi]`` (``lo == hi``: fixed).

    Examples
    --------
    >>> import numpy as np
    >>> s = Span(2.0, 4.0)
    >>> 2.0 <= s.draw(np.random.default_rng(0)) <= 4.0, Span(3.0, 3.0).draw(None), str(s)
    (True, 3.0, '[2, 4]')
    """

    lo: float
    hi: float

    def draw(self, rng: Any) -> float:
        """A value from ``rng`` (a numpy Generator); the bound itself when fixed."""
        if self.hi <= self.lo:
            return self.lo
        return float(self.lo + (self.hi - self.lo) * rng.random())

    @property
    def fixed(self) -> bool:
        return self.hi <= self.lo

    def __str__(self) -> str:
        return f"{self.lo:g}" if self.fixed else f"[{self.lo:g}, {self.hi:g}]"


# -- declaring keys ------------------------------------------------------------------------------

#: The kinds of value a key can hold; a key may also bring its own ``parse`` function.
KINDS = ("number", "int", "bool", "str", "choice", "span", "section", "custom")


def key(
    default: Any,
    doc: str,
    *,
    kind: str = "number",
    unit: str = "",
    low: float = -math.inf,
    high: float = math.inf,
    open_low: bool = False,
    choices: tuple[str, ...] = (),
    optional: bool = False,
    parse: Callable[[Any, str], Any] | None = None,
    type_text: str = "",
    factory: Callable[[], Any] | None = None,
) -> Any:
    """A dataclass field that is also a file key (see the module docstring).

    Parameters
    ----------
    default
        The value when the file leaves the key out (ignored with ``factory``).
    doc
        One line for the format reference.
    kind
        One of :data:`KINDS`: ``span`` takes a number or ``[low, high]``; ``section`` a
        nested section (its dataclass is the field's default's type, from ``factory``);
        ``custom`` calls ``parse(value, what)``.
    unit
        Written in the reference and in messages, e.g. ``"m"``, ``"s"``, ``"rad"``.
    low, high, open_low
        The allowed range of a number (and of both ends of a span).
    choices
        The allowed strings of a ``choice``.
    optional
        ``null`` (None) is allowed.
    type_text
        How the reference names the type, when the kind's own name would not say it.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}")
    meta = {
        "doc": doc,
        "kind": kind,
        "unit": unit,
        "low": low,
        "high": high,
        "open_low": open_low,
        "choices": choices,
        "optional": optional,
        "parse": parse,
        "type_text": type_text,
    }
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _value(meta: Mapping[str, Any], value: Any, what: str, section_type: Any) -> Any:
    if value is None:
        if meta["optional"]:
            return None
        raise SceneError(f"{what}: a value is needed (null is not allowed here)")
    kind = meta["kind"]
    rng = {"low": meta["low"], "high": meta["high"], "open_low": meta["open_low"]}
    if kind == "number":
        return number(value, what, **rng)
    if kind == "int":
        return int(number(value, what, integer=True, **rng))
    if kind == "bool":
        if not isinstance(value, bool):
            raise SceneError(f"{what}: expected true or false, got {brief(value)}")
        return value
    if kind == "str":
        if not isinstance(value, str) or not value.strip():
            raise SceneError(f"{what}: expected a non-empty string, got {brief(value)}")
        return value
    if kind == "choice":
        if not isinstance(value, str) or value not in meta["choices"]:
            raise SceneError(
                f"{what}: {brief(value)} is not recognized (valid: {', '.join(meta['choices'])})"
            )
        return value
    if kind == "span":
        if isinstance(value, list):
            if len(value) != 2:
                raise SceneError(f"{what}: a range is [low, high], got {brief(value)}")
            lo = number(value[0], f"{what}[0]", **rng)
            hi = number(value[1], f"{what}[1]", **rng)
            if hi < lo:
                raise SceneError(f"{what}: range [{lo:g}, {hi:g}] has low above high")
            return Span(lo, hi)
        return number(value, what, **rng)
    if kind == "section":
        return load_section(section_type, value, what)
    parse = meta["parse"]
    assert parse is not None, f"custom key {what} needs a parse function"
    return parse(value, what)


def mapping(value: Any, what: str, allowed: set[str], required: set[str]) -> Mapping[str, Any]:
    """``value`` if it is a mapping with string keys, every one of them ``allowed`` and every
    ``required`` one present; otherwise a :class:`SceneError` naming ``what`` and the key."""
    if not isinstance(value, Mapping):
        raise SceneError(f"{what}: expected a mapping, got {type(value).__name__}")
    for k in value:
        if not isinstance(k, str):
            raise SceneError(f"{what}: keys must be strings, got {brief(k, 40)}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise SceneError(
            f"{what}: unknown key {brief(unknown[0], 40)} (allowed: {', '.join(sorted(allowed))})"
        )
    missing = sorted(required - set(value))
    if missing:
        raise SceneError(f"{what}: missing required key {missing[0]!r}")
    return value


def load_section(cls: Any, value: Any, what: str, *, required: tuple[str, ...] = ()) -> Any:
    """Read the mapping ``value`` into the dataclass ``cls`` by its :func:`key` fields.

    ``None`` gives the defaults. Unknown keys, missing ``required`` keys and bad values are
    :class:`SceneError` s naming ``what`` and the key.
    """
    fields = {f.name: f for f in dataclasses.fields(cls) if "kind" in f.metadata}
    value = mapping({} if value is None else value, what, set(fields), set(required))
    kwargs = {}
    for name, f in fields.items():
        if name not in value:
            continue
        section_type = None
        if f.metadata["kind"] == "section":
            assert callable(f.default_factory)
            section_type = type(f.default_factory())
        kwargs[name] = _value(f.metadata, value[name], f"{what}: {name}", section_type)
    return cls(**kwargs)


def describe(cls: Any, prefix: str = "") -> list[dict[str, str]]:
    """Rows of the format reference for the dataclass ``cls``: key (dotted), type, unit,
    default, range and documentation; nested sections are expanded."""
    rows = []
    for f in dataclasses.fields(cls):
        meta = f.metadata
        if "kind" not in meta:
            continue
        name = f"{prefix}{f.name}"
        kind = meta["kind"]
        factory = f.default_factory
        default = factory() if callable(factory) else f.default
        if kind == "section":
            rows.append(
                {
                    "key": name,
                    "type": "section",
                    "unit": "",
                    "default": "",
                    "range": "",
                    "doc": meta["doc"],
                }
            )
            rows += describe(type(default), name + ".")
            continue
        lo, hi = meta["low"], meta["high"]
        if kind in ("number", "int", "span") and (math.isfinite(lo) or math.isfinite(hi)):
            rng = f"{'(' if meta['open_low'] else '['}{lo:g}, {hi:g}]"
        elif kind == "choice":
            rng = " | ".join(meta["choices"])
        else:
            rng = ""
        type_text = (
            meta["type_text"]
            or {
                "number": "number",
                "int": "integer",
                "bool": "true/false",
                "str": "string",
                "choice": "choice",
                "span": "number or [low, high]",
                "custom": "value",
            }[kind]
        )
        if meta["optional"]:
            type_text += " or null"
        rows.append(
            {
                "key": name,
                "type": type_text,
                "unit": meta["unit"],
                "default": _show(default),
                "range": rng,
                "doc": meta["doc"],
            }
        )
    return rows


def _show(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return "[" + ", ".join(_show(v) for v in value) + "]" if value else "[]"
    return str(value)
