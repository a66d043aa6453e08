"""Initial rail irregularity and roughness spectra.

Four ways to make the initial vertical irregularity z(x) (m) of the studied section, as in the seed thesis
(section 3.4.1) plus a lateral one:

* :func:`iso3095_realisation`: the ISO 3095 limit spectrum (``../shared/reference/iso3095_limit.csv``, 1/3-octave
  band levels in dB re 1 um): per band, sinusoids with seeded random phases whose rms sums to the band level;
  their wavelengths are whole fractions of the generated length and at least three DFT bins apart, so the
  spectrum of the realisation over that length reproduces the levels exactly, with or without a Hann window;
* :func:`harmonic_irregularity`: a list of wavelengths and amplitudes;
* :func:`read_irregularity`: a measured space-domain signal (CSV with columns x, z in m) resampled to the grid;
* :func:`lateral_irregularity`: an optional lateral shift of the rail profile with smooth longitudinal variation
  (a few long-wave sinusoids, seeded), for the rail surface.

Spectra: :func:`third_octave_levels` gives roughness levels L = 10 log10(z_rms^2 / (1 um)^2) in 1/3-octave
wavelength bands from the one-sided DFT power of the signal (Hann window with its energy correction for
measured signals; none for periodic realisations), :func:`transfer_function` the complex ratio of two signals'
spectra in fractional-octave bands (thesis eq. 4.1: H = dZ / R between rail irregularity and wear depth).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from corrsim.errors import ConfigError

REFERENCE_UM = 1e-6
THIRD_OCTAVE = 2.0 ** (1.0 / 3.0)


def default_iso3095_file() -> Path:
    """The shared reference limit spectrum (next to the project), or the copy packaged with corrsim."""
    from corrsim.defaults import DATA

    for candidate in (DATA.resolve().parents[2] / "shared" / "reference" / "iso3095_limit.csv",
                      DATA / "iso3095_limit.csv"):
        if candidate.is_file():
            return candidate
    raise ConfigError("ISO 3095 limit spectrum not found (corrsim/data/iso3095_limit.csv)")


def read_iso3095(path=None) -> tuple[np.ndarray, np.ndarray]:
    """Band centre wavelengths (m, decreasing) and limit levels (dB re 1 um) from the reference CSV."""
    path = Path(path) if path is not None else default_iso3095_file()
    rows = []
    try:
        with open(path, newline="") as fh:
            lines = [ln for ln in fh if not ln.startswith("#")]
        for row in csv.DictReader(lines):
            rows.append((float(row["wavelength_cm"]) * 1e-2, float(row["level_db"])))
    except (OSError, KeyError, ValueError) as exc:
        raise ConfigError(f"cannot read ISO 3095 limit spectrum {path}: {exc}") from None
    rows.sort(reverse=True)
    return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


def iso3095_bands(shortest: float = 0.02, longest: float = 0.64, path=None):
    """1/3-octave band centres (m) between ``shortest`` and ``longest`` with the ISO 3095 limit levels (dB) and
    a flag per band that is True where the level was extrapolated: the reference table ends at 40 cm, and the
    50 and 63 cm bands the thesis includes (2-64 cm) continue its long-wave slope (2.0 dB per band between
    25 and 40 cm) in a straight line."""
    wl, level = read_iso3095(path)
    centres = band_centres(shortest, longest, 3)
    log_wl = np.log10(wl)
    slope = (level[0] - level[3]) / (log_wl[0] - log_wl[3])          # dB per decade over the longest four
    inside = centres <= wl[0] * 1.03
    levels = np.where(inside, np.interp(np.log10(centres), log_wl[::-1], level[::-1]),
                      level[0] + slope * (np.log10(centres) - log_wl[0]))
    return centres, levels, ~inside


@dataclass
class Irregularity:
    """A vertical irregularity z(x) on a uniform grid (m), optionally with a lateral profile shift y(x) (m)."""

    x: np.ndarray
    z: np.ndarray
    y: np.ndarray | None = None
    description: str = ""

    @property
    def dx(self) -> float:
        return float(self.x[1] - self.x[0])

    def to_csv(self, path) -> Path:
        """Write ``x,z`` (and ``y``) columns in m, atomically."""
        from corrsim.store import atomic_write_text

        cols = [self.x, self.z] + ([self.y] if self.y is not None else [])
        header = "x,z" + (",y" if self.y is not None else "")
        body = "\n".join(",".join(f"{v:.10g}" for v in row) for row in zip(*cols))
        return atomic_write_text(Path(path), header + "\n" + body + "\n")


# Largest irregularity (m) a signal may hold: track geometry irregularities of tens of metres' wavelength reach
# tens of millimetres, rail roughness and corrugation micrometres to a few tenths of a millimetre (EN 13848,
# ISO 3095). Anything larger is not a rail and would overflow the spectra.
MAX_IRREGULARITY = 0.05


def _check_irregularity(values, what: str) -> None:
    values = np.asarray(values, dtype=float)
    if values.size and not np.max(np.abs(values)) <= MAX_IRREGULARITY:
        raise ConfigError(f"{what} reaches {np.max(np.abs(values)):.3g} m, beyond the {MAX_IRREGULARITY} m a rail "
                          "irregularity may have (track geometry: tens of mm; roughness: um to tenths of a mm)")


def _grid(length: float, dx: float) -> np.ndarray:
    if not (length > 0 and dx > 0 and length / dx >= 4):
        raise ConfigError(f"length ({length} m) and dx ({dx} m) must be positive with at least 4 samples")
    if length / dx > 5e7:
        raise ConfigError(f"{length / dx:.0f} samples is too many (length / dx > 5e7)")
    n = int(round(length / dx))
    return np.arange(n) * dx


def iso3095_realisation(length: float = 10.0, dx: float = 1e-3, seed: int = 0, shortest: float = 0.02,
                        longest: float = 0.64, components_per_band: int = 5, path=None) -> Irregularity:
    """A random irregularity whose 1/3-octave spectrum over ``length`` equals the ISO 3095 limit (2-64 cm)."""
    x = _grid(length, dx)
    n = x.size
    length = n * dx
    centres, levels, _ = iso3095_bands(shortest, longest, path)
    if 2 * dx >= shortest * 2 ** (-1 / 6):
        raise ConfigError(f"dx = {dx} m cannot resolve the shortest band ({shortest} m)")
    rng = np.random.default_rng(seed)
    z = np.zeros(n)
    for c, level in zip(centres, levels):
        lo, hi = c * 2 ** (-1 / 6), c * 2 ** (1 / 6)          # band edges in wavelength
        # whole numbers of cycles over the length strictly inside the band (one bin of margin when possible)
        m = np.arange(math.ceil(length / hi), math.floor(length / lo) + 1)
        m = m[(length / m > lo) & (length / m < hi)]
        inner = m[1:-1] if m.size > 2 else m
        if inner.size == 0:
            raise ConfigError(f"length {length} m too short for the {c * 100:.1f} cm band")
        # at least 3 bins apart: a Hann window spreads each component over its two neighbour bins, and
        # overlapping spreads of two components would interfere (phase-dependent band levels)
        pick = inner[::max(3, math.ceil(inner.size / components_per_band))]
        rms = REFERENCE_UM * 10 ** (level / 20)
        amplitude = rms * math.sqrt(2.0 / pick.size)
        phases = rng.uniform(0, 2 * np.pi, pick.size)
        for cycles, phase in zip(pick, phases):
            z += amplitude * np.sin(2 * np.pi * cycles * x / length + phase)
    return Irregularity(x, z, description=f"ISO 3095 limit realisation {shortest * 100:g}-{longest * 100:g} cm, "
                                          f"seed {seed}")


def harmonic_irregularity(wavelengths, amplitudes, length: float = 10.0, dx: float = 1e-3, seed: int = 0,
                          random_phase: bool = False) -> Irregularity:
    """Sum of sinusoids A_i sin(2 pi x / lambda_i + phase_i) (m); phases 0 unless ``random_phase`` (seeded)."""
    wavelengths = np.atleast_1d(np.asarray(wavelengths, dtype=float))
    amplitudes = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    if wavelengths.shape != amplitudes.shape or wavelengths.size == 0:
        raise ConfigError("give as many amplitudes as wavelengths (at least one)")
    if not (np.all(wavelengths > 2 * dx) and np.all(np.isfinite(amplitudes)) and np.all(amplitudes >= 0)):
        raise ConfigError(f"wavelengths must exceed 2 dx = {2 * dx} m and amplitudes be finite and >= 0")
    _check_irregularity(amplitudes.sum(), "the sum of the amplitudes")
    x = _grid(length, dx)
    phases = np.random.default_rng(seed).uniform(0, 2 * np.pi, wavelengths.size) if random_phase \
        else np.zeros(wavelengths.size)
    z = sum(a * np.sin(2 * np.pi * x / w + p) for w, a, p in zip(wavelengths, amplitudes, phases))
    return Irregularity(x, np.asarray(z, dtype=float), description="harmonic: " + ", ".join(
        f"{w * 100:g} cm x {a * 1e6:g} um" for w, a in zip(wavelengths, amplitudes)))


def read_irregularity(path, dx: float | None = None, length: float | None = None) -> Irregularity:
    """A measured irregularity from a CSV with header ``x,z`` (m), resampled linearly to ``dx`` (default: the
    file's mean spacing) from its first x, over ``length`` (default: the whole file)."""
    from contact.files import read_input_bytes

    path = Path(path)
    data = read_input_bytes(path, "roughness file", "table", ConfigError)
    try:
        lines = data.decode("utf-8").splitlines()
        reader = csv.DictReader(ln for ln in lines if not ln.startswith("#"))
        rows = [(float(r["x"]), float(r["z"])) for r in reader]
    except UnicodeDecodeError as exc:
        raise ConfigError(f"cannot read roughness file {path}: {exc}") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"roughness file {path}: needs numeric columns x,z ({exc})") from None
    if len(rows) < 4:
        raise ConfigError(f"roughness file {path}: fewer than 4 samples")
    x, z = np.array(rows).T
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        raise ConfigError(f"roughness file {path}: NaN or infinite values")
    if np.any(np.diff(x) <= 0):
        raise ConfigError(f"roughness file {path}: x must increase strictly")
    _check_irregularity(z, f"roughness file {path}: z")
    dx = float(dx) if dx else float(np.mean(np.diff(x)))
    span = x[-1] - x[0] if length is None else float(length)
    if span > x[-1] - x[0] + 1e-9:
        raise ConfigError(f"roughness file {path} covers {x[-1] - x[0]:.3f} m, less than {span} m")
    grid = _grid(span + dx, dx)[: int(round(span / dx)) + 1]
    return Irregularity(grid, np.interp(x[0] + grid, x, z), description=f"measured: {path.name}")


