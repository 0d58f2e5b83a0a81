"""The map schema's validation: the field tables (what each field is, an example for fix
hints) and the parser that turns a composed YAML document into a :class:`MapSpec`, field by
field, failing with a :class:`MapError` that names the field, its line, what is wrong and how to
fix it. Bodies must not overlap at the start (:mod:`alongside.sim.map_geometry` does the
geometry)."""

from __future__ import annotations

import difflib
import math
import re
from typing import Any, NoReturn

from alongside.limits import shown
from alongside.sim.map_geometry import Shape, ShapeGrid, dist_poly_shape, fixed_shapes
from alongside.sim.map_types import (
    GOAL_KINDS,
    HUMAN_KINDS,
    HUMAN_RADIUS,
    MAX_WORLD_SIZE,
    PERSON_KINDS,
    ROBOT_RADIUS,
    SCHEMA_VERSION,
    Box,
    Cylinder,
    HumanSpec,
    MapError,
    MapSpec,
    Pose,
    PoseRegion,
    Segment,
)

__all__ = ["MapParser", "MAX_HUMAN_SPEED", "MAX_DWELL"]

MAX_HUMAN_SPEED = 10.0  # m/s: faster than anyone walks or runs; the APF and path kernels assume walkers
MAX_DWELL = 3600.0  # s: the longest stand at a waypoint (an hour; longer is a static human)


