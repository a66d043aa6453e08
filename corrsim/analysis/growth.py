"""Growth over a run: the final summary of a run directory (worn volumes, band levels initial and final, the
dominant wavelength, growth per iteration) and the spread of growth over a traffic mix's classes."""

from __future__ import annotations

import numpy as np

from corrsim.analysis.spectra import kept, levels_of, rail_line
from corrsim.record.rundir import RunDirectory
from corrsim.study.rail_state import RailState


def class_growth(rail: RailState, side: int, band: float, passes: int, per_class: dict, roughness) -> dict:
    """Per traffic class, the growth (dB) of each 1/3-octave level over one iteration had all its ``passes``
    been of that class: levels of the rail plus the class's own wear per passage (all wheelsets, not weighted by
    its share) times ``passes``, less the levels before. The spread over the classes is the spread of growth a
    traffic mix or an input distribution implies (None where a band has no content)."""
    from corrsim.analysis.roughness import third_octave_levels

    keep = kept(rail)
    _, before = third_octave_levels(rail_line(rail, side, band)[keep], rail.dx, roughness.shortest, roughness.longest)
    out = {}
    for name, (_, mine) in per_class.items():
        alone = rail.copy()
        alone.wear[side] = alone.wear[side] + passes * sum(mine.values())
        _, after = third_octave_levels(rail_line(alone, side, band)[keep], rail.dx, roughness.shortest,
                                       roughness.longest)
        out[name] = [float(g) if np.isfinite(g) else None for g in after - before]
    return out


def growth_spread(specs: list, shares: dict, initial: np.ndarray, wavelengths: np.ndarray) -> dict:
    """The spread of roughness growth over a traffic mix's classes: per class and band the mean growth per
    iteration (dB) of the class alone (:func:`class_growth`, from each iteration's rail), beside the mix's;
    at the mix's dominant band (largest growth) the classes' minimum, maximum, share-weighted mean and standard
    deviation."""
    import warnings

    names = list(shares)
    with warnings.catch_warnings():          # a band without content in every iteration stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        per_class = {n: np.nanmean([[np.nan if g is None else g for g in s["class_growth_db"][n]] for s in specs],
                                   axis=0) for n in names}
    mix = (levels_of(specs[-1]) - initial) / len(specs)
    out = {"wavelength": [float(w) for w in wavelengths],
           "mix_db_per_iteration": [float(g) if np.isfinite(g) else None for g in mix],
           "classes_db_per_iteration": {n: [float(g) if np.isfinite(g) else None for g in v]
                                        for n, v in per_class.items()}}
    if np.any(np.isfinite(mix)):
        j = int(np.nanargmax(mix))
        at = np.array([per_class[n][j] for n in names])
        w = np.array([shares[n] for n in names])
        ok = np.isfinite(at)                 # a class without content in that band counts out
        if ok.any():
            at, w = at[ok], w[ok]
            mean = float(np.sum(w * at) / np.sum(w))
            out["dominant_band"] = {"wavelength": float(wavelengths[j]), "mix_db_per_iteration": float(mix[j]),
                                    "min_db_per_iteration": float(np.min(at)),
                                    "max_db_per_iteration": float(np.max(at)), "mean_db_per_iteration": mean,
                                    "std_db_per_iteration": float(np.sqrt(np.sum(w * (at - mean) ** 2) / np.sum(w))),
                                    "classes": int(ok.sum())}
    return out


def final_summary(study, run: RunDirectory, results: list) -> dict:
    """Totals over the completed iterations (``results``, :class:`corrsim.record.results.IterationResult` in order) of the
    :class:`corrsim.study.study.Study` ``study`` run in ``run``: wear per wheelset, leading/trailing ratio,
    band levels initial and final, dominant wavelength (largest level growth), growth per iteration,
    timings."""
    config = study.config
    n = len(results)
    specs = [run.spectra(k) for k in range(1, n + 1)]
    summary = {"iterations": n, "passes": n * config.study.passes_per_iteration, "complete": n == config.iterations,
               "timings": {"dynamics_s": sum(r.timings["dynamics_s"] for r in results),
                           "reevaluation_s": sum(r.timings["reevaluation_s"] for r in results)},
               "skipped_steps": sum(r.skipped_steps for r in results),
               "reevaluated_steps": sum(r.reevaluated_steps for r in results)}
    if (run.run_in / "summary.json").exists():
        summary["timings"]["run_in_s"] = run.read_json("run_in/summary.json").get("wall_time_s", 0.0)
    if not results:
        return summary
    per_ws = {}
    for r in results:
        for w, v in r.wear_volume_per_passage.items():
            per_ws[w] = per_ws.get(w, 0.0) + v * config.study.passes_per_iteration
    summary["wear_volume"] = per_ws
    if any(r.classes for r in results):          # a traffic mix: each class's worn volume (weighted by its share)
        classes = {}
        for r in results:
            for name, c in r.classes.items():
                entry = classes.setdefault(name, {"share": c["share"], "wear_volume": {}})
                for w, v in c["wear_volume_per_passage"].items():
                    entry["wear_volume"][w] = entry["wear_volume"].get(w, 0.0) + \
                        c["share"] * v * config.study.passes_per_iteration
        summary["classes"] = classes
        # the spread the mix implies: each class's worn volume per passage of its own (not share-weighted)
        own = {name: sum(c["wear_volume"].values()) / (c["share"] * summary["passes"]) for name, c in classes.items()}
        shares = {name: c["share"] for name, c in classes.items()}
        summary["class_spread"] = {"wear_volume_per_passage_min": min(own.values()),
                                   "wear_volume_per_passage_max": max(own.values()),
                                   "wear_volume_per_passage_mean": sum(shares[n] * v for n, v in own.items())}
    ws = sorted(per_ws, key=int)
    if len(ws) >= 2 and per_ws[ws[1]] > 0:
        summary["leading_trailing_wear_ratio"] = per_ws[ws[0]] / per_ws[ws[1]]
    from corrsim.analysis.roughness import third_octave_levels

    rail = RailState.load(run.rail_file(0))
    band = specs[0]["band_u"]
    keep = kept(rail)
    c, initial = third_octave_levels(rail_line(rail, study.studied_side, band)[keep], rail.dx,
                                     config.roughness.shortest, config.roughness.longest)
    final = levels_of(specs[-1])
    growth = final - initial
    if "classes" in summary and all("class_growth_db" in s for s in specs):
        summary["class_spread"]["growth"] = growth_spread(
            specs, {n: c["share"] for n, c in summary["classes"].items()}, initial, c)
    summary["band_levels"] = [{"wavelength": float(w), "initial_db": float(a), "final_db": float(b)}
                              for w, a, b in zip(c, initial, final) if np.isfinite(a) and np.isfinite(b)]
    if np.any(np.isfinite(growth)):
        summary["dominant_wavelength"] = float(c[int(np.nanargmax(growth))])
        summary["growth_per_iteration_db"] = [float(np.nanmax(levels_of(s) - initial)) for s in specs]
    summary["max_wear_depth"] = results[-1].max_wear_depth
    return summary
