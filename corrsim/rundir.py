"""The run directory of ``corrsim iterate``: its layout, manifest, resolved config and completed iterations.

Layout (every file written atomically; an iteration is complete when its ``summary.json`` exists)::

    config.toml          resolved study configuration: alone it describes and reproduces the run
    manifest.json        command, versions, seed, SHA-256 of every input file, what the study resolved
                         (profiles, inclinations, flexible wheelsets), derived run positions
    run_in/              corrsim simulate from run_in_start to the restart position (state.npz)
    iterations/0000/     rail.npz (initial rail state)
    iterations/0001/     dynamics/ (contacts.parquet, summary.json, ...), wear.npz (wear of one passage per
                         wheelset), rail.npz (after the update), spectra.json, summary.json
    summary.json         totals after the last iteration

Re-running on the same directory resumes after the last complete iteration; a directory made with another
configuration (or other input files) is refused before anything in it is touched.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import numpy as np

from .config import Config, load_config
from .errors import ConfigError
from .store import atomic_write_json, atomic_write_text

MANIFEST_VERSION = 2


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


def _results_relevant(config: Config) -> dict:
    """The config without what does not change results (the worker count may change on resume)."""
    d = config.to_dict()
    d["contact"].pop("workers")
    return d


class RunDirectory:
    """Paths and state of one iterate run directory."""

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
        return self.path / "iterations" / f"{k:04d}"

    def partial(self, k: int) -> Path:
        return self.path / "iterations" / f".{k:04d}.partial"

    def completed_iterations(self) -> int:
        k = 0
        while (self.iteration(k + 1) / "summary.json").exists():
            k += 1
        return k

    def is_initialised(self) -> bool:
        return self.config_file.exists()

    def load_config(self) -> Config:
        try:
            return load_config(self.config_file)
        except ConfigError as exc:
            raise ConfigError(f"{self.path}: its config.toml is unreadable ({exc})") from None

    def read_json(self, relative: str) -> dict:
        path = self.path / relative
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{self.path}: cannot read {relative} ({exc}); the run directory is damaged") from None

    def prepare(self, study, command: str, positions: dict) -> dict:
        """Create or check the directory for ``study``; returns the manifest. A directory of another config,
        or whose input files changed, is refused before anything in it is touched."""
        config = study.config
        hashes = study.input_hashes()
        if self.is_initialised():
            previous = self.load_config()
            mine, theirs = _results_relevant(config), _results_relevant(previous)
            if mine != theirs:
                diff = [f"{s}.{k}" for s, vals in mine.items() for k, v in vals.items()
                        if theirs.get(s, {}).get(k) != v]
                diff += [f"{s}.{k}" for s, vals in theirs.items() for k in vals if k not in mine.get(s, {})]
                raise ConfigError(f"{self.path} was made with a different config ({', '.join(diff)} differ); use "
                                  "another --out or the same options")
            manifest = self.read_json("manifest.json")
            saved = manifest.get("inputs", {})
            changed = [k for k, v in hashes.items() if k in saved and saved[k].get("sha256") != v["sha256"]]
            if changed:
                raise ConfigError(f"{self.path}: input file {hashes[changed[0]]['path']} ({changed[0]}) changed "
                                  "since the run began (its SHA-256 differs); use another --out")
            return manifest
        if self.path.exists() and any(p.name != "manifest.json" for p in self.path.iterdir()):
            raise ConfigError(f"{self.path} exists and is not a corrsim iterate run directory (no config.toml)")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create the run directory {self.path}: {exc.strerror or exc}") from None
        manifest = {"version": MANIFEST_VERSION, "command": command, "seed": config.study.seed,
                    "versions": versions(), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                    "inputs": hashes, "study": study.describe(), **positions}
        atomic_write_json(self.manifest_file, manifest)
        atomic_write_text(self.config_file, config.to_toml())        # last: marks the directory as initialised
        return manifest
