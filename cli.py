"""The ``corrsim`` command line: parse, call one library function, print. Input errors exit with code 2."""

from __future__ import annotations

import os
import sys


def _interrupted_hook(kind, value, traceback):
    """Ctrl-C at any moment, also while the modules load: one line and exit code 130 (128 + SIGINT), no
    traceback; every other uncaught exception as Python shows it."""
    if issubclass(kind, KeyboardInterrupt):
        sys.stderr.write("error: interrupted\n")
        sys.stderr.flush()
        os._exit(130)
    sys.__excepthook__(kind, value, traceback)


sys.excepthook = _interrupted_hook
os.environ.setdefault("MPLBACKEND", "Agg")     # the commands write figures to files and never open a window

import json  # noqa: E402  (after the hook: an interrupt while these load is one line too)
import warnings  # noqa: E402

import click  # noqa: E402

from contact.errors import ConvergenceError, InputError  # noqa: E402
from corrsim import defaults  # noqa: E402  (plain values: loads nothing else)
from models.errors import DynamicsError  # noqa: E402


def _error_line(message: str, caught: list) -> str:
    """The one ``error:`` line of a failed command; a numerical warning raised on the way becomes part of it
    (it often says why: an overflow of a value out of range)."""
    line = " ".join(f"error: {message}".split("\n"))
    if caught:
        line += f" (after a warning: {' '.join(str(caught[0].message).split())})"
    return line


class _Group(click.Group):
    """Turns every input error raised below into one line on stderr and exit code 2."""

    def invoke(self, ctx):
        # warnings (numpy's RuntimeWarnings on the way to an error) never print lines of their own
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                return super().invoke(ctx)
            except InputError as exc:
                click.echo(_error_line(str(exc), caught), err=True)
                sys.exit(2)
            except ConvergenceError as exc:          # not the user's input: a solver gave up
                click.echo(_error_line(f"{exc} (a solver did not converge)", caught), err=True)
                sys.exit(1)
            except DynamicsError as exc:             # nor is a derailment: the study ran, the vehicle did not
                click.echo(_error_line(str(exc), caught), err=True)
                sys.exit(1)
            except OSError as exc:      # a path the system refuses (a name too long, a file as a folder): input
                where = f" {exc.filename!r:.120}" if exc.filename is not None else ""
                click.echo(_error_line(f"cannot use{where}: {exc.strerror or exc}", caught), err=True)
                sys.exit(2)
            except ValueError as exc:
                if "null byte" not in str(exc):
                    raise
                click.echo(_error_line("a path holds a NUL character", caught), err=True)
                sys.exit(2)

    def main(self, *args, **kwargs):
        """The program (``args`` from the command line): once its outcome is printed, a Ctrl-C while the
        interpreter shuts down is ignored, so the exit code is the command's."""
        try:
            return self._main(*args, **kwargs)
        finally:
            if not args and "args" not in kwargs:          # run as the program, not from a test's runner
                import signal

                signal.signal(signal.SIGINT, signal.SIG_IGN)

    def _main(self, *args, **kwargs):
        # click's own usage errors (bad option values, missing arguments) as one line too
        try:
            return super().main(*args, standalone_mode=False, **kwargs)
        except KeyboardInterrupt:
            click.echo("error: interrupted", err=True)
            sys.exit(130)
        except click.UsageError as exc:
            if type(exc).__name__ == "NoArgsIsHelpError":  # bare `corrsim`: show the help
                click.echo(exc.ctx.get_help())
                sys.exit(0)
            where = f" ({exc.ctx.command_path})" if exc.ctx else ""
            click.echo(f"error: {exc.format_message()}{where}", err=True)
            sys.exit(2)
        except click.exceptions.Abort as exc:
            if isinstance(exc.__cause__, KeyboardInterrupt):
                click.echo("error: interrupted", err=True)
                sys.exit(130)
            click.echo("error: aborted", err=True)
            sys.exit(1)


def _json(obj) -> None:
    click.echo(json.dumps(obj, indent=2, default=float, allow_nan=False))


def json_option(what: str = "the result as one JSON object"):
    """The ``--json`` flag of every command that prints a result."""
    return click.option("--json", "as_json", is_flag=True, help=f"Print {what}.")


