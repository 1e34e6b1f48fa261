"""Servo and link parameters of the simulated cell, with where every number comes from.

All values are SI (N·m, rad, kg, m, s). The servo's position loop (stiffness ``kp``,
back-EMF damping ``b``, stall torque, mass, from the data sheets) is
:mod:`planner.motion.servo_dynamics`; it maps exactly onto a MuJoCo position actuator plus joint
damping:

* actuator gain ``kp``, force range ``±τ_stall`` (the saturated PWM);
* joint damping ``b = τ_stall / ω_0``,

so that at saturation the joint torque is ``τ_stall − b ω = τ_stall (1 − ω/ω_0)``.

The rotor inertia is not published. The armature (reflected rotor inertia ``J_r N²``) is an
*estimate* from ``J_r ≈ 1.0e-7 kg·m²``, the order of a Ø16–20 mm coreless DC micromotor;
it changes the transient only, never the steady state the tests check.

Links are aluminium round tubes, Ø16 × 1.5 mm (density 2700 kg/m³ → 0.184 kg/m),
simulated as solid cylinders of the tube's mass (the transverse inertia ``m L²/12``
dominates; the radial term differs by < 1 % for links ≥ 100 mm). Servo housings (X series)
are 28.5 × 46.5 × 34 mm.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from planner.motion import servo_dynamics as data_sheet  # the planner's servo, from its data sheet
from planner.servos import ServoModel

ROTOR_INERTIA = 1.0e-7  # kg·m², estimate (see module docstring)

ALUMINIUM_DENSITY = 2700.0  # kg/m³
TUBE_OUTER_RADIUS = 0.008  # m
TUBE_WALL = 0.0015  # m
SERVO_SIZE = (0.0465, 0.0285, 0.034)  # m, along the link, across, height (X-series housing)


@dataclass(frozen=True)
class ServoDynamics(data_sheet.ServoDynamics):
    """The data-sheet servo of :mod:`planner.motion.servo_dynamics` plus what only the simulation needs."""

    @property
    def armature(self) -> float:
        """Reflected rotor inertia (kg·m²), ``J_r N²`` with the estimated rotor inertia."""
        return ROTOR_INERTIA * self.gear_ratio**2


def servo_dynamics(model: ServoModel) -> ServoDynamics:
    """The simulation parameters of a configured servo model (see
    :func:`planner.motion.servo_dynamics.servo_dynamics`)."""
    return ServoDynamics(**dataclasses.asdict(data_sheet.servo_dynamics(model)))


def tube_mass(length: float) -> float:
    """Mass (kg) of an aluminium link tube of ``length`` metres."""
    inner = TUBE_OUTER_RADIUS - TUBE_WALL
    return ALUMINIUM_DENSITY * math.pi * (TUBE_OUTER_RADIUS**2 - inner**2) * length
