"""How near the robot's own body a surface is, for a footprint other than the thesis' disc.

The thesis judges a collision by the laser: the nearest range below ε_obs = 0.4 m (Table 3.1),
which on the Fetch (a 0.30 m disc with its laser at the centre) is a surface within 0.10 m of
the body. For another footprint (a robot profile's rectangle, ``alongside.sim.robots``) the envs
keep that margin, the *skin* s = ε_obs − 0.30 m, round the footprint itself:

- the **clearance** of a scan is the smallest distance from a return to the footprint:
  ``Footprint.distance`` of the return's point in the robot frame (origin at the turning point,
  the laser at (``laser_x``, 0)), exact for both shapes. For a disc on the laser it is the range
  less the radius, so ``clearance < s`` is the thesis' ``range < ε_obs``. A return is a point on
  a surface, so its distance to the box is exact where a beam's range less the box's edge along
  that beam would overstate it (by up to 2.4× on the side of the 0.7 × 0.55 m box near its front
  corners, which the laser sees at a slant);
- a **crash** is a clearance below s, or the simulator's contact flag;
- ``d_obs``, what the envs' flags, the near-body cost and the crash test read, is the clearance
  plus 0.30 m: the range the Fetch's laser would read at the same clearance, so every threshold
  of the thesis keeps its meaning (``d_obs < ε_obs`` is the crash).

The Fetch itself (a params' ``footprint`` of None) takes none of this: its crash is the scan's
minimum below ε_obs, bit for bit as before.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from alongside.sim.robots import Footprint

__all__ = ["THESIS_RADIUS", "skin", "check_footprint", "beam_edges", "Clearance", "profile_body", "step_eps"]

THESIS_RADIUS = 0.30  # m, the Fetch's disc, for which the thesis set ε_obs = 0.4 m


def skin(eps_obs: float) -> float:
    """m: the margin round the footprint that counts as a collision: ε_obs less the Fetch's
    0.30 m (0.10 m with the thesis' numbers)."""
    return float(eps_obs) - THESIS_RADIUS


def check_footprint(owner: str, footprint: Footprint | None, laser_x: float, eps_obs: float) -> None:
    """Refuse a params' footprint that the envs cannot judge, in one line naming the field."""
    if footprint is None:
        if laser_x != 0.0:
            raise ValueError(f"{owner}.laser_x={laser_x}: without a footprint the robot is the thesis' disc with its "
                             f"laser at the centre. Fix: pass footprint= too, or use {owner}.for_robot(profile).")
        return
    if not isinstance(footprint, Footprint):
        raise ValueError(f"{owner}.footprint={footprint!r}: need an alongside.sim.robots.Footprint or None. "
                         f"Fix: use {owner}.for_robot(load_robot(NAME)).")
    if not skin(eps_obs) > 0.0:
        raise ValueError(f"{owner}.eps_obs={eps_obs}: with a footprint the collision margin is eps_obs − "
                         f"{THESIS_RADIUS} m round the body, which must be > 0. Fix: use eps_obs=0.4.")
    if not (np.isfinite(laser_x) and -footprint.rear <= laser_x <= (footprint.radius if footprint.shape == "disc"
                                                                      else footprint.front)):
        raise ValueError(f"{owner}.laser_x={laser_x}: the laser must lie on the footprint. Fix: give a value "
                         "between its rear and front edges (m ahead of the turning point).")


def beam_edges(footprint: Footprint, laser_x: float, angles: np.ndarray) -> np.ndarray:
    """(n,) m: distance from the laser at (``laser_x``, 0) along each beam (``angles`` (n,) rad,
    robot frame) to the footprint's edge (the laser lies on the footprint)."""
    c, s = np.cos(angles), np.sin(angles)
    if footprint.shape == "disc":  # |(laser_x + t c, t s)| = r
        return -laser_x * c + np.sqrt(footprint.radius**2 - (laser_x * s) ** 2)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (footprint.front - laser_x) / c, np.where(c < 0, (-footprint.rear - laser_x) / c, np.inf))
        ty = np.where(s != 0, 0.5 * footprint.width / np.abs(s), np.inf)
    return np.minimum(tx, ty)