def _result(obj, as_json: bool, text=None) -> None:
    """Print a command's result in the one style of the command line: JSON with ``--json``, else lines for a
    person (``text(obj)``, or :func:`corrsim.text.format_result`)."""
    if as_json:
        _json(obj)
        return
    if text is None:
        from corrsim.text import format_result as text
    click.echo(text(obj))


@click.group(cls=_Group)
@click.version_option(package_name="corrsim")
def main():
    """corrsim: rail corrugation growth on curves (SI units everywhere)."""


@main.group(cls=_Group)
def contact():
    """Single contact problems and wheel-rail contact geometry."""


@contact.command("solve")
@click.argument("case", type=click.Path(dir_okay=False))
@json_option()
@click.option("--fields", type=click.Path(dir_okay=False), help="Write the element fields to this .npz (kalker).")
def contact_solve(case, as_json, fields):
    """Solve the contact problem described in CASE.toml."""
    from corrsim.cases.contact_case import format_case_result, solve_case_file

    _result(solve_case_file(case, fields), as_json, format_case_result)


@contact.command("geometry")
@click.option("--rail", type=click.Path(dir_okay=False), help="Rail profile (.prr, .ban, .csv); default 50E3.")
@click.option("--wheel", type=click.Path(dir_okay=False), help="Wheel profile (.prw, .ban, .csv); default S1002.")
@click.option("--inclination", type=float,
              help="Rail inclination (slope)  [default: 0.025, or 0 for a rail file that says it is canted].")
@click.option("--gauge", type=float, default=1.435, show_default=True, help="Track gauge (m).")
@click.option("--flange-back", type=float, default=1.360, show_default=True, help="Flange back distance (m).")
@click.option("--nominal-radius", type=float, default=0.4125, show_default=True, help="Nominal rolling radius (m).")
@click.option("--shifts", default="-0.010:0.010:0.001", show_default=True,
              help="Lateral shifts START:STOP:STEP (m), + towards the right rail.")
@click.option("--yaw", type=float, default=0.0, show_default=True, help="Wheelset yaw angle (rad).")
@click.option("--mirror-rail", is_flag=True, help="Flip the rail file's lateral axis (field side must be +).")
@click.option("--mirror-wheel", is_flag=True, help="Flip the wheel file's lateral axis (flange must be -).")
@json_option("a JSON list of rows")
def contact_geometry(rail, wheel, inclination, gauge, flange_back, nominal_radius, shifts, yaw, mirror_rail,
                     mirror_wheel, as_json):
    """Contact points, rolling radii and contact angles of a wheelset over lateral shift."""
    from corrsim.cases.geometry_report import format_table, geometry_report

    rows, conicity = geometry_report(rail, wheel, inclination, gauge, flange_back, nominal_radius, shifts, yaw,
                                     mirror_rail, mirror_wheel)
    _result(rows, as_json, lambda rows: format_table(rows, conicity))


@main.group(cls=_Group)
def modes():
    """Modal analyses: the flexible wheelset and the coupled vehicle-track system."""


@modes.command("wheelset")
@click.option("--modes", "n_modes", type=int, default=12, show_default=True, help="Number of flexible modes.")
@click.option("--axle-box-mass", type=float, default=0.0, show_default=True,
              help="kg per axle box, lumped on the journals (the vehicle parameter axle_box_mass).")
@json_option()
def modes_wheelset(n_modes, axle_box_mass, as_json):
    """Mass, inertia and free-free flexible modes (with shape labels) of the FE wheelset."""
    from corrsim.analysis.modes import format_wheelset, wheelset_report

    rep = wheelset_report(n_modes, axle_box_mass=axle_box_mass)
    _result(rep, as_json, format_wheelset)


@modes.command("coupled")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), help="Study configuration (TOML).")
@click.option("--rigid", is_flag=True, default=None, help="All wheelsets rigid.")
@click.option("--from-state", type=click.Path(exists=True, file_okay=False),
              help="Linearise about the restart state of a corrsim simulate run directory (of the same study).")
