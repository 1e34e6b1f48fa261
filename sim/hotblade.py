"""The hot-blade cell's own parts in MuJoCo: the blade as a flex rod, the foam block on the feed slide.

**The blade** (:func:`blade_rod`) is a steel strip ``L × w × t`` standing on its edge in the
cutting plane (the world x-y plane): it bends in the plane about its weak axis,
``EI = E w t³/12``, and its width is along world z. It is the 1D flexcomp of :mod:`sim.wire`,
clamped in both grippers like the wire, with

* the weak-axis ``EI``: the flex's second moment is ``π r⁴/4`` of its radius, so the flex
  gets the radius ``r = (w t³ / 3π)^(1/4)`` with ``π r⁴/4 = w t³/12`` (0.644 mm for the
  shipped 13 × 0.5 mm blade);
* the blade's real mass ``ρ L w t`` (18.4 g), not that of a round rod of radius ``r``.

*Anisotropy.* A 1D flex bends isotropically, while the strip is ``(w/t)²`` stiffer across
its width (676× for 13 × 0.5 mm). The flex has ``dof="2d"``: its vertices move only in the
cutting plane, so the out-of-plane mode — the stiff axis — is held rigid, and the in-plane
shape is the elastica of the weak axis, what the planner's GNB computes. That is the right
model because the only out-of-plane load is gravity (−z, along the width), which loads the
stiff axis: the clamped-clamped sag of the straight blade under its own weight,
``q L⁴ / (384 E I_stiff)`` with ``q = ρ w t g`` = 5.0e-4 N/mm and ``E I_stiff = E t w³/12`` =
1.83e7 N·mm², is 1.2e-3 mm for the shipped blade — negligible against the 0.5 mm kerf (the
in-plane bent blade spans a shorter chord and sags less). A 1D flex free out of the plane
would instead sag with the *weak* axis, 676× more. The flex is drawn as a round rod of
radius ``r``; the strip's width is not drawn.

**The block and the feed** (:func:`add_block`, :func:`add_feed_class`,
:func:`add_feed_actuator`). The foam block is the body ``block`` (a translucent box of the
block's size, no collisions, of foam of :data:`FOAM_DENSITY`) on the slide joint named as the
config's feed axis, along world −z: the slide position ``f`` (mm) is the joint's ``qpos``
(``f · 1e-3`` m) and the block frame's origin is at world height ``PLANE_HEIGHT − f`` (its x-y
footprint at the config's block origin), so the cutting plane meets the block at block-frame
``z = f``. The feed servo is a position actuator of its servo model's class whose length is
the *motor angle* (rad): ``gear`` = ``1000 · rad_per_mm`` rad per metre of slide (an ideal,
stiff lead screw or belt, :func:`feed_gear`). Its gain and force range are the servo's, in
motor units (N·m/rad, N·m); the joint's damping and armature are the servo's back-EMF damping
and reflected rotor inertia moved to the slide, ``b g²`` and ``J g²``, so that the slide follows
its command as the servo does (a ramp trails by ``b / kp``, :mod:`sim.servo`). The block's
weight loads the servo by ``m g / g`` N·m, a steady error of ``m g / (g kp)`` rad (0.002 mm for
the shipped 80 g block).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco

from planner.config import BlockSpec, FeedSpec, HotBladeSpec
from sim import servo as sv
from sim.mjcf import numbers
from sim.wire import MM, FlexRod

#: Density (kg/m³) of the foam block: expanded polystyrene, the usual hot-wire foam (EPS 15–30).
FOAM_DENSITY = 25.0
#: The MJCF default class of the feed's slide joint and actuator (a child of its servo model's class).
FEED_CLASS = "feed"
#: Name of the block's body.
BLOCK_BODY = "block"


def blade_rod(blade: HotBladeSpec) -> FlexRod:
    """The hot blade as a flex rod: its length, the radius whose ``π r⁴/4`` is the strip's weak-axis
    ``w t³/12``, its Young's modulus and its mass (see the module docstring)."""
    radius = (blade.width * blade.thickness**3 / (3.0 * math.pi)) ** 0.25
    return FlexRod(length=blade.length, radius=radius, youngs_modulus=blade.youngs_modulus, mass=blade.mass)


