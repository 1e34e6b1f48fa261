"""The blade job as a :class:`planner.jobs.Job`: its members, from the blade job's modules."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes

from planner.config import CellConfig
from planner.geometry import Curve
from planner.jobs.blade import _evaluate, _output
from planner.jobs.blade._plan import plan_blade
from planner.jobs.blade._types import BladePlan
from planner.outputs import Staging
from planner.progress import Progress
from planner.types import FloatArray
from sim.sample import SimSample


class BladeJobType:
    """One arm cuts a fair contour with the blade tangent to it."""

    kind = "blade"

    def plan(self, config: CellConfig, progress: Progress) -> BladePlan:
        return plan_blade(config, progress=progress)

    def write(self, plan: BladePlan, out_dir: str | Path | Staging, figures: bool = True) -> list[Path]:
        return _output.write_plan(plan, out_dir, figures)

    def summary(self, plan: BladePlan, files: Sequence[Path]) -> dict[str, Any]:
        return _output.summary(plan, files)

    def format_lines(self, summary: dict[str, Any]) -> list[str]:
        return _output.format_lines(summary)

    def simulated_wire(self, plan: BladePlan) -> Curve | None:
        return None

    def errors(self, plan: BladePlan, samples: Sequence[SimSample]) -> dict[str, FloatArray]:
        return _evaluate.errors(plan, samples)

    def evaluation(self, plan: BladePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray]) -> dict[str, Any]:
        return _evaluate.evaluation(plan, samples, errs)

    def write_evaluation(self, plan: BladePlan, samples: Sequence[SimSample], stage: Staging) -> list[Path]:
        return []

    def plot_evaluation(
        self, plan: BladePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray], geometry: Axes, errors: Axes
    ) -> None:
        _evaluate.plot_evaluation(plan, samples, errs, geometry, errors)

    def format_evaluation(self, evaluation: dict[str, Any], summary: dict[str, Any]) -> list[str]:
        return _evaluate.format_evaluation(evaluation, summary)


#: The blade job.
BLADE = BladeJobType()

__all__ = ["BLADE", "BladeJobType"]
