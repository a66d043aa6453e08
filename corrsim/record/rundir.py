"""The run directory of ``corrsim iterate``: its layout, manifest, resolved config and completed iterations.

Layout (every file written atomically; an iteration is complete when its ``summary.json`` exists)::

    config.toml          resolved study configuration: alone it describes and reproduces the run
    manifest.json        command, versions, seed, SHA-256 of every input file, what the study resolved
                         (profiles, inclinations, flexible wheelsets), derived run positions
    run_in/              corrsim simulate from the run-in start (manifest: run_in, run_in_from) to the restart
                         position (state.npz)
    iterations/0000/     rail.npz (initial rail state)
    iterations/0001/     dynamics/ (contacts.parquet, summary.json, ...), wear.npz (wear of one passage per
                         wheelset), rail.npz (after the update), spectra.json, summary.json
    summary.json         totals after the last iteration

Re-running on the same directory resumes after the last complete iteration; a directory made with another
configuration (or other input files) is refused before anything in it is touched.
"""

from __future__ import annotations

import json
import math
import platform
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from corrsim.study.config import load_config
from corrsim.study.schema import Config
from corrsim.errors import ConfigError
from corrsim.store import atomic_write_json, atomic_write_text

# 3: the car held at the study speed (a version-2 directory holds a coasting car's states and results);
# 4: the rails roll on their pads and the wheel load acts where it touches (other states, another track);
# 5: the steady-curving run-in; 6: the step scaled with the speed and a 1 m worn-profile transition by default
# (other steps and restart positions)
MANIFEST_VERSION = 6
LOCK_FILE = ".corrsim.lock"
_HELD: set = set()        # run directories this process holds (absolute paths): a nested hold is the same one


def versions() -> dict:
    """Versions of corrsim, Python and the numerical libraries (and Exudyn if present)."""
    import numba
    import scipy

    import corrsim

    out = {"corrsim": corrsim.__version__, "python": platform.python_version(), "numpy": np.__version__,
           "scipy": scipy.__version__, "numba": numba.__version__}
    try:
        import exudyn

        out["exudyn"] = exudyn.__version__
    except ImportError:
        pass
    return out


def results_relevant(config: Config) -> dict:
    """The config without what does not change results (the worker count may change on resume)."""
    d = config.to_dict()
    d["contact"].pop("workers")
    return d


def _lock_holder(lock: Path) -> str:
    """'process N' holding a flock on ``lock`` (from Linux's /proc/locks), or 'another process'."""
    import os

    try:
        inode = os.stat(lock).st_ino
        for line in Path("/proc/locks").read_text().splitlines():
            fields = line.split()
            if "FLOCK" in fields and fields[-3].rsplit(":", 1)[-1] == str(inode):
                return f"process {fields[-4]}"
    except (OSError, IndexError):
        pass
    return "another process"


def _same(a, b) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def _check_derived(path, manifest: dict, positions: dict, described: dict) -> None:
    """On resume: the manifest's derived values (run positions, what the study resolved) must be what the config
    gives now; an edited manifest would silently change the result (another end position, another wheel)."""
    fresh = json.loads(json.dumps({**positions, "study": described}))
    for key, value in fresh.items():
        if key not in manifest or not _same(manifest[key], value):
            raise ConfigError(f"{path}: manifest.json's {key} ({manifest.get(key)!r:.60}) is not what the config "
                              f"gives ({value!r:.60}): the run directory was edited or damaged; use another --out")


