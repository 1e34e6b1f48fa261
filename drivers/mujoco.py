"""The Driver protocol on the MuJoCo model of the cell (:mod:`sim.cell`).

``send(q)`` sets the position actuators' targets (rad), ``advance(dt)`` steps the physics
by ``dt`` seconds of simulated time (``simulated_time = True``: the streaming loop runs as
fast as the machine allows unless it paces to the wall clock), ``read()`` returns the
simulated joint angles (rad; a hot-blade cell's feed axis in motor radians, after the
arms' joints, as in the config). The servo model (gain, torque limit, back-EMF damping) is
the one of :mod:`sim.servo`, so the simulated arms lag and give under load the way the
real servos do.

On ``open`` the cell is built, the joints are put at ``initial_q`` (default: the model's
rest posture) and, in a wire or hot-blade cell, the wire (the hot blade) is laid on
``initial_wire`` (e.g. the GNB shape the planner predicts at the start; default: a Hermite
curve between the clamps) and settled; simulated time then starts at 0. Every advance
appends a :class:`SimSample` to :attr:`MujocoDriver.samples` (joint angles, tool poses, the
wire's centreline, the slide position of a hot-blade cell's feed) when ``record`` is on.
A MuJoCo warning during stepping (e.g. diverging physics) raises
``DriverError``. Like the real servos, ``send`` refuses with ``LimitError`` a command that
the joints' calibration (:class:`planner.calibration.Calibration`) cannot map to a tick;
the simulated servos themselves are continuous (not quantised to ticks).
"""

from __future__ import annotations

import time
from pathlib import Path

import mujoco
import numpy as np

from drivers import DriverError
from drivers.base import DriverBase
from planner.calibration import Calibration
from planner.config import CellConfig
from planner.errors import LimitError
from planner.geometry import Curve
from planner.types import FloatArray
from sim import cell as sc
from sim import hotblade as hb
from sim import wire as sw
from sim.render import VideoRecorder
from sim.sample import SimSample


