"""How closely a simulated run followed its plan: the numbers ``wireplan run`` prints.

Inputs are a plan (:class:`planner.jobs.wire.WirePlan` or :class:`planner.jobs.blade.BladePlan`) and
the :class:`sim.sample.SimSample` list a :class:`drivers.mujoco.MujocoDriver` recorded
(one sample per streamed cycle, ``driver.samples``). All distances are millimetres.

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
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from planner import gnb
from planner.jobs.blade._plan import BladePlan, distance_to_polyline, project_to_polyline
from planner.geometry import Curve, wrap_angle
from planner.jobs.wire import WirePlan
from sim.sample import SimSample
from planner.types import FloatArray



def _times(samples: Sequence[SimSample]) -> FloatArray:
    if len(samples) == 0:
        raise ValueError("no simulation samples (was the driver recording, and did the stream run?)")
    return np.array([s.t for s in samples])


def nearest_samples(times: FloatArray, samples: Sequence[SimSample]) -> list[SimSample]:
    """For each time (s), the sample whose time is nearest (the earlier one on a tie)."""
    ts = _times(samples)
    k = np.argmin(np.abs(np.asarray(times, dtype=float)[:, None] - ts[None, :]), axis=1)
    return [samples[int(i)] for i in k]


def wire_distance(sample: SimSample, curve: Curve) -> float:
    """Largest distance (mm) between the sample's wire points and the points of ``curve`` at
    the same arc lengths (the curve's arc length scaled to the wire's length)."""
    if sample.wire is None or sample.wire_s is None:
        raise ValueError("the sample has no wire (a blade cell?)")
    s = sample.wire_s * (curve.length / float(sample.wire_s[-1]))
    x, y, _, _ = curve.at(curve.s[0] + s)
    return float(np.max(np.hypot(sample.wire[:, 0] - x, sample.wire[:, 1] - y)))


def wire_shape_errors(plan: WirePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per planned step (shape (len(plan.steps),)): the wire distance (mm, see the module
    docstring) between the sample nearest the step's time and the GNB shape the planner
    predicted for that step."""
    picked = nearest_samples(np.array([st.time for st in plan.steps]), samples)
    return np.array([wire_distance(sm, st.shape) for sm, st in zip(picked, plan.steps)])


def wire_model_errors(plan: WirePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per planned step (shape (len(plan.steps),)): the wire distance (mm) between the sample
    nearest the step's time and the GNB equilibrium between *that sample's* clamp poses
    (same length and stiffness as the plan, warm-started from the step's planned shape)."""
    picked = nearest_samples(np.array([st.time for st in plan.steps]), samples)
    EI = float(plan.info.get("EI", plan.config.wire.bending_stiffness))
    out = []
    for sm, st in zip(picked, plan.steps):
        if sm.clamps is None:
            raise ValueError("the sample has no clamp poses (a blade cell?)")
        w = gnb.solve(sm.clamps[0], sm.clamps[1], length=st.shape.length, EI=EI, guess=st.shape, stability=False)
        out.append(wire_distance(sm, w))
    return np.array(out)


def tool_path_errors(plan: BladePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per sample (shape (len(samples),)): distance (mm) of the simulated tool point (the
    blade's holder, arm 0) from the planned tool path — the polyline through the planned
    tool poses (lead-in, contour, lead-out), itself within the plan's ``max_chord_error``
    of the contour."""
    _times(samples)
    tool = np.array([[sm.tools[0].x, sm.tools[0].y] for sm in samples])
    return distance_to_polyline(tool, np.column_stack([plan.poses.x, plan.poses.y]))


def tool_heading_errors(plan: BladePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per sample: |simulated tool heading − planned heading at the simulated tool point's
    projection onto the planned tool path| (rad, wrapped to [0, π]); the blade should stay
    tangent to the cut. The planned heading is interpolated linearly between the two planned
    poses around the projection (comparing with the nearest pose instead would count the
    heading change across half a pose spacing, κ·Δs/2 — 1.9° on the built-in contour)."""
    _times(samples)
    tool = np.array([[sm.tools[0].x, sm.tools[0].y, sm.tools[0].heading] for sm in samples])
    planned = plan.poses.array
    _, i, u = project_to_polyline(tool[:, :2], planned[:, :2])
    heading = np.unwrap(planned[:, 2])
    along = heading[i] + u * (heading[i + 1] - heading[i])
    return np.abs(wrap_angle(tool[:, 2] - along))


def _stats(name: str, unit: str, values: FloatArray) -> dict[str, float]:
    return {f"{name}_max_{unit}": float(np.max(values)), f"{name}_median_{unit}": float(np.median(values)),
            f"{name}_final_{unit}": float(values[-1])}


def errors(plan: WirePlan | BladePlan, samples: Sequence[SimSample]) -> dict[str, FloatArray]:
    """The error arrays of a run, each computed once, with the times they belong to (s).

    Wire job, per planned step: ``time_s``, ``wire_shape_error_mm`` (:func:`wire_shape_errors`),
    ``wire_model_error_mm`` (:func:`wire_model_errors`). Blade job, per sample: ``time_s``,
    ``tool_path_error_mm``, ``tool_heading_error_rad``.
    """
    if isinstance(plan, WirePlan):
        return {"time_s": np.array([st.time for st in plan.steps]),
                "wire_shape_error_mm": wire_shape_errors(plan, samples),
                "wire_model_error_mm": wire_model_errors(plan, samples)}
    if isinstance(plan, BladePlan):
        return {"time_s": _times(samples), "tool_path_error_mm": tool_path_errors(plan, samples),
                "tool_heading_error_rad": tool_heading_errors(plan, samples)}
    raise TypeError(f"plan must be a WirePlan or a BladePlan, got {type(plan).__name__}")


def summary(plan: WirePlan | BladePlan, samples: Sequence[SimSample],
            errs: dict[str, FloatArray] | None = None) -> dict[str, Any]:
    """What the run achieved against the plan, as a flat JSON-ready dict (mm, rad, s).

    Wire job: ``wire_shape_error_{max,median,final}_mm`` (:func:`wire_shape_errors`) and
    ``wire_model_error_{max,median,final}_mm`` (:func:`wire_model_errors`), and the largest
    clamp position error ``clamp_position_error_max_mm`` (simulated vs planned clamp poses at
    the steps). Blade job: ``tool_path_error_{max,median,final}_mm`` and
    ``tool_heading_error_{max,median,final}_rad``. Both: ``simulated_time_s``, ``samples``.
    ``errs``: the arrays of :func:`errors` when the caller has them already.
    """
    errs = errors(plan, samples) if errs is None else errs
    out: dict[str, Any] = {"simulated_time_s": float(_times(samples)[-1]), "samples": len(samples)}
    for key, values in errs.items():
        if key != "time_s":
            name, unit = key.rsplit("_", 1)
            out.update(_stats(name, unit, values))
    if isinstance(plan, WirePlan):
        picked = nearest_samples(errs["time_s"], samples)
        out["clamp_position_error_max_mm"] = float(max(
            max(sm.clamps[0].distance_to(st.left), sm.clamps[1].distance_to(st.right))  # type: ignore[index]
            for sm, st in zip(picked, plan.steps)))
    return out


__all__ = ["nearest_samples", "wire_distance", "wire_shape_errors", "wire_model_errors", "tool_path_errors",
           "tool_heading_errors", "errors", "summary"]
