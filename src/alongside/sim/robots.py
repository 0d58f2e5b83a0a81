"""Robot profiles: a base's speed and acceleration limits and its footprint, as a YAML file.

Two ship with the package (``src/alongside/robots/``): ``fetch``, the thesis' base (Table 5.1:
v ≤ 0.75 m/s, |ω| ≤ 1.2 rad/s, a 0.30 m disc with the laser at its centre; the default and the
thesis reproductions' robot), and ``fast``, a base that keeps up with a person walking 1.5 m/s
(v ≤ 1.8 m/s, |ω| ≤ 2.0 rad/s, a 0.7 × 0.55 m rectangle). A user's own profile is a file of
the same fields (docs/simulator.md, "Robot profiles")::

    version: 1
    name: my-base
    v_max: 1.2          # m/s forward          v_min: -0.3   # m/s reverse (≤ 0)
    w_max: 1.5          # rad/s, |ω|           accel_v: 1.5  # m/s²      accel_w: 3.0  # rad/s²
    footprint: {shape: rectangle, length: 0.6, width: 0.5, front: 0.45}   # or {shape: disc, radius: 0.3}
    laser_x: 0.0        # m, the laser ahead of the turning point (0 only, for now)

Frames: the robot frame has its origin at the turning point (the midpoint of the drive
wheels), x forward, y left. A rectangle's front edge lies ``front`` m ahead of the turning
point and its rear edge ``length - front`` m behind it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from alongside.limits import InputError, load_yaml, read_file
from alongside.sim.world import RobotParams

__all__ = ["Footprint", "RobotProfile", "ROBOTS", "load_robot", "available_robots"]

ROBOTS = ("fetch", "fast")  # the profiles shipped in the package
MAX_BYTES = 64 * 1024  # a profile is a few hundred bytes
_TOP = ("version", "name", "v_max", "v_min", "w_max", "accel_v", "accel_w", "footprint", "laser_x")
_FIX = "see docs/simulator.md, 'Robot profiles', or copy src/alongside/robots/fast.yaml"


@dataclass(frozen=True)
class Footprint:
    """A disc of ``radius`` m centred on the turning point, or a rectangle ``length`` × ``width``
    m whose front edge is ``front`` m ahead of the turning point."""

    shape: str  # "disc" | "rectangle"
    radius: float = 0.0  # m (disc)
    length: float = 0.0  # m, along the heading (rectangle)
    width: float = 0.0  # m (rectangle)
    front: float = 0.0  # m, turning point → front edge (rectangle)

    @property
    def rear(self) -> float:
        """m from the turning point back to the rear edge (a disc: its radius)."""
        return self.radius if self.shape == "disc" else self.length - self.front

    @property
    def circumscribed(self) -> float:
        """Radius (m) of the smallest disc about the turning point that holds the footprint."""
        if self.shape == "disc":
            return self.radius
        return math.hypot(max(self.front, self.rear), 0.5 * self.width)

    @property
    def inscribed(self) -> float:
        """Radius (m) of the largest disc about the turning point inside the footprint."""
        if self.shape == "disc":
            return self.radius
        return min(self.front, self.rear, 0.5 * self.width)

    def cover(self, n: int = 3) -> tuple[np.ndarray, float]:
        """``n`` discs of one radius along the x axis that hold the footprint, for a planner or a
        shield that wants discs: (centres (n,) m ahead of the turning point, radius m), each
        disc holding an n-th of a rectangle's length (the smallest such radius); a disc: itself.
        (The simulator's contact sweeps the rectangle itself: a disc cover reaches past its ends.)"""
        if self.shape == "disc":
            return np.zeros(1), self.radius
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"Footprint.cover: n={n!r} discs. Fix: a whole number ≥ 1, e.g. 3.")
        part = self.length / n
        centres = -self.rear + part * (np.arange(n) + 0.5)
        return centres, math.hypot(0.5 * part, 0.5 * self.width)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (m) from robot-frame points (..., 2) to the footprint's edge:
        positive outside, negative inside (exact for both shapes)."""
        p = np.asarray(points, np.float64)
        if self.shape == "disc":
            return np.hypot(p[..., 0], p[..., 1]) - self.radius
        cx = 0.5 * (self.front - self.rear)  # the rectangle's centre, ahead of the turning point
        qx = np.abs(p[..., 0] - cx) - 0.5 * self.length
        qy = np.abs(p[..., 1]) - 0.5 * self.width
        outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
        return outside + np.minimum(np.maximum(qx, qy), 0.0)


@dataclass(frozen=True)
class RobotProfile:
    """A base's limits and footprint (see the module docstring for the file)."""

    name: str
    v_max: float  # m/s
    v_min: float  # m/s (≤ 0: reverse)
    w_max: float  # rad/s
    accel_v: float  # m/s²
    accel_w: float  # rad/s²
    footprint: Footprint
    laser_x: float = 0.0  # m, the laser ahead of the turning point
    source: str = ""

    @property
    def bounds(self) -> np.ndarray:
        """(v_min, v_max, ω_min, ω_max), the action range a policy of this base commands."""
        return np.array([self.v_min, self.v_max, -self.w_max, self.w_max])

    @property
    def target_speed_cap(self) -> float:
        """m/s: the fastest target a suite draws for this base: 0.9 × its top speed, rounded down
        to 0.05 m/s (fetch 0.65, fast 1.60)."""
        return math.floor(0.9 * self.v_max / 0.05 + 1e-9) * 0.05

    def robot_params(self, **overrides: Any) -> RobotParams:
        """The simulator's robot: acceleration limits and the footprint for contact — the disc,
        or the rectangle itself (swept exactly, turns included; people see it as the disc about
        its centre that holds it: ``RobotParams.rectangle``)."""
        fp = self.footprint
        shape = {"radius": fp.radius} if fp.shape == "disc" else \
            {"radius": math.hypot(0.5 * fp.length, 0.5 * fp.width), "length": fp.length, "width": fp.width,
             "front": fp.front}
        return RobotParams(**{**shape, "max_accel_v": self.accel_v, "max_accel_w": self.accel_w, **overrides})


