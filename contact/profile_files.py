"""Profile files: SIMPACK ``.prr`` / ``.prw`` (with their settings: mirroring, units, offsets, rotation),
MiniProf ``.ban`` and two-column CSV (lateral, height in mm), read into a :class:`contact.profiles.Profile`; and
whether a file's comment says its rail is given already inclined (canted) in the track.

Numbers are read as text (never evaluated); a file with too few points, non-finite or out-of-range coordinates,
or a lateral axis that is not monotone after its visible part is taken, is a :class:`ProfileError`.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .errors import ProfileError
from .profiles import Profile


_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_NUMBER_ROW = re.compile(rf"^[\s\"']*({_FLOAT})[\s,;]+({_FLOAT})(?:[\s,;]|$)")


def _read_text(path: Path) -> str:
    from .files import read_input_bytes

    data = read_input_bytes(path, "profile file", "profile", ProfileError)
    if b"\x00" in data:
        raise ProfileError(f"{path.name}: not a text file")
    return data.decode("utf-8", errors="replace")  # comments may hold other encodings


def _simpack(path: Path):
    """Parse a SIMPACK .prr/.prw file: returns (points y, z in file units, settings dict)."""
    settings: dict[str, float] = {}
    rows = []
    in_points = False
    ended = False
    block = ""
    for raw in _read_text(path).splitlines():
        line = raw.split("!", 1)[0].strip()
        if not line:
            continue
        if line.endswith(".begin") and line != "point.begin":
            block = line[: -len(".begin")]
            continue
        if line == "point.begin":
            in_points = True
            ended = False
            continue
        if line == "point.end":
            in_points = False
            ended = True
            continue
        if in_points:
            parts = line.replace(",", " ").split()
            try:
                row = (float(parts[0]), float(parts[1]))
            except (ValueError, IndexError):
                raise ProfileError(f"{path.name}: unreadable point line {raw.strip()!r}") from None
            if not all(math.isfinite(v) for v in row):
                raise ProfileError(f"{path.name}: non-finite point {raw.strip()!r}")
            rows.append(row)
        elif "=" in line:
            key, value = (t.strip() for t in line.split("=", 1))
            try:
                number = float(value)
            except ValueError:
                if key == "comment":
                    settings["comment"] = value.strip("'\"")
                continue
            if not math.isfinite(number):
                raise ProfileError(f"{path.name}: setting {key} = {value} is not a finite number")
            settings[f"{block}.{key}" if block == "header" else key] = number
    if not rows:
        raise ProfileError(f"{path.name}: no point.begin ... point.end block with profile points")
    if not ended:
        raise ProfileError(f"{path.name}: the point block has no point.end (the file is cut short?)")
    pts = np.array(rows)
    return pts[:, 0], pts[:, 1], settings


def _apply_simpack_settings(y, z, st):
    """SIMPACK's preprocessing order: shift, rotate, bounds, mirror; then convert lengths to metres. Absurd
    points or factors may overflow here: :class:`Profile` refuses the non-finite or far points that result."""
    with np.errstate(over="ignore", invalid="ignore"):
        return _simpack_transform(y, z, st)


def _simpack_transform(y, z, st):
    y = y + st.get("shift.y", 0.0)
    z = z + st.get("shift.z", 0.0)
    if st.get("units.ang.f", 1.0) <= 0:
        raise ProfileError("units.ang.f must be positive")
    angle = st.get("rotate", 0.0) / st.get("units.ang.f", 1.0)
    if angle:
        c, s = math.cos(angle), math.sin(angle)
        y, z = c * y - s * z, s * y + c * z
    for axis, arr in (("y", y), ("z", z)):
        lo, hi = st.get(f"bound.{axis}.min", 1.0), st.get(f"bound.{axis}.max", 0.0)
        if lo < hi:
            keep = (arr >= lo) & (arr <= hi)
            y, z = y[keep], z[keep]
    if st.get("mirror.y", 0.0) == 1.0:
        y = -y
    if st.get("mirror.z", 0.0) == 1.0:
        z = -z
    factor = st.get("units.len.f", 1000.0)
    if factor <= 0:
        raise ProfileError("units.len.f must be positive")
    return y / factor, z / factor


def _miniprof(path: Path):
    """X, Y rows after the ``key=value`` header; every other non-empty line must be a point, and their count
    the header's ``XYPoints`` where it gives one."""
    rows = []
    declared = None
    for number, raw in enumerate(_read_text(path).splitlines(), start=1):
        if "=" in raw:
            key, _, value = raw.partition("=")
            if key.strip().lower() == "xypoints" and value.strip():
                try:
                    declared = int(value.strip())
                except ValueError:
                    raise ProfileError(f"{path.name}: XYPoints = {value.strip()!r} is not a whole number") from None
            continue
        if not raw.strip():
            continue
        m = _NUMBER_ROW.match(raw)
        if m is None:
            raise ProfileError(f"{path.name}: line {number} is not an X,Y point: {raw.strip()!r}")
        rows.append((float(m.group(1)), float(m.group(2))))
    if not rows:
        raise ProfileError(f"{path.name}: no X,Y points found in MiniProf file")
    if declared is not None and declared != len(rows):
        raise ProfileError(f"{path.name}: the header declares {declared} points (XYPoints), the file has "
                           f"{len(rows)} (cut short or edited?)")
    pts = np.array(rows)
    return pts[:, 0] * 1e-3, pts[:, 1] * 1e-3


