"""Comparing a simulated run with its plan: the pieces every job shares.

The samples are the :class:`sim.sample.SimSample` list a :class:`drivers.mujoco.MujocoDriver`
recorded (one per streamed cycle). Times in s, distances in mm, angles in rad.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from planner.types import FloatArray
from sim.sample import SimSample


def sample_times(samples: Sequence[SimSample]) -> FloatArray:
    """The samples' times (s); ``ValueError`` when there are none."""
    if len(samples) == 0:
        raise ValueError("no simulation samples (was the driver recording, and did the stream run?)")
    return np.array([s.t for s in samples])


def nearest_samples(times: FloatArray, samples: Sequence[SimSample]) -> list[SimSample]:
    """For each time (s), the sample whose time is nearest (the earlier one on a tie)."""
    ts = sample_times(samples)
    k = np.argmin(np.abs(np.asarray(times, dtype=float)[:, None] - ts[None, :]), axis=1)
    return [samples[int(i)] for i in k]


def statistics(errs: dict[str, FloatArray], samples: Sequence[SimSample]) -> dict[str, Any]:
    """``simulated_time_s``, ``samples`` and, for every error array ``<name>_<unit>`` of ``errs``
    but ``time_s``, ``<name>_{max,median,final}_<unit>``."""
    out: dict[str, Any] = {"simulated_time_s": float(sample_times(samples)[-1]), "samples": len(samples)}
    for key, values in errs.items():
        if key != "time_s":
            name, unit = key.rsplit("_", 1)
            out.update(
                {
                    f"{name}_max_{unit}": float(np.max(values)),
                    f"{name}_median_{unit}": float(np.median(values)),
                    f"{name}_final_{unit}": float(values[-1]),
                }
            )
    return out


__all__ = ["nearest_samples", "sample_times", "statistics"]
