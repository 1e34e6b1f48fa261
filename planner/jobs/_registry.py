"""The registry of jobs: which :class:`~planner.jobs.Job` plans a config, by its ``[cell] job`` kind.

To add a job, give it a sub-package of :mod:`planner.jobs` with a :class:`~planner.jobs.Job`
object and list that object in :data:`JOBS` (and its ``[job]`` table in :mod:`planner.config`).
"""

from __future__ import annotations

from planner.config import CellConfig
from planner.errors import ConfigError
from planner.jobs._protocol import Job
from planner.jobs.blade import BLADE
from planner.jobs.hotblade import HOTBLADE
from planner.jobs.wire import WIRE

#: Every job, by kind.
JOBS: dict[str, Job] = {job.kind: job for job in (WIRE, BLADE, HOTBLADE)}


def job_of_kind(kind: str) -> Job:
    """The job of kind ``kind``; :class:`~planner.errors.ConfigError` for an unknown one."""
    try:
        return JOBS[kind]
    except KeyError:
        raise ConfigError(f"unknown job kind {kind!r}; expected one of {', '.join(map(repr, JOBS))}") from None


def job_for(config: CellConfig) -> Job:
    """The job that plans ``config`` (by ``config.job_kind``); :class:`~planner.errors.ConfigError`
    naming the config's file for an unknown kind."""
    if config.job_kind not in JOBS:
        raise ConfigError(
            f"unknown job kind {config.job_kind!r}; expected one of {', '.join(map(repr, JOBS))}",
            file=config.path,
            key="cell.job",
        )
    return JOBS[config.job_kind]


__all__ = ["JOBS", "job_for", "job_of_kind"]