def lateral_irregularity(x, amplitude: float = 1e-3, wavelengths=(3.0, 5.0, 8.0), seed: int = 0) -> np.ndarray:
    """Lateral shift (m) of the rail profile along x: sinusoids of long ``wavelengths`` (m) with seeded random
    phases, scaled so the largest |shift| equals ``amplitude``."""
    if not (amplitude >= 0 and all(w > 0 for w in wavelengths)):
        raise ConfigError("lateral irregularity needs amplitude >= 0 and positive wavelengths")
    _check_irregularity(amplitude, "the lateral irregularity")
    rng = np.random.default_rng(seed)
    x = np.asarray(x, dtype=float)
    y = sum(np.sin(2 * np.pi * x / w + rng.uniform(0, 2 * np.pi)) for w in wavelengths)
    peak = np.max(np.abs(y))
    return amplitude * y / peak if peak > 0 else np.zeros_like(x)


def band_centres(shortest: float, longest: float, fraction: int = 3) -> np.ndarray:
    """Fractional-octave band centre wavelengths (m, decreasing): base-10 series 10^(k / (10 fraction / 3))."""
    per_decade = 10 * fraction / 3
    k = np.arange(math.floor(per_decade * math.log10(shortest)), math.ceil(per_decade * math.log10(longest)) + 1)
    c = 10.0 ** (k / per_decade)
    return c[(c >= shortest * 0.97) & (c <= longest * 1.03)][::-1]