@click.option("--model", help=f"Vehicle model: .py file, module name or entry point  [default: {defaults.MODEL}].")
@click.option("--friction", type=float, help=f"Wheel-rail friction coefficient  [default: {defaults.FRICTION:g}].")
@click.option("--speed", type=float, help=f"Speed (km/h)  [default: {defaults.SPEED:g}].")
@click.option("--max-frequency", type=float, default=1000.0, show_default=True, help="Highest mode listed (Hz).")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False),
              help="Draw each listed mode's shape (axle line and wheels, rails, sleeper) as one PNG in this folder.")
@json_option()
def modes_coupled(config_file, rigid, from_state, model, friction, speed, max_frequency, plot_dir, as_json):
    """Eigenfrequencies, damping and contact shares of the vehicle-track system linearised in steady curving."""
    import math

    if not (math.isfinite(max_frequency) and max_frequency > 1.0):      # modes are listed from 1 Hz up
        raise click.BadParameter(f"must be a finite frequency above 1 Hz (the lowest mode listed), got "
                                 f"{max_frequency}", param_hint="'--max-frequency'")
    from corrsim.analysis.modes import coupled_report, format_coupled
    from corrsim.study.study import study_from

    study = study_from(config_file, {"study": {"model": model, "friction": friction, "speed": speed,
                                               "flexible": False if rigid else None}})
    if plot_dir is not None:                     # the folder before the linearisation: a bad one costs no minutes
        from pathlib import Path

        if Path(plot_dir).exists() and not Path(plot_dir).is_dir():
            raise click.BadParameter(f"{plot_dir} exists and is not a folder", param_hint="'--plot'")
    rep = coupled_report(study, from_state, max_frequency=max_frequency)
    if plot_dir is not None:
        from corrsim.figures.modes import write_mode_shapes

        rep["figures"] = write_mode_shapes(rep, plot_dir)
    _result(rep, as_json, format_coupled)


@main.group(cls=_Group)
def track():
    """Moving track model: receptance and calibration."""


@track.command("receptance")
@click.option("--config", "config_file", type=click.Path(dir_okay=False),
              help="Study configuration (TOML) whose [track_model] to use  [default: the reference track].")
@json_option()
def track_receptance(config_file, as_json):
    """Vertical, lateral and cross (lateral load, vertical response) rail receptance, 10-600 Hz, and the
    track's modes."""
    from corrsim.studies.receptance import format_receptance, receptance_report, study_track

    _result(receptance_report(params=study_track(config_file)), as_json, format_receptance)


@track.command("calibrate")
@click.argument("measured", required=False, type=click.Path(dir_okay=False))
@click.option("--targets", type=click.Path(dir_okay=False),
              help="Fit to a table of model-property targets (TOML) instead of a measured receptance; "
                   "'thesis' for the seed thesis' targets shipped with corrsim.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False),
              help="Start from this study's [track_model] (and keep its geometry)  [default: the reference track].")
@click.option("--out", type=click.Path(dir_okay=False),
              help="Also write the fitted parameters as a TOML file for a study's [track_model] file.")
@json_option()
def track_calibrate(measured, targets, config_file, out, as_json):
    """Fit the track parameters to MEASURED.csv (frequency, vertical/lateral magnitude and phase), or to the
    model-property targets of --targets (receptance peaks of the track, modes of the vehicle-track system
    linearised in steady curving)."""
    if (measured is None) == (targets is None):
        raise click.UsageError("give a measured receptance file or --targets, one of them")
    if out is not None:                      # the output before the fit: a bad --out costs no minutes
        from corrsim.store import writable_file

        writable_file(out)
    if targets is not None:
        from corrsim.study.study import study_from
        from corrsim.studies.track_calibration import THESIS_TARGETS, targets_report

        path = THESIS_TARGETS if targets == "thesis" else targets
        _result(targets_report(path, study_from(config_file), out), as_json)
        return
    from corrsim.studies.receptance import calibration_report, study_track

    _result(calibration_report(measured, out, study_track(config_file)), as_json)


@main.command("simulate")
@click.option("--config", "config_file", type=click.Path(dir_okay=False),
              help="Study configuration (TOML): track, profiles, material, track model, vehicle.")
