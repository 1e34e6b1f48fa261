"""How closely a simulated wire job followed its plan.

Wire shape distance: the largest distance between points of equal arc length,
``max_i |p_sim(s_i) − p_plan(s_i)|`` over the simulated wire's points ``s_i``. It is never
smaller than the distance between the two curves as sets, and it also sees the wire sliding
along itself (e.g. one clamp displaced along the tangent).

The simulated wire can differ from the plan for two reasons, reported separately:

* :func:`wire_shape_errors` — against the GNB shape the planner predicted at each step:
  everything (servo following lag and give under the wire's load, wire dynamics, the
  MuJoCo discretisation);
* :func:`wire_model_errors` — against the GNB equilibrium between the clamp poses the
  *simulation* reached at that moment: the wire model alone (dynamics and discretisation),
  independent of how well the servos tracked.

All distances are millimetres, times seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from planner import gnb
from planner.geometry import Curve, Pose
from planner.jobs._evaluation import nearest_samples, statistics
from planner.jobs.wire._types import WirePlan
from planner.types import FloatArray
from sim.sample import SimSample


def wire_distance(sample: SimSample, curve: Curve) -> float:
    """Largest distance (mm) between the sample's wire points and the points of ``curve`` at
    the same arc lengths (the curve's arc length scaled to the wire's length)."""
    if sample.wire is None or sample.wire_s is None:
        raise ValueError("the sample has no wire (a blade cell?)")
    s = sample.wire_s * (curve.length / float(sample.wire_s[-1]))
    x, y, _, _ = curve.at(curve.s[0] + s)
    return float(np.max(np.hypot(sample.wire[:, 0] - x, sample.wire[:, 1] - y)))


def _clamps(sample: SimSample) -> tuple[Pose, Pose]:
    """The wire's end poses held by the two clamps in ``sample``."""
    if sample.clamps is None:
        raise ValueError("the sample has no clamp poses (a blade cell?)")
    return sample.clamps


def _step_samples(plan: WirePlan, samples: Sequence[SimSample]) -> list[SimSample]:
    return nearest_samples(np.array([st.time for st in plan.steps]), samples)


def wire_shape_errors(plan: WirePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per planned step (shape (len(plan.steps),)): the wire distance (mm, see the module
    docstring) between the sample nearest the step's time and the GNB shape the planner
    predicted for that step."""
    return np.array([wire_distance(sm, st.shape) for sm, st in zip(_step_samples(plan, samples), plan.steps)])


def wire_model_errors(plan: WirePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per planned step (shape (len(plan.steps),)): the wire distance (mm) between the sample
    nearest the step's time and the GNB equilibrium between *that sample's* clamp poses
    (same length and stiffness as the plan, warm-started from the step's planned shape)."""
    EI = float(plan.info.get("EI", plan.config.wire.bending_stiffness if plan.config.wire else np.nan))
    out = []
    for sm, st in zip(_step_samples(plan, samples), plan.steps):
        a, b = _clamps(sm)
        w = gnb.solve(a, b, length=st.shape.length, EI=EI, guess=st.shape, stability=False)
        out.append(wire_distance(sm, w))
    return np.array(out)


def errors(plan: WirePlan, samples: Sequence[SimSample]) -> dict[str, FloatArray]:
    """Per planned step: ``time_s``, ``wire_shape_error_mm`` (:func:`wire_shape_errors`),
    ``wire_model_error_mm`` (:func:`wire_model_errors`)."""
    return {
        "time_s": np.array([st.time for st in plan.steps]),
        "wire_shape_error_mm": wire_shape_errors(plan, samples),
        "wire_model_error_mm": wire_model_errors(plan, samples),
    }


def evaluation(plan: WirePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray]) -> dict[str, Any]:
    """``wire_shape_error_{max,median,final}_mm``, ``wire_model_error_{max,median,final}_mm``,
    the largest clamp position error ``clamp_position_error_max_mm`` (simulated against
    planned clamp poses at the steps), ``simulated_time_s`` and ``samples``."""
    out = statistics(errs, samples)
    picked = nearest_samples(errs["time_s"], samples)
    out["clamp_position_error_max_mm"] = float(
        max(
            max(a.distance_to(st.left), b.distance_to(st.right)) for (a, b), st in zip(map(_clamps, picked), plan.steps)
        )
    )
    return out


def plot_evaluation(
    plan: WirePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray], geometry: Axes, error_axes: Axes
) -> None:
    """Planned and simulated wire at the start, middle and goal steps; both errors against time."""
    steps = plan.steps
    picked = nearest_samples(errs["time_s"], samples)
    for k in sorted({0, len(steps) // 2, len(steps) - 1}):
        geometry.plot(
            steps[k].shape.x,
            steps[k].shape.y,
            "-",
            color="tab:blue",
            lw=1.5,
            label="planned GNB shape" if k == 0 else None,
        )
        wire = picked[k].wire
        assert wire is not None
        geometry.plot(
            wire[:, 0],
            wire[:, 1],
            "o",
            color="tab:red",
            ms=2.5,
            label="simulated wire (MuJoCo flexcomp)" if k == 0 else None,
        )
    error_axes.plot(errs["time_s"], errs["wire_shape_error_mm"], color="tab:red", label="wire vs planned shape")
    error_axes.plot(
        errs["time_s"],
        errs["wire_model_error_mm"],
        color="tab:gray",
        label="wire vs GNB between the clamps reached (the wire model)",
    )
    geometry.set_title("wire at start, middle and goal")


def format_evaluation(shape: dict[str, Any], plan_summary: dict[str, Any]) -> list[str]:
    """The simulated wire against the planned shapes, in words (mm and % of the length)."""
    length = plan_summary.get("wire", {}).get("length_mm")
    share = f" ({100.0 * shape['wire_shape_error_max_mm'] / length:.3f} % of the length)" if length else ""
    return [
        f"  simulated wire vs planned GNB shapes: max {shape['wire_shape_error_max_mm']:.3f} mm{share}, "
        f"median {shape['wire_shape_error_median_mm']:.3f} mm",
        f"  of which the wire model (vs GNB between the clamp poses reached): max "
        f"{shape['wire_model_error_max_mm']:.3f} mm; clamps off their planned positions by at most "
        f"{shape['clamp_position_error_max_mm']:.3f} mm",
    ]


__all__ = [
    "errors",
    "evaluation",
    "format_evaluation",
    "plot_evaluation",
    "wire_distance",
    "wire_model_errors",
    "wire_shape_errors",
]
