"""Plain-text forms of the command line's results: what a person reads when ``--json`` is not given.

:func:`format_result` gives any result (a JSON-able dict) as one ``name  value`` line per scalar, nested tables
by dotted names, long lists by their length; commands with a table of their own format it themselves."""

from __future__ import annotations

import math

MAX_LINES = 40       # a longer result ends with a pointer to --json


def _value(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value).lower() if isinstance(value, bool) else "-"
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else str(value)
    return str(value)


def _lines(obj, prefix: str = ""):
    for key, value in obj.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _lines(value, name + ".")
        elif isinstance(value, (list, tuple)):
            if len(value) <= 6 and all(not isinstance(v, (dict, list, tuple)) for v in value):
                yield name, ", ".join(_value(v) for v in value) or "(none)"
            else:
                yield name, f"({len(value)} {'rows' if value and isinstance(value[0], dict) else 'values'})"
        else:
            yield name, _value(value)


def format_result(obj) -> str:
    """``obj`` (a dict, or a list of dicts) as aligned ``name  value`` lines, at most :data:`MAX_LINES`."""
    if isinstance(obj, list):
        obj = {str(k): row for k, row in enumerate(obj)}
    lines = list(_lines(obj))
    width = min(48, max((len(n) for n, _ in lines), default=0))
    text = [f"{n:<{width}}  {v}" for n, v in lines[:MAX_LINES]]
    if len(lines) > MAX_LINES:
        text.append(f"... {len(lines) - MAX_LINES} more (--json prints everything)")
    return "\n".join(text)
