"""What a job is: the members every job of a cell provides, and what its plan carries.

A job turns a :class:`~planner.config.CellConfig` into a plan (:meth:`Job.plan`), writes it
(:meth:`Job.write`), summarises it (:meth:`Job.summary`, :meth:`Job.format_lines`) and,
after a simulated run, compares what the simulation did with what was planned
(:meth:`Job.errors`, :meth:`Job.evaluation`, :meth:`Job.plot_evaluation`,
:meth:`Job.format_evaluation`). The registry (:mod:`planner.jobs._registry`) finds the job
of a config by its ``[cell] job`` kind. Units: mm, rad, s (summary keys say which).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

from matplotlib.axes import Axes

from planner.config import CellConfig
from planner.geometry import Curve
from planner.motion.trajectory import JointTrajectory
from planner.outputs import Staging
from planner.progress import Progress
from planner.types import FloatArray
from sim.sample import SimSample


class JobPlan(Protocol):
    """What every plan carries: its config and the joint trajectory to stream."""

    @property
    def config(self) -> CellConfig: ...

    @property
    def trajectory(self) -> JointTrajectory: ...


class Job(Protocol):
    """The members of a job (see the module docstring)."""

    #: The ``[cell] job`` value of the configs this job plans.
    kind: str

    def plan(self, config: CellConfig, progress: Progress) -> Any:
        """The plan (a :class:`JobPlan`); raises ``InfeasibleError`` before anything is written."""

    def write(self, plan: Any, out_dir: str | Path | Staging, figures: bool = True) -> list[Path]:
        """Write the plan's files and (``figures``) its figures into ``out_dir``, whole or not at all."""

    def summary(self, plan: Any, files: Sequence[Path]) -> dict[str, Any]:
        """JSON-ready numbers of the plan (``job``, ``cell``, ``duration_s``, ``joints``, ...)."""

    def format_lines(self, summary: dict[str, Any]) -> list[str]:
        """The job's own lines of the human summary (indented two spaces)."""

    def simulated_wire(self, plan: Any) -> Curve | None:
        """The wire shape the simulated cell starts with (None: the cell holds no wire)."""

    def errors(self, plan: Any, samples: Sequence[SimSample]) -> dict[str, FloatArray]:
        """Error arrays of a simulated run against the plan, with ``time_s`` (s)."""

    def evaluation(self, plan: Any, samples: Sequence[SimSample], errs: dict[str, FloatArray]) -> dict[str, Any]:
        """Flat JSON-ready statistics of ``errs`` (and what else the job compares)."""

    def write_evaluation(self, plan: Any, samples: Sequence[SimSample], stage: Staging) -> list[Path]:
        """Files of the simulated run the job writes into the run's folder ``stage`` (final paths)."""

    def plot_evaluation(
        self, plan: Any, samples: Sequence[SimSample], errs: dict[str, FloatArray], geometry: Axes, errors: Axes
    ) -> None:
        """Draw simulated against planned geometry on ``geometry`` and ``errs`` against time on ``errors``."""

    def format_evaluation(self, evaluation: dict[str, Any], summary: dict[str, Any]) -> list[str]:
        """The lines saying how the simulated run followed the plan (``summary``: the plan's)."""


__all__ = ["Job", "JobPlan"]
