"""Servo and link parameters of the simulated cell, with where every number comes from.

All values are SI (N·m, rad, kg, m, s). A Dynamixel X-series servo in position mode is a
P controller on the motor PWM: ``PWM = (KPP / 128) · e`` with ``e`` the position error in
ticks and ``KPP`` the *Position P Gain* register (84), saturated at the *PWM Limit*
register (36, 885 = 100 %). A DC motor at a fixed PWM has a linear torque-speed line
``τ = τ_stall · PWM/885 · (1 − ω/ω_0)``. This maps exactly onto a MuJoCo position
actuator plus joint damping:

* ``kp = τ_stall · (KPP/128) · (4096 / 2π) / 885``        (N·m/rad, actuator gain)
* force range ``±τ_stall``                                  (the saturated PWM)
* joint damping ``b = τ_stall / ω_0``                       (N·m·s/rad, back-EMF)

so that at saturation the joint torque is ``τ_stall − b ω = τ_stall (1 − ω/ω_0)``.

Data sheet values (ROBOTIS e-Manual, XM430-W350 and XL430-W250 pages):

============  ===========  ==============  ======  ===========  ==========  ============
model         stall torque  no-load speed  mass    gear ratio   P gain      size (mm)
============  ===========  ==============  ======  ===========  ==========  ============
XM430-W350    4.1 N·m 12 V  46 rpm 12 V     82 g    353.5 : 1    800         28.5×46.5×34
XL430-W250    1.4 N·m 11.1V 57 rpm 11.1 V   57.2 g  258.5 : 1    640         28.5×46.5×34
============  ===========  ==============  ======  ===========  ==========  ============

The rotor inertia is not published. The armature (reflected rotor inertia ``J_r N²``) is an
*estimate* from ``J_r ≈ 1.0e-7 kg·m²``, the order of a Ø16–20 mm coreless DC micromotor;
it changes the transient only, never the steady state the tests check.

Links are aluminium round tubes, Ø16 × 1.5 mm (density 2700 kg/m³ → 0.184 kg/m),
simulated as solid cylinders of the tube's mass (the transverse inertia ``m L²/12``
dominates; the radial term differs by < 1 % for links ≥ 100 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.config import ServoModel

TICKS_PER_REV = 4096
PWM_LIMIT = 885
ROTOR_INERTIA = 1.0e-7  # kg·m², estimate (see module docstring)

ALUMINIUM_DENSITY = 2700.0  # kg/m³
TUBE_OUTER_RADIUS = 0.008  # m
TUBE_WALL = 0.0015  # m
SERVO_SIZE = (0.0465, 0.0285, 0.034)  # m, along the link, across, height (X-series housing)


@dataclass(frozen=True)
class ServoDynamics:
    """Simulation parameters of one servo model (SI)."""

    name: str
    stall_torque: float  # N·m
    no_load_speed: float  # rad/s
    mass: float  # kg
    gear_ratio: float
    position_p_gain: int  # register value, KPP

    @property
    def kp(self) -> float:
        """Position actuator gain (N·m/rad) equivalent to the servo's P gain before saturation."""
        return self.stall_torque * (self.position_p_gain / 128.0) * (TICKS_PER_REV / (2 * math.pi)) / PWM_LIMIT

    @property
    def damping(self) -> float:
        """Joint damping (N·m·s/rad): the slope of the motor's torque-speed line."""
        return self.stall_torque / self.no_load_speed

    @property
    def armature(self) -> float:
        """Reflected rotor inertia (kg·m²), ``J_r N²`` with the estimated rotor inertia."""
        return ROTOR_INERTIA * self.gear_ratio**2

    @property
    def following_lag(self) -> float:
        """Time (s) by which the servo trails a constant-speed ramp, ``b / kp`` (first order:
        the steady lag of ``kp (q_goal − q) = b q̇``)."""
        return self.damping / self.kp

    @property
    def saturation_error(self) -> float:
        """Position error (rad) above which the PWM saturates and the torque is the stall torque."""
        return self.stall_torque / self.kp


_DATASHEET = {
    "XM430-W350": dict(stall_torque=4.1, mass=0.082, gear_ratio=353.5, position_p_gain=800),
    "XL430-W250": dict(stall_torque=1.4, mass=0.0572, gear_ratio=258.5, position_p_gain=640),
}


def servo_dynamics(model: ServoModel) -> ServoDynamics:
    """The simulation parameters of a configured servo model (no-load speed from the config's model)."""
    try:
        sheet = _DATASHEET[model.name]
    except KeyError:
        raise ValueError(f"no simulation data for servo model {model.name!r}; known: {sorted(_DATASHEET)}") from None
    return ServoDynamics(name=model.name, no_load_speed=model.max_speed, **sheet)


def tube_mass(length: float) -> float:
    """Mass (kg) of an aluminium link tube of ``length`` metres."""
    inner = TUBE_OUTER_RADIUS - TUBE_WALL
    return ALUMINIUM_DENSITY * math.pi * (TUBE_OUTER_RADIUS**2 - inner**2) * length
