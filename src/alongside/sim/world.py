"""Batched world state: parameters, static geometry and dynamic state as arrays.

Every array has a leading world axis ``B``. Worlds may differ (different maps in one batch): a
world holds up to ``N`` objects of a kind and ``n_<kind>[b]`` says how many of them are real; the
rest is padding that kernels never read.

Frames: world x right, y up, yaw counter-clockwise from +x; robot frame x forward, y left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "HUMAN_STATIC",
    "HUMAN_PATH",
    "HUMAN_APF",
    "HUMAN_SFM",
    "HUMAN_ORCA",
    "WALKER_FIELDS",
    "RobotParams",
    "LaserParams",
    "PedestrianParams",
    "SocialForceParams",
    "OrcaParams",
    "WalkerParams",
    "RealismParams",
    "SimParams",
    "Geometry",
    "Humans",
    "Robot",
    "SimState",
    "beam_angles",
    "box_rows",
    "make_geometry",
    "make_humans",
    "make_state",
    "seed_worlds",
]

HUMAN_STATIC = 0
HUMAN_PATH = 1
HUMAN_APF = 2
HUMAN_SFM = 3  # social force (Helbing & Molnár 1995)
HUMAN_ORCA = 4  # optimal reciprocal collision avoidance (van den Berg et al. 2011)


@dataclass(frozen=True)
class RobotParams:
    """The robot's body and drive: differential drive with acceleration-limited velocity
    tracking, and a footprint for contact. The default is the Fetch base, a disc of ``radius``
    about the turning point. With a ``length``, the footprint is a ``length`` × ``width``
    rectangle whose front edge is ``front`` ahead of the turning point (``rectangle``), swept
    exactly by the contact test, its turns included; people see it as the disc of ``radius``
    about the rectangle's centre, which must hold the rectangle."""

    radius: float = 0.30  # m: the disc; with a rectangle, the disc about its centre that holds it
    max_accel_v: float = 1.0  # m/s², |dv/dt| limit of the velocity tracker
    max_accel_w: float = 3.0  # rad/s², |dω/dt| limit of the velocity tracker
    odom_noise_v: float = 0.0  # m/s, std of Gaussian noise on the reported linear velocity
    odom_noise_w: float = 0.0  # rad/s, std of Gaussian noise on the reported angular velocity
    length: float = 0.0  # m, a rectangle footprint along the heading (0: the disc of radius)
    width: float = 0.0  # m, the rectangle across the heading
    front: float = 0.0  # m, the turning point to the rectangle's front edge (its rear edge: length − front behind)

    def __post_init__(self) -> None:
        _positive(self, "radius", "max_accel_v", "max_accel_w")
        _non_negative(self, "odom_noise_v", "odom_noise_w", "length", "width", "front")
        if self.length > 0.0 or self.width > 0.0 or self.front > 0.0:
            if not (self.length > 0.0 and self.width > 0.0 and self.front <= self.length):
                raise ValueError(f"RobotParams: length={self.length}, width={self.width}, front={self.front}: a "
                                 "rectangle needs length > 0, width > 0 and 0 ≤ front ≤ length. Fix: e.g. "
                                 "RobotParams.rectangle(0.7, 0.55, 0.6).")
            hold = math.hypot(0.5 * self.length, 0.5 * self.width)
            if self.radius < hold - 1e-9:
                raise ValueError(f"RobotParams.radius={self.radius}: people would walk into the {self.length} × "
                                 f"{self.width} m rectangle; its holding disc is {hold:.4f} m. Fix: use "
                                 "RobotParams.rectangle(length, width, front), which sets it.")

    @classmethod
    def rectangle(cls, length: float, width: float, front: float, **kw) -> RobotParams:
        """A rectangle footprint (m), ``radius`` the disc about its centre that holds it."""
        return cls(radius=math.hypot(0.5 * length, 0.5 * width), length=length, width=width, front=front, **kw)

    @property
    def centre_x(self) -> float:
        """m: the footprint's centre ahead of the turning point (0 for the disc)."""
        return self.front - 0.5 * self.length if self.length > 0.0 else 0.0

    def footprint(self) -> np.ndarray:
        """The kernels' packing: (front, rear, half width, centre ahead of the turning point), m;
        zeros for the disc."""
        if self.length == 0.0:
            return np.zeros(4)
        return np.array([self.front, self.length - self.front, 0.5 * self.width, self.centre_x])