@click.option("--model", help=f"Vehicle model: .py file, module name or entry point  [default: {defaults.MODEL}].")
@click.option("--friction", type=float, help=f"Wheel-rail friction coefficient  [default: {defaults.FRICTION:g}].")
@click.option("--speed", type=float, help=f"Speed (km/h)  [default: {defaults.SPEED:g}].")
@click.option("--from", "start", type=float, default=175.0, show_default=True, help="Start position (m).")
@click.option("--to", type=float, default=205.0, show_default=True, help="End position (m).")
@click.option("--from-state", type=click.Path(), help="Continue from a run directory's state.npz.")
@click.option("--restart-at", type=float, default=190.0, show_default=True, help="Where to write state.npz (m).")
@click.option("--step", type=float,
              help="Largest time step (s); shortened to a whole number of steps per sample  "
                   "[default: the study's dynamics.time_step; 0, its integrator's stable step at the speed].")
@click.option("--rigid", is_flag=True, default=None, help="All wheelsets rigid.")
@click.option("--rigid-track", is_flag=True, default=None, help="Rigid rails instead of the moving track model.")
@click.option("--record-from", type=float, help="Record contact histories from this position on (m).")
@click.option("--rail-surface", type=click.Path(dir_okay=False),
              help="Rail surface (.npz: x0, dx, y0, dy, dz[2, nx, ny], m) seen by the wheels.")
@click.option("--steady-start", is_flag=True,
              help="Start in steady curving: the study's section.relax_length (m) of relaxation damping at "
                   "section.relax_rate (1/s), then free (needs constant curvature under the car).")
@click.option("--out", required=True, type=click.Path(file_okay=False), help="Run directory.")
@json_option()
def simulate_cmd(config_file, model, friction, speed, start, to, from_state, restart_at, step, rigid, rigid_track,
                 record_from, rail_surface, steady_start, out, as_json):
    """One passage of the vehicle on the study's curve; writes contacts.parquet, summary.json, state.npz."""
    from corrsim.run.simulate import simulate
    from corrsim.study.study import study_from

    study = study_from(config_file, {"study": {"model": model, "friction": friction, "speed": speed,
                                               "flexible": False if rigid else None},
                                     "dynamics": {"time_step": step},
                                     "track_model": {"moving": False if rigid_track else None}})
    relax = {}
    if steady_start:
        from corrsim.run.simulate import steady_start_options

        relax = steady_start_options(study, start)
    res = simulate(study, out, start, to, from_state, restart_at, record_from=record_from,
                   rail_surface=rail_surface, **relax)
    _result(res, as_json)


@main.group(cls=_Group)
def roughness():
    """Initial rail roughness: generate a realisation, print a spectrum."""


def _float_list(text, name):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"{name} must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise click.BadParameter(f"{name} is empty")
    return values


@roughness.command("generate")
@click.option("--iso3095", "mode", flag_value="iso3095", help="ISO 3095 limit spectrum (2-64 cm), random phases.")
@click.option("--wavelengths", help="Comma-separated wavelengths (m), with --amplitudes.")
@click.option("--amplitudes", help="Comma-separated amplitudes (m), one per wavelength.")
@click.option("--from-file", "from_file", type=click.Path(dir_okay=False), help="Measured x,z CSV (m) to resample.")
@click.option("--length", type=float, default=10.0, show_default=True, help="Length of the signal (m).")
@click.option("--dx", type=float, default=0.001, show_default=True, help="Sample spacing (m).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random phases.")
@click.option("--lateral", type=float, default=0.0, show_default=True,
              help="Also a lateral profile shift of this largest amplitude (m), smooth along x (column y).")
@click.option("--out", required=True, type=click.Path(dir_okay=False), help="CSV file to write (x,z in m).")
@json_option()
def roughness_generate(mode, wavelengths, amplitudes, from_file, length, dx, seed, lateral, out, as_json):
    """Write a rail irregularity realisation as a CSV with header x,z (m)."""
    from corrsim.analysis.roughness import generate_irregularity

    res = generate_irregularity(mode, wavelengths and _float_list(wavelengths, "--wavelengths"),
                                amplitudes and _float_list(amplitudes, "--amplitudes"), from_file, length, dx, seed,
                                lateral, out)
    _result(res, as_json)