def _csv(path: Path):
    rows = []
    for number, raw in enumerate(_read_text(path).splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        m = _NUMBER_ROW.match(line)
        if m is None:
            if rows:
                raise ProfileError(f"{path.name}: line {number} is not two numbers: {raw.strip()!r}")
            continue  # header line
        rows.append((float(m.group(1)), float(m.group(2))))
    if not rows:
        raise ProfileError(f"{path.name}: no numeric rows (expected two columns: lateral, height in mm)")
    pts = np.array(rows)
    return pts[:, 0] * 1e-3, pts[:, 1] * 1e-3


def read_profile(path, kind: str | None = None, mirror: bool = False, smoothing: float = 0.0) -> Profile:
    """Read a profile file into a :class:`Profile` (metres inside, the module's conventions).

    Formats, chosen by suffix:

    * ``.prr`` / ``.prw`` (SIMPACK rail / wheel): header settings shift, rotate, bounds, mirror and unit
      factor are applied; SIMPACK's z axis points down, so a rail's height is -z and a wheel's height
      (radius increase) is +z. The kind comes from the header ``type`` (0 rail, 1 wheel).
    * ``.ban`` (MiniProf): X, Y in mm, Y downwards; X is taken to run from the gauge side to the field side
      reversed (as in the Manchester benchmark file), so lateral = -X; a rail's height is -Y, a wheel's +Y.
    * ``.csv`` / ``.txt`` / ``.dat``: two columns lateral, height in mm in the module's conventions, optional
      header line, ``#`` comments, separated by commas, semicolons or blanks.

    ``mirror=True`` flips the lateral coordinate after reading (profiles of the other side of the track).
    A SIMPACK rail whose comment says it is "already canted" gets ``canted = True`` (:func:`says_canted`).
    """
    path = Path(path)
    if not path.is_file():
        raise ProfileError(f"profile file not found: {path}")
    suffix = path.suffix.lower()
    if suffix in (".prr", ".prw"):
        y, z, st = _simpack(path)
        y, z = _apply_simpack_settings(y, z, st)
        file_kind = {0.0: "rail", 1.0: "wheel"}.get(st.get("header.type"), "rail" if suffix == ".prr" else "wheel")
        if kind is not None and kind != file_kind:
            raise ProfileError(f"{path.name}: expected a {kind} profile, the file holds a {file_kind} profile")
        kind = file_kind
        lateral, height = y, (-z if kind == "rail" else z)
    elif suffix == ".ban":
        kind = kind or "rail"
        x, yv = _miniprof(path)
        lateral, height = -x, (-yv if kind == "rail" else yv)
    elif suffix in (".csv", ".txt", ".dat"):
        if kind is None:
            raise ProfileError(f"{path.name}: say whether this is a wheel or a rail profile")
        lateral, height = _csv(path)
    else:
        raise ProfileError(f"{path.name}: unknown profile format {suffix!r} (use .prr, .prw, .ban or .csv)")
    if mirror:
        lateral = -lateral
    profile = Profile(lateral, height, kind, path.stem, smoothing)
    if suffix in (".prr", ".prw") and kind == "rail":
        profile.canted = says_canted(str(st.get("comment", "")))
    return profile


# The canted marker of a SIMPACK comment such as 'UIC60 rail profile ... - already canted' (the Manchester
# benchmark's rail): "already canted", "already inclined", "pre-canted", "pre canted", "precanted", "pre-inclined"
_CANTED = re.compile(r"\b(?:already[\s-]+(?:canted|inclined)|pre[\s-]?(?:canted|inclined))\b", re.IGNORECASE)
# a marker's clause ends at , ; : . ( ) [ ] or a dash between blanks
_CLAUSE = re.compile(r"[,;:.()\[\]]|\s[-\u2013\u2014]\s")
_NEGATIONS = {"not", "no", "never", "neither", "nor", "without", "none", "nothing", "non", "un"}
# an answer after the marker: 'already canted: no', 'pre-canted = false'
_NEGATIVE_ANSWER = re.compile(r"\s*[:=]\s*[\"']?(?:no|false|n|0)\b", re.IGNORECASE)


def says_canted(comment: str) -> bool:
    """True if a profile file's comment says its rail is given canted: the marker (:data:`_CANTED`) counts
    unless one of the three words before it in its clause is a negation (not, no, never, neither, nor, without,
    a word ending in n't: 'not already canted', 'is not  already canted', 'neither already canted nor inclined',
    'not-already canted') or a negative answer follows it ('already canted: no')."""
    for m in _CANTED.finditer(comment):
        start = max((b.end() for b in _CLAUSE.finditer(comment, 0, m.start())), default=0)
        before = re.findall(r"[a-z']+", comment[start: m.start()].lower())[-3:]
        if any(w in _NEGATIONS or w.endswith("n't") for w in before) or _NEGATIVE_ANSWER.match(comment, m.end()):
            continue
        return True
    return False
