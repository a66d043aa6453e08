"""Influence products on a regular grid as FFT convolutions (memory O(n), time O(n log n)).

The displacement of element I due to piecewise-constant loads q_J on a regular grid depends on the element
offset only, u_I = sum_J a(I - J) q_J: a discrete linear convolution of the load field with the table of
influence numbers over offsets. Placing the table circularly in a period that holds each of its offsets once
(2 nx + 1 by 2 ny - 1), zero-padding the load to the same size and multiplying their real FFTs gives every u_I at once, exactly (to round-off), with no wrap-around reaching the
outputs (the standard method; e.g. Liu, Wang & Liu, Wear 243 (2000) 101, "A versatile method of discrete
convolution and FFT (DC-FFT) for contact analyses"). Dense products cost O(n^2) and their matrices O(m^2) memory; here the kernel's spectrum
takes O(n).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy import fft


@njit(cache=True)
def _scatter_pair(values, rows, cols, buf):
    """buf[k, rows[a], cols[a]] = values[k * m + a] for the m listed elements, k = 0, 1."""
    m = rows.size
    for a in range(m):
        buf[0, rows[a], cols[a]] = values[a]
        buf[1, rows[a], cols[a]] = values[m + a]


@njit(cache=True)
def _clear_pair(rows, cols, buf):
    for a in range(rows.size):
        buf[0, rows[a], cols[a]] = 0.0
        buf[1, rows[a], cols[a]] = 0.0


@njit(cache=True)
def _pair_product(sxx, sxy, syy, sx, sy, out):
    """out = [[xx, xy], [xy, yy]] (sx, sy), per frequency."""
    n0, n1 = sx.shape
    for i in range(n0):
        for j in range(n1):
            a, b, c = sxx[i, j], sxy[i, j], syy[i, j]
            u, v = sx[i, j], sy[i, j]
            out[0, i, j] = a * u + b * v
            out[1, i, j] = b * u + c * v


@njit(cache=True)
def _gather_pair(full, rows, cols, steady, out):
    """out[k * m + a] = full[k, rows[a], cols[a]] (minus the value one element further on, steady)."""
    m = rows.size
    for a in range(m):
        i, j = rows[a], cols[a]
        if steady:
            out[a] = full[0, i, j] - full[0, i + 1, j]
            out[m + a] = full[1, i, j] - full[1, i + 1, j]
        else:
            out[a] = full[0, i, j]
            out[m + a] = full[1, i, j]


class GridConvolution:
    """u = a * q on an (nx, ny) grid for one or more influence tables over element offsets.

    ``tables``: arrays (2 nx + 1, 2 ny - 1), entry [di + nx, dj + ny - 1] the influence at offset (di, dj) (the
    layout of :func:`contact.kalker.influence.influence_tables`, whose extra offsets +-nx allow products seen one
    element further on). ``shift`` (elements in x, 0 or 1): the field seen from x + shift dx.
    """

    def __init__(self, tables: dict, nx: int, ny: int, shift: int = 0):
        self.nx, self.ny, self.shift = int(nx), int(ny), int(shift)
        mi, mj = 2 * nx + 1, 2 * ny - 1
        # a circular convolution of period N >= 2 nx + 1 (x) and 2 ny - 1 (y) holds every offset of the table
        # once, so no wrap-around reaches the outputs (offsets -nx ... nx cover the windows shift 0 and 1)
        self.shape = (fft.next_fast_len(mi, real=True), fft.next_fast_len(mj, real=True))
        self.spectra = {}
        for name, table in tables.items():
            if table.shape != (mi, mj):
                raise ValueError(f"influence table {name} has shape {table.shape}, expected {(mi, mj)}")
            kernel = np.zeros(self.shape)
            kernel[:mi, :mj] = table
            # entry [di + nx, dj + ny - 1] to position (di mod N1, dj mod N2)
            kernel = np.roll(kernel, (-nx, -(ny - 1)), axis=(0, 1))
            self.spectra[name] = fft.rfft2(kernel)

    @property
    def nbytes(self) -> int:
        return sum(s.nbytes for s in self.spectra.values())

    def spectrum(self, field: np.ndarray) -> np.ndarray:
        """The real FFT of a load field (nx, ny) at the padded size (reusable over several tables)."""
        return fft.rfft2(field, self.shape)

    def apply(self, name: str, field_spectrum: np.ndarray) -> np.ndarray:
        """Displacement (nx, ny) from the table ``name`` and a load's :meth:`spectrum`."""
        return self.window(fft.irfft2(self.spectra[name] * field_spectrum, self.shape), self.shift)

    def tangential_full(self, load: np.ndarray) -> np.ndarray:
        """Both circular convolutions (2, *shape) of a tangential load (2, nx, ny) with the coupling
        [[xx, xy], [xy, yy]]: one forward and one inverse FFT of the stacked pair, from a zero-padded buffer kept
        between calls (a call's fixed cost in scipy.fft is about that of a 100 x 80 transform: stacked and
        pre-padded, the product takes 0.55 of the four separate transforms' time)."""
        buf = getattr(self, "_load_buffer", None)
        if buf is None:
            buf = self._load_buffer = np.zeros((2,) + self.shape)
        buf[:, :self.nx, :self.ny] = load
        return self._pair_inverse(fft.rfft2(buf))

    def _pair_inverse(self, spectrum: np.ndarray) -> np.ndarray:
        """The circular convolutions (2, *shape) of a stacked pair of load spectra with the 2 x 2 coupling."""
        sp = self.spectra
        product = np.empty_like(spectrum)
        _pair_product(sp["xx"], sp["xy"], sp["yy"], spectrum[0], spectrum[1], product)
        return fft.irfft2(product, self.shape)

    def tangential_at(self, values: np.ndarray, rows: np.ndarray, cols: np.ndarray, steady: bool) -> np.ndarray:
        """The tangential displacement (2m,) at m listed elements (grid rows and columns) due to a traction
        (2m,) on the same elements, stacked [x..., y...]: :meth:`tangential_full` with the scatter, the spectral
        product and the gather compiled (a matrix-free solver's product; called tens of times per solve).
        ``steady``: the displacement minus that seen one element further on (A - A(x + dx))."""
        buf = getattr(self, "_scatter_buffer", None)     # zero outside the elements of a call, between calls
        if buf is None:
            buf = self._scatter_buffer = np.zeros((2,) + self.shape)
        _scatter_pair(values, rows, cols, buf)
        try:
            spectrum = fft.rfft2(buf)
        finally:
            _clear_pair(rows, cols, buf)
        full = self._pair_inverse(spectrum)
        out = np.empty(values.size)
        _gather_pair(full, rows, cols, steady, out)
        return out

    def window(self, full: np.ndarray, shift: int) -> np.ndarray:
        """The (nx, ny) displacement (leading axes kept) seen from x + shift dx (shift 0 or 1) out of a
        circular convolution (:meth:`tangential_full`)."""
        return full[..., shift:self.nx + shift, :self.ny]