@roughness.command("spectrum")
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--shortest", type=float, default=0.02, show_default=True, help="Shortest band centre (m).")
@click.option("--longest", type=float, default=0.64, show_default=True, help="Longest band centre (m).")
@click.option("--window", type=click.Choice(["hann", "none"]), default="hann", show_default=True)
@json_option("a JSON list of rows")
def roughness_spectrum(path, shortest, longest, window, as_json):
    """Roughness level in 1/3-octave bands (dB re 1 um) of an x,z CSV (m)."""
    from corrsim.analysis.roughness import format_spectrum, spectrum_report

    _result(spectrum_report(path, shortest, longest, window), as_json, format_spectrum)


@main.command("iterate")
@click.option("--passes", type=int, help=f"Train passages in total  [default: {defaults.PASSES}].")
@click.option("--passes-per-iteration", type=int, help=f"Passages per iteration (wear multiplier)  [default: {defaults.PASSES_PER_ITERATION}].")
@click.option("--friction", type=float, help=f"Wheel-rail friction coefficient  [default: {defaults.FRICTION:g}].")
@click.option("--speed", type=float, help=f"Speed (km/h)  [default: {defaults.SPEED:g}].")
@click.option("--model", help=f"Vehicle model: .py file, module name or entry point  [default: {defaults.MODEL}].")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), help="Study configuration (TOML).")
@click.option("--seed", type=int, help=f"Seed of the initial roughness  [default: {defaults.SEED}].")
@click.option("--rigid", is_flag=True, default=None, help="All wheelsets rigid.")
@click.option("--out", default="corrsim-run", show_default=True, type=click.Path(file_okay=False),
              help="Run directory (re-running the same command resumes it).")
@click.option("--dry-run", is_flag=True, help="Check the study and print its plan; run and write nothing.")
@click.option("--scheduler", help="Dask scheduler address (tcp://host:8786), or 'local': the traffic classes (or "
              "the re-evaluation's jobs) of each iteration on that cluster; workers elsewhere need the run "
              "directory on a shared file system.")
@json_option()
def iterate_cmd(passes, passes_per_iteration, friction, speed, model, config_file, seed, rigid, out, dry_run,
                scheduler, as_json):
    """Predict roughness growth: run-in, then dynamics -> contact re-evaluation -> wear -> rail update."""
    from corrsim.run.iterate import plan_iterate, run_iterate
    from corrsim.study.study import study_from

    values = {"passes": passes, "passes_per_iteration": passes_per_iteration, "friction": friction, "speed": speed,
              "model": model, "seed": seed, "flexible": False if rigid else None}
    study = study_from(config_file, {"study": values})
    if dry_run:
        _result(plan_iterate(study, out), as_json)
        return
    _result(run_iterate(study, out, " ".join(["corrsim"] + sys.argv[1:]), scheduler=scheduler), as_json)


@main.command("sweep")
@click.option("--friction", help="Comma-separated friction coefficients, e.g. 0.2,0.3,0.4,0.6.")
@click.option("--speed", help="Comma-separated speeds (km/h).")
@click.option("--passes", help="Comma-separated total passage counts.")
@click.option("--passes-per-iteration", help="Comma-separated passages per iteration.")
@click.option("--seed", help="Comma-separated roughness seeds.")
@click.option("--set", "settings", multiple=True, metavar="SECTION.KEY=V1,V2",
              help="Any value of the study config, e.g. track_model.pad_stiffness_lateral=60e6,90e6 (repeatable).")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), help="Base study configuration (TOML).")
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True,
              help="Parallel runs on this machine (1-64, as contact.workers).")
@click.option("--scheduler", help="Dask scheduler address (tcp://host:8786), or 'local' for a LocalCluster.")
@click.option("--out", default="corrsim-sweep", show_default=True, type=click.Path(file_okay=False),
              help="Directory of the run directories.")
@json_option()
def sweep_cmd(friction, speed, passes, passes_per_iteration, seed, settings, config_file, workers, scheduler, out,
              as_json):
    """Independent corrsim iterate runs over parameter lists, on a process pool or a Dask cluster."""
    from corrsim.study.config import load_config
    from corrsim.studies.sweep import parse_list, parse_settings, run_sweep

    values = {"friction": parse_list(friction, float, "friction"), "speed": parse_list(speed, float, "speed"),
              "passes": parse_list(passes, int, "passes"),
              "passes_per_iteration": parse_list(passes_per_iteration, int, "passes-per-iteration"),
              "seed": parse_list(seed, int, "seed")}
    values = {k: v for k, v in values.items() if v}
    values.update(parse_settings(settings))
    _result(run_sweep(load_config(config_file), values, out, workers, scheduler), as_json)


