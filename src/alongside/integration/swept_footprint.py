"""How far a rectangular footprint moves before it comes within a margin of a laser return: the
rule-based followers' obstacle test for a robot profile's box (``alongside.sim.robots.Footprint``;
the thesis' disc keeps ``rule_followers.free_arc_length``).

The clearance of a pose to a return is the exact distance from the return, in that pose's frame,
to the footprint (``Footprint.distance``); a motion is free while every return's clearance stays
at least ``margin``. A return already nearer than that blocks only motion that brings it nearer
still (by 0.01 m), as a return inside the disc blocks only motion toward it.

- :func:`free_arc_time`: along a unicycle arc (v, ω) from the origin facing +x, the time to the
  first pose that breaks the margin. The poses are stepped by conservative advancement: no point
  of the box moves faster than v + |ω|·r (r: the circle about the turning point that holds it),
  and a distance is 1-Lipschitz, so a step of (least clearance − margin) / (v + |ω|·r) s cannot
  pass a return; a step is at least 0.02 m of such motion (within 0.02 m of the margin the last
  pose known clear is reported). An arc repeats after a full turn, so one turn clear is inf.
- :func:`free_ray_box`: the box turned to face a direction and driven straight along it, exact
  (the first contact of its front edge, or of the margin's round corners, with a return).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from alongside.sim.kernel_base import KW
from alongside.sim.robots import Footprint

__all__ = ["box_of", "free_arc_time", "free_ray_box"]

STEP_MIN = 0.02  # m of body motion: the shortest conservative step (the error bound near the margin)
BACK_OFF = 0.01  # m: a return already within the margin blocks motion that brings it this much nearer


def box_of(footprint: Footprint) -> tuple[float, float, float]:
    """(rear, front, half width) m of a rectangle footprint, about its turning point."""
    if footprint.shape != "rectangle":
        raise ValueError(f"footprint shape {footprint.shape!r}: a box is a rectangle. Fix: judge a disc by its radius.")
    return float(footprint.rear), float(footprint.front), 0.5 * float(footprint.width)


def _per_return(margin, real: np.ndarray) -> np.ndarray:
    """(B, m) float64: the margin of every return (one number, or one per return)."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(margin, np.float64), real.shape))


@njit(inline="always", **KW)
def _box_distance(x, y, cx, hl, hw):
    """Signed distance of (x, y) to the box of centre (cx, 0), half sizes hl, hw (Footprint.distance)."""
    qx, qy = abs(x - cx) - hl, abs(y) - hw
    return math.sqrt(max(qx, 0.0) ** 2 + max(qy, 0.0) ** 2) + min(max(qx, qy), 0.0)


def free_arc_time(cand: np.ndarray, pts: np.ndarray, real: np.ndarray, footprint: Footprint,
                  margin: float | np.ndarray, s_cap: float) -> np.ndarray:
    """(B, K) s: how long the box can drive each candidate (cand (B, K, 2): v ≥ 0, ω) from the
    origin facing +x before a ``real`` (B, m) return of ``pts`` (B, m, 2) (turning-point frame)
    comes within ``margin`` (m, or (B, m): one per return) of it; inf where it never does within ``s_cap`` m of travel (v > 0),
    within one full turn, or at all (at rest: v, |ω| ≤ 1e-9)."""
    rear, front, hw = box_of(footprint)
    out = np.empty(cand.shape[:2])
    _free_arc_box_kernel(np.ascontiguousarray(cand, np.float64), np.ascontiguousarray(pts, np.float64),
                         np.ascontiguousarray(real, np.bool_), rear, front, hw, _per_return(margin, real), float(s_cap),
                         float(footprint.circumscribed), out)
    return out


@njit(**KW)
def _free_arc_box_kernel(cand, pts, real, rear, front, hw, margin, s_cap, rc, out):
    cx, hl = 0.5 * (front - rear), 0.5 * (front + rear)
    n = pts.shape[1]
    keep = np.empty(n)  # the clearance a return must keep
    slack = np.empty(n)  # its clearance at the start less that
    for b in range(cand.shape[0]):
        for j in range(n):
            if real[b, j]:
                d0 = _box_distance(pts[b, j, 0], pts[b, j, 1], cx, hl, hw)
                keep[j] = min(margin[b, j], d0 - BACK_OFF)
                slack[j] = d0 - keep[j]
            else:
                keep[j], slack[j] = 0.0, np.inf
        for k in range(cand.shape[1]):
            v, w = cand[b, k, 0], cand[b, k, 1]
            speed = abs(v) + abs(w) * rc  # m/s: no point of the box moves faster
            if v <= 1e-9 and abs(w) <= 1e-9:  # at rest
                out[b, k] = np.inf
                continue
            t_cap = s_cap / v if v > 1e-9 else np.inf
            if abs(w) > 1e-9:
                t_cap = min(t_cap, 2.0 * math.pi / abs(w))
            travel = speed * t_cap  # m: the most any point of the box moves
            t, t_clear, free = 0.0, 0.0, np.inf
            while True:
                th = w * t
                c, s = math.cos(th), math.sin(th)
                if abs(w) < 1e-6:
                    px, py = v * t, 0.0
                else:
                    px, py = v * s / w, v * (1.0 - c) / w
                g = np.inf
                for j in range(n):
                    if slack[j] > travel:  # never reached on this arc (and not a return)
                        continue
                    dx, dy = pts[b, j, 0] - px, pts[b, j, 1] - py
                    d = _box_distance(c * dx + s * dy, -s * dx + c * dy, cx, hl, hw) - keep[j]
                    if d < g:
                        g = d
                if g < 0.0:
                    free = t_clear
                    break
                if g < 0.005:
                    free = t
                    break
                if t >= t_cap:
                    break
                t_clear = t
                t = min(t + max(g, STEP_MIN) / speed, t_cap)
            out[b, k] = free


def free_ray_box(dirs: np.ndarray, pts: np.ndarray, real: np.ndarray, footprint: Footprint,
                 margin: float | np.ndarray) -> np.ndarray:
    """(B, K) m: how far the box, turned to face each angle ``dirs`` (B, K) rad and driven straight
    along it, moves before a ``real`` return of ``pts`` (B, m, 2) (turning-point frame) comes within
    ``margin`` of it (inf: never). Returns beside the turned box or behind its front edge do not
    block; one already within the margin ahead blocks at once."""
    _, front, hw = box_of(footprint)
    out = np.empty(dirs.shape)
    _free_ray_box_kernel(np.ascontiguousarray(dirs, np.float64), np.ascontiguousarray(pts, np.float64),
                         np.ascontiguousarray(real, np.bool_), front, hw, _per_return(margin, real), out)
    return out


@njit(**KW)
def _free_ray_box_kernel(dirs, pts, real, front, hw, margin, out):
    for b in range(dirs.shape[0]):
        for k in range(dirs.shape[1]):
            c, s = math.cos(dirs[b, k]), math.sin(dirs[b, k])
            best = np.inf
            for j in range(pts.shape[1]):
                if not real[b, j]:
                    continue
                along = c * pts[b, j, 0] + s * pts[b, j, 1]
                lat = max(abs(-s * pts[b, j, 0] + c * pts[b, j, 1]) - hw, 0.0)
                m = margin[b, j]
                if lat >= m or along <= front:
                    continue
                best = min(best, max(along - front - math.sqrt(m * m - lat * lat), 0.0))
            out[b, k] = best