@dataclass(frozen=True)
class LaserParams:
    """The SICK TIM571 of the Fetch: beams evenly over the field of view, at the robot centre."""

    n_beams: int = 662  # beams, evenly spaced from -fov/2 to +fov/2
    fov: float = float(np.deg2rad(220.0))  # rad
    range_min: float = 0.05  # m
    range_max: float = 25.0  # m; a beam that hits nothing reads range_max
    noise_std: float = 0.0  # m, std of Gaussian range noise
    dropout: float = 0.0  # probability that a beam reads range_max
    spurious: float = 0.0  # probability that a beam reads a short return, uniform in [range_min, true range)

    def __post_init__(self) -> None:
        if self.n_beams < 2:
            raise ValueError(f"LaserParams.n_beams={self.n_beams}: need at least 2 beams. Fix: use 662 (the TIM571).")
        if not 0.0 < self.fov < 2 * np.pi:
            raise ValueError(f"LaserParams.fov={self.fov}: must be in (0, 2π) rad. Fix: use np.deg2rad(220).")
        if not 0.0 <= self.range_min < self.range_max:
            raise ValueError(
                f"LaserParams range_min={self.range_min}, range_max={self.range_max}: need 0 ≤ range_min < range_max."
            )
        _non_negative(self, "noise_std")
        for name in ("dropout", "spurious"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ValueError(f"LaserParams.{name}={getattr(self, name)}: must be a probability in [0, 1). "
                                 "Fix: use 0.0 for none.")


@dataclass(frozen=True)
class PedestrianParams:
    """How APF pedestrians (kind ``apf``) walk (thesis Eq. 6.1–6.3, SPEC §6). Each tick a
    pedestrian scores 9 candidates — the 8 compass directions at ``lookahead`` and staying — by
    U_attr = ½ k_p |c − goal|² plus, for every body (static obstacles, the other humans, the
    robot) at edge-to-edge distance ρ ≤ ρ0, U_rep = ½ η (1/ρ − 1/ρ0)²; it turns toward the
    lowest at most ``w_max``, walks at its own speed times cos(heading error) (stands when
    staying scores lowest), never into a body, and takes its next goal within ``goal_tol``."""

    k_p: float = 1.0  # 1/m², position gain of U_attr (Eq. 6.1)
    eta: float = 1.0  # m², gain of U_rep (Eq. 6.2)
    rho0: float = 1.0  # m, range of a body's influence (Eq. 6.2)
    lookahead: float = 0.5  # m, distance of the 8 moving candidates
    w_max: float = 2.0  # rad/s, turn-rate limit
    goal_tol: float = 0.3  # m, a goal this near counts as reached

    def __post_init__(self) -> None:
        _positive(self, "k_p", "rho0", "lookahead", "w_max", "goal_tol")
        _non_negative(self, "eta")

    def array(self) -> np.ndarray:
        """The kernels' packing (``kernels.APF_FIELDS`` order)."""
        return np.array([self.k_p, self.eta, self.rho0, self.lookahead, self.w_max, self.goal_tol])


@dataclass(frozen=True)
class SocialForceParams:
    """Social-force pedestrians (kind ``sfm``, Helbing & Molnár 1995, with their paper's
    constants): a walker relaxes toward its preferred velocity over ``tau`` and is pushed by
    V0·exp(−b/σ) of every other body (b the semi-minor axis of an ellipse stretched along that
    body's step ``delta_t`` ahead; here measured from contact, b − (r_i + r_j), so the push at
    contact is V0/σ = 7 m/s² whatever the radii) and U0/R·exp(−d/R) of static bodies (d from
    the walker's centre)."""

    tau: float = 0.5  # s, relaxation time toward the preferred velocity
    v0_ped: float = 2.1  # m²/s², V0: strength of another body's repulsive potential
    sigma: float = 0.3  # m, σ: its range
    delta_t: float = 2.0  # s, Δt: the potential reaches |v_j|·Δt along the other's velocity
    u0_wall: float = 10.0  # m²/s², U0: strength of a static body's potential
    r_wall: float = 0.2  # m, R: its range (distance from the walker's centre)
    phi: float = float(np.deg2rad(100.0))  # rad, half angle of view (2φ = 200°)
    c_behind: float = 0.5  # weight of a force from a body outside the view
    max_accel: float = 5.0  # m/s², cap on the summed acceleration

    def __post_init__(self) -> None:
        _positive(self, "tau", "sigma", "r_wall", "max_accel")
        _non_negative(self, "v0_ped", "delta_t", "u0_wall")
        if not 0.0 < self.phi <= np.pi:
            raise ValueError(f"SocialForceParams.phi={self.phi}: must be in (0, π] rad. Fix: np.deg2rad(100).")
        if not 0.0 <= self.c_behind <= 1.0:
            raise ValueError(f"SocialForceParams.c_behind={self.c_behind}: must be in [0, 1]. Fix: 0.5.")


@dataclass(frozen=True)
class OrcaParams:
    """ORCA pedestrians (kind ``orca``, van den Berg et al. 2011, the RVO2 formulation): each
    decision takes the velocity nearest the preferred one that leaves every other body a
    collision-free ``tau`` (people share the avoidance half and half with other sfm/orca
    walkers; the robot and scripted walkers are avoided wholly) and approaches a static body at
    most gap/``tau_static``."""

    tau: float = 2.0  # s, time horizon against people and the robot
    tau_static: float = 1.0  # s, time horizon against static bodies
    safety: float = 0.05  # m added to every combined radius
    bias: float = 0.1  # share of the walker's speed added to its right when someone ahead within 2 m walks toward it

    def __post_init__(self) -> None:
        _positive(self, "tau", "tau_static")
        _non_negative(self, "safety", "bias")


# the kernels' packing of WalkerParams (``WalkerParams.array``; crowd_kernels reads it by index)
WALKER_FIELDS = (
    "period", "neighbours", "reach", "reach_static", "goal_tol", "arrive_tol", "slow_radius", "speed_factor", "jitter",
    "stall_speed", "stall_time", "detour_angle", "detour_time", "turn_rate",
    "sfm.tau", "sfm.v0_ped", "sfm.sigma", "sfm.delta_t", "sfm.u0_wall", "sfm.r_wall", "sfm.phi", "sfm.c_behind",
    "sfm.max_accel", "orca.tau", "orca.tau_static", "orca.safety", "orca.bias", "robot_berth",
)


@dataclass(frozen=True)
class WalkerParams:
    """Social-force and ORCA pedestrians (kinds ``sfm``, ``orca``; docs/simulator.md): what both
    share — when they decide, whom they look at, how they walk their goals and get out of a
    stall — and each model's own constants. A walker decides a velocity every ``period`` and
    walks it every physics tick, stopping short of any body (it never overlaps one)."""

    period: float = 0.1  # s between decisions (Follow-Bench's step)
    neighbours: int = 10  # the nearest people within reach a walker looks at
    reach: float = 5.0  # m, centre to centre: people farther away are not looked at
    reach_static: float = 3.0  # m, from the walker's edge: static bodies farther away are not looked at
    goal_tol: float = 0.5  # m: a goal this near counts as reached (the next one is taken)
    arrive_tol: float = 0.2  # m: this near its last goal (no loop) a walker stands
    slow_radius: float = 1.0  # m: within this of the last goal the preferred speed falls linearly (to ¼ at least)
    speed_factor: float = 1.3  # a walker's top speed is this × its speed
    jitter: float = 0.02  # m/s, half width of the uniform noise on the preferred velocity (breaks symmetric stand-offs)
    stall_speed: float = 0.1  # m/s: making less way toward the goal while wanting to walk counts as stalled
    stall_time: float = 2.0  # s stalled before a detour
    detour_angle: float = float(np.deg2rad(30.0))  # rad, the preferred direction turns this far right on a detour (× the stalls in a row, up to 3)
    detour_time: float = 1.0  # s, length of a detour
    turn_rate: float = float(np.pi)  # rad/s, the heading turns toward the walking direction at most this fast
    # m added to the robot's disc by the walkers who yield: they keep this much clear of it, outside
    # the thesis' collision skin (a body within 0.4 m of a 0.30 m robot's laser, 0.1 m from its edge)
    robot_berth: float = 0.15
    sfm: SocialForceParams = field(default_factory=SocialForceParams)
    orca: OrcaParams = field(default_factory=OrcaParams)

    def __post_init__(self) -> None:
        _positive(self, "period", "reach", "goal_tol", "arrive_tol", "slow_radius", "speed_factor", "stall_time", "turn_rate")
        _non_negative(self, "reach_static", "jitter", "stall_speed", "detour_angle", "detour_time", "robot_berth")
        if isinstance(self.neighbours, bool) or not isinstance(self.neighbours, (int, np.integer)) or self.neighbours < 1:
            raise ValueError(f"WalkerParams.neighbours={self.neighbours!r}: must be a whole number ≥ 1. Fix: 10.")

    def array(self) -> np.ndarray:
        """The kernels' packing (``WALKER_FIELDS`` order)."""
        def get(name: str) -> float:
            obj = self
            for part in name.split("."):
                obj = getattr(obj, part)
            return float(obj)
        return np.array([get(name) for name in WALKER_FIELDS])


@dataclass(frozen=True)
class RealismParams:
    """Departures from an ideal simulator, all off by default (docs/simulator.md, "Realism
    models"): a real robot's command latency, a simulator's or an OS's real-time pacing, wheel
    slip and encoder calibration. The laser's noise and the odometry's noise are in
    :class:`LaserParams` and :class:`RobotParams`."""

    latency: float = 0.0  # s, mean delay before a new command reaches the wheels (the previous one runs meanwhile)
    latency_std: float = 0.0  # s, its std (normal, cut at 0; at most the action's length)
    rtf: float = 1.0  # real-time factor: sim seconds per wall second of a wall-timed wait (fixed step, min_duration)
    rtf_std: float = 0.0  # relative std of each wall-timed wait's sim length (normal, per action)
    scan_lag: float = 0.0  # s, the robot moves on under its command a uniform [0, scan_lag] after the scan
    slip: float = 0.0  # mean share of the wheels' motion lost to slip, per tick (v and ω drawn apart)
    slip_std: float = 0.0  # its std (normal, cut to [0, 0.95])
    odom_scale: float = 1.0  # the encoders' scale: odometry reports this times the wheels' (v, ω)
    # the navigation goal is seen from the robot's own pose estimate (Robot.est: the odometry
    # integrated from the episode's start, as openai_ros tasks read /odom), not from its true pose
    odom_pose: bool = False

    def __post_init__(self) -> None:
        _non_negative(self, "latency", "latency_std", "rtf_std", "scan_lag", "slip", "slip_std")
        _positive(self, "rtf", "odom_scale")
        for name in ("latency", "latency_std", "rtf", "rtf_std", "scan_lag", "slip", "slip_std", "odom_scale"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"RealismParams.{name}={getattr(self, name)}: must be finite.")
        if not isinstance(self.odom_pose, (bool, np.bool_)):
            raise ValueError(f"RealismParams.odom_pose={self.odom_pose!r}: must be true or false.")
        if self.slip >= 0.95:
            raise ValueError(f"RealismParams.slip={self.slip}: must be < 0.95 (a share of the motion). Fix: e.g. 0.05.")

    @property
    def ideal(self) -> bool:
        return self == RealismParams()

    def array(self) -> np.ndarray:
        """The kernels' packing (``kernels.REALISM_FIELDS`` order)."""
        return np.array([self.latency, self.latency_std, self.rtf, self.rtf_std, self.scan_lag, self.slip,
                         self.slip_std, self.odom_scale, float(self.odom_pose)])


@dataclass(frozen=True)
class SimParams:
    dt: float = 0.02  # s, physics tick
    robot: RobotParams = field(default_factory=RobotParams)
    laser: LaserParams = field(default_factory=LaserParams)
    pedestrians: PedestrianParams = field(default_factory=PedestrianParams)
    walkers: WalkerParams = field(default_factory=WalkerParams)
    realism: RealismParams = field(default_factory=RealismParams)

    def __post_init__(self) -> None:
        _positive(self, "dt")


def _positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not value > 0:
            raise ValueError(f"{type(obj).__name__}.{name}={value}: must be > 0.")


def _non_negative(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not value >= 0:
            raise ValueError(f"{type(obj).__name__}.{name}={value}: must be ≥ 0.")


def beam_angles(laser: LaserParams) -> np.ndarray:
    """Beam angles in the robot frame, (n_beams,) float64 rad, from -fov/2 to +fov/2."""
    return np.linspace(-laser.fov / 2, laser.fov / 2, laser.n_beams)


@dataclass(frozen=True)
class Geometry:
    """Static obstacles of B worlds (float64; kernels cast what they need).

    circles  (B, NC, 3): x, y, r (m)
    boxes    (B, NB, 6): centre x, y, half extents hx, hy (m), cos(yaw), sin(yaw)
    segments (B, NS, 4): x0, y0, x1, y1 (m), thin walls
    n_*      (B,) int32: how many of each are real in world b
    """

    circles: np.ndarray
    n_circles: np.ndarray
    boxes: np.ndarray
    n_boxes: np.ndarray
    segments: np.ndarray
    n_segments: np.ndarray

    @property
    def batch(self) -> int:
        return self.circles.shape[0]


@dataclass(frozen=True)
class Humans:
    """Humans of B worlds: the target person (index 0 when ``has_person``), static models and
    moving humans. Arrays are mutated in place by the kernels.

    pose   (B, NH, 3): x, y, heading (m, rad)
    radius (B, NH): m
    kind   (B, NH) int8: HUMAN_STATIC, HUMAN_PATH, HUMAN_APF, HUMAN_SFM or HUMAN_ORCA
    speed  (B, NH): m/s along the path
    path   (B, NH, P, 2): waypoints (m); path_len (B, NH) int32; path_idx (B, NH) int32 next waypoint
    loop   (B, NH) bool: go back to the first waypoint after the last
    n      (B,) int32: humans in world b
    vel    (B, NH, 2): world velocity, m/s (the chosen one of sfm/orca walkers, the last tick's
           motion of the others)
    yields (B, NH) bool: avoids the robot (false: walks as if it were not there, but is still
           stopped by it); the target person never yields
    memory (B, NH, 4): sfm/orca walkers' stall time (s), detour time left (s), gap to the
           nearest static body at the last decision (m), stalls in a row
    clock  (B,): s until the next decision of the world's sfm/orca walkers
    dwell  (B, NH, P): s a scripted walker stands on reaching each waypoint (0: walks straight on)
    wait   (B, NH): s of standing left at the waypoint he last reached
    """

    pose: np.ndarray
    radius: np.ndarray
    kind: np.ndarray
    speed: np.ndarray
    path: np.ndarray
    path_len: np.ndarray
    path_idx: np.ndarray
    loop: np.ndarray
    n: np.ndarray
    has_person: np.ndarray  # (B,) bool
    vel: np.ndarray
    yields: np.ndarray
    memory: np.ndarray
    clock: np.ndarray
    dwell: np.ndarray
    wait: np.ndarray


@dataclass(frozen=True)
class Robot:
    """Robot state of B worlds, (B,) float64 arrays mutated in place by the kernels.

    pose (B, 3) x, y, yaw; vel (B, 2) actual (v, ω) of the wheels (with slip the body moves
    less); cmd (B, 2) commanded (v, ω); applied (B, 2) the command the wheels follow now (the
    previous one while a latency runs); odom (B, 2) reported (v, ω) with noise; est (B, 3) the
    robot's own pose estimate, the odometry integrated from the episode's start (with
    ``RealismParams.odom_pose``; otherwise it stays where the episode started); contact (B,)
    bool, true while pushed against a body.
    """

    pose: np.ndarray
    vel: np.ndarray
    cmd: np.ndarray
    odom: np.ndarray
    contact: np.ndarray
    applied: np.ndarray
    est: np.ndarray


@dataclass(frozen=True)
class SimState:
    geometry: Geometry
    humans: Humans
    robot: Robot
    rng: np.ndarray  # (B,) uint64: per-world state of the in-kernel generator (splitmix64)

    @property
    def batch(self) -> int:
        return self.robot.pose.shape[0]


def _pad_stack(rows: list[np.ndarray], width: int, min_len: int = 1) -> tuple[np.ndarray, np.ndarray]:
    n = np.array([len(r) for r in rows], dtype=np.int32)
    out = np.zeros((len(rows), max(min_len, int(n.max(initial=0))), width))
    for b, r in enumerate(rows):
        if len(r):
            out[b, : len(r)] = r
    return out, n


def box_rows(boxes: np.ndarray) -> np.ndarray:
    """Boxes (k, 5) x, y, w, h (full extents), yaw → the kernels' rows (k, 6): centre, half
    extents, cos(yaw), sin(yaw)."""
    x = np.asarray(boxes, float).reshape(-1, 5)
    return np.column_stack([x[:, 0], x[:, 1], x[:, 2] / 2, x[:, 3] / 2, np.cos(x[:, 4]), np.sin(x[:, 4])])


def make_geometry(
    circles: list[np.ndarray], boxes: list[np.ndarray], segments: list[np.ndarray],
    capacity: dict[str, int] | None = None,
) -> Geometry:
    """Batch per-world obstacle lists into padded arrays.

    circles[b]: (k, 3) x, y, r; boxes[b]: (k, 5) x, y, w, h (full extents), yaw; segments[b]: (k, 4).
    ``capacity``: room for at least this many "circles", "boxes", "segments" per world (worlds
    rewritten later, e.g. procedural rooms).
    """
    if not len(circles) == len(boxes) == len(segments):
        raise ValueError("make_geometry: circles, boxes and segments need one entry per world.")
    cap = capacity or {}
    c, nc = _pad_stack([np.asarray(x, float).reshape(-1, 3) for x in circles], 3, cap.get("circles", 1))
    bx, nb = _pad_stack([box_rows(x) for x in boxes], 6, cap.get("boxes", 1))
    s, ns = _pad_stack([np.asarray(x, float).reshape(-1, 4) for x in segments], 4, cap.get("segments", 1))
    return Geometry(c, nc, bx, nb, s, ns)


def make_humans(batch: int, humans: list[list[dict]] | None = None, has_person: np.ndarray | None = None,
                capacity: dict[str, int] | None = None) -> Humans:
    """Batch per-world human lists. Each human is a dict with keys x, y, heading and optionally
    radius (0.25 m), kind (HUMAN_*), speed, path ((k, 2) waypoints; an apf, sfm or orca
    walker's goals), loop, yields (True), dwell ((k,) s standing at each waypoint; none by
    default). ``capacity``: room for at least this many "humans"
    per world and "path" waypoints per human."""
    humans = humans if humans is not None else [[] for _ in range(batch)]
    if len(humans) != batch:
        raise ValueError(f"make_humans: got {len(humans)} human lists for {batch} worlds.")
    cap = capacity or {}
    nh = max(1, cap.get("humans", 1), max((len(h) for h in humans), default=0))
    npath = max(1, cap.get("path", 1), max((len(np.asarray(x.get("path", ()))) for h in humans for x in h), default=0))
    pose = np.zeros((batch, nh, 3))
    radius = np.full((batch, nh), 0.25)
    kind = np.zeros((batch, nh), np.int8)
    speed = np.zeros((batch, nh))
    path = np.zeros((batch, nh, npath, 2))
    path_len = np.zeros((batch, nh), np.int32)
    dwell = np.zeros((batch, nh, npath))
    loop = np.zeros((batch, nh), bool)
    yields = np.ones((batch, nh), bool)
    n = np.zeros(batch, np.int32)
    for b, hs in enumerate(humans):
        n[b] = len(hs)
        for i, h in enumerate(hs):
            pose[b, i] = (h["x"], h["y"], h.get("heading", 0.0))
            radius[b, i] = h.get("radius", 0.25)
            kind[b, i] = h.get("kind", HUMAN_STATIC)
            speed[b, i] = h.get("speed", 0.0)
            p = np.asarray(h.get("path", ()), float).reshape(-1, 2)
            path[b, i, : len(p)] = p
            path_len[b, i] = len(p)
            d = np.asarray(h.get("dwell", ()), float).reshape(-1)
            if len(d) not in (0, len(p)) or not (np.isfinite(d) & (d >= 0.0)).all():
                raise ValueError(f"make_humans: human {i} of world {b} has dwell {d.tolist()} for {len(p)} "
                                 "waypoints. Fix: give one time ≥ 0 s per waypoint, or none.")
            dwell[b, i, : len(d)] = d
            loop[b, i] = bool(h.get("loop", False))
            yields[b, i] = bool(h.get("yields", True))
    hp = np.zeros(batch, bool) if has_person is None else np.asarray(has_person, bool)
    return Humans(pose, radius, kind, speed, path, path_len, np.zeros((batch, nh), np.int32), loop, n, hp,
                  np.zeros((batch, nh, 2)), yields, np.zeros((batch, nh, 4)), np.zeros(batch), dwell,
                  np.zeros((batch, nh)))


def seed_worlds(seed: int | np.random.SeedSequence, batch: int) -> tuple[list[np.random.Generator], np.ndarray]:
    """Split a run's seed into one numpy Generator per world (resets) and one uint64 kernel
    generator state per world (in-kernel noise). Same seed, same numbers."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    children = ss.spawn(batch)
    gens = [np.random.Generator(np.random.PCG64(c)) for c in children]
    states = np.array([c.generate_state(1, np.uint64)[0] for c in children], dtype=np.uint64)
    return gens, states


def make_state(geometry: Geometry, humans: Humans, rng_state: np.ndarray) -> SimState:
    """A state with every robot at the origin at rest; place robots with ``robot.pose[:] = ...``."""
    batch = geometry.batch
    if humans.pose.shape[0] != batch or rng_state.shape != (batch,):
        raise ValueError("make_state: geometry, humans and rng_state need the same number of worlds.")
    robot = Robot(
        pose=np.zeros((batch, 3)),
        vel=np.zeros((batch, 2)),
        cmd=np.zeros((batch, 2)),
        odom=np.zeros((batch, 2)),
        contact=np.zeros(batch, bool),
        applied=np.zeros((batch, 2)),
        est=np.zeros((batch, 3)),
    )
    return SimState(geometry, humans, robot, rng_state.astype(np.uint64).copy())