def _spectrum(z: np.ndarray, dx: float, window: str):
    z = np.asarray(z, dtype=float) - np.mean(z)
    n = z.size
    if window == "hann":
        w = np.hanning(n)
        correction = n / np.sum(w ** 2)                 # keeps the mean-square value
    elif window == "none":
        w, correction = np.ones(n), 1.0
    else:
        raise ConfigError(f"unknown window {window!r} (hann or none)")
    spec = np.fft.rfft(z * w)
    wavenumber = np.arange(spec.size) / (n * dx)       # cycles per metre
    return spec, wavenumber, correction


def third_octave_levels(z, dx: float, shortest: float = 0.02, longest: float = 0.64, window: str = "hann",
                        fraction: int = 3):
    """Roughness level per fractional-octave band (dB re 1 um): centre wavelengths (m, decreasing) and levels.

    Band rms^2 = sum over the band's DFT bins of 2 |Z_k|^2 / N^2 (one-sided power), edges at centre *
    2^(+-1 / (2 fraction)); bands with no bin give NaN."""
    n = np.asarray(z).size
    if n < 4:
        raise ConfigError("a spectrum needs at least 4 samples")
    spec, wavenumber, correction = _spectrum(z, dx, window)
    power = 2.0 * np.abs(spec) ** 2 / n ** 2 * correction
    power[0] = 0.0
    if n % 2 == 0:
        power[-1] /= 2.0
    centres = band_centres(shortest, longest, fraction)
    half = 2.0 ** (1.0 / (2 * fraction))
    levels = np.full(centres.size, np.nan)
    for i, c in enumerate(centres):
        inside = (wavenumber > 1 / (c * half)) & (wavenumber <= half / c)
        if inside.any():
            ms = power[inside].sum()
            levels[i] = 10 * np.log10(ms / REFERENCE_UM ** 2) if ms > 0 else -np.inf
    return centres, levels


