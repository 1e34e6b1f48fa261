"""wireplan sim: MuJoCo models of the cell (arms, grippers, blade, wire) built from the configs.

* :mod:`sim.cell` — ``build_model(config) -> (model, data, handles)``, joint/tool/clamp getters.
* :mod:`sim.wire` — the wire (any :class:`~sim.wire.FlexRod`) as a 1D flexcomp (a discrete elastic
  rod with twist) clamped to two bodies; its centreline; a fixture with two fixed clamps, in the
  plane or in space (``settle_between`` two :class:`~planner.rod3d.Pose3`); settling; deviation
  from a curve.
* :mod:`sim.hotblade` — the hot-blade cell's parts: the blade as a flex rod (weak-axis EI, the
  out-of-plane mode held), the foam block on the feed slide and its servo.
* :mod:`sim.mjcf` — number formatting for the MJCF text.
* :mod:`sim.servo` — the MuJoCo side of the servos (armature) on top of :mod:`planner.motion.servo_dynamics`
  (datasheet gains); the servo-load compensation of the commands is in :mod:`planner.jobs._compensation`.
* :mod:`sim.render` — optional offscreen video.
* :mod:`sim.sample` — :class:`~sim.sample.SimSample`, one recorded state of a run (each job
  compares them with its plan: ``planner.jobs.wire._evaluate``, ``planner.jobs.blade._evaluate``).

This package module does not import ``mujoco`` itself, so :func:`prefer_offscreen_gl` can
still choose the OpenGL backend.
"""

from __future__ import annotations

import os
import sys


def prefer_offscreen_gl(backend: str = "egl") -> str:
    """Default ``MUJOCO_GL`` to a headless backend (``egl`` or ``osmesa``) when it is unset and
    ``mujoco`` has not been imported yet (MuJoCo reads it once, at import). Returns the
    backend in effect (``'<unset>'`` when mujoco was already imported without one)."""
    if backend not in ("egl", "osmesa"):
        raise ValueError(f"backend must be 'egl' or 'osmesa', got {backend!r}")
    if "MUJOCO_GL" not in os.environ and "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = backend
    return os.environ.get("MUJOCO_GL", "<unset>")
