"""The ``wireplan`` command.

Angles on the command line are in **degrees** (counter-clockwise from +x); lengths are in
the user's unit (the configs use millimetres). ``wireplan rod3d`` takes a gripper's
orientation in space as a unit quaternion (w, x, y, z) of its frame. ``--json`` prints a machine-readable
summary on stdout.

Errors: a user error (bad value, impossible request, solver failure, hardware fault, an
output that cannot be written) exits with status 2, and the **last line on stderr is the
one-line error** ``wireplan COMMAND: error: ...``. An argument the parser itself rejects
(unknown option, a value that is not a number, ...) prints the command's usage lines
first; any other error prints that line alone, after the progress lines (``wireplan:
<stage> <percent> %``) of work already done. No user error prints a traceback (one would
be a bug, reported as such with status 1).

Outputs: every output path (``--plot``, ``--csv``, ``--out``) is checked as soon as the
arguments are read, before any work starts; a figure name without a suffix gets ``.png``
and the files reported are the names really written. Report folders (``--out``) are
written whole or not at all (:mod:`planner.outputs`): a failed command leaves nothing.

This is the only planner module that imports ``drivers`` or ``sim``, and only lazily,
inside the subcommands that need them.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from planner.config import BAUD_RATES
from planner.errors import InputError, WireplanError
from planner.geometry import Pose

EXIT_USER_ERROR = 2


class _Fail(WireplanError):
    """A command-line usage error found after argparse (e.g. inconsistent options)."""


def _one_line(message: str) -> str:
    """``message`` on one line (the error convention of the module docstring)."""
    return " ".join(line.strip() for line in message.splitlines() if line.strip())


class _Parser(argparse.ArgumentParser):
    """An argument parser whose rejections print the usage, then the one-line error
    ``wireplan COMMAND: error: ...`` last, and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_USER_ERROR, f"{self.prog}: error: {_one_line(message)}\n")


def _check_outputs(args: argparse.Namespace) -> None:
    """Check every output path of the command before any work, replacing each by the path that
    will really be written (:class:`~planner.errors.OutputError` if it cannot be). The paths
    are those :func:`_output` registered: a ``"figure"`` (``.png`` added without a suffix),
    a data ``"file"`` or a report ``"folder"``."""
    for dest, kind in getattr(args, "output_paths", {}).items():
        if getattr(args, dest) is not None:
            setattr(args, dest, _output_check(kind)(getattr(args, dest)))


def _output_check(kind: str) -> Callable[[str], Path]:
    if kind == "figure":
        from planner.plots import check_figure_path  # imports matplotlib: only when a figure is asked for

        return check_figure_path
    from planner import outputs

    return outputs.check_output_file if kind == "file" else outputs.check_output_dir


def _output(p: argparse.ArgumentParser, flag: str, kind: str, **kwargs: Any) -> None:
    """Add the output option ``flag`` to ``p``, to be checked by :func:`_check_outputs`."""
    action = p.add_argument(flag, **kwargs)
    p.set_defaults(output_paths={**(p.get_default("output_paths") or {}), action.dest: kind})


def _numbers(text: str, counts: tuple[int, ...], what: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} must be numbers separated by commas, got {text!r}") from None
    if len(values) not in counts or not all(math.isfinite(v) for v in values):
        expected = " or ".join(str(c) for c in counts)
        raise argparse.ArgumentTypeError(f"{what} needs {expected} finite numbers, got {text!r}")
    return values


def pose_arg(text: str) -> Pose:
    """Parse ``X,Y,DEG`` into a Pose (heading given in degrees)."""
    x, y, deg = _numbers(text, (3,), "a pose X,Y,DEG")
    return Pose.from_degrees(x, y, deg)


def point_arg(text: str) -> tuple[float, float, float | None]:
    """Parse ``X,Y`` or ``X,Y,DEG`` (heading in degrees, optional)."""
    values = _numbers(text, (2, 3), "a point X,Y[,DEG]")
    return values[0], values[1], (math.radians(values[2]) if len(values) == 3 else None)