def feed_gear(feed: FeedSpec) -> float:
    """Motor rotation per metre of slide travel (rad/m): the feed actuator's gear."""
    return feed.rad_per_mm / MM


def block_mass(block: BlockSpec) -> float:
    """The foam block's mass (kg)."""
    bx, by, bz = block.size
    return FOAM_DENSITY * bx * by * bz * MM**3


def add_feed_class(servo_class: ET.Element, feed: FeedSpec) -> None:
    """Append the feed's default class to ``servo_class`` (the MJCF default class of the feed
    servo's model, whose position actuator it inherits): a slide joint along world −z with the
    servo's damping and armature moved to the slide, the actuator geared to the motor angle."""
    dyn = sv.servo_dynamics(feed.servo.model)
    g = feed_gear(feed)
    cls = ET.SubElement(servo_class, "default", {"class": FEED_CLASS})
    ET.SubElement(
        cls,
        "joint",
        {
            "type": "slide",
            "axis": "0 0 -1",
            "damping": numbers(dyn.damping * g**2),
            "armature": numbers(dyn.armature * g**2),
        },
    )
    ET.SubElement(cls, "position", {"gear": numbers(g), "inheritrange": "0"})


def add_block(world: ET.Element, feed: FeedSpec, block: BlockSpec, height: float) -> None:
    """Append the block's body on its feed slide to ``world``; the cutting plane is at ``height`` (m)."""
    x0, y0 = block.origin
    body = ET.SubElement(
        world, "body", {"name": BLOCK_BODY, "childclass": "cell", "pos": numbers(x0 * MM, y0 * MM, height)}
    )
    ET.SubElement(
        body, "joint", {"name": feed.name, "class": FEED_CLASS, "range": numbers(feed.lower * MM, feed.upper * MM)}
    )
    half = [0.5 * v * MM for v in block.size]
    ET.SubElement(
        body,
        "geom",
        {
            "name": BLOCK_BODY,
            "type": "box",
            "size": numbers(*half),
            "pos": numbers(*half),
            "material": "foam",
            "mass": numbers(block_mass(block)),
        },
    )


def add_feed_actuator(actuator: ET.Element, feed: FeedSpec) -> None:
    """Append the feed servo's position actuator to ``actuator``: ctrl = motor angle (rad), in the
    feed joint's limits (motor units)."""
    ET.SubElement(
        actuator,
        "position",
        {
            "name": feed.name,
            "joint": feed.name,
            "class": FEED_CLASS,
            "ctrlrange": numbers(feed.joint.lower, feed.joint.upper),
        },
    )


@dataclass(frozen=True)
class FeedHandles:
    """Indices of the compiled feed axis: the slide joint's ``qpos_adr`` and ``dof_adr``, its
    actuator, the block's body and ``metres_per_rad`` (slide travel per motor radian, m/rad)."""

    qpos_adr: int
    dof_adr: int
    actuator_id: int
    block_body: int
    metres_per_rad: float


def feed_handles(model: mujoco.MjModel, feed: FeedSpec) -> FeedHandles:
    """Look up the compiled feed axis of ``feed`` (built by :func:`add_block` and :func:`add_feed_actuator`)."""
    joint = model.joint(feed.name)
    return FeedHandles(
        qpos_adr=int(joint.qposadr[0]),
        dof_adr=int(joint.dofadr[0]),
        actuator_id=int(model.actuator(feed.name).id),
        block_body=int(model.body(BLOCK_BODY).id),
        metres_per_rad=1.0 / feed_gear(feed),
    )


def slide_position(data: mujoco.MjData, feed: FeedHandles) -> float:
    """The slide position ``f`` (mm): the cutting plane meets the block at block-frame z = f."""
    return float(data.qpos[feed.qpos_adr]) / MM
