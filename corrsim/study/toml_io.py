"""TOML in and out: reading a config or a fitted ``[track_model]`` file, and writing ``config.toml`` and
``[track_model]`` files (tomli-w), every value checked finite and encodable before.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import fields
from pathlib import Path

from models.track_model import TrackParameters

from corrsim.errors import ConfigError


def _toml_control(c: str) -> bool:
    """A character TOML forbids raw in a string or a comment: U+0000-U+001F but tab, and U+007F (TOML 1.0)."""
    return (c < " " and c != "\t") or c == "\x7f"


def encodable(text: str) -> str:
    """``text`` if UTF-8 can hold it (a path of undecodable bytes holds lone surrogates, which no TOML file can)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise ConfigError(f"{text.encode('utf-8', 'backslashreplace').decode()[:80]!r} is not valid UTF-8 text (a "
                          "file name of undecodable bytes?); rename it") from None
    return text


def toml_comment(text: str) -> list:
    """``text`` as TOML comment lines: one per line of it, every character TOML forbids in a comment escaped as
    \\uXXXX, so a user's string (a path, a name) can never end the comment or make the file unreadable."""
    return ["# " + "".join(f"\\u{ord(c):04X}" if _toml_control(c) else c for c in encodable(line))
            for line in text.split("\n")]


def check_writable(value) -> None:
    """Refuse a config value TOML cannot hold: a non-finite number, text that is not UTF-8, another type."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"config value {value} is not finite")
        return
    if isinstance(value, str):
        encodable(value)
        return
    if isinstance(value, (list, tuple)):
        for v in value:
            check_writable(v)
        return
    if isinstance(value, dict):
        for k, v in value.items():
            encodable(str(k))
            check_writable(v)
        return
    raise ConfigError(f"config value {value!r} cannot be written to TOML")


def toml_value(value) -> str:
    """One value as TOML text (``tomli-w``), for a line ``key = value`` of a hand-made file."""
    import tomli_w

    check_writable(value)
    return tomli_w.dumps({"v": value})[len("v = "):].rstrip("\n")


def read_toml(path, what: str = "config") -> dict:
    """A TOML file's tables, or one ConfigError line saying why it cannot be read."""
    from contact.files import read_input_text

    path = Path(path)
    text = read_input_text(path, what, "config", ConfigError)
    try:
        return parse_toml(text)
    except ConfigError as exc:
        raise ConfigError(f"{what} {path} is not valid TOML: {exc}") from None


def parse_toml(text: str) -> dict:
    """TOML text's tables, or a ConfigError: besides its syntax errors, Python's parser fails on an integer of
    thousands of digits (ValueError) and on arrays nested thousands deep (RecursionError)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(exc)) from None
    except ValueError as exc:               # int("1" * 5000): beyond Python's digit limit
        raise ConfigError((str(exc).splitlines() or ["a value cannot be read"])[0]) from None
    except RecursionError:
        raise ConfigError("values nested too deep") from None


def read_track_model_file(path) -> dict:
    """Moving-track parameters from a TOML file (as written by ``corrsim track calibrate --out``): a
    ``[track_model]`` table, or the parameters at the top level. Unknown keys are refused."""
    path = Path(path)
    data = read_toml(path, "track model file")
    values = data.get("track_model", data)
    if not isinstance(values, dict):
        raise ConfigError(f"track model file {path}: [track_model] must be a table")
    known = {f.name for f in fields(TrackParameters)}
    unknown = [k for k in values if k not in known]
    if unknown:
        raise ConfigError(f"track model file {path}: unknown parameter {unknown[0]!r} (known: {', '.join(sorted(known))})")
    return dict(values)


def track_model_toml(parameters: dict, comment: str = "") -> str:
    """A ``[track_model]`` TOML file of moving-track parameters (SI units), readable as ``[track_model] file``."""
    import tomli_w

    values = {k: float(v) for k, v in parameters.items()}
    check_writable(values)
    return "\n".join(toml_comment(comment) + [""] if comment else []) + tomli_w.dumps({"track_model": values})
