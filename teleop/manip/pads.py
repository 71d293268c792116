"""Fingertip pads as the grip sees them: the centre of curvature under each fingertip site.

A fingertip presses an object along the normal of its surface at the contact, and that normal passes
through the centre of curvature of the fingertip's geometry there: the centre of a sphere, the nearest
point of a capsule's axis. Aiming these centres (not the sites on the skin) at the object's centre
puts every contact normal through the object's centre, so that the grip squeezes the object instead
of pushing it out between rounded fingertips.

For each fingertip site, the geom of its body whose surface lies nearest to the site is taken; a
sphere gives its centre, a capsule the nearest point of its axis segment, an ellipsoid or cylinder its
centre line point likewise (the shorter axes as the radius), and any other geom (box, mesh) the site
itself with radius 0. The centre is added to the hand's model as a site ``manip_pad_<finger>``
(group 4, invisible by default) for :class:`teleop.sim.ik.FingertipIK` to place.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from teleop.hands.sim_hand import SimHand

__all__ = ["PAD_PREFIX", "Pad", "add_pad_sites", "find_pads"]

PAD_PREFIX = "manip_pad_"
"""Prefix of the pad-centre site names."""


@dataclass(frozen=True)
class Pad:
    """One fingertip pad.

    Attributes:
        finger: the human finger the fingertip follows.
        body: the fingertip site's body.
        centre: (3,) the centre of curvature in the body's frame, metres.
        offset: (3,) the site's position minus the centre, body frame, metres.
        radius: distance from the centre to the skin through the site, metres.
    """

    finger: str
    body: str
    centre: np.ndarray
    offset: np.ndarray
    radius: float

    @property
    def site(self) -> str:
        """The name of the pad-centre site."""
        return PAD_PREFIX + self.finger


def _local(m: mujoco.MjModel, g: int, p: np.ndarray) -> np.ndarray:
    """Point ``p`` of the body frame in geom ``g``'s frame."""
    inv, out = np.empty(4), np.empty(3)
    mujoco.mju_negQuat(inv, m.geom_quat[g])
    mujoco.mju_rotVecQuat(out, p - m.geom_pos[g], inv)
    return out


def _to_body(m: mujoco.MjModel, g: int, p: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    mujoco.mju_rotVecQuat(out, p, m.geom_quat[g])
    return m.geom_pos[g] + out


def _centre(m: mujoco.MjModel, g: int, site: np.ndarray) -> tuple[np.ndarray, float] | None:
    """(centre in the body frame, radius) of geom ``g`` under ``site`` (body frame), or None."""
    t, size = int(m.geom_type[g]), m.geom_size[g]
    G = mujoco.mjtGeom
    p = _local(m, g, site)
    if t == int(G.mjGEOM_SPHERE):
        c, r = np.zeros(3), size[0]
    elif t == int(G.mjGEOM_CAPSULE):
        c, r = np.array([0.0, 0.0, np.clip(p[2], -size[1], size[1])]), size[0]
    elif t == int(G.mjGEOM_CYLINDER):
        c, r = np.array([0.0, 0.0, np.clip(p[2], -size[1], size[1])]), size[0]
    elif t == int(G.mjGEOM_ELLIPSOID):
        k = int(np.argmax(size))
        c = np.zeros(3)
        c[k] = np.clip(p[k], -(size[k] - min(size)), size[k] - min(size))
        r = float(min(size))
    else:
        return None
    return _to_body(m, g, c), float(r)


def find_pads(hand: SimHand) -> tuple[Pad, ...]:
    """The pad of each of ``hand``'s fingertips (module docstring), in :attr:`SimHand.tip_sites` order."""
    m = hand.model
    pads = []
    for finger, s in zip(hand.fingers, hand.tip_sites, strict=True):
        sid = m.site(s).id
        b = int(m.site_bodyid[sid])
        site = m.site_pos[sid].copy()
        best: tuple[float, np.ndarray, float] | None = None
        for g in np.flatnonzero(m.geom_bodyid == b):
            if not (m.geom_contype[g] or m.geom_conaffinity[g]):
                continue
            found = _centre(m, int(g), site)
            if found is None:
                continue
            c, r = found
            gap = abs(np.linalg.norm(site - c) - r)
            if best is None or gap < best[0]:
                best = (gap, c, r)
        if best is None:
            c, r = site, 0.0
        else:
            c = best[1]
            r = float(np.linalg.norm(site - c)) if best[0] > best[2] else best[2]
        pads.append(Pad(finger, m.body(b).name, c, site - c, float(r)))
    return tuple(pads)


def add_pad_sites(spec: mujoco.MjSpec, pads: tuple[Pad, ...]) -> None:
    """Add each pad's centre as a site of its body to ``spec``."""
    for p in pads:
        spec.body(p.body).add_site(name=p.site, pos=list(p.centre), size=[0.002, 0, 0], group=4)