class Clearance:
    """The clearance and crash test of one env's robot (module docstring): ``footprint`` with its
    laser ``laser_x`` m ahead of the turning point, the beams at ``angles`` (n,) rad, ε_obs."""

    def __init__(self, footprint: Footprint, laser_x: float, angles: np.ndarray, eps_obs: float) -> None:
        self.footprint = footprint
        self.laser_x = float(laser_x)
        self.skin = skin(eps_obs)
        self.dirs = np.stack([np.cos(angles), np.sin(angles)], -1)  # (n, 2) beam directions
        # m, a range below which some beam's return is a crash for certain (inside the footprint or
        # within the skin along the beam, so within it): what the stc step stops an action at
        self.sure_crash_range = float(beam_edges(footprint, laser_x, angles).min() + self.skin)

    def points(self, scan: np.ndarray) -> np.ndarray:
        """(B, n, 2) m: the returns of ``scan`` (B, n) in the robot frame (turning point origin)."""
        pts = np.asarray(scan, np.float64)[..., None] * self.dirs
        pts[..., 0] += self.laser_x
        return pts

    def clearance(self, scan: np.ndarray) -> np.ndarray:
        """(B,) m: the smallest distance from a return of ``scan`` (B, n) to the footprint
        (negative: inside it); ``Footprint.distance`` of ``points``, compiled (a step's work)."""
        fp = self.footprint
        if fp.shape == "disc":
            foot = (1.0, fp.radius, 0.0, 0.0)
        else:
            foot = (2.0, 0.5 * (fp.front - fp.rear), 0.5 * fp.length, 0.5 * fp.width)
        out = np.empty(len(scan))
        return _min_distance(np.ascontiguousarray(scan), self.dirs, self.laser_x, *foot, out)

    def d_obs(self, scan: np.ndarray) -> np.ndarray:
        """(B,) m: the clearance plus the Fetch's 0.30 m, the range its laser would read at the
        same clearance: ``d_obs < ε_obs`` is a clearance below the skin."""
        return self.clearance(scan) + THESIS_RADIUS

    def gap(self, xy: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """(...) m: edge-to-edge gap from the footprint to discs of ``radius`` (...) centred at
        ``xy`` (..., 2) in the robot frame."""
        return self.footprint.distance(xy) - radius


@njit(cache=True)
def _min_distance(scan, dirs, laser_x, kind, a, b, c, out):
    """(B,) the smallest signed distance of the returns (laser at (laser_x, 0)) to a disc of
    radius a about the origin (kind 1) or a rectangle of centre (a, 0), half sizes b, c (kind 2)."""
    for w in range(scan.shape[0]):
        best = np.inf
        for k in range(scan.shape[1]):
            r = np.float64(scan[w, k])
            x, y = laser_x + r * dirs[k, 0], r * dirs[k, 1]
            if kind == 1.0:
                d = np.sqrt(x * x + y * y) - a
            else:
                qx, qy = abs(x - a) - b, abs(y) - c
                d = np.sqrt(max(qx, 0.0) ** 2 + max(qy, 0.0) ** 2) + min(max(qx, qy), 0.0)
            best = min(best, d)
        out[w] = best
    return out


def profile_body(robot) -> dict:
    """The ``footprint`` and ``laser_x`` params fields for a robot profile: none for a disc of
    0.30 m with its laser at the centre (the Fetch: the thesis' test, the params' defaults)."""
    fp = robot.footprint
    if fp.shape == "disc" and fp.radius == THESIS_RADIUS and robot.laser_x == 0.0:
        return {}
    return {"footprint": fp, "laser_x": float(robot.laser_x)}


def step_eps(eps_obs: float, clearance: Clearance | None) -> float:
    """m: the range at which the stc step ends an action as a collision (``sim.StepSpec.eps_obs``):
    ε_obs for the thesis' disc; for another footprint the range below which a return is a crash
    for certain, so that a body beside the footprint but clear of it ends no action early."""
    return float(eps_obs) if clearance is None else clearance.sure_crash_range