def available_robots() -> list[str]:
    """The names of the profiles shipped in the package."""
    return list(ROBOTS)


def _profile_path(name: str | Path) -> Path:
    if isinstance(name, str) and name in ROBOTS:
        return Path(str(resources.files("alongside") / "robots" / f"{name}.yaml"))
    path = Path(name)
    if not str(name).strip() or path.suffix not in (".yaml", ".yml"):
        raise InputError(f"--robot {name!r}" if str(name).strip() else "--robot ''", None,
                         "is neither a shipped profile nor a .yaml file",
                         f"use one of {', '.join(ROBOTS)}, or a profile file (my-base.yaml)")
    return path


def load_robot(name: str | Path = "fetch") -> RobotProfile:
    """A robot profile by name (``fetch``, ``fast``) or YAML path, checked: a bad file, field
    or value is refused with one line naming the file, the field and the fix."""
    path = _profile_path(name)
    source = str(path)
    if not path.exists():
        raise InputError(source, None, "no such robot profile", f"use one of {', '.join(ROBOTS)}, or an existing file")
    doc, lines = load_yaml(read_file(path, what="robot profile", max_bytes=MAX_BYTES), source)
    if not isinstance(doc, dict):
        raise InputError(source, None, f"holds {type(doc).__name__}, not a mapping of fields", _FIX)

    def bad(field: str, problem: str, fix: str = _FIX) -> InputError:
        return InputError(source, field, problem, fix, line=lines.get(field))

    unknown = sorted(set(doc) - set(_TOP))
    if unknown:
        raise bad(unknown[0], "unknown field", f"remove it (known: {', '.join(_TOP)})")
    missing = [k for k in _TOP if k not in doc and k != "laser_x"]
    if missing:
        raise bad(missing[0], "missing", f"add it ({_FIX})")
    if doc["version"] != 1 or isinstance(doc["version"], bool):
        raise bad("version", f"unsupported version {doc['version']!r} (this release reads version 1)", "write version: 1")
    if not isinstance(doc["name"], str) or not doc["name"].strip():
        raise bad("name", f"{doc['name']!r} is not a name", "give a short name, e.g. name: my-base")

    def number(field: str, value: Any, low: float, high: float, low_ok: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise bad(field, f"{value!r} is not a finite number", f"give a number in ({low:g}, {high:g}]")
        if not (low <= value if low_ok else low < value) or value > high:
            raise bad(field, f"{value:g} is out of range", f"give a number in {'[' if low_ok else '('}{low:g}, {high:g}]")
        return float(value)

    v_max = number("v_max", doc["v_max"], 0.0, 5.0)
    v_min = number("v_min", doc["v_min"], -v_max, 0.0, low_ok=True)
    w_max = number("w_max", doc["w_max"], 0.0, 2 * math.pi)
    accel_v = number("accel_v", doc["accel_v"], 0.0, 20.0)
    accel_w = number("accel_w", doc["accel_w"], 0.0, 50.0)
    fp = doc["footprint"]
    if not isinstance(fp, dict) or fp.get("shape") not in ("disc", "rectangle"):
        raise bad("footprint", "must be a mapping with shape: disc or shape: rectangle",
                  "write footprint: {shape: disc, radius: 0.3} or {shape: rectangle, length: 0.7, width: 0.55, front: 0.6}")
    keys = {"disc": ("shape", "radius"), "rectangle": ("shape", "length", "width", "front")}[fp["shape"]]
    extra = sorted(set(fp) - set(keys))
    if extra or len(fp) != len(keys):
        raise bad(f"footprint.{extra[0]}" if extra else "footprint", f"a {fp['shape']} takes {', '.join(keys[1:])}",
                  f"give exactly {', '.join(keys[1:])}")
    if fp["shape"] == "disc":
        footprint = Footprint("disc", radius=number("footprint.radius", fp["radius"], 0.05, 2.0))
    else:
        length = number("footprint.length", fp["length"], 0.1, 4.0)
        width = number("footprint.width", fp["width"], 0.1, 4.0)
        front = number("footprint.front", fp["front"], 0.0, length)
        if front >= length:
            raise bad("footprint.front", f"{front:g} m puts the turning point at or behind the rear edge",
                      f"give a front below the length ({length:g} m)")
        footprint = Footprint("rectangle", length=length, width=width, front=front)
    laser_x = number("laser_x", doc.get("laser_x", 0.0), -footprint.rear, footprint.front, low_ok=True)
    if laser_x != 0.0:  # the simulator casts its laser from the turning point
        raise bad("laser_x", f"{laser_x:g} m: a laser off the turning point is not simulated yet",
                  "write laser_x: 0 (the laser over the turning point, as both shipped profiles have it)")
    return RobotProfile(name=doc["name"].strip(), v_max=v_max, v_min=v_min, w_max=w_max, accel_v=accel_v,
                        accel_w=accel_w, footprint=footprint, laser_x=laser_x, source=source)
