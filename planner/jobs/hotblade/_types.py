"""What a planned hot-blade job holds: its stations, the cut it predicts, the trajectory to stream.

Frames and units: blade end poses, shapes and tool poses in the world's cutting plane (mm,
rad CCW from +x); sections, the cut surface and the design in the block frame (mm; z = the
feed position at which a section is cut). Joint vectors in config order: the two arms'
joints, then the feed axis in motor rad (:class:`planner.config.FeedSpec`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import trimesh

from planner.config import CellConfig
from planner.geometry import Curve
from planner.gnb import GNBResult
from planner.jobs.hotblade._fit import StationFit
from planner.jobs.hotblade._spatial import SpatialCheck
from planner.jobs.hotblade._surface import Deviation
from planner.motion.trajectory import JointTrajectory
from planner.pose import Pose
from planner.rod3d import Rod3DResult
from planner.types import FloatArray


@dataclass(frozen=True, eq=False)
class HotBladeStation:
    """The blade at one station along the feed.

    ``feed`` (mm): the slide position (the block's z in the cutting plane); ``time`` (s): when
    the cell passes it. ``left``/``right``: the blade's end poses (world, mm, rad; tangent
    along the blade from left to right); ``shape``: the GNB equilibrium between them;
    ``target``: the design section offset by half the kerf toward the waste (world frame);
    ``fit``: the station fit. ``q``: where the joints are (rad, 7); ``command``: the servo
    goals that hold them there against the blade's load (rad, 7). ``max_deviation`` (mm): the
    largest distance from this station's cut section to the design. ``spatial``: the blade in
    space under its weight, with its lateral-torsional margin
    (:mod:`planner.jobs.hotblade._spatial`).
    """

    index: int
    feed: float
    time: float
    left: Pose
    right: Pose
    shape: GNBResult
    target: Curve
    fit: StationFit
    q: FloatArray
    command: FloatArray
    max_deviation: float
    spatial: Rod3DResult

    @property
    def max_strain(self) -> float:
        """The blade's largest bending strain |κ|·t/2 here."""
        return float(self.shape.max_strain or 0.0)

    @property
    def stability_margin(self) -> float:
        """GNB's dimensionless stability margin (> 0: stable)."""
        return float(self.shape.stability_margin)

    @property
    def spatial_margin(self) -> float:
        """The spatial (lateral-torsional and in-plane) stability margin μL²/EI (> 0: stable)."""
        return float(self.spatial.stability_margin)


@dataclass(frozen=True, eq=False)
class CutSection:
    """One section of the predicted cut surface: at feed ``feed`` (mm) the part's face is the
    polyline ``points`` ((n, 2), block frame, mm: the blade inside the block offset by half the
    kerf toward the part); ``station``: the index of the station it is, or None for a section
    between stations (where the joints follow the planned path between their waypoints);
    ``max_deviation`` (mm): its largest distance to the design; ``spatial_margin``: the
    spatial stability margin of the blade cutting it (μL²/EI, > 0: stable)."""

    feed: float
    points: FloatArray
    station: int | None
    max_deviation: float
    spatial_margin: float


@dataclass(frozen=True, eq=False)
class HotBladePlan:
    """The planned hot-blade job.

    ``stations``: the blade fitted at every station; ``sections``: the cut checked densely
    (stations and the sections between them, increasing feed); ``cut``: the predicted cut
    surface lofted through ``sections`` (block frame), ``design``: the design mesh,
    ``deviation``: the cut's distance from the design. ``trajectory``: the servo commands of
    all seven joints (see :mod:`planner.jobs.hotblade._plan`). ``spatial``: every held blade
    in space (:class:`~planner.jobs.hotblade._spatial.SpatialCheck`). ``info``: timings, servo
    compensation, feed and motion figures.
    """

    config: CellConfig
    stations: tuple[HotBladeStation, ...]
    sections: tuple[CutSection, ...]
    cut: trimesh.Trimesh
    design: trimesh.Trimesh
    deviation: Deviation
    trajectory: JointTrajectory
    spatial: SpatialCheck
    info: Mapping[str, Any] = field(default_factory=dict)


__all__ = ["CutSection", "HotBladePlan", "HotBladeStation"]