def _config_path(text: str) -> Path:
    """A config path as given, or the name of a built-in cell (``wire_cell``, ``blade_cell.toml``,
    ``hotblade_cell``)."""
    from planner.config import builtin_config_dir

    path = Path(text)
    if path.exists():
        return path
    for candidate in (builtin_config_dir() / text, builtin_config_dir() / f"{text}.toml"):
        if candidate.exists():
            return candidate
    return path  # load_config reports the missing file


def _emit(args: argparse.Namespace, summary: dict[str, Any], human: Callable[[], None]) -> None:
    if getattr(args, "json", False):
        json.dump(summary, sys.stdout, indent=2, default=_json_default)
        sys.stdout.write("\n")
    else:
        human()


def _readable(value: Any) -> str:
    """Numbers to 10 significant digits (lists and dicts element-wise) for the human summaries."""
    if isinstance(value, float):
        return f"{value:.10g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_readable(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_readable(v)}" for k, v in value.items()) + "}"
    if hasattr(value, "shape") and getattr(value, "size", 1) > 4:  # numpy arrays: their shape, not a dump
        return f"array of shape {tuple(value.shape)} (see --json)"
    if hasattr(value, "tolist"):
        return _readable(value.tolist())
    return str(value)


def _json_default(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot serialise {type(value).__name__}")


# --------------------------------------------------------------------------- fairness
def _cmd_fairness(args: argparse.Namespace) -> None:
    from planner.curves import bezier, fairness

    curves = [bezier.cubic_between(args.start, args.end, d, d).to_curve(label=f"BZ {d:g}") for d in args.bezier]
    if args.cbs:
        from planner import cbs

        curves.append(cbs.solve([args.start, args.end]))
    if args.gnb:
        from planner import gnb

        curves.extend(gnb.solve(args.start, args.end, length=L) for L in args.gnb)
    if not curves:
        raise _Fail("nothing to compare: give --bezier D [D ...], --cbs and/or --gnb L [L ...]")
    reference = fairness.arc_reference(args.start, args.end)  # E0 of the seed's tables, when an arc fits
    rows = fairness.compare(curves, reference=reference)
    files = []
    if args.plot:
        from planner import plots

        files.append(plots.plot_comparison(curves, args.plot))
    summary = {
        "start": _pose_dict(args.start),
        "end": _pose_dict(args.end),
        "reference_energy": reference,
        "curves": [row.as_dict() for row in rows],
        "files": [str(f) for f in files],
    }
    _emit(args, summary, lambda: print(fairness.format_table(rows)))


def _pose_dict(p: Pose) -> dict[str, float]:
    return {"x": p.x, "y": p.y, "heading_deg": math.degrees(p.heading)}


# --------------------------------------------------------------------------- cbs / gnb
def _design_points(
    points: list[tuple[float, float, float | None]],
) -> tuple[list[tuple[float, float]], float | None, float | None]:
    """``--point X,Y[,DEG]`` values → (x, y) pairs and the end headings (rad or None)."""
    if len(points) < 2:
        raise _Fail(f"give at least two --point X,Y[,DEG] (got {len(points)})")
    inner = [i for i, p in enumerate(points[1:-1], start=1) if p[2] is not None]
    if inner:
        raise _Fail(f"a heading is only used at the ends; --point {inner[0] + 1} has one")
    return [(p[0], p[1]) for p in points], points[0][2], points[-1][2]


def _cmd_cbs(args: argparse.Namespace) -> None:
    from planner import cbs
    from planner.curves import fairness

    xy, start_heading, end_heading = _design_points(args.point)
    if args.closed and (start_heading is not None or end_heading is not None):
        raise _Fail("a closed contour takes no end headings: give the points as X,Y")
    curve = cbs.solve(xy, start_heading=start_heading, end_heading=end_heading, closed=args.closed)
    _finish_curve(args, curve, fairness)


def _cmd_gnb(args: argparse.Namespace) -> None:
    from planner import gnb
    from planner.curves import fairness

    if args.sweep is not None:
        _gnb_sweep(args, gnb)
        return
    result = gnb.solve(
        args.start,
        args.end,
        length=args.length,
        EI=args.ei,
        radius=args.radius,
        yield_strain=args.yield_strain,
        accuracy=args.accuracy,
    )
    _finish_curve(args, result, fairness, extra=_gnb_facts(result))


def _gnb_sweep(args: argparse.Namespace, gnb: Any) -> None:
    """Energy against length along one branch (the seed's figure 5 for Task 1)."""
    from planner import validate

    first, last, step = (
        validate.number(f"--sweep {name}", v, positive=True, kind="length")
        for name, v in zip(("FROM", "TO", "STEP"), args.sweep)
    )
    if not last > first:
        raise _Fail(f"--sweep FROM TO STEP needs FROM < TO, got {first:g} {last:g} {step:g}")
    count = math.ceil((last - first) / step) + 1
    if count > gnb.MAX_SWEEP_LENGTHS:
        raise _Fail(
            f"--sweep {first:g} {last:g} {step:g} asks for {count:g} lengths; at most "
            f"{gnb.MAX_SWEEP_LENGTHS}: use a larger STEP"
        )
    import numpy as np

    lengths = np.append(np.arange(first, last, step), last)
    results = gnb.sweep(args.start, args.end, lengths, EI=args.ei, progress=not args.json)
    files = []
    if args.plot:
        from planner.curves import fairness

        reference = fairness.arc_reference(args.start, args.end)
        files.append(gnb.plot_energy_sweep(results, args.plot, reference=reference))
    rows = [
        {"length": float(L), "bending_energy": r.bending_energy, "stable": r.stable, "self_contact": r.self_contact}
        for L, r in zip(lengths, results)
    ]
    summary = {
        "start": _pose_dict(args.start),
        "end": _pose_dict(args.end),
        "sweep": rows,
        "files": [str(f) for f in files],
    }

    def human() -> None:
        print(f"{'length':>10}  {'energy':>12}  stable  self_contact")
        for row in rows:
            print(
                f"{row['length']:10.3f}  {row['bending_energy']:12.7f}  {str(row['stable']):6}  {row['self_contact']}"
            )
        for f in files:
            print(f"wrote {f}")

    _emit(args, summary, human)


def _gnb_facts(w: Any) -> dict[str, Any]:
    """What the grippers hold and whether the wire is safe, from a ``GNBResult``."""
    facts = {
        "start_force": [float(v) for v in w.force],
        "start_moment": float(w.moment),
        "end_force": [float(v) for v in w.end_force],
        "end_moment": float(w.end_moment),
        "elastic_energy": float(w.elastic_energy),
        "stable": w.stable,
        "stability_margin": float(w.stability_margin),
        "stability_margin_error": float(w.stability_error),
        "stability": w.stability_verdict,
        "self_contact": w.self_contact,
        "contact_at": w.contact_at,
        "elements": int(w.elements),
    }
    if "error_estimate" in w.info:
        facts["error_estimate"] = float(w.info["error_estimate"])
    if w.max_strain is not None:
        facts.update(max_strain=float(w.max_strain), elastic=w.elastic)
    return facts


def _finish_curve(args: argparse.Namespace, curve: Any, fairness: Any, extra: dict[str, Any] | None = None) -> None:
    files = []
    if args.plot:
        from planner import plots

        files.append(plots.plot_comparison([curve], args.plot))
    if args.csv:
        from planner.curves import export

        files.append(export.write(curve, args.csv, "csv"))
    summary = {
        "label": curve.label,
        "length": curve.length,
        "bending_energy": fairness.bending_energy(curve),
        "curvature_variation": fairness.curvature_variation(curve),
        "start": _pose_dict(curve.start),
        "end": _pose_dict(curve.end),
        "report": dict(curve.info),
        **(extra or {}),
        "files": [str(f) for f in files],
    }

    rows = [(key, summary[key]) for key in ("label", "length", "bending_energy", "curvature_variation")]
    _emit(args, summary, lambda: _print_rows([*rows, *summary["report"].items(), *(extra or {}).items()], files))


def _print_rows(rows: Sequence[tuple[str, Any]], files: Sequence[Path]) -> None:
    """The human summary of one shape: ``key: value`` lines (:func:`_readable`), then the files written."""
    for key, value in rows:
        print(f"{key:>20}: {_readable(value)}")
    for f in files:
        print(f"{'wrote':>20}: {f}")


# --------------------------------------------------------------------------- rod3d
def pose3_arg(text: str) -> Any:
    """Parse ``X,Y,Z,QW,QX,QY,QZ`` (a position and a unit quaternion w, x, y, z: normalised when
    its length is within ``planner.rod3d.ORTHONORMAL_TOL`` of 1, refused otherwise) or, as
    ``wireplan gnb`` takes it, the planar ``X,Y,DEG`` (the pose at z = 0 turned by DEG degrees
    about z) into a :class:`planner.rod3d.Pose3`."""
    from planner.rod3d import Pose3

    values = _numbers(text, (7, 3), "a pose X,Y,Z,QW,QX,QY,QZ (or planar X,Y,DEG)")
    if len(values) == 3:
        return Pose3.from_planar(Pose.from_degrees(*values))
    try:
        return Pose3.from_quaternion(values[:3], values[3:])
    except InputError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def vector_arg(text: str) -> list[float]:
    """Parse ``A,B,C`` into three finite numbers."""
    return _numbers(text, (3,), "a vector A,B,C")


#: The sampled shape in ``wireplan rod3d --json`` (arrays, one entry per sample).
ROD3D_SAMPLES = ("s", "x", "y", "z", "quaternion", "curvature")


def _cmd_rod3d(args: argparse.Namespace) -> None:
    from planner import rod3d

    result = rod3d.solve(
        args.start,
        args.end,
        args.length,
        EI_y=args.ei_z if args.ei_y is None else args.ei_y,
        EI_z=args.ei_z,
        GJ=args.gj,
        gravity=args.gravity,
        natural_curvature=args.natural_curvature,
        radius=args.radius,
        yield_strain=args.yield_strain,
        accuracy=args.accuracy,
    )
    files = [rod3d.plot_rod3d(result, args.plot)] if args.plot else []
    facts = _rod3d_facts(result)
    summary = {**facts, **_rod3d_samples(result), "files": [str(f) for f in files]}
    first = ("label", "length", "report")
    rows = [
        *((key, facts[key]) for key in first[:2]),
        *facts["report"].items(),
        *((key, value) for key, value in facts.items() if key not in first),
        ("samples", f"{len(result.s)} ({', '.join(ROD3D_SAMPLES)}: see --json)"),
    ]
    _emit(args, summary, lambda: _print_rows(rows, files))


def _pose3_dict(p: Any) -> dict[str, Any]:
    return {
        "x": float(p.position[0]),
        "y": float(p.position[1]),
        "z": float(p.position[2]),
        "quaternion": p.quaternion.tolist(),
    }


def _rod3d_facts(r: Any) -> dict[str, Any]:
    """What the grippers hold and whether the wire is safe, from a ``Rod3DResult``: the keys of
    :func:`_gnb_facts` (forces and moments as 3-vectors, world components) and the twist."""
    facts: dict[str, Any] = {
        "label": r.label,
        "length": r.length,
        "report": {**r.info, "segments": r.segments, "steps": r.steps},
        "start": _pose3_dict(r.start),
        "end": _pose3_dict(r.end),
        "start_force": r.start_force,
        "start_moment": r.start_moment,
        "end_force": r.end_force,
        "end_moment": r.end_moment,
        "elastic_energy": r.elastic_energy,
        "max_curvature": r.max_curvature,
        "max_twist": r.max_twist,
        "stable": r.stable,
        "stability_margin": r.stability_margin,
        "stability_margin_error": r.stability_error,
        "stability": r.stability_verdict,
        "self_contact": r.self_contact,
        "contact_at": r.contact_at,
    }
    if "error_estimate" in r.info:
        facts["error_estimate"] = r.info["error_estimate"]
    if r.max_strain is not None:
        facts.update(
            max_bending_strain=r.max_bending_strain,
            max_torsional_strain=r.max_torsional_strain,
            max_strain=r.max_strain,
            elastic=r.elastic,
        )
    return facts


def _rod3d_samples(r: Any) -> dict[str, Any]:
    """The sampled shape: arc length, position, the material frame as unit quaternions
    (w, x, y, z; columns d1, d2, d3 of the rotation) and the body curvature (u_x twist rate,
    u_y, u_z bending; 1/length)."""
    from planner.rod3d import Pose3

    quaternions = [Pose3(p, R).quaternion for p, R in zip(r.positions, r.rotations)]
    return {"s": r.s, "x": r.x, "y": r.y, "z": r.z, "quaternion": quaternions, "curvature": r.curvature}


def _cmd_fit(args: argparse.Namespace) -> None:
    from planner import cbs
    from planner.jobs import wire

    xy, start_heading, end_heading = _design_points(args.point)
    target = cbs.solve(xy, start_heading=start_heading, end_heading=end_heading)
    fit = wire.fit_target(target, length=args.length)
    files = wire.write_fit(fit, args.out)
    summary = {
        "target_length": target.length,
        "length": fit.length,
        "length_free": fit.length_free,
        "start": _pose_dict(fit.start),
        "end": _pose_dict(fit.end),
        "max_deviation": fit.max_deviation,
        "rms_deviation": fit.rms_deviation,
        "stable": fit.shape.stable,
        "files": [str(f) for f in files],
    }

    def human() -> None:
        s, e = fit.start, fit.end
        print(f"target: CBS through {len(xy)} points, length {target.length:.4f}")
        print(
            f"grippers: start ({s.x:.4f}, {s.y:.4f}, {math.degrees(s.heading):.3f} deg), "
            f"end ({e.x:.4f}, {e.y:.4f}, {math.degrees(e.heading):.3f} deg)"
        )
        print(
            f"wire length {fit.length:.4f} ({'fitted' if fit.length_free else 'given'}); deviation from the "
            f"target: max {fit.max_deviation:.4g}, rms {fit.rms_deviation:.4g}; stable: {fit.shape.stable}"
        )
        for f in files:
            print(f"wrote {f}")

    _emit(args, summary, human)


# --------------------------------------------------------------------------- plan / run
def _cmd_plan(args: argparse.Namespace) -> None:
    from planner.config import load_config

    config = load_config(_config_path(args.config))
    from planner import jobs

    plan = jobs.plan(config, progress=not args.json)
    files = jobs.write_plan(config, plan, args.out)
    summary = jobs.summary(config, plan, files)
    _emit(args, summary, lambda: print(jobs.format_summary(summary)))


def _cmd_run(args: argparse.Namespace) -> None:
    from planner.config import load_config

    config = load_config(_config_path(args.config))
    if args.video:
        from sim import prefer_offscreen_gl

        prefer_offscreen_gl()  # a headless OpenGL backend unless MUJOCO_GL says otherwise
    from planner import run as run_mod

    summary = run_mod.run(
        config,
        driver=args.driver,
        port=args.port,
        realtime=args.realtime,
        out_dir=Path(args.out),
        video=args.video,
        progress=not args.json,
    )
    _emit(args, summary, lambda: print(run_mod.format_summary(summary)))
    if summary["stream"]["ended"] == "interrupted":
        raise KeyboardInterrupt  # status 130 like any interrupted command; the report is written


def _cmd_batch(args: argparse.Namespace) -> None:
    from planner import batch

    if args.scheduler is not None and args.workers is not None:
        raise _Fail("--workers sizes the local pool; the Dask cluster of --scheduler has its own workers")
    batch.check_batch_dir(args.out)  # before connecting to a scheduler
    client = batch.dask_client(args.scheduler) if args.scheduler is not None else None
    try:
        result = batch.plan_batch(
            _config_path(args.config),
            args.designs,
            args.out,
            executor=client,
            workers=args.workers,
            figures=not args.no_figures,
            progress=not args.json,
        )
    finally:
        if client is not None:
            client.close()
    report = result.report()
    _emit(args, report, lambda: print(batch.format_table(report)))
    if not result.ok:  # exit status 2, as for any error: the table is written
        n, c = len(result.rows), result.counts
        raise batch.BatchError(
            f"{n - c['planned'] - c['reused']} of {n} pieces did not plan ({c['failed']} failed, "
            f"{c['crashed']} crashed, {c['pending']} pending); see {result.files[0]}"
        )


#: ``wireplan emulate`` without ``--config``: the servo IDs and the baud rate of the bus.
DEFAULT_EMULATOR_IDS = [1, 2, 3]
DEFAULT_BAUDRATE = 1000000


def _cmd_emulate(args: argparse.Namespace) -> None:
    from drivers import emulator

    ids, baudrate = args.ids or DEFAULT_EMULATOR_IDS, args.baudrate or DEFAULT_BAUDRATE
    models: str | dict[int, str] = "XM430-W350"  # one model for every servo, or a model per id
    if args.config is not None:  # "" is a (bad) config name, not "none given"
        from planner.config import load_config

        given = [flag for flag, value in (("--ids", args.ids), ("--baudrate", args.baudrate)) if value is not None]
        if given:
            raise InputError(
                f"{' and '.join(given)} cannot be given with --config: the config names the servos "
                f"and the bus's baud rate"
            )

        config = load_config(_config_path(args.config))
        ids = [j.servo.id for j in config.joints]
        models = {j.servo.id: j.servo.model.name for j in config.joints}
        baudrate = config.bus.baudrate
    emulator.run_emulator(ids, baudrate=baudrate, models=models, announce=print)


def _cmd_synthesize(args: argparse.Namespace) -> None:
    from planner.curves import synthesis

    summary = synthesis.run_cli(args.problem, out_dir=args.out, announce=None if args.json else print)
    _emit(args, summary, lambda: None)


def _ids_arg(text: str) -> list[int]:
    try:
        ids = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"servo IDs must be integers separated by commas, got {text!r}") from None
    if not ids or any(not 0 <= i <= 252 for i in ids) or len(set(ids)) != len(ids):
        raise argparse.ArgumentTypeError(f"servo IDs must be distinct integers 0..252, got {text!r}")
    return ids