@main.command("network")
@click.argument("curves_file", type=click.Path(dir_okay=False))
@click.option("--out", required=True, type=click.Path(file_okay=False),
              help="Network directory: curves/<name>/ run directories, network.csv, network.json, network.png.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), help="Base study configuration (TOML).")
@click.option("--passes", type=click.IntRange(1, None),
              help="A study of this many passages per curve, with the base config's integrator [default: the "
                   "screening, 8000 passages with velocity Verlet].")
@click.option("--limit", help="Grinding criterion for passages and days to it (as corrsim plan: iso3095+DB, level:DB, "
                              "depth:M).")
@click.option("--bands", default="0.02:0.64", show_default=True, help="Wavelengths SHORTEST:LONGEST (m) of --limit.")
@click.option("--passages-per-day", type=float, help="Vehicle passages per day (a row's passages_per_day wins).")
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True,
              help="Curves in parallel on this machine (1-64).")
@click.option("--scheduler", help="Dask scheduler address (tcp://host:8786), or 'local' for a LocalCluster.")
@click.option("--rerun-changed", is_flag=True,
              help="Run a curve again whose values changed since its run directory was made (the old one goes to "
                   "OUT/replaced/).")
@json_option("the table as one JSON object")
def network_cmd(curves_file, out, config_file, passes, limit, bands, passages_per_day, workers, scheduler,
                rerun_changed, as_json):
    """Every curve of CURVES_FILE (CSV: name, radius, direction, cant, transition_length, speed, friction; optional
    rail, inclination, wheel, model, passages_per_day, config) as a study, ranked by growth and days to grinding.
    Exit 1 when any curve failed (its error is in the table)."""
    from corrsim.analysis.plan import Criterion
    from corrsim.study.config import load_config
    from corrsim.studies.network import run_network, text_table

    criterion = None
    if limit is not None:
        try:
            lo, hi = (float(v) for v in bands.split(":"))
        except ValueError:
            raise click.UsageError(f"--bands must be SHORTEST:LONGEST in m, got {bands!r}") from None
        criterion = Criterion.parse(limit, (lo, hi))
    result = run_network(curves_file, out, load_config(config_file), passes, criterion, passages_per_day, workers,
                         scheduler, rerun_changed)
    _result(result, as_json, text_table)
    if result["failed"]:
        sys.exit(1)


@main.command("report")
@click.argument("run_dir", type=click.Path(file_okay=False))
@json_option()
def report_cmd(run_dir, as_json):
    """Figures (PNG), summary.json and report.html (one self-contained page) of a corrsim iterate run directory,
    in RUN_DIR/report; of a sweep directory, sweep_summary.json (each run's fastest-growing band), with two swept
    parameters map.png, and report.html; of a corrsim validate directory, its report.html again."""
    from pathlib import Path

    if (Path(run_dir) / "report.md").is_file() and not (Path(run_dir) / "config.toml").is_file():
        from corrsim.figures.page import validation_page

        _result({"page": str(validation_page(run_dir))}, as_json)
        return
    if (Path(run_dir) / "sweep.json").is_file():
        from corrsim.studies.sweep import sweep_report

        _result(sweep_report(run_dir), as_json)
        return
    from corrsim.figures.report import make_report

    _result(make_report(run_dir), as_json)


@main.command("plan")
@click.argument("run_dir", type=click.Path(exists=True, file_okay=False))
@click.option("--limit", required=True,
              help="Grinding criterion: iso3095+DB (1/3-octave level DB above the ISO 3095 limit), level:DB "
                   "(dB re 1 um) or depth:METRES (peak to peak in --bands).")
@click.option("--bands", default="0.02:0.64", show_default=True, help="Wavelengths SHORTEST:LONGEST (m) considered.")
@click.option("--fit-last", type=int, default=5, show_default=True, help="Iterations fitted for extrapolation.")
@click.option("--passages-per-day", type=float, help="Vehicle passages per day, for the days to the limit.")
@json_option()
def plan_cmd(run_dir, limit, bands, fit_last, passages_per_day, as_json):
    """Passages (and days) until a grinding criterion is met, from a run's (or each sweep run's) growth."""
    from corrsim.analysis.plan import Criterion
    from corrsim.studies.plan import plan

    try:
        lo, hi = (float(v) for v in bands.split(":"))
    except ValueError:
        raise click.UsageError(f"--bands must be SHORTEST:LONGEST in m, got {bands!r}") from None
    _result(plan(run_dir, Criterion.parse(limit, (lo, hi)), fit_last, passages_per_day), as_json)


