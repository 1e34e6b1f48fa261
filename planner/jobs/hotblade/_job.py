"""The hot-blade job as a :class:`planner.jobs.Job`: its members, from the hot-blade job's modules."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes

from planner.config import CellConfig
from planner.geometry import Curve
from planner.jobs.hotblade import _evaluate, _output
from planner.jobs.hotblade._plan import plan_hotblade
from planner.jobs.hotblade._types import HotBladePlan
from planner.outputs import Staging
from planner.progress import Progress
from planner.types import FloatArray
from sim.sample import SimSample


class HotBladeJobType:
    """A bent elastic blade, held by two arms, cuts a doubly curved surface as the foam moves through it."""

    kind = "hotblade"

    def plan(self, config: CellConfig, progress: Progress) -> HotBladePlan:
        return plan_hotblade(config, progress=progress)

    def write(self, plan: HotBladePlan, out_dir: str | Path | Staging, figures: bool = True) -> list[Path]:
        return _output.write_plan(plan, out_dir, figures)

    def summary(self, plan: HotBladePlan, files: Sequence[Path]) -> dict[str, Any]:
        return _output.summary(plan, files)

    def format_lines(self, summary: dict[str, Any]) -> list[str]:
        return _output.format_lines(summary)

    def simulated_wire(self, plan: HotBladePlan) -> Curve | None:
        return plan.stations[0].shape

    def errors(self, plan: HotBladePlan, samples: Sequence[SimSample]) -> dict[str, FloatArray]:
        return _evaluate.errors(plan, samples)

    def evaluation(
        self, plan: HotBladePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray]
    ) -> dict[str, Any]:
        return _evaluate.evaluation(plan, samples, errs)

    def write_evaluation(self, plan: HotBladePlan, samples: Sequence[SimSample], stage: Staging) -> list[Path]:
        return _evaluate.write_evaluation(plan, samples, stage)

    def plot_evaluation(
        self,
        plan: HotBladePlan,
        samples: Sequence[SimSample],
        errs: dict[str, FloatArray],
        geometry: Axes,
        errors: Axes,
    ) -> None:
        _evaluate.plot_evaluation(plan, samples, errs, geometry, errors)

    def format_evaluation(self, evaluation: dict[str, Any], summary: dict[str, Any]) -> list[str]:
        return _evaluate.format_evaluation(evaluation, summary)


#: The hot-blade job.
HOTBLADE = HotBladeJobType()

__all__ = ["HOTBLADE", "HotBladeJobType"]