_NEGATIVE_VALUE = re.compile(r"^-\d*\.?\d+([eE][-+]?\d+)?(,-?\d*\.?\d+([eE][-+]?\d+)?)*$")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wireplan`` command (angles in degrees)."""
    parser = _Parser(
        prog="wireplan",
        description="Plan motions for robot cells handling elastic strips: wire shapes (GNB), fair blade "
        "paths (CBS), joint trajectories, and streaming to Dynamixel servos or MuJoCo. "
        "Angles are in degrees, counter-clockwise from +x.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, handler: Callable[[argparse.Namespace], None], help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(handler=handler, parser=p)
        # values like "-20,5" or "-90" are coordinates and angles, not options
        p._negative_number_matcher = _NEGATIVE_VALUE
        return p

    def outputs(p: argparse.ArgumentParser, csv: bool = True) -> None:
        _output(
            p,
            "--plot",
            "figure",
            metavar="FILE",
            help="write a plot (curve and curvature profile); PNG unless the suffix names another figure format",
        )
        if csv:
            _output(p, "--csv", "file", metavar="FILE", help="write the sampled curve (s, x, y, heading, curvature)")
        p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")

    def wire_options(p: argparse.ArgumentParser, strains: str, refined: str) -> None:
        """--radius (reporting ``strains``), --yield-strain and --accuracy (refining ``refined``)."""
        p.add_argument("--radius", type=float, metavar="R", help=f"wire radius: report {strains}")
        p.add_argument(
            "--yield-strain", type=float, metavar="E", help="elastic limit strain: say whether the wire stays elastic"
        )
        p.add_argument(
            "--accuracy",
            type=float,
            metavar="A",
            help=f"refine the {refined} until the estimated discretisation error of the energy and the "
            "shape is at most A (relative; e.g. 1e-9)",
        )

    p = add("fairness", _cmd_fairness, "Compare the fairness (bending energy) of curves between two poses.")
    p.add_argument("--start", type=pose_arg, required=True, metavar="X,Y,DEG", help="start pose (heading in degrees)")
    p.add_argument("--end", type=pose_arg, required=True, metavar="X,Y,DEG", help="end pose (heading in degrees)")
    p.add_argument(
        "--bezier",
        type=float,
        nargs="+",
        default=[],
        metavar="D",
        help="cubic Bezier curves with inner control points at distance D along the end tangents",
    )
    p.add_argument("--cbs", action="store_true", help="add the corotational beam spline")
    p.add_argument(
        "--gnb", type=float, nargs="+", default=[], metavar="L", help="add the wire equilibrium (GNB) of each length L"
    )
    outputs(p, csv=False)

    p = add("cbs", _cmd_cbs, "Fair path through points by the corotational beam spline.")
    p.add_argument(
        "--point",
        type=point_arg,
        action="append",
        default=[],
        metavar="X,Y[,DEG]",
        help="a design point; DEG (degrees) at the first/last point clamps the end heading",
    )
    p.add_argument("--closed", action="store_true", help="closed contour through the points")
    outputs(p)

    p = add("gnb", _cmd_gnb, "Equilibrium shape of a wire of given length held at two gripper poses.")
    p.add_argument("--start", type=pose_arg, required=True, metavar="X,Y,DEG", help="start gripper pose (degrees)")
    p.add_argument("--end", type=pose_arg, required=True, metavar="X,Y,DEG", help="end gripper pose (degrees)")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--length", type=float, metavar="L", help="wire length")
    what.add_argument(
        "--sweep",
        type=float,
        nargs=3,
        metavar=("FROM", "TO", "STEP"),
        help="follow one equilibrium branch over wire lengths FROM..TO (energy against length; "
        "with --plot, the seed's figure 5)",
    )
    p.add_argument("--ei", type=float, default=1.0, metavar="EI", help="bending stiffness (default 1)")
    wire_options(p, "the maximum bending strain κ·r", "elements")
    outputs(p)

    p = add(
        "rod3d",
        _cmd_rod3d,
        "Equilibrium of a wire in space (twist, two bending stiffnesses) held at two gripper poses, "
        "with its reactions and its stability in space.",
    )
    for flag, which in (("--start", "start"), ("--end", "end")):
        p.add_argument(
            flag,
            type=pose3_arg,
            required=True,
            metavar="X,Y,Z,QW,QX,QY,QZ",
            help=f"{which} gripper pose: position and unit quaternion (w, x, y, z); the wire leaves along the "
            "frame's x-axis, the material frame is the gripper frame; or planar X,Y,DEG (z = 0, turned about z)",
        )
    p.add_argument("--length", type=float, required=True, metavar="L", help="wire length")
    p.add_argument("--ei-z", type=float, default=1.0, metavar="EI", help="bending stiffness about z (default 1)")
    p.add_argument("--ei-y", type=float, metavar="EI", help="bending stiffness about y (default: --ei-z, a round wire)")
    p.add_argument("--gj", type=float, required=True, metavar="GJ", help="torsional stiffness about x")
    p.add_argument("--gravity", type=vector_arg, metavar="GX,GY,GZ", help="dead load per length (world)")
    p.add_argument(
        "--natural-curvature",
        type=vector_arg,
        metavar="UX,UY,UZ",
        help="curvature of the unloaded wire (body: twist, about y, about z; 1/length)",
    )
    wire_options(p, "the bending and torsional strains", "integration steps")
    outputs(p, csv=False)

    p = add(
        "fit",
        _cmd_fit,
        "Gripper poses (and wire length) whose equilibrium best fits the CBS through "
        "design points: bending a wire to a wanted shape.",
    )
    p.add_argument(
        "--point",
        type=point_arg,
        action="append",
        default=[],
        required=True,
        metavar="X,Y[,DEG]",
        help="design point of the target shape; headings (degrees) only at the ends; repeat",
    )
    p.add_argument("--length", type=float, metavar="L", help="wire length (default: fitted too)")
    _output(p, "--out", "folder", default="wireplan-fit", metavar="DIR", help="output folder (default wireplan-fit)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")

    p = add("plan", _cmd_plan, "Plan the job of a cell config into joint trajectories and plots.")
    p.add_argument("config", help="cell config (TOML; mm, degrees), or a built-in cell name: wire_cell, blade_cell")
    _output(p, "--out", "folder", default="wireplan-plan", metavar="DIR", help="output folder (default wireplan-plan)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")

    p = add("run", _cmd_run, "Plan a cell's job and stream it to the simulated cell or the servos.")
    p.add_argument("config", help="cell config (TOML; mm, degrees), or a built-in cell name: wire_cell, blade_cell")
    p.add_argument("--driver", choices=("sim", "dynamixel"), default="sim", help="where to stream (default sim)")
    p.add_argument(
        "--port",
        metavar="PORT",
        help="serial port, --driver dynamixel only (default from the config); 'emulator' starts "
        "the built-in servo emulator",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="--driver sim only: run the simulation in real time (default: as fast as possible; "
        "servos always run in real time)",
    )
    p.add_argument("--out", default="wireplan-run", metavar="DIR", help="report folder (default wireplan-run)")
    p.add_argument(
        "--video",
        metavar="FILE",
        help="--driver sim only: render the simulated run to a .gif or .mp4 (needs offscreen OpenGL)",
    )
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")

    p = add(
        "batch",
        _cmd_batch,
        "Plan many pieces: one cell config, many designs (meshes for a hot-blade cell, TOML job tables or "
        "configs for any cell), each in a worker process; resumable (docs/batch.md).",
    )
    p.add_argument("config", help="cell config (TOML; mm, degrees), or a built-in cell name")
    p.add_argument("designs", nargs="+", metavar="DESIGN", help="design files (.stl/.obj/.ply, or .toml)")
    p.add_argument(
        "--out", required=True, metavar="DIR", help="batch folder: DIR/<piece>-<hash>/, batch.csv, batch.json"
    )
    p.add_argument("--workers", type=int, metavar="N", help="processes of the local pool (default: the cores)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="plan on the Dask cluster of this scheduler, e.g. tcp://host:8786 (pip install 'wireplan[cluster]')",
    )
    p.add_argument(
        "--no-figures",
        action="store_true",
        help="write the pieces' tables, trajectories and summaries, not their figures (*.png): faster",
    )
    p.add_argument("--json", action="store_true", help="print batch.json on stdout")

    p = add("emulate", _cmd_emulate, "Run a Dynamixel Protocol 2.0 servo bus emulator on a pseudo-terminal.")
    p.add_argument("--ids", type=_ids_arg, metavar="1,2,3", help="servo IDs (default 1,2,3; not with --config)")
    p.add_argument(
        "--baudrate",
        type=int,
        choices=BAUD_RATES,
        metavar="BAUD",
        help=f"nominal baud rate, one of {', '.join(map(str, BAUD_RATES))} (default 1000000; not with --config)",
    )
    p.add_argument(
        "--config",
        metavar="CONFIG",
        help="emulate the servos of this cell config (IDs, models, baud rate), e.g. wire_cell",
    )

    p = add("synthesize", _cmd_synthesize, "Newton synthesis of a closed curve with prescribed curvature (seed 001).")
    p.add_argument("problem", help="synthesis problem (TOML)")
    _output(
        p,
        "--out",
        "folder",
        default="wireplan-synthesis",
        metavar="DIR",
        help="output folder (default wireplan-synthesis)",
    )
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit status."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named by the command they were given to, with its usage
        args.parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        _check_outputs(args)
        args.handler(args)
    except WireplanError as exc:
        print(f"wireplan {args.command}: error: {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print(f"wireplan {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `wireplan ... | head`: the reader left, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