@main.command("optimise")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), help="Study configuration (TOML).")
@click.option("--vary", multiple=True, required=True, help="SECTION.KEY=LOW:HIGH, e.g. study.speed=20:40 (repeat).")
@click.option("--objective", default="growth", show_default=True, help="growth or passages-to-limit.")
@click.option("--limit", help="For passages-to-limit: a corrsim plan criterion (iso3095+DB, level:DB, depth:M).")
@click.option("--budget", type=int, default=20, show_default=True, help="Evaluations (runs) in total.")
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True,
              help="Evaluations in parallel (design phase; 1-64, as contact.workers).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the Latin-hypercube design.")
@click.option("--scheduler", help="Dask scheduler address, or 'local' for a local Dask cluster.")
@click.option("--out", required=True, type=click.Path(file_okay=False), help="Optimisation directory (resumable).")
@json_option()
def optimise_cmd(config_file, vary, objective, limit, budget, workers, seed, scheduler, out, as_json):
    """Config values that minimise growth (or maximise passages to a limit), over short runs."""
    from corrsim.study.config import load_config
    from corrsim.studies.optimise import optimise, parse_vary

    base = load_config(config_file)
    if not 0 <= seed < 2 ** 63:
        raise click.UsageError(f"--seed must be a non-negative integer, got {seed}")
    _result(optimise(base, parse_vary(vary, base), objective, budget, out, limit, workers, seed, scheduler), as_json)


@main.command("validate")
@click.option("--out", required=True, type=click.Path(file_okay=False),
              help="Validation directory: report.md, figures, summary.json, runs/ (resumable).")
@click.option("--quick", is_flag=True, help="Leave out the 40,000-passage reference run (fig. 4.16).")
@click.option("--reference-run", type=click.Path(exists=True, file_okay=False),
              help="A complete corrsim iterate run of the reference study to use for fig. 4.16 instead of a new one.")
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True,
              help="Runs in parallel (processes; 1-64, as contact.workers).")
@json_option()
def validate(out, quick, reference_run, workers, as_json):
    """Re-run the thesis' chapter 4 (figs. 4.2-4.16) and compare, statement by statement."""
    from corrsim.studies.validate.workflow import run_validation

    summary = run_validation(out, quick=quick, workers=workers, reference_run=reference_run)
    _result(summary, as_json, lambda s: f"{s['holds']} of {s['assessed']} assessed statements hold; report: "
                                        f"{out}/report.md")


@main.command("bench")
@json_option("the figures as one JSON object")
@click.option("--quick", is_flag=True, help="Fewer repeats; the dynamics run in from 185 m, no full run.")
@click.option("--skip-dynamics", is_flag=True, help="Only the contact kernels (no vehicle runs).")
@click.option("--reference-study", is_flag=True,
              help="Also time the whole reference study (corrsim iterate --passes 40000, 10-15 minutes).")
@click.option("--compare-accurate", is_flag=True,
              help="With --reference-study: run it also with the careful settings (full run-in, equal pieces) and "
                   "compare band levels, worn volumes and dominant wavelength.")
def bench(as_json, quick, skip_dynamics, reference_study, compare_accurate):
    """Benchmarks of the kernels and of the vehicle-track runs on this machine."""
    from corrsim.studies.bench import format_benchmarks, run_benchmarks

    if compare_accurate and not reference_study:
        raise click.UsageError("--compare-accurate needs --reference-study")
    if quick and reference_study:
        raise click.UsageError("--reference-study is the whole 40,000-passage study (10-15 minutes; with "
                               "--compare-accurate about 30): it has no quick form, leave out --quick")
    res = run_benchmarks(quick, dynamics=not skip_dynamics, reference_study=reference_study,
                         compare_accurate=compare_accurate)
    _result(res, as_json, format_benchmarks)


if __name__ == "__main__":
    main()