def _join(prefix: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else key


# --------------------------------------------------------------------------------------------
# Field tables: name → (example value written in a fix hint, what it is)
# --------------------------------------------------------------------------------------------

_TOP = {
    "version": ("1", "schema version"),
    "name": ("my-map", "map name"),
    "description": ("'a room'", "free text"),
    "width": ("10.0", "world width along x in m"),
    "height": ("10.0", "world height along y in m"),
    "border_walls": ("true", "walls along the border"),
    "walls": ("[]", "thin walls"),
    "cylinders": ("[]", "cylinders"),
    "boxes": ("[]", "rotated boxes"),
    "humans": ("[]", "static or moving humans"),
    "robot_starts": ("[{x: 5.0, y: 1.0, yaw_deg: 90}]", "fixed robot starts"),
    "robot_start_region": (
        "{x: [1, 2], y: [1, 2], yaw_deg: [-30, 30]}",
        "uniform robot start region",
    ),
    "goals": ("[[2.0, 8.0]]", "navigation goal candidates"),
    "person": ("{x: 5.0, y: 5.0, heading_deg: 0}", "the target person"),
}
_WALL = {
    "x0": ("0.0", "x of the first end in m"),
    "y0": ("0.0", "y of the first end in m"),
    "x1": ("1.0", "x of the second end in m"),
    "y1": ("0.0", "y of the second end in m"),
}
_CYLINDER = {"x": ("1.0", "centre x in m"), "y": ("1.0", "centre y in m"), "r": ("0.5", "radius in m")}
_BOX = {
    "x": ("1.0", "centre x in m"),
    "y": ("1.0", "centre y in m"),
    "w": ("1.0", "full extent along the box's own x in m"),
    "h": ("0.5", "full extent along the box's own y in m"),
    "yaw_deg": ("0", "rotation in degrees"),
}
_POSE = {"x": ("1.0", "x in m"), "y": ("1.0", "y in m"), "yaw_deg": ("90", "heading in degrees")}
_REGION = {
    "x": ("[1.0, 2.0]", "x range in m"),
    "y": ("[1.0, 2.0]", "y range in m"),
    "yaw_deg": ("[-30, 30]", "heading range in degrees"),
}
_HUMAN = {
    "kind": ("static", "one of static, path, apf, sfm, orca"),
    "x": ("1.0", "initial x in m"),
    "y": ("1.0", "initial y in m"),
    "heading_deg": ("0", "initial heading in degrees"),
    "radius": ("0.25", "body radius in m"),
    "path": ("[[1, 1], [5, 1]]", "waypoints in m"),
    "goals": ("[[1, 1], [5, 5]]", "goals in m, walked in turn"),
    "speed": ("0.5", "walking speed in m/s"),
    "loop": ("false", "repeat the path or goals"),
    "yields": ("false", "avoids the robot"),
    "dwell": ("[0, 3.0]", "seconds standing at each waypoint"),
}
# which kinds of human a field applies to, and the kind a fix suggests
_OWNERS = {"path": (("path",), "path"), "loop": (("path", "sfm", "orca"), "path"), "goals": (GOAL_KINDS, "apf"),
           "speed": (("path", *GOAL_KINDS), "path"), "yields": (GOAL_KINDS, "sfm"), "dwell": (("path",), "path")}
# YAML 1.1 (PyYAML) reads a number with an exponent as a float only with a decimal point and a
# signed exponent (1.0e-1, 1.0e+308); 1e-1 and 1.0e308 are read as text.
_EXPONENT = re.compile(r"[-+]?(\d+(\.\d*)?|\.\d+)[eE][-+]?\d+")
_NUMBER_WITH_UNIT = re.compile(r"[-+]?\d+(\.\d*)?\s*(m|cm|mm|deg|°|rad|s|m/s)")
# Radian-looking names users may reach for: the file takes degrees.
_DEGREE_ALIASES = {"yaw": "yaw_deg", "heading": "heading_deg", "theta": "yaw_deg", "angle": "yaw_deg"}
# Other natural names that difflib would not match to the short schema names.
_SYNONYMS = {
    "radius": "r", "r": "radius", "width": "w", "height": "h", "length": "w", "size_x": "w", "size_y": "h",
    "velocity": "speed", "v": "speed", "waypoints": "path", "type": "kind", "loops": "loop",
    "start": "robot_starts", "starts": "robot_starts", "start_region": "robot_start_region",
    "target": "person", "obstacles": "cylinders",
}


class MapParser:
    """Reads the composed document field by field; every failure is a :class:`MapError`."""

    def __init__(self, source: str, lines: dict[str, int]) -> None:
        self.source = source
        self.lines = lines
        self.width = math.inf
        self.height = math.inf

    # ---------------------------------------------------------------- error helpers
    def fail(self, field: str, problem: str, fix: str) -> NoReturn:
        line = self.lines.get(field)
        if line is None:  # a missing field: point at its parent
            parent = field.rsplit(".", 1)[0] if "." in field else field.rsplit("[", 1)[0]
            line = self.lines.get(parent) if parent != field else None
        raise MapError(self.source, field or None, problem, fix, line)

    def mapping(self, value: Any, field: str, table: dict[str, tuple[str, str]], what: str) -> dict:
        if not isinstance(value, dict):
            self.fail(field, f"expected a mapping ({what}), got {_describe(value)}",
                      f"write it as 'key: value' lines or {{{', '.join(list(table)[:3])}, ...}}")
        for key in value:
            if key not in table:
                self.unknown_key(_join(field, key), key, table)
        return value

    def unknown_key(self, field: str, key: str, table: dict[str, tuple[str, str]]) -> NoReturn:
        allowed = ", ".join(table)
        if key in _DEGREE_ALIASES and _DEGREE_ALIASES[key] in table:
            self.fail(field, f"unknown field (allowed here: {allowed})",
                      f"angles in map files are in degrees: rename '{key}' to '{_DEGREE_ALIASES[key]}'")
        close = [_SYNONYMS[key]] if _SYNONYMS.get(key) in table else \
            difflib.get_close_matches(key, list(table), n=1, cutoff=0.6)
        if close:
            self.fail(field, f"unknown field (allowed here: {allowed})", f"did you mean '{close[0]}'?")
        self.fail(field, f"unknown field (allowed here: {allowed})", "remove it or rename it to one of those")

    def required(self, m: dict, key: str, field: str, table: dict[str, tuple[str, str]]) -> Any:
        if key not in m:
            example, what = table[key]
            self.fail(_join(field, key), f"missing required field ({what})", f"add '{key}: {example}'")
        return m[key]

    # ---------------------------------------------------------------- scalar readers
    def number(self, value: Any, field: str, unit: str, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            fix = f"write a plain number in {unit}, such as 0.5"
            overflow = isinstance(value, str) and _looks_like_number(value) and not math.isfinite(float(value))
            if overflow:  # 1.0e400: a number YAML could not hold, not a formatting slip
                self.fail(field, f"{shown(value, 40)} is beyond any float (it overflows to infinity)",
                          f"give a finite value in {unit}")
            if isinstance(value, str) and _EXPONENT.fullmatch(value.strip()):
                fix = f"PyYAML reads {shown(value.strip(), 40)} as text; write {_yaml_float(value.strip())}"
            elif isinstance(value, str) and _NUMBER_WITH_UNIT.fullmatch(value.strip()):
                fix = f"drop the unit: numbers in map files are plain ({unit})"
            self.fail(field, f"expected a number ({unit}), got {_describe(value)}", fix)
        try:
            x = float(value)
        except OverflowError:  # an integer of hundreds of digits
            self.fail(field, f"a {len(str(abs(value)))}-digit number is beyond any float",
                      f"give a finite value in {unit}")
        if not math.isfinite(x):
            self.fail(field, f"must be a finite number, got {x}", f"give a finite value in {unit}")
        if positive and x <= 0.0:
            self.fail(field, f"must be > 0, got {x:g}", f"give a positive size in {unit}")
        return x

    def boolean(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            self.fail(field, f"expected true or false, got {_describe(value)}", "write true or false")
        return value

    def string(self, value: Any, field: str, *, one_line: bool = False) -> str:
        if not isinstance(value, str) or not value.strip():
            self.fail(field, f"expected a non-empty string, got {_describe(value)}",
                      "write some text, e.g. my-room")
        bad = _CONTROL.search(value) if one_line else None
        if bad is not None:
            self.fail(field, f"holds a control character ({shown(bad.group())}) in {shown(value, 40)}",
                      "write the name on one line, e.g. my-room")
        if one_line and len(value) > 200:
            self.fail(field, f"{len(value):,} characters long", "give a name of at most 200 characters, e.g. my-room")
        return value

    def sequence(self, value: Any, field: str, what: str, example: str) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            self.fail(field, f"expected a list of {what}, got {_describe(value)}",
                      f"write a YAML list, e.g. {example}")
        return value

    def point(self, value: Any, field: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            self.fail(field, f"expected a pair [x, y] in m, got {_describe(value)}",
                      "write it as [x, y], e.g. [2.0, 8.0]")
        return (self.number(value[0], _join(field, 0), "m"), self.number(value[1], _join(field, 1), "m"))

    def span(self, value: Any, field: str, unit: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            self.fail(field, f"expected a range [lo, hi] in {unit}, got {_describe(value)}",
                      "write it as [lo, hi], e.g. [1.0, 2.0] (equal ends give a fixed value)")
        lo = self.number(value[0], _join(field, 0), unit)
        hi = self.number(value[1], _join(field, 1), unit)
        if lo > hi:
            self.fail(field, f"range is reversed ({lo:g} > {hi:g})", f"write it as [{hi:g}, {lo:g}]")
        return lo, hi

    def size(self, value: Any, field: str) -> float:
        """A side of the world, m: > 0 and at most MAX_WORLD_SIZE (grids over the world must fit)."""
        x = self.number(value, field, "m", positive=True)
        if x > MAX_WORLD_SIZE:
            self.fail(field, f"{x:g} m is more than a world may measure ({MAX_WORLD_SIZE:g} m at most: the "
                      "simulator keeps 0.1 m grids over it)", f"give a {field} of at most {MAX_WORLD_SIZE:g} m")
        return x

    # ---------------------------------------------------------------- bounds
    def inside(self, field: str, pts: list[tuple[float, float]], margin: float, what: str) -> None:
        """All ``pts`` at least ``margin`` inside the world rectangle."""
        w, h = self.width, self.height
        for px, py in pts:
            if not (margin - 1e-9 <= px <= w - margin + 1e-9 and margin - 1e-9 <= py <= h - margin + 1e-9):
                m = f" (keeping its {margin:g} m radius inside)" if margin > 0 else ""
                if 2 * margin > min(w, h) + 1e-9:  # no position fits: the range would read [0.4, -0.4]
                    side, size, adj = ("width", w, "wide") if 2 * margin > w + 1e-9 else ("height", h, "high")
                    self.fail(field, f"{what} needs {2 * margin:g} m of room across, the world is {size:g} m "
                              f"{adj}", f"enlarge {side} to at least {2 * margin:g} m")
                self.fail(
                    field,
                    f"{what} at ({px:.4g}, {py:.4g}) is outside the world [0, {w:g}] × [0, {h:g}]{m}",
                    f"move it inside x ∈ [{margin:g}, {w - margin:g}], y ∈ [{margin:g}, {h - margin:g}] "
                    f"m, or enlarge width/height",
                )

    # ---------------------------------------------------------------- the document
    def map_spec(self, doc: Any, default_name: str) -> MapSpec:
        if doc is None:
            self.fail("", "the map is empty", "start from the example in docs/maps.md "
                      "(version, width, height, robot_starts, ...)")
        if not isinstance(doc, dict):
            raise MapError(self.source, None, f"the top level must be a mapping of fields, got {_describe(doc)}",
                           "write 'version: 1', 'width: ...', ... as top-level keys (see docs/maps.md)", 1)
        for key in doc:
            if key not in _TOP:
                self.unknown_key(key, key, _TOP)

        version = self.required(doc, "version", "", _TOP)
        if isinstance(version, str) and version.strip() == str(SCHEMA_VERSION):
            self.fail("version", f"the version is the text {shown(version)}, not the number {SCHEMA_VERSION}",
                      f"write 'version: {SCHEMA_VERSION}' without quotes")
        if isinstance(version, bool) or version != SCHEMA_VERSION:
            self.fail("version", f"unsupported schema version {shown(version, 40)} (this alongside reads version "
                      f"{SCHEMA_VERSION})", f"write 'version: {SCHEMA_VERSION}' and follow docs/maps.md")
        name = self.string(doc["name"], "name", one_line=True) if "name" in doc else default_name
        description = self.string(doc["description"], "description") if "description" in doc else ""
        self.width = self.size(self.required(doc, "width", "", _TOP), "width")
        self.height = self.size(self.required(doc, "height", "", _TOP), "height")
        border = self.boolean(doc.get("border_walls", True), "border_walls")

        walls = self.items(doc, "walls", self.wall, "walls", "[{x0: 0, y0: 5, x1: 4, y1: 5}]")
        cylinders = self.items(doc, "cylinders", self.cylinder, "cylinders", "[{x: 3, y: 4, r: 0.5}]")
        boxes = self.items(doc, "boxes", self.box, "boxes", "[{x: 3, y: 4, w: 1, h: 0.5, yaw_deg: 30}]")
        humans = self.items(doc, "humans", lambda v, f: self.human(v, f, HUMAN_KINDS), "humans",
                            "[{x: 3, y: 4, heading_deg: 90}]")
        person = self.human(doc["person"], "person", PERSON_KINDS) if doc.get("person") is not None else None

        has_starts = doc.get("robot_starts") not in (None, [])
        has_region = doc.get("robot_start_region") is not None
        if has_starts == has_region:
            which = ("both 'robot_starts' and 'robot_start_region' are given" if has_starts
                     else "neither 'robot_starts' nor 'robot_start_region' is given")
            self.fail("robot_starts", f"{which}; exactly one is needed",
                      "keep one: a list of fixed starts 'robot_starts: [{x: 5, y: 1, yaw_deg: 90}]' or a region "
                      "'robot_start_region: {x: [1, 2], y: [1, 2], yaw_deg: [-30, 30]}'")
        starts = self.items(doc, "robot_starts", self.pose, "poses", "[{x: 5, y: 1, yaw_deg: 90}]")
        region = self.region(doc["robot_start_region"], "robot_start_region") if has_region else None
        goals = self.items(doc, "goals", self.point, "[x, y] pairs", "[[2, 8], [5, 8]]")
        for i, g in enumerate(goals):
            self.inside(f"goals[{i}]", [g], 0.0, "the goal")

        spec = MapSpec(
            name=name, source=self.source, width=self.width, height=self.height, border_walls=border,
            walls=walls, cylinders=cylinders, boxes=boxes, humans=humans, robot_starts=starts,
            robot_start_region=region, goals=goals, person=person, description=description,
        )
        self.check_clearances(spec)
        return spec

    # ---------------------------------------------------------------- objects
    def items(self, doc: dict, key: str, read: Any, what: str, example: str) -> tuple:
        """``doc[key]``, an optional list, read item by item as ``read(value, "key[i]")``."""
        values = self.sequence(doc.get(key), key, what, example)
        return tuple(read(v, f"{key}[{i}]") for i, v in enumerate(values))

    def wall(self, value: Any, field: str) -> Segment:
        m = self.mapping(value, field, _WALL, "a wall {x0, y0, x1, y1}")
        x0, y0, x1, y1 = (self.number(self.required(m, k, field, _WALL), _join(field, k), "m") for k in _WALL)
        if math.hypot(x1 - x0, y1 - y0) < 1e-6:
            self.fail(field, "the wall has zero length (both ends are the same point)",
                      "give two different end points, or remove the wall")
        self.inside(field, [(x0, y0), (x1, y1)], 0.0, "an end point")
        return Segment(x0, y0, x1, y1)

    def cylinder(self, value: Any, field: str) -> Cylinder:
        m = self.mapping(value, field, _CYLINDER, "a cylinder {x, y, r}")
        x = self.number(self.required(m, "x", field, _CYLINDER), _join(field, "x"), "m")
        y = self.number(self.required(m, "y", field, _CYLINDER), _join(field, "y"), "m")
        r = self.number(self.required(m, "r", field, _CYLINDER), _join(field, "r"), "m", positive=True)
        self.inside(field, [(x, y)], r, "the cylinder")
        return Cylinder(x, y, r)

    def box(self, value: Any, field: str) -> Box:
        m = self.mapping(value, field, _BOX, "a box {x, y, w, h, yaw_deg}")
        x = self.number(self.required(m, "x", field, _BOX), _join(field, "x"), "m")
        y = self.number(self.required(m, "y", field, _BOX), _join(field, "y"), "m")
        w = self.number(self.required(m, "w", field, _BOX), _join(field, "w"), "m", positive=True)
        h = self.number(self.required(m, "h", field, _BOX), _join(field, "h"), "m", positive=True)
        yaw = math.radians(self.number(m.get("yaw_deg", 0.0), _join(field, "yaw_deg"), "degrees"))
        b = Box(x, y, w, h, yaw)
        self.inside(field, list(b.corners()), 0.0, "a corner of the box")
        return b

    def pose(self, value: Any, field: str) -> Pose:
        m = self.mapping(value, field, _POSE, "a pose {x, y, yaw_deg}")
        x = self.number(self.required(m, "x", field, _POSE), _join(field, "x"), "m")
        y = self.number(self.required(m, "y", field, _POSE), _join(field, "y"), "m")
        yaw_deg = self.number(self.required(m, "yaw_deg", field, _POSE), _join(field, "yaw_deg"), "degrees")
        yaw = math.radians(yaw_deg)
        self.inside(field, [(x, y)], ROBOT_RADIUS, "the robot start")
        return Pose(x, y, yaw)

    def region(self, value: Any, field: str) -> PoseRegion:
        m = self.mapping(value, field, _REGION, "a region {x: [lo, hi], y: [lo, hi], yaw_deg: [lo, hi]}")
        xs = self.span(self.required(m, "x", field, _REGION), _join(field, "x"), "m")
        ys = self.span(self.required(m, "y", field, _REGION), _join(field, "y"), "m")
        yaws = self.span(self.required(m, "yaw_deg", field, _REGION), _join(field, "yaw_deg"), "degrees")
        self.inside(field, [(xs[0], ys[0]), (xs[1], ys[1])], ROBOT_RADIUS, "a corner of the start region")
        return PoseRegion(xs, ys, (math.radians(yaws[0]), math.radians(yaws[1])))

    def human(self, value: Any, field: str, kinds: tuple[str, ...]) -> HumanSpec:
        m = self.mapping(value, field, _HUMAN, "a human {x, y, heading_deg, kind, ...}")
        kind = m.get("kind", "static")
        if kind not in kinds:
            close = difflib.get_close_matches(str(kind), kinds, n=1)
            extra = (" (the target person stands or walks a path, or walks to goals as sfm or orca)"
                     if kinds == PERSON_KINDS else "")
            fix = f"use one of: {', '.join(kinds)}"
            self.fail(_join(field, "kind"), f"unknown human kind {kind!r}{extra}",
                      f"did you mean '{close[0]}'? Or {fix}" if close else fix)
        for key, (owners, suggest) in _OWNERS.items():
            if key in m and kind not in owners:
                allowed = owners[0] if len(owners) == 1 else f"{', '.join(owners[:-1])} and {owners[-1]}"
                self.fail(_join(field, key),
                          f"'{key}' only applies to kind{'s' if len(owners) > 1 else ''} {allowed}, this human is "
                          f"kind '{kind}'", f"remove '{key}' or set 'kind: {suggest}'")
        yields = True
        if "yields" in m:
            yields = self.boolean(m["yields"], _join(field, "yields"))
            if yields and kinds == PERSON_KINDS:
                self.fail(_join(field, "yields"), "the target person never yields to the robot (he is the one "
                          "followed)", "remove 'yields' (or write 'yields: false')")
        radius = self.number(m.get("radius", HUMAN_RADIUS), _join(field, "radius"), "m", positive=True)

        path: tuple[tuple[float, float], ...] = ()
        goals: tuple[tuple[float, float], ...] = ()
        speed = 0.0
        loop = False
        dwell: tuple[float, ...] = ()
        if kind == "path":
            raw = self.sequence(m.get("path"), _join(field, "path"), "[x, y] waypoints", "[[1, 1], [5, 1]]")
            path = tuple(self.point(v, _join(_join(field, "path"), i)) for i, v in enumerate(raw))
            if len(path) < 2:
                self.fail(_join(field, "path"), f"a path human needs at least 2 waypoints, got {len(path)}",
                          "list two or more [x, y] waypoints, e.g. path: [[25, 2], [16, 2]]")
            for i, p in enumerate(path):
                self.inside(_join(_join(field, "path"), i), [p], radius, "the waypoint")
            loop = self.boolean(m.get("loop", False), _join(field, "loop"))
            dwell = self.dwell(m, _join(field, "dwell"), len(path))
        if kind in GOAL_KINDS:
            raw = self.sequence(m.get("goals"), _join(field, "goals"), "[x, y] goals", "[[1, 1], [5, 5]]")
            goals = tuple(self.point(v, _join(_join(field, "goals"), i)) for i, v in enumerate(raw))
            if not goals:
                self.fail(_join(field, "goals"), f"an {kind} human needs at least 1 goal",
                          "list its goals, e.g. goals: [[1, 1], [8, 8]]")
            for i, g in enumerate(goals):
                self.inside(_join(_join(field, "goals"), i), [g], radius, "the goal")
            if kind != "apf":  # an apf pedestrian always goes round again (thesis ch. 6.2)
                loop = self.boolean(m.get("loop", False), _join(field, "loop"))
        if kind in ("path", *GOAL_KINDS):
            if "speed" not in m:
                self.fail(_join(field, "speed"),
                          f"missing required field for kind {kind} (walking speed in m/s)",
                          "add 'speed: 0.5'")
            speed = self.number(m["speed"], _join(field, "speed"), "m/s")
            if speed <= 0.0:
                self.fail(_join(field, "speed"), f"a moving human needs speed > 0, got {speed:g}",
                          "give a walking speed such as 0.5 (m/s), or make it 'kind: static'")
            if speed > MAX_HUMAN_SPEED:
                self.fail(_join(field, "speed"), f"{speed:g} m/s is faster than a person moves "
                          f"({MAX_HUMAN_SPEED:g} m/s at most)", "give a walking speed such as 0.5 (m/s)")

        if kind == "path" and ("x" not in m) != ("y" not in m):
            missing = "y" if "x" in m else "x"
            self.fail(_join(field, missing), "give both x and y, or neither (the human then starts at path[0])",
                      f"add '{missing}: ...' or remove the other one")
        if kind == "path" and "x" not in m:
            x, y = path[0]
        else:
            x = self.number(self.required(m, "x", field, _HUMAN), _join(field, "x"), "m")
            y = self.number(self.required(m, "y", field, _HUMAN), _join(field, "y"), "m")
        if "heading_deg" in m:
            heading = math.radians(self.number(m["heading_deg"], _join(field, "heading_deg"), "degrees"))
        elif kind == "path":  # face along the first leg that has a length
            nxt = next((p for p in path if math.hypot(p[0] - x, p[1] - y) > 1e-9), path[-1])
            heading = math.atan2(nxt[1] - y, nxt[0] - x)
        else:
            heading = 0.0
        self.inside(field, [(x, y)], radius, "the human")
        return HumanSpec(x=x, y=y, heading=heading, kind=kind, path=path, goals=goals, speed=speed,
                         loop=loop, radius=radius, yields=yields, dwell=dwell)

    def dwell(self, m: dict, field: str, n_path: int) -> tuple[float, ...]:
        """A path walker's standing times, s: one finite value in [0, MAX_DWELL] per waypoint."""
        if "dwell" not in m:
            return ()
        example = "[" + ", ".join(["0"] * (n_path - 1) + ["3.0"]) + "]"
        raw = self.sequence(m["dwell"], field, "seconds, one per waypoint", example)
        if len(raw) != n_path:
            self.fail(field, f"{len(raw)} value{'s' if len(raw) != 1 else ''} for {n_path} waypoints",
                      f"give one time in s per waypoint (0 to walk straight on), e.g. dwell: {example}")
        out = []
        for i, v in enumerate(raw):
            t = self.number(v, _join(field, i), "s")
            if t < 0.0:
                self.fail(_join(field, i), f"a negative standing time ({t:g} s)",
                          "give 0 (walk straight on) or a time in s such as 3.0")
            if t > MAX_DWELL:
                self.fail(_join(field, i), f"{t:g} s is more than a stop at a waypoint ({MAX_DWELL:g} s at most)",
                          "give a time in s such as 3.0, or make the human 'kind: static'")
            out.append(t)
        return tuple(out)

    # ---------------------------------------------------------------- clearances
    def check_clearances(self, spec: MapSpec) -> None:
        """Bodies must not overlap at the start, and goals/waypoints must be reachable spots.
        Every test looks only at the shapes near it (:class:`ShapeGrid`) and reports the first
        overlap in the order of the file, as a test of all pairs would."""
        fixed = ShapeGrid(fixed_shapes(spec))
        bodies = [(f"humans[{i}]", h) for i, h in enumerate(spec.humans)]
        if spec.person is not None:
            bodies.append(("person", spec.person))
        discs = [Shape(label, "circle", ((h.x, h.y),), h.radius) for label, h in bodies]
        others = ShapeGrid(discs)
        r_max = max((h.radius for _, h in bodies), default=0.0)
        # humans vs fixed obstacles and vs each other; their waypoints and APF goals vs obstacles
        for k, (label, h) in enumerate(bodies):
            self.clear_point(label, (h.x, h.y), h.radius, fixed, "the human")
            for k2 in others.indices_around((h.x, h.y), h.radius + r_max):
                label2, h2 = bodies[k2]
                gap = math.hypot(h.x - h2.x, h.y - h2.y) - h.radius - h2.radius
                if k2 > k and gap < -1e-9:
                    self.fail(label2, f"overlaps {label} (the two discs intersect by {_metres(-gap)})",
                              f"move it at least {_at_least(-gap)} further from {label}")
            for key, pts in (("path", h.path), ("goals", h.goals)):
                for i, p in enumerate(pts):
                    what = "the human at this waypoint" if key == "path" else "the human at this goal"
                    self.clear_point(f"{label}.{key}[{i}]", p, h.radius, fixed, what)
        everything = (fixed, others)
        for i, s in enumerate(spec.robot_starts):
            self.clear_point(f"robot_starts[{i}]", (s.x, s.y), ROBOT_RADIUS, everything,
                             f"the robot (r = {ROBOT_RADIUS:.2f} m)")
        if spec.robot_start_region is not None:
            rg = spec.robot_start_region
            poly = ((rg.x[0], rg.y[0]), (rg.x[1], rg.y[0]), (rg.x[1], rg.y[1]), (rg.x[0], rg.y[1]))
            m = ROBOT_RADIUS
            for shape in (s for g in everything for s in g.near(rg.x[0] - m, rg.y[0] - m, rg.x[1] + m, rg.y[1] + m)):
                gap = dist_poly_shape(poly, shape)
                if gap < ROBOT_RADIUS - 1e-9:
                    self.fail("robot_start_region",
                              f"a robot (r = {ROBOT_RADIUS:.2f} m) started in this region can overlap {shape.label}, "
                              f"which comes within {gap:.2f} m of the region",
                              f"shrink the region or move it at least {_at_least(ROBOT_RADIUS - gap)} further "
                              f"from {shape.label}")
        for i, g in enumerate(spec.goals):
            self.clear_point(f"goals[{i}]", g, ROBOT_RADIUS, everything, "a robot standing on the goal")

    def clear_point(self, field: str, p: tuple[float, float], radius: float,
                    shapes: ShapeGrid | tuple[ShapeGrid, ...], what: str) -> None:
        """A disc of ``radius`` at ``p`` must not overlap any of ``shapes`` (touching is fine;
        several grids are looked at in turn)."""
        for shape in (s for g in (shapes if isinstance(shapes, tuple) else (shapes,)) for s in g.around(p, radius)):
            if shape.label == field:
                continue
            gap = dist_poly_shape((p,), shape) - radius
            if gap < -1e-9:
                self.fail(field, f"{what} at ({p[0]:.4g}, {p[1]:.4g}) overlaps {shape.label} by {_metres(-gap)}",
                          f"move it at least {_at_least(-gap)} away from {shape.label}")


def _metres(x: float) -> str:
    """An overlap in m as the messages write it: 0.35 m, or "less than 0.01 m"."""
    return f"{x:.2f} m" if x >= 0.005 else "less than 0.01 m"


def _at_least(x: float) -> str:
    """How far to move, to the centimetre and at least 0.01 m (an overlap of 3 mm is not
    "move it at least 0.00 m")."""
    return f"{max(x, 0.01):.2f} m"


_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def _yaml_float(text: str) -> str:
    """How to write ``text``, a number with an exponent that PyYAML reads as a string, so that
    it reads a float: a decimal point in the mantissa and a signed exponent (1e-1 → 1.0e-1,
    1.0e308 → 1.0e+308)."""
    mantissa, _, exponent = text.lower().partition("e")
    missing = []
    if "." not in mantissa:
        mantissa, missing = mantissa + ".0", ["a decimal point"]
    if exponent[:1] not in ("+", "-"):
        exponent, missing = "+" + exponent, [*missing, "a sign in the exponent"]
    return f"{mantissa}e{exponent} (with {' and '.join(missing)}), or a plain decimal"


def _looks_like_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"the bool {str(value).lower()}"
    if isinstance(value, str):
        return f"the text {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return f"{type(value).__name__} {value!r}"