def normal_solve_fft(h: np.ndarray, conv: GridConvolution, self_compliance: float, area: float, force: float,
                     approach: float, force_control: bool, p: np.ndarray, tol: float, maxit: int):
    """Polonsky-Keer conjugate gradients for the normal problem (the algorithm of
    :func:`contact.kalker.normal.normal_solve`, there with dense products) with the products by FFT: for large grids.

    h (nx, ny) undeformed distance (m); the table "normal" of ``conv`` and its centre entry ``self_compliance``
    (m/Pa); ``force`` (N) prescribed if
    ``force_control``, else ``approach`` (m); p (nx, ny) starting pressure (Pa), a copy is returned.
    Returns (p, approach, iterations, converged)."""
    hh = np.asarray(h, dtype=float) - (0.0 if force_control else approach)
    p = np.array(p, dtype=float)
    if p.sum() <= 0.0:
        hmin = hh.min()
        span = max(hh.max() - hmin, 1e-30)
        low = hh <= hmin + 0.2 * span
        p = np.where(low, force / (area * np.count_nonzero(low)) if force_control else 1e6, 0.0)
    elif force_control:
        p *= force / (area * p.sum())     # a warm start of another force (see normal_solve)
    t = np.zeros_like(p)
    g_old, delta_flag, converged, gbar, it = 1.0, False, False, 0.0, 0
    for it in range(1, maxit + 1):
        contact = p > 0.0
        u = conv.apply("normal", conv.spectrum(p))
        gbar = float(np.mean((u + hh)[contact])) if contact.any() else 0.0
        g = u + hh - (gbar if force_control else 0.0)
        G = float(np.sum(g[contact] ** 2))
        ratio = G / g_old if (delta_flag and g_old > 0.0) else 0.0
        t = np.where(contact, g + ratio * t, 0.0)
        g_old = G
        r = conv.apply("normal", conv.spectrum(t))
        rbar = float(np.mean(r[contact])) if (force_control and contact.any()) else 0.0
        den = float(np.sum(((r - rbar) * t)[contact]))
        tau = float(np.sum((g * t)[contact])) / den if den != 0.0 else 0.0
        tau_new = tau if tau > 0.0 else 1.0 / self_compliance
        new = np.where(contact, np.maximum(p - tau * t, 0.0), 0.0)
        opening = ~contact & (g < 0.0)
        delta_flag = not opening.any()
        new[opening] = -tau_new * g[opening]
        p = new
        if force_control:
            total = p.sum()
            if total <= 0.0:
                break
            p *= force / (area * total)
        if contact.any():
            res = float(np.max(np.abs(g[contact])))
            scale = float(np.max(np.abs(u[contact])))
            if it > 1 and delta_flag and res <= tol * max(scale, 1e-30):
                converged = True
                break
    return p, (gbar if force_control else approach), it, converged