class MujocoDriver(DriverBase):
    """Stream joint targets to the simulated cell of ``config``.

    ``realtime=True`` makes :meth:`advance` wait until the wall clock has caught up with the
    simulated time (for watching; the streaming loop's own ``realtime`` does the same).
    """

    simulated_time = True

    def __init__(
        self,
        config: CellConfig,
        *,
        realtime: bool = False,
        options: sc.SimOptions = sc.SimOptions(),
        initial_q: FloatArray | None = None,
        initial_wire: Curve | None = None,
        record: bool = True,
    ):
        self.config = config
        self.joint_names = tuple(j.name for j in config.joints)
        self.calibration = Calibration.from_joints(config.joints)
        self.realtime = realtime
        self.options = options
        self.initial_q = None if initial_q is None else np.asarray(initial_q, dtype=float).copy()
        self.initial_wire = initial_wire
        self.record = record
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self.handles: sc.CellHandles | None = None
        self.samples: list[SimSample] = []
        self.settle_steps = 0
        self.video_path: Path | None = None
        self._video: VideoRecorder | None = None
        self._enabled = False
        self._closed = False
        self._wall0 = 0.0
        self._warnings = np.zeros(0, dtype=int)

    # ------------------------------------------------------------------ protocol
    def open(self) -> None:
        if self.model is not None:
            self._closed = False
            return
        model, data, handles = sc.build_model(self.config, self.options)
        q0 = handles.rest_q if self.initial_q is None else self.initial_q
        lower = np.array([j.lower for j in self.config.joints])
        upper = np.array([j.upper for j in self.config.joints])
        if q0.shape != lower.shape or np.any(q0 < lower) or np.any(q0 > upper):
            raise LimitError(
                f"initial joint angles {np.round(q0, 6).tolist()} rad are not "
                f"{len(lower)} angles inside the joint limits"
            )
        sc.set_joint_positions(model, data, handles, q0)
        if handles.wire is not None:
            if self.initial_wire is not None:
                shape = sw.sample_curve(self.initial_wire, handles.wire.mesh)
            else:
                shape = sw.hermite_shape(
                    sc.clamp_pose(data, handles, 0),
                    sc.clamp_pose(data, handles, 1),
                    handles.wire.mesh.length,
                    handles.wire.mesh.s,
                )
            sw.set_wire_shape(model, data, handles.wire, shape)
            self.settle_steps = sw.settle(model, data)
        data.time = 0.0
        self.model, self.data, self.handles = model, data, handles
        self._warnings = np.zeros(len(data.warning), dtype=int)
        self._check_warnings(data)

    def enable(self) -> None:
        self._require_open("enable")
        self._enabled = True
        self._wall0 = time.perf_counter()

    def send(self, q: FloatArray) -> None:
        _, data, handles = self._require_open("send")
        if not self._enabled:
            raise DriverError("send() before enable(): the simulated servos are not powered")
        q = np.asarray(q, dtype=float)
        if q.shape != (len(self.joint_names),) or not np.all(np.isfinite(q)):
            raise DriverError(f"command must be {len(self.joint_names)} finite joint angles (rad), got {q!r}")
        self.calibration.to_ticks(q)  # what the real servos would refuse, the simulated ones refuse too
        data.ctrl[handles.actuator_ids] = q

    def advance(self, dt: float) -> None:
        """Step the physics by ``dt`` seconds (rounded to whole timesteps, at least one)."""
        model, data, _ = self._require_open("advance")
        if not dt > 0:
            raise ValueError(f"dt must be positive, got {dt!r}")
        for _ in range(max(1, round(dt / model.opt.timestep))):
            mujoco.mj_step(model, data)
            if self._video is not None:
                self._video.capture(data)
        self._check_warnings(data)
        if self.record:
            self.samples.append(self.sample())
        if self.realtime:
            lag = self._wall0 + data.time - time.perf_counter()
            if lag > 0:
                time.sleep(lag)

    def read(self) -> FloatArray:
        _, data, handles = self._require_open("read")
        return sc.joint_positions(data, handles)

    def stop(self) -> None:
        """Hold the current position (targets := measured angles)."""
        if self.data is not None and self.handles is not None and not self._closed:
            self.data.ctrl[self.handles.actuator_ids] = self.read()

    def close(self) -> None:
        """Finish the video (if any). The model, data and samples stay readable."""
        if self._closed:
            return
        self._closed = True
        self._enabled = False
        if self._video is not None:
            video, self._video = self._video, None
            self.video_path = video.close()

    # ------------------------------------------------------------------ extras
    def start_video(self, path: str | Path, *, fps: float = 30.0, width: int = 960, height: int = 540) -> None:
        """Record the run to ``path`` (.gif or .mp4). Raises ``sim.render.RenderUnavailable``
        without an offscreen OpenGL context (the run can go on without video)."""
        self.open()
        model, data, _ = self._require_open("start_video")
        self._video = VideoRecorder(model, path, fps=fps, width=width, height=height)
        self._video.capture(data)

    def sample(self) -> SimSample:
        """The current state as a :class:`SimSample`."""
        _, data, handles = self._require_open("sample")
        tools = tuple(sc.tool_pose(data, handles, k) for k in range(len(handles.arms)))
        feed_mm = None if handles.feed is None else hb.slide_position(data, handles.feed)
        if handles.wire is None:
            return SimSample(t=float(data.time), q=self.read(), tools=tools, feed_mm=feed_mm)
        return SimSample(
            t=float(data.time),
            q=self.read(),
            tools=tools,
            wire=sw.wire_centreline(data, handles.wire).copy(),
            wire_s=handles.wire.mesh.s,
            clamps=(sc.clamp_pose(data, handles, 0), sc.clamp_pose(data, handles, 1)),
            feed_mm=feed_mm,
        )

    def _require_open(self, what: str) -> tuple[mujoco.MjModel, mujoco.MjData, sc.CellHandles]:
        """The open cell's model, data and handles; ``DriverError`` when it is not open."""
        if self.model is None or self._closed:
            raise DriverError(f"{what}() on a MujocoDriver that is not open")
        assert self.data is not None and self.handles is not None  # open() sets all three together
        return self.model, self.data, self.handles

    def _check_warnings(self, data: mujoco.MjData) -> None:
        counts = np.array([w.number for w in data.warning])
        new = np.flatnonzero(counts > self._warnings)
        self._warnings = counts
        if new.size:
            kind = mujoco.mjtWarning(int(new[0])).name
            raise DriverError(
                f"MuJoCo warned {kind} at t = {data.time:.4f} s: the simulation is not trustworthy", result=kind
            )


__all__ = ["MujocoDriver", "SimSample"]
