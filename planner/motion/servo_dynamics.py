"""What a Dynamixel servo in position mode does under load, from its data sheet (pure numbers).

All values are SI (N·m, rad, kg, s). A Dynamixel X-series servo in position mode is a P
controller on the motor PWM: ``PWM = (KPP / 128) · e`` with ``e`` the position error in
ticks and ``KPP`` the *Position P Gain* register (84), saturated at the *PWM Limit*
register (36, 885 = 100 %). A DC motor at a fixed PWM has a linear torque-speed line
``τ = τ_stall · PWM/885 · (1 − ω/ω_0)``. Below saturation the servo is therefore a spring
towards its goal with a viscous back-EMF damping:

* stiffness ``kp = τ_stall · (KPP/128) · (ticks/rev / 2π) / 885``   (N·m/rad)
* damping ``b = τ_stall / ω_0``                                    (N·m·s/rad)
* saturation: the torque is at most ``τ_stall``, reached at the error ``τ_stall / kp``;
* at rest under an external torque ``τ_ext``: ``kp (q_goal − q) + τ_ext = 0``;
* on a ramp of speed ``v`` it trails by ``b v / kp``, i.e. by the time ``b / kp``
  (the steady error of ``kp (q_goal − q) = b q̇``; the inertia adds no steady error).

:mod:`planner.jobs._compensation` uses these to command the wire job; :mod:`sim.servo`
builds the MuJoCo actuators from the same numbers.

The data-sheet values come from the servo catalogue, :mod:`planner.servos`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.servos import ServoModel

__all__ = ["PWM_LIMIT", "ServoDynamics", "servo_dynamics"]

PWM_LIMIT = 885  # PWM Limit register at 100 %


@dataclass(frozen=True)
class ServoDynamics:
    """Data-sheet facts of one servo model (SI) and the position loop they make."""

    name: str
    stall_torque: float  # N·m
    no_load_speed: float  # rad/s
    mass: float  # kg
    gear_ratio: float
    position_p_gain: int  # register value, KPP
    ticks_per_revolution: int = 4096

    @property
    def kp(self) -> float:
        """Stiffness (N·m/rad) of the position loop before the PWM saturates."""
        return (
            self.stall_torque * (self.position_p_gain / 128.0) * (self.ticks_per_revolution / (2 * math.pi)) / PWM_LIMIT
        )

    @property
    def damping(self) -> float:
        """Viscous damping (N·m·s/rad): the slope of the motor's torque-speed line."""
        return self.stall_torque / self.no_load_speed

    @property
    def following_lag(self) -> float:
        """Time (s) by which the servo trails a constant-speed ramp, ``b / kp``."""
        return self.damping / self.kp

    @property
    def saturation_error(self) -> float:
        """Position error (rad) above which the PWM saturates and the torque is the stall torque."""
        return self.stall_torque / self.kp


def servo_dynamics(model: ServoModel) -> ServoDynamics:
    """The position loop of a catalogued servo model (:data:`planner.servos.SERVO_MODELS`)."""
    return ServoDynamics(
        name=model.name,
        stall_torque=model.stall_torque,
        no_load_speed=model.max_speed,
        mass=model.mass,
        gear_ratio=model.gear_ratio,
        position_p_gain=model.position_p_gain,
        ticks_per_revolution=model.ticks_per_revolution,
    )
