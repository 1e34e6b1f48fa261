"""The hot-blade job: a bent elastic blade swept through foam cuts a doubly curved surface.

Two arms hold the ends of a thin heated steel strip standing on its edge in the cutting plane; it
takes the shape of an elastica (:mod:`planner.gnb`), and a feed axis moves the foam block through
it. At stations along the feed the blade's end poses are fitted so that its part inside the block
cuts the design (Brander, Gravesen & Nørbjerg, "Approximation by planar elastic curves", 2017);
the cut between stations is checked too, and the predicted cut surface, the nearest surface the
blade can cut, is measured against the design (Brander et al., "Designing for hot-blade cutting",
2016). Derivation and conventions: ``docs/hotblade_job.md``.

Public: :func:`plan_hotblade`, :func:`write_plan`, :func:`summary`, the plan's types
(:class:`HotBladePlan`, :class:`HotBladeStation`, :class:`CutSection`), the design input
(:func:`load_design_mesh`, :class:`Station`, :func:`stations_mesh`, :func:`section_profiles`),
the station fit (:func:`fit_station`, :func:`fit_stations`, :class:`StationFit`,
:class:`Footprint`) and the cut surface's tools (:func:`cut_surface`, :func:`deviation`,
:class:`Deviation`, :func:`surface_distance`, :func:`write_stl`).
"""

from planner.jobs.hotblade._design import Station, load_design_mesh, offset_profile, section_profiles, stations_mesh
from planner.jobs.hotblade._fit import Footprint, StationFit, fit_station, fit_stations
from planner.jobs.hotblade._job import HOTBLADE
from planner.jobs.hotblade._output import summary, write_plan
from planner.jobs.hotblade._plan import plan_hotblade
from planner.jobs.hotblade._surface import Deviation, cut_surface, deviation, surface_distance, write_stl
from planner.jobs.hotblade._types import CutSection, HotBladePlan, HotBladeStation

__all__ = [
    "HOTBLADE",
    "CutSection",
    "Deviation",
    "Footprint",
    "HotBladePlan",
    "HotBladeStation",
    "Station",
    "StationFit",
    "cut_surface",
    "deviation",
    "fit_station",
    "fit_stations",
    "load_design_mesh",
    "offset_profile",
    "plan_hotblade",
    "section_profiles",
    "stations_mesh",
    "summary",
    "surface_distance",
    "write_plan",
    "write_stl",
]