def read_checked_json(path, keys: tuple = (), kind: type = dict, where: str = "", name: str | None = None):
    """The one reader of a run directory's JSON files: ``path`` as JSON of type ``kind`` holding ``keys``, or
    one ConfigError line naming the file (truncated, of another type, a FIFO, too large: damaged)."""
    from contact.files import read_input_bytes

    name = name or str(path)
    damaged = "; the run directory is damaged"
    try:
        data = json.loads(read_input_bytes(path, name, "table", ConfigError).decode("utf-8"))
    except ConfigError as exc:
        raise ConfigError(f"{where}{exc}{damaged}") from None
    except (ValueError, RecursionError) as exc:
        reason = (str(exc).splitlines() or ["not JSON"])[0]
        raise ConfigError(f"{where}cannot read {name} ({reason}){damaged}") from None
    if not isinstance(data, kind):
        raise ConfigError(f"{where}cannot read {name} (a JSON {type(data).__name__}, not {kind.__name__}){damaged}")
    missing = [k for k in keys if k not in data]
    if missing:
        raise ConfigError(f"{where}cannot read {name} (no {missing[0]!r}){damaged}")
    return data


ITERATIONS = "iterations"        # the folder of the iterations: spelled here only


class RunDirectory:
    """Paths and state of one iterate run directory: every path of its layout is one of its methods."""

    def __init__(self, path):
        self.path = Path(path)

    @property
    def config_file(self) -> Path:
        return self.path / "config.toml"

    @property
    def manifest_file(self) -> Path:
        return self.path / "manifest.json"

    @property
    def run_in(self) -> Path:
        return self.path / "run_in"

    def iteration(self, k: int) -> Path:
        return self.path / ITERATIONS / f"{k:04d}"

    def rail_file(self, k: int) -> Path:
        """The rail after iteration ``k`` (0: the initial rail)."""
        return self.iteration(k) / "rail.npz"

    def wear_file(self, k: int) -> Path:
        """Iteration ``k``'s wear depth per wheelset and passage."""
        return self.iteration(k) / "wear.npz"

    def contacts_file(self, k: int) -> Path:
        """Iteration ``k``'s contact histories of the dynamics (1 mm samples over the section)."""
        return self.iteration(k) / "dynamics" / "contacts.parquet"

    def iteration_summary(self, k: int, keys: tuple = ()) -> dict:
        """Iteration ``k``'s ``summary.json``, checked (:meth:`read_json`)."""
        return self.read_json(f"{ITERATIONS}/{k:04d}/summary.json", keys)

    def partial(self, k: int) -> Path:
        return self.path / ITERATIONS / f".{k:04d}.partial"

    def completed_iterations(self) -> int:
        k = 0
        while (self.iteration(k + 1) / "summary.json").exists():
            k += 1
        return k

    def is_initialised(self) -> bool:
        return self.config_file.exists()

    def check_path(self) -> None:
        """The directory and the files it will hold can be made: no part of its path longer than a file name may
        be (255 bytes), nor the whole path with the deepest file of the layout (about 60 bytes) than 4095."""
        import os

        text = os.fsencode(os.path.abspath(self.path))
        longest = max(text.split(b"/"), key=len)
        if len(longest) > 255:
            raise ConfigError(f"--out {str(self.path)[:60]}...: a part of the path has {len(longest)} bytes, more "
                              "than the 255 a file name may have")
        if len(text) + 64 > 4095:
            raise ConfigError(f"--out {str(self.path)[:60]}...: the path has {len(text)} bytes; the run's files "
                              "would exceed the 4095 a path may have")

    def is_run_directory(self) -> bool:
        """Whether this is a ``corrsim iterate`` run directory (its config and manifest exist)."""
        return self.config_file.is_file() and self.manifest_file.is_file()

    def folder(self, relative: str) -> Path:
        """The folder ``relative`` inside this directory, made if missing; a file, a symbolic link or anything
        else in its place is refused (a write never leaves the run directory)."""
        path = self.path / relative
        if path.is_symlink() or (path.exists() and not path.is_dir()):
            raise ConfigError(f"{path} exists and is not a folder; move it away")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create {path}: {exc.strerror or exc}") from None
        return path

    @contextmanager
    def locked(self):
        """Hold this directory for one process: a second run, report, plan, validation or simulation writing
        into it is refused at once, naming the holder (every command that writes into a run directory holds it). The lock (``flock`` on the empty file ``.corrsim.lock``) ends with its process, however that
        ends, so a killed run never blocks the next; taking it writes nothing into a directory."""
        import fcntl

        import os

        key = os.path.abspath(self.path)
        if key in _HELD:                # this process holds it already (iterate writing its report): one owner
            yield self
            return
        created = not self.path.exists()
        lock = self.path / LOCK_FILE
        mine = False
        for _ in range(10):
            try:
                self.path.mkdir(parents=True, exist_ok=True)
                fh = open(lock, "a")
            except OSError as exc:
                raise ConfigError(f"cannot create the run directory {self.path}: {exc.strerror or exc}") from None
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                raise ConfigError(f"{self.path} is in use by {_lock_holder(lock)} (another corrsim run); wait for "
                                  "it to finish or use another --out") from None
            try:      # the file may have been unlinked by a holder that just left: lock the one at the path
                same = os.fstat(fh.fileno()).st_ino == os.stat(lock).st_ino
            except OSError:
                same = False
            if same:
                mine = True
                break
            fh.close()
        if not mine:
            raise ConfigError(f"cannot lock {lock}: it keeps being replaced")
        _HELD.add(key)
        try:
            yield self
        finally:
            _HELD.discard(key)
            if mine and not self.config_file.exists():     # nothing was made here: leave no trace
                lock.unlink(missing_ok=True)
                if created:
                    try:
                        self.path.rmdir()
                    except OSError:
                        pass
            fh.close()

    def load_config(self) -> Config:
        try:
            return load_config(self.config_file)
        except ConfigError as exc:
            raise ConfigError(f"{self.path}: its config.toml is unreadable ({exc})") from None

    def study(self):
        """The study of this run directory as data (:func:`corrsim.study.study.build_study` with the wheelsets its
        manifest recorded): the vehicle model its config names is never imported, so a run directory from
        someone else runs no code when it is read (``report``, ``validate --reference-run``)."""
        from corrsim.study.study import build_study

        config = self.load_config()
        manifest = self.read_json("manifest.json")
        recorded = manifest.get("study") if isinstance(manifest, dict) else None
        return build_study(config, recorded if recorded is not None else {}, str(self.path))

    def section_speed(self, k: int = 1, traffic_class: str | None = None) -> float:
        """The car's mean speed (m/s) over the section in iteration ``k`` (of ``traffic_class`` in a traffic mix),
        as its passage measured it: what every wavelength-frequency conversion of the run uses (a mechanism at
        f shows at V / f)."""
        speed = self.read_json(f"iterations/{k:04d}/summary.json").get("section_speed") or {}
        if traffic_class is not None:
            speed = speed.get(traffic_class) or {}
        if not isinstance(speed.get("mean"), (int, float)) or not speed["mean"] > 0:
            raise ConfigError(f"{self.path}: iteration {k} records no section speed (made before the car was held "
                              "at its speed: run it again)")
        return float(speed["mean"])

    def read_json(self, relative: str, keys: tuple = (), kind: type = dict):
        """A JSON file of this directory, checked: a regular file below its size limit, of JSON type ``kind``
        (an object by default) holding ``keys``; anything else is one line naming the file (damaged)."""
        return read_checked_json(self.path / relative, keys, kind, f"{self.path}: ", relative)

    def spectra(self, k: int) -> dict:
        """Iteration ``k``'s ``spectra.json``, its running band ``band_u`` checked: a finite position on the rail
        head (within 0.1 m of the profile origin), as the run wrote it."""
        data = self.read_json(f"{ITERATIONS}/{k:04d}/spectra.json", keys=("band_u",))
        band = data["band_u"]
        if isinstance(band, bool) or not isinstance(band, (int, float)) or not abs(band) < 0.1:
            raise ConfigError(f"{self.path}: iterations/{k:04d}/spectra.json's band_u ({band!r:.30}) is not a "
                              "position on the rail head; the run directory is damaged")
        return data

    def check_iterations(self, first: int, last: int) -> None:
        """The iteration folders ``first``..``last`` that a run will make: nothing but a folder (or nothing) may
        be in their place, nor in that of their hidden work folders."""
        for k in range(first, last + 1):
            for path in (self.iteration(k), self.partial(k)):
                if path.is_symlink() or (path.exists() and not path.is_dir()):
                    raise ConfigError(f"{self.path}: {path.relative_to(self.path)} is not a folder; the run "
                                      "directory is damaged (move it away to run on)")

    def prepare(self, study, command: str, positions: dict) -> dict:
        """Create or check the directory for ``study``; returns the manifest. A directory of another config,
        or whose input files changed, is refused before anything in it is touched."""
        config = study.config
        self.check_path()
        hashes = study.input_hashes()
        if self.is_initialised():
            # the version first: an earlier corrsim's config.toml resolves to other defaults today, and "made with a
            # different config" would name them instead of the reason
            manifest = self.read_json("manifest.json")          # a JSON object, or one line naming it
            if manifest.get("version") != MANIFEST_VERSION:
                raise ConfigError(f"{self.path} was made by an earlier corrsim (manifest version "
                                  f"{manifest.get('version')!r:.20}, this one writes {MANIFEST_VERSION}: before 3 "
                                  "the car coasted instead of holding its speed, before 4 the rails did not roll "
                                  "on their pads, before 5 the run-in always started on the tangent, before 6 every "
                                  "speed ran at the step of 30 km/h and the worn profile ramped in over 4 m); run "
                                  "it again in a new directory")
            previous = self.load_config()
            mine, theirs = results_relevant(config), results_relevant(previous)
            if mine != theirs:
                diff = [s for s in set(mine) | set(theirs) if not isinstance(mine.get(s, {}), dict)
                        or not isinstance(theirs.get(s, {}), dict)]          # the traffic mix: a list
                diff = [s for s in diff if mine.get(s) != theirs.get(s)]
                diff += [f"{s}.{k}" for s, vals in mine.items() if isinstance(vals, dict) for k, v in vals.items()
                         if theirs.get(s, {}).get(k) != v]
                diff += [f"{s}.{k}" for s, vals in theirs.items() if isinstance(vals, dict) for k in vals
                         if k not in mine.get(s, {})]
                raise ConfigError(f"{self.path} was made with a different config ({', '.join(diff)} differ); use "
                                  "another --out or the same options")
            _check_derived(self.path, manifest, positions, study.describe())
            saved = manifest.get("inputs", {})
            changed = [k for k, v in hashes.items() if k in saved and saved[k].get("sha256") != v["sha256"]]
            if changed:
                raise ConfigError(f"{self.path}: input file {hashes[changed[0]]['path']} ({changed[0]}) changed "
                                  "since the run began (its SHA-256 differs); use another --out")
            return manifest
        if self.path.exists() and any(p.name not in ("manifest.json", LOCK_FILE) for p in self.path.iterdir()):
            raise ConfigError(f"{self.path} exists and is not a corrsim iterate run directory (no config.toml)")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create the run directory {self.path}: {exc.strerror or exc}") from None
        manifest = {"version": MANIFEST_VERSION, "command": command, "seed": config.study.seed,
                    "versions": versions(), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                    "inputs": hashes, "study": study.describe(),
                    "dynamics": {"integrator": config.dynamics.integrator,
                                 # s, the largest step at the study speed (a traffic class at another speed: its own)
                                 "time_step": config.dynamics.step_at(config.study.speed),
                                 "sample_distance": config.dynamics.sample_distance},  # m of travel per sample
                    **positions}
        atomic_write_json(self.manifest_file, manifest)
        atomic_write_text(self.config_file, config.to_toml())        # last: marks the directory as initialised
        return manifest
