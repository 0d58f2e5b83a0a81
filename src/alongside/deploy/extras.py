"""What the deployed core computes beyond the union state for a policy set: the meta-agent's
view (:func:`meta_view`), the robust sub-policies' waypoints and the person's velocity
(:class:`DeployExtras`), and, for a set that sees the person only in line of sight, what it last
saw of him (:class:`DeploySighting`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from alongside.envs.attending import AttendParams, spot_positions, straight_carrot
from alongside.integration.generator import UNION_EXTRA, clip_person, side_widening
from alongside.integration.visibility import TAU_CAP, VEL_CAP

__all__ = ["in_robot_frame", "meta_view", "DeployExtras", "DeploySighting"]


def in_robot_frame(v: np.ndarray, yaw: float) -> np.ndarray:
    """(2,) a fixed-frame vector ``v`` (a velocity) in the frame of a robot heading ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1]])


def meta_view(union: np.ndarray, clip: float | None) -> np.ndarray:
    """The meta-agent's observation: the union state with the person at most ``clip`` m away,
    same direction (as ``FollowingTask.observe``)."""
    return clip_person(union, clip)


@dataclass(frozen=True)
class DeployExtras:
    """What a set's robust sub-policies read beyond the union state (``SubPolicies.extras``),
    as a deployed robot computes them without a map: each attending side's waypoint
    ``att_waypoint`` m along the straight line to that side's spot (the spot where nearer) and
    then the person's velocity; navigation's waypoint ``nav_waypoint`` m along the straight line
    to the person — the simulator's ``FollowParams(carrot="straight")``. All in the robot frame.
    ``layout``: the order the exported graph's ``extras`` input holds them."""

    nav_waypoint: float | None = None  # m (None: navigation reads none)
    att_waypoint: float | None = None  # m (None: attending reads none)
    att_person_velocity: bool = False
    spot_offset: float = AttendParams().spot_offset  # m beside the person
    # m: the spots lie up to this much further out beside a walking person (GeneratorParams.side_widen)
    side_widen: float | None = None

    @classmethod
    def of(cls, sub, side_widen: float | None = None) -> "DeployExtras | None":
        """The extras a ``SubPolicies`` reads (None: the union state only), the spots widened
        by ``side_widen`` (the set's ``GeneratorParams.side_widen``)."""
        if not sub.extras:
            return None
        return cls(sub.nav_waypoint, sub.att_waypoint, bool(sub.att_person_velocity), side_widen=side_widen)

    @classmethod
    def from_meta(cls, md: dict | None) -> "DeployExtras | None":
        return None if not md else cls(md["nav_waypoint_m"], md["att_waypoint_m"], md["att_person_velocity"],
                                       md["spot_offset_m"], md.get("side_widen_m"))

    def meta(self) -> dict:
        return {"nav_waypoint_m": self.nav_waypoint, "att_waypoint_m": self.att_waypoint,
                "att_person_velocity": self.att_person_velocity, "spot_offset_m": self.spot_offset,
                "side_widen_m": self.side_widen,
                "layout": [{"name": k, "start": a, "size": b - a} for k, (a, b) in self.slices.items()]}

    @property
    def slices(self) -> dict[str, tuple[int, int]]:
        """Each reader's columns of the packed extras: "nav" (waypoint x, y), "left", "right"
        (waypoint x, y, then the person's velocity vx, vy, where read)."""
        out, at = {}, 0
        if self.nav_waypoint is not None:
            out["nav"], at = (0, 2), 2
        k = 2 * (self.att_waypoint is not None) + 2 * self.att_person_velocity
        if k:
            out["left"], out["right"] = (at, at + k), (at + k, at + 2 * k)
        return out

    @property
    def width(self) -> int:
        return max((b for _, b in self.slices.values()), default=0)

    def compute(self, union: np.ndarray, person_velocity: np.ndarray) -> dict[str, np.ndarray]:
        """{"nav", "left", "right": (B, k) float32} from union states (B, n + 5) and the person's
        velocity (B, 2) m/s in the robot frame (``ActionGenerator``'s ``extras``)."""
        n = union.shape[1] - UNION_EXTRA
        person = np.asarray(union[:, n:n + 2], np.float64)
        alpha = np.asarray(union[:, n + 4], np.float64)
        origin = np.zeros_like(person)
        out = {}
        if self.nav_waypoint is not None:
            out["nav"] = straight_carrot(origin, person, self.nav_waypoint).astype(np.float32)
        if "left" in self.slices:
            vel = np.asarray(person_velocity, np.float64).reshape(-1, 2)
            off = self.spot_offset + side_widening(vel, self.side_widen)  # as FollowingTask.believed_spots
            spots = spot_positions(person, alpha, off)  # robot frame: his heading there is α
            for side, spot in (("left", spots[:, 0]), ("right", spots[:, 1])):
                parts = [straight_carrot(origin, spot, self.att_waypoint)] if self.att_waypoint is not None else []
                if self.att_person_velocity:
                    parts.append(vel)
                out[side] = np.concatenate(parts, -1).astype(np.float32)
        return out

    def pack(self, extras: dict[str, np.ndarray]) -> np.ndarray:
        """(B, width) float32: ``extras`` laid out as the exported graph's ``extras`` input."""
        return np.concatenate([extras[k] for k in self.slices], -1).astype(np.float32)


class DeploySighting:
    """What a set trained with the person in line of sight only (``target_obs`` visible) knows of
    him on a deployed robot, as the simulator's ``integration.visibility.Sighting``: where the
    tracker last gave his pose (fixed frame), his heading and velocity then, and when. Between
    poses he is believed at the last one moved on at that velocity for at most ``horizon`` s
    (the set's ``predict_horizon``); the deployed robot has no map to keep the belief inside."""

    def __init__(self, horizon: float) -> None:
        self.horizon = float(horizon)
        self.xy: np.ndarray | None = None  # m, fixed frame (None: never seen)
        self.heading = 0.0
        self.vel = np.zeros(2)  # m/s, fixed frame
        self.t_seen = -math.inf

    def seen(self, xy: np.ndarray, heading: float, vel: np.ndarray, t: float) -> None:
        self.xy, self.heading, self.vel, self.t_seen = np.array(xy, np.float64), float(heading), np.array(vel), t

    def tau(self, t: float) -> float:
        """s since he was last seen."""
        return max(0.0, t - self.t_seen)

    def believed(self, t: float) -> np.ndarray:
        """(2,) m, fixed frame: where he is believed at time t."""
        return self.xy + self.vel * min(self.tau(t), self.horizon)

    def extra(self, t: float, yaw: float) -> np.ndarray:
        """(1, 3) float32: τ (s, at most ``TAU_CAP``) and his last seen velocity in the frame of a
        robot heading ``yaw`` (m/s, within ±``VEL_CAP``): what the meta-agent reads after the union state."""
        v = in_robot_frame(self.vel, yaw)
        return np.r_[min(self.tau(t), TAU_CAP), np.clip(v, -VEL_CAP, VEL_CAP)].astype(np.float32)[None, :]
