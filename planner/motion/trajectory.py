"""The joint trajectory every planner produces and every driver streams.

A :class:`JointTrajectory` is sampled at a fixed rate: ``t[k] = k / rate_hz`` seconds,
``q`` joint positions (rad), ``qd`` velocities (rad/s), ``qdd`` accelerations (rad/s²),
each of shape (N, dof), with one name per joint column.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from planner.types import FloatArray


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """Joint positions, velocities and accelerations sampled at ``rate_hz`` (SI: s, rad)."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    joint_names: tuple[str, ...]
    rate_hz: float
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or len(t) < 1:
            raise ValueError(f"t must be a non-empty 1-D array, got shape {t.shape}")
        for name in ("q", "qd", "qdd"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (len(t), len(self.joint_names)):
                raise ValueError(f"{name} must have shape ({len(t)}, {len(self.joint_names)}), got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} contains NaN or infinite values")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        t.setflags(write=False)
        object.__setattr__(self, "t", t)
        if not self.rate_hz > 0:
            raise ValueError(f"rate_hz must be positive, got {self.rate_hz!r}")

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample."""
        return float(self.t[-1] - self.t[0])

    def __len__(self) -> int:
        return len(self.t)

    def to_csv(self, path: str | Path) -> Path:
        """Write columns t, then q_<joint>, qd_<joint>, qdd_<joint> for every joint."""
        path = Path(path)
        header = ["t"] + [f"{p}_{n}" for p in ("q", "qd", "qdd") for n in self.joint_names]
        data = np.column_stack([self.t, self.q, self.qd, self.qdd])
        with path.open("w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(data.tolist())
        return path

    @classmethod
    def from_csv(cls, path: str | Path, rate_hz: float | None = None) -> JointTrajectory:
        """Read a file written by :meth:`to_csv` (values round-trip exactly). The joint names
        come from the ``q_<joint>`` columns; ``rate_hz`` (not stored in the CSV) defaults to
        (N - 1) / (t[-1] - t[0]), and must be given for a single sample."""
        path = Path(path)
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        if not rows:
            raise ValueError(f"{path}: empty file, expected a header row")
        header = rows[0]
        n = (len(header) - 1) // 3
        names = [h[2:] for h in header[1 : 1 + n]]
        expected = ["t"] + [f"{p}_{j}" for p in ("q", "qd", "qdd") for j in names]
        if n < 1 or header != expected:
            raise ValueError(f"{path}: header {header} is not t, q_<joint>..., qd_<joint>..., qdd_<joint>...")
        data = np.array(rows[1:], dtype=float).reshape(-1, len(header))
        t = data[:, 0]
        if rate_hz is None:
            if len(t) < 2:
                raise ValueError(f"{path}: a single sample does not tell the rate; give rate_hz")
            rate_hz = (len(t) - 1) / float(t[-1] - t[0])
        return cls(
            t=t,
            q=data[:, 1 : 1 + n],
            qd=data[:, 1 + n : 1 + 2 * n],
            qdd=data[:, 1 + 2 * n :],
            joint_names=tuple(names),
            rate_hz=float(rate_hz),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "rate_hz": self.rate_hz,
            "joint_names": list(self.joint_names),
            "t": self.t.tolist(),
            "q": self.q.tolist(),
            "qd": self.qd.tolist(),
            "qdd": self.qdd.tolist(),
        }

    def to_json(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_dict()), encoding="utf-8")
        return path

    @classmethod
    def from_json(cls, path: str | Path) -> JointTrajectory:
        d = json.loads(Path(path).read_text(encoding="utf-8"))
        return cls(
            t=np.array(d["t"]),
            q=np.array(d["q"]),
            qd=np.array(d["qd"]),
            qdd=np.array(d["qdd"]),
            joint_names=tuple(d["joint_names"]),
            rate_hz=float(d["rate_hz"]),
        )