def transfer_function(input_signal, output_signal, dx: float, shortest: float = 0.02, longest: float = 0.64,
                      fraction: int = 12, window: str = "hann"):
    """Complex transfer function H = sum(Y X*) / sum(|X|^2) per fractional-octave band between an input (rail
    irregularity R) and an output (wear depth dZ) on the same grid (thesis eq. 4.1, 1/12-octave bands)."""
    x_spec, wavenumber, _ = _spectrum(input_signal, dx, window)
    y_spec, _, _ = _spectrum(output_signal, dx, window)
    centres = band_centres(shortest, longest, fraction)
    half = 2.0 ** (1.0 / (2 * fraction))
    h = np.full(centres.size, np.nan + 0j)
    # bands without input content (only rounding noise, < 1e-12 of the input's total power) have no H: NaN
    floor = 1e-12 * np.sum(np.abs(x_spec[1:]) ** 2)
    for i, c in enumerate(centres):
        inside = (wavenumber > 1 / (c * half)) & (wavenumber <= half / c)
        denominator = np.sum(np.abs(x_spec[inside]) ** 2)
        if inside.any() and denominator > floor:
            h[i] = np.sum(y_spec[inside] * np.conj(x_spec[inside])) / denominator
    return centres, h


def generate_irregularity(mode, wavelengths, amplitudes, from_file, length: float, dx: float, seed: int,
                          lateral: float, out) -> dict:
    """``corrsim roughness generate``: exactly one source (ISO 3095, wavelengths + amplitudes, or a file)."""
    sources = [mode == "iso3095", bool(wavelengths or amplitudes), from_file is not None]
    if sum(sources) != 1:
        raise ConfigError("choose exactly one of --iso3095, --wavelengths/--amplitudes, --from-file")
    if not (math.isfinite(length) and math.isfinite(dx)):
        raise ConfigError("length and dx must be finite")
    if not 0 <= seed < 2 ** 63:
        raise ConfigError(f"--seed must be a non-negative integer below 2^63, got {seed}")
    if sources[0]:
        irr = iso3095_realisation(length, dx, seed)
    elif sources[1]:
        if not (wavelengths and amplitudes):
            raise ConfigError("--wavelengths needs --amplitudes (and the other way round)")
        irr = harmonic_irregularity(wavelengths, amplitudes, length, dx, seed)
    else:
        irr = read_irregularity(from_file, dx, length)
    if lateral:
        irr.y = lateral_irregularity(irr.x, lateral, seed=seed)
    irr.to_csv(out)
    return {"file": str(out), "samples": int(irr.x.size), "length": float(irr.x.size * irr.dx), "dx": irr.dx,
            "rms": float(np.std(irr.z)), "description": irr.description}


def spectrum_report(path, shortest: float = 0.02, longest: float = 0.64, window: str = "hann") -> list:
    """``corrsim roughness spectrum``: [{"wavelength": m, "level_db": dB re 1 um}, ...] of an x,z CSV."""
    if not (0 < shortest < longest):
        raise ConfigError("band range needs 0 < shortest < longest")
    irr = read_irregularity(path)
    centres, levels = third_octave_levels(irr.z, irr.dx, shortest, longest, window)
    return [{"wavelength": float(c), "level_db": float(v)} for c, v in zip(centres, levels) if np.isfinite(v)]


def format_spectrum(rows: list) -> str:
    """1/3-octave levels (:func:`spectrum_report`) as a table for a person."""
    lines = []
    lines.append(f"{'wavelength (cm)':>16} {'level (dB re 1 um)':>20}")
    for r in rows:
        lines.append(f"{r['wavelength'] * 100:16.2f} {r['level_db']:20.2f}")
    return "\n".join(lines)
