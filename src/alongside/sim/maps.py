"""Map files: the public YAML schema, loading and validation of the simulator's worlds.

A map is a YAML file (schema ``version: 1``, documented in ``docs/maps.md``) that describes one
rectangular world ``[0, width] × [0, height]`` (m): thin walls, cylinders, rotated boxes, humans
(static models, scripted waypoint walkers, APF pedestrians), where the robot starts, the
navigation goal candidates and the target person. :func:`load_map` reads a shipped map by name
(``"nav-train"``) or any file by path and returns a frozen :class:`MapSpec`; the simulator turns
that into batched arrays.

Angles are degrees in the file (``yaw_deg``, ``heading_deg``) and radians in :class:`MapSpec`.
Every problem raises :class:`MapError` naming the file, the dotted field (``cylinders[2].r``,
with its line), what is wrong and how to fix it.
"""

from __future__ import annotations

import difflib
import errno
import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn

import yaml

__all__ = [
    "HUMAN_KINDS",
    "HUMAN_RADIUS",
    "ROBOT_RADIUS",
    "SCHEMA_VERSION",
    "Box",
    "Cylinder",
    "HumanSpec",
    "MapError",
    "MapSpec",
    "Pose",
    "PoseRegion",
    "Segment",
    "available_maps",
    "load_map",
    "parse_map",
]

SCHEMA_VERSION = 1
ROBOT_RADIUS = 0.30  # m, Fetch base disc (SPEC §1); used to check that starts and goals are clear
HUMAN_RADIUS = 0.25  # m, default human disc (SPEC §1)
HUMAN_KINDS = ("static", "path", "apf")
PERSON_KINDS = ("static", "path")  # the target person stands or walks a path (SPEC §1, §6)


# --------------------------------------------------------------------------------------------
# Schema objects (what the simulator codes against)
# --------------------------------------------------------------------------------------------


class MapError(ValueError):
    """A map file is unreadable or invalid.

    ``str(err)`` reads ``"<file>: field '<dotted.path>': <what is wrong>. Fix: <how>"``; when the
    problem is with the whole file (YAML syntax, unknown shipped name) the ``field '…': `` part is
    left out. The parts are kept as attributes for programs: ``source``, ``field`` (or None),
    ``problem``, ``fix``, ``line`` and ``column`` (1-based, or None).
    """

    def __init__(
        self,
        source: str,
        field: str | None,
        problem: str,
        fix: str,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.source, self.field, self.problem, self.fix = source, field, problem, fix
        self.line, self.column = line, column
        where = f"field '{field}': " if field is not None else ""
        at = ""
        if line is not None:
            at = f" (line {line}, column {column})" if column is not None else f" (line {line})"
        super().__init__(f"{source}: {where}{problem}{at}. Fix: {fix}")


@dataclass(frozen=True)
class Cylinder:
    """Upright cylinder (a circle in 2D)."""

    x: float  # m, centre
    y: float  # m, centre
    r: float  # m, radius


@dataclass(frozen=True)
class Box:
    """Rotated box: centre, full extents along its own axes, yaw of its own x axis."""

    x: float  # m, centre
    y: float  # m, centre
    w: float  # m, full extent along the box's own x axis
    h: float  # m, full extent along the box's own y axis
    yaw: float  # rad, counter-clockwise from world +x

    def corners(self) -> tuple[tuple[float, float], ...]:
        """The four corners (m), counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hw, hh = 0.5 * self.w, 0.5 * self.h
        return tuple(
            (self.x + c * u - s * v, self.y + s * u + c * v)
            for u, v in ((-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh))
        )


@dataclass(frozen=True)
class Segment:
    """Thin wall from (x0, y0) to (x1, y1), m."""

    x0: float
    y0: float
    x1: float
    y1: float


@dataclass(frozen=True)
class Pose:
    """Planar pose."""

    x: float  # m
    y: float  # m
    yaw: float  # rad


@dataclass(frozen=True)
class PoseRegion:
    """Poses drawn uniformly and independently from the three closed ranges."""

    x: tuple[float, float]  # m, (lo, hi)
    y: tuple[float, float]  # m, (lo, hi)
    yaw: tuple[float, float]  # rad, (lo, hi)


@dataclass(frozen=True)
class HumanSpec:
    """A human disc with a heading: a static model, a waypoint walker or an APF pedestrian.

    ``kind == "path"``: starts at (x, y) and walks at ``speed`` to ``path[0]``, ``path[1]``, …;
    after the last waypoint it stops there, or with ``loop`` heads back to ``path[0]`` and goes
    round again. In the file x, y default to ``path[0]`` and the heading to the direction of the
    first leg. ``kind == "apf"``: driven by the artificial potential field toward ``goals`` in
    turn (SPEC §6), ``speed`` is its cruising speed.
    """

    x: float  # m, initial position
    y: float  # m
    heading: float  # rad, initial heading
    kind: str = "static"  # "static" | "path" | "apf"
    path: tuple[tuple[float, float], ...] = ()  # m, waypoints (kind "path")
    goals: tuple[tuple[float, float], ...] = ()  # m, goals in turn (kind "apf")
    speed: float = 0.0  # m/s, along the path / APF cruising speed
    loop: bool = False  # path: go back to the first waypoint after the last
    radius: float = HUMAN_RADIUS  # m


@dataclass(frozen=True)
class MapSpec:
    """One validated world. Hashable (all tuples), so renderers may cache on it."""

    name: str
    source: str  # file path, or "<string>"
    width: float  # m; the world spans [0, width] × [0, height]
    height: float  # m
    border_walls: bool  # four thin walls along the border
    walls: tuple[Segment, ...]
    cylinders: tuple[Cylinder, ...]
    boxes: tuple[Box, ...]
    humans: tuple[HumanSpec, ...]  # static models and moving humans, NOT the target person
    robot_starts: tuple[Pose, ...]  # fixed starts, one drawn uniformly per episode
    robot_start_region: PoseRegion | None  # or: a uniform region (exactly one of the two is set)
    goals: tuple[tuple[float, float], ...]  # m, navigation goal candidates, may be empty
    person: HumanSpec | None  # the target person, may be None
    description: str = ""  # free text from the file

    def border_segments(self) -> tuple[Segment, ...]:
        """``walls`` followed, when ``border_walls``, by the bottom, right, top and left border."""
        if not self.border_walls:
            return self.walls
        w, h = self.width, self.height
        border = (
            Segment(0.0, 0.0, w, 0.0),
            Segment(w, 0.0, w, h),
            Segment(w, h, 0.0, h),
            Segment(0.0, h, 0.0, 0.0),
        )
        return self.walls + border


# --------------------------------------------------------------------------------------------
# Public entry points
# --------------------------------------------------------------------------------------------


def _maps_dir() -> Path:
    return Path(str(resources.files("alongside") / "maps"))


def available_maps() -> list[str]:
    """Names of the shipped maps (``src/alongside/maps/*.yaml``), sorted."""
    return sorted(p.stem for p in _maps_dir().glob("*.yaml"))


def load_map(name_or_path: str | os.PathLike[str]) -> MapSpec:
    """Load a shipped map by name (``"nav-train"``) or a map file by path (``"my/room.yaml"``).

    A plain string that names a shipped map is the shipped map; anything else is a path.
    """
    if isinstance(name_or_path, str) and name_or_path in available_maps():
        path = _maps_dir() / f"{name_or_path}.yaml"
    else:
        path = Path(name_or_path)
        if path.is_symlink() and not path.exists():
            try:
                path.resolve(strict=True)
            except RuntimeError:  # Python < 3.13 reports a loop this way
                raise MapError(str(name_or_path), None, "a symbolic link that points back to itself (a loop)",
                               "fix the link, or give the map file's own path") from None
            except OSError as err:
                problem = ("a symbolic link that points back to itself (a loop)" if err.errno == errno.ELOOP
                           else f"a symbolic link to {os.readlink(path)}, which does not exist")
                raise MapError(str(name_or_path), None, problem, "fix the link, or give the map file's own path") from None
        if not path.exists():
            text = str(name_or_path)
            looks_like_path = os.sep in text or "/" in text or path.suffix in (".yaml", ".yml")
            if isinstance(name_or_path, str) and not looks_like_path:
                close = difflib.get_close_matches(text, available_maps(), n=1)
                hint = f"did you mean '{close[0]}'? Or " if close else ""
                raise MapError(
                    text,
                    None,
                    f"no shipped map of that name and no such file (shipped maps: "
                    f"{', '.join(available_maps())})",
                    f"{hint}use one of the shipped names, or give the path to a .yaml map file",
                )
            raise MapError(
                text, None, "no such file", "check the path (relative paths start at the current directory)"
            )
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise MapError(
            str(path), None, f"not UTF-8 text ({err.reason} at byte {err.start})", "save the map as UTF-8 YAML"
        ) from None
    except OSError as err:
        raise MapError(
            str(path), None, f"cannot read the file ({err.strerror})", "give the path of a readable .yaml file"
        ) from None
    return parse_map(text, source=str(path), default_name=path.stem)


def parse_map(text: str, source: str = "<string>", *, default_name: str = "unnamed") -> MapSpec:
    """Parse and validate map YAML text; ``source`` names it in errors and in ``MapSpec.source``.

    ``default_name`` is the map's name when the file has no ``name`` field.
    """
    if len(text) > _MAX_BYTES:
        raise MapError(source, None, f"the file holds {len(text):,} characters, more than a map needs "
                       f"({_MAX_BYTES:,} at most)", "check that this is a map file (docs/maps.md)")
    doc, lines = _compose(text, source)
    return _Parser(source, lines).map_spec(doc, default_name)


# --------------------------------------------------------------------------------------------
# YAML → plain values, remembering the line of every dotted field
# --------------------------------------------------------------------------------------------


def _join(prefix: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else key


_MAX_VALUES = 100_000  # values a map file may expand to (a big map holds a few thousand)
_MAX_BYTES = 5_000_000  # bytes of a map file


def _compose(text: str, source: str) -> tuple[Any, dict[str, int]]:
    """Safe-load ``text``; also return ``{dotted field: 1-based line}``. Duplicate keys are errors."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        what = err.problem or err.context or "syntax error"
        raise MapError(
            source,
            None,
            f"invalid YAML: {what}",
            "correct the syntax there (usual causes: inconsistent indentation, a missing ':' "
            "after a key, an unclosed '[' or '{', a tab instead of spaces)",
            mark.line + 1 if mark is not None else None,
            mark.column + 1 if mark is not None else None,
        ) from None
    except yaml.YAMLError as err:
        raise MapError(source, None, f"invalid YAML: {err}", "correct the YAML syntax") from None
    lines: dict[str, int] = {}
    if root is None:
        return None, lines
    loader = yaml.SafeLoader("")
    count = [0]

    def convert(node: yaml.Node, path: str, depth: int) -> Any:
        count[0] += 1
        if count[0] > _MAX_VALUES:  # aliases of aliases expand exponentially ("billion laughs")
            raise MapError(source, None, f"the file expands to more than {_MAX_VALUES:,} values (nested YAML "
                           "aliases '&a [*b, *b, ...]' repeat their anchors' contents)",
                           "write the obstacles out, or use fewer nested aliases", node.start_mark.line + 1)
        if depth > 50:
            top = path.split(".")[0].split("[")[0]
            raise MapError(source, top or None, "nested more than 50 levels deep (a recursive alias?)",
                           "remove the alias that refers to itself", node.start_mark.line + 1)
        lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            explicit: set[str] = set()
            for key_node, _ in node.value:  # duplicates among the keys written here
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = loader.construct_object(key_node) if isinstance(key_node, yaml.ScalarNode) else None
                line = key_node.start_mark.line + 1
                if not isinstance(key, str):
                    got = repr(key_node.value) if isinstance(key_node, yaml.ScalarNode) else "a list or mapping"
                    raise MapError(source, path or None, f"a key must be a plain field name, got {got}",
                                   "use field names such as 'width' or 'x' as keys", line)
                if key in explicit:
                    raise MapError(source, _join(path, key), "given twice", "keep one of the two entries", line)
                explicit.add(key)
            # resolve '<<' merge keys like yaml.safe_load does: merged entries first, then
            # the explicit ones, which win
            loader.flatten_mapping(node)
            out: dict[Any, Any] = {}
            for key_node, value_node in node.value:
                key = loader.construct_object(key_node) if isinstance(key_node, yaml.ScalarNode) else None
                if not isinstance(key, str):
                    raise MapError(source, path or None, "a merged ('<<') mapping has a key that is not a plain name",
                                   "merge only mappings with field names as keys", key_node.start_mark.line + 1)
                sub = _join(path, key)
                out[key] = convert(value_node, sub, depth + 1)
                lines[sub] = key_node.start_mark.line + 1
            return out
        if isinstance(node, yaml.SequenceNode):
            return [convert(item, _join(path, i), depth + 1) for i, item in enumerate(node.value)]
        try:
            return loader.construct_object(node)
        except yaml.YAMLError as err:
            raise MapError(
                source, path or None, f"cannot read this value ({err})", "write a plain number, string or bool",
                node.start_mark.line + 1,
            ) from None

    return convert(root, "", 0), lines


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
    "kind": ("static", "one of static, path, apf"),
    "x": ("1.0", "initial x in m"),
    "y": ("1.0", "initial y in m"),
    "heading_deg": ("0", "initial heading in degrees"),
    "radius": ("0.25", "body radius in m"),
    "path": ("[[1, 1], [5, 1]]", "waypoints in m"),
    "goals": ("[[1, 1], [5, 5]]", "APF goals in m"),
    "speed": ("0.5", "walking speed in m/s"),
    "loop": ("false", "repeat the path"),
}
# YAML 1.1 (PyYAML) reads 1e-1 as a string: only 1.0e-1 is a float.
_EXPONENT_WITHOUT_DOT = re.compile(r"[-+]?\d+(\.\d*)?[eE][-+]?\d+")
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


@dataclass(frozen=True)
class _Shape:
    """An obstacle for clearance checks: a circle, a convex polygon or a segment."""

    label: str  # dotted field or a description ("the bottom border wall")
    kind: str  # "circle" | "poly"
    pts: tuple[tuple[float, float], ...]  # circle: (centre,); poly: vertices (2 = a segment)
    r: float = 0.0


class _Parser:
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
                self.fail(field, f"{value} is beyond any float (it overflows to infinity)",
                          f"give a finite value in {unit}")
            if isinstance(value, str) and _EXPONENT_WITHOUT_DOT.fullmatch(value.strip()):
                fix = (f"PyYAML reads '{value}' as text; write it with a decimal point "
                       f"(e.g. 1.0e-1 instead of 1e-1) or as a plain decimal")
            elif isinstance(value, str) and _NUMBER_WITH_UNIT.fullmatch(value.strip()):
                fix = f"drop the unit: numbers in map files are plain ({unit})"
            self.fail(field, f"expected a number ({unit}), got {_describe(value)}", fix)
        x = float(value)
        if not math.isfinite(x):
            self.fail(field, f"must be a finite number, got {x}", f"give a finite value in {unit}")
        if positive and x <= 0.0:
            self.fail(field, f"must be > 0, got {x:g}", f"give a positive size in {unit}")
        return x

    def boolean(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            self.fail(field, f"expected true or false, got {_describe(value)}", "write true or false")
        return value

    def string(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            self.fail(field, f"expected a non-empty string, got {_describe(value)}",
                      "write some text, e.g. my-room")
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

    # ---------------------------------------------------------------- bounds
    def inside(self, field: str, pts: list[tuple[float, float]], margin: float, what: str) -> None:
        """All ``pts`` at least ``margin`` inside the world rectangle."""
        w, h = self.width, self.height
        for px, py in pts:
            if not (margin - 1e-9 <= px <= w - margin + 1e-9 and margin - 1e-9 <= py <= h - margin + 1e-9):
                m = f" (keeping its {margin:g} m radius inside)" if margin > 0 else ""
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
        if isinstance(version, bool) or version != SCHEMA_VERSION:
            self.fail("version", f"unsupported schema version {version!r} (this alongside reads version "
                      f"{SCHEMA_VERSION})", f"write 'version: {SCHEMA_VERSION}' and follow docs/maps.md")
        name = self.string(doc["name"], "name") if "name" in doc else default_name
        description = self.string(doc["description"], "description") if "description" in doc else ""
        self.width = self.number(self.required(doc, "width", "", _TOP), "width", "m", positive=True)
        self.height = self.number(self.required(doc, "height", "", _TOP), "height", "m", positive=True)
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
            extra = " (the target person stands or walks a path)" if kinds == PERSON_KINDS else ""
            fix = f"use one of: {', '.join(kinds)}"
            self.fail(_join(field, "kind"), f"unknown human kind {kind!r}{extra}",
                      f"did you mean '{close[0]}'? Or {fix}" if close else fix)
        for key, owner in (("path", "path"), ("loop", "path"), ("goals", "apf"), ("speed", "moving")):
            wrong = kind == "static" if owner == "moving" else kind != owner
            if key in m and wrong:
                allowed = "path and apf" if owner == "moving" else owner
                self.fail(_join(field, key),
                          f"'{key}' only applies to kind {allowed}, this human is kind '{kind}'",
                          f"remove '{key}' or set 'kind: {'path' if owner == 'moving' else owner}'")
        radius = self.number(m.get("radius", HUMAN_RADIUS), _join(field, "radius"), "m", positive=True)

        path: tuple[tuple[float, float], ...] = ()
        goals: tuple[tuple[float, float], ...] = ()
        speed = 0.0
        loop = False
        if kind == "path":
            raw = self.sequence(m.get("path"), _join(field, "path"), "[x, y] waypoints", "[[1, 1], [5, 1]]")
            path = tuple(self.point(v, _join(_join(field, "path"), i)) for i, v in enumerate(raw))
            if len(path) < 2:
                self.fail(_join(field, "path"), f"a path human needs at least 2 waypoints, got {len(path)}",
                          "list two or more [x, y] waypoints, e.g. path: [[25, 2], [16, 2]]")
            for i, p in enumerate(path):
                self.inside(_join(_join(field, "path"), i), [p], radius, "the waypoint")
            loop = self.boolean(m.get("loop", False), _join(field, "loop"))
        if kind == "apf":
            raw = self.sequence(m.get("goals"), _join(field, "goals"), "[x, y] goals", "[[1, 1], [5, 5]]")
            goals = tuple(self.point(v, _join(_join(field, "goals"), i)) for i, v in enumerate(raw))
            if not goals:
                self.fail(_join(field, "goals"), "an apf human needs at least 1 goal",
                          "list its goals, e.g. goals: [[1, 1], [8, 8]]")
            for i, g in enumerate(goals):
                self.inside(_join(_join(field, "goals"), i), [g], radius, "the goal")
        if kind in ("path", "apf"):
            if "speed" not in m:
                self.fail(_join(field, "speed"),
                          f"missing required field for kind {kind} (walking speed in m/s)",
                          "add 'speed: 0.5'")
            speed = self.number(m["speed"], _join(field, "speed"), "m/s")
            if speed <= 0.0:
                self.fail(_join(field, "speed"), f"a moving human needs speed > 0, got {speed:g}",
                          "give a walking speed such as 0.5 (m/s), or make it 'kind: static'")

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
                         loop=loop, radius=radius)

    # ---------------------------------------------------------------- clearances
    def check_clearances(self, spec: MapSpec) -> None:
        """Bodies must not overlap at the start, and goals/waypoints must be reachable spots."""
        fixed = list(_fixed_shapes(spec))
        bodies = [(f"humans[{i}]", h) for i, h in enumerate(spec.humans)]
        if spec.person is not None:
            bodies.append(("person", spec.person))
        # humans vs fixed obstacles and vs each other; their waypoints and APF goals vs obstacles
        for k, (label, h) in enumerate(bodies):
            self.clear_point(label, (h.x, h.y), h.radius, fixed, "the human")
            for label2, h2 in bodies[k + 1:]:
                gap = math.hypot(h.x - h2.x, h.y - h2.y) - h.radius - h2.radius
                if gap < -1e-9:
                    self.fail(label2, f"overlaps {label} (the two discs intersect by {-gap:.2f} m)",
                              f"move it at least {-gap:.2f} m further from {label}")
            for key, pts in (("path", h.path), ("goals", h.goals)):
                for i, p in enumerate(pts):
                    what = "the human at this waypoint" if key == "path" else "the human at this goal"
                    self.clear_point(f"{label}.{key}[{i}]", p, h.radius, fixed, what)
        everything = fixed + [_Shape(label, "circle", ((h.x, h.y),), h.radius) for label, h in bodies]
        for i, s in enumerate(spec.robot_starts):
            self.clear_point(f"robot_starts[{i}]", (s.x, s.y), ROBOT_RADIUS, everything,
                             f"the robot (r = {ROBOT_RADIUS:.2f} m)")
        if spec.robot_start_region is not None:
            rg = spec.robot_start_region
            poly = ((rg.x[0], rg.y[0]), (rg.x[1], rg.y[0]), (rg.x[1], rg.y[1]), (rg.x[0], rg.y[1]))
            for shape in everything:
                gap = _dist_poly_shape(poly, shape)
                if gap < ROBOT_RADIUS - 1e-9:
                    self.fail("robot_start_region",
                              f"a robot (r = {ROBOT_RADIUS:.2f} m) started in this region can overlap {shape.label}, "
                              f"which comes within {gap:.2f} m of the region",
                              f"shrink the region or move it at least {ROBOT_RADIUS - gap:.2f} m further "
                              f"from {shape.label}")
        for i, g in enumerate(spec.goals):
            self.clear_point(f"goals[{i}]", g, ROBOT_RADIUS, everything, "a robot standing on the goal")

    def clear_point(
        self, field: str, p: tuple[float, float], radius: float, shapes: list[_Shape], what: str
    ) -> None:
        """A disc of ``radius`` at ``p`` must not overlap any of ``shapes`` (touching is fine)."""
        for shape in shapes:
            if shape.label == field:
                continue
            gap = _dist_poly_shape((p,), shape) - radius
            if gap < -1e-9:
                self.fail(field, f"{what} at ({p[0]:.4g}, {p[1]:.4g}) overlaps {shape.label} by {-gap:.2f} m",
                          f"move it at least {-gap:.2f} m away from {shape.label}")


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


# --------------------------------------------------------------------------------------------
# Geometry for the clearance checks (float64, exact for circles, convex polygons, segments)
# --------------------------------------------------------------------------------------------


def _fixed_shapes(spec: MapSpec) -> Iterator[_Shape]:
    for i, s in enumerate(spec.walls):
        yield _Shape(f"walls[{i}]", "poly", ((s.x0, s.y0), (s.x1, s.y1)))
    if spec.border_walls:
        for side, s in zip(("bottom", "right", "top", "left"), spec.border_segments()[len(spec.walls):]):
            name = f"the {side} border wall"
            yield _Shape(name, "poly", ((s.x0, s.y0), (s.x1, s.y1)))
    for i, c in enumerate(spec.cylinders):
        yield _Shape(f"cylinders[{i}]", "circle", ((c.x, c.y),), c.r)
    for i, b in enumerate(spec.boxes):
        yield _Shape(f"boxes[{i}]", "poly", b.corners())


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _dist_point_segment(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    ll = dx * dx + dy * dy
    t = 0.0 if ll == 0.0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / ll))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def _segments_cross(a, b, c, d) -> bool:
    d1, d2, d3, d4 = _cross(c, d, a), _cross(c, d, b), _cross(a, b, c), _cross(a, b, d)
    return ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and 0 not in (d1, d2, d3, d4)


def _dist_segment_segment(a, b, c, d) -> float:
    if _segments_cross(a, b, c, d):
        return 0.0
    return min(_dist_point_segment(a, c, d), _dist_point_segment(b, c, d),
               _dist_point_segment(c, a, b), _dist_point_segment(d, a, b))


def _inside_convex(p: tuple[float, float], poly: tuple[tuple[float, float], ...]) -> bool:
    """Strictly-or-on-boundary inside a convex polygon with non-zero area."""
    if len(poly) < 3:
        return False
    area = sum(_cross(poly[0], poly[i], poly[i + 1]) for i in range(1, len(poly) - 1))
    if abs(area) < 1e-12:
        return False
    sign = 1.0 if area > 0 else -1.0
    return all(sign * _cross(poly[i], poly[(i + 1) % len(poly)], p) >= 0.0 for i in range(len(poly)))


def _edges(poly: tuple[tuple[float, float], ...]) -> Iterator[tuple[tuple[float, float], tuple[float, float]]]:
    if len(poly) == 1:
        yield poly[0], poly[0]
    elif len(poly) == 2:
        yield poly[0], poly[1]
    else:
        for i in range(len(poly)):
            yield poly[i], poly[(i + 1) % len(poly)]


def _dist_poly_poly(p: tuple[tuple[float, float], ...], q: tuple[tuple[float, float], ...]) -> float:
    """Distance between two convex point sets (a point, a segment or a polygon); 0 if they meet."""
    if any(_inside_convex(v, q) for v in p) or any(_inside_convex(v, p) for v in q):
        return 0.0
    return min(_dist_segment_segment(a, b, c, d) for a, b in _edges(p) for c, d in _edges(q))


def _dist_poly_shape(p: tuple[tuple[float, float], ...], shape: _Shape) -> float:
    """Distance from the convex set ``p`` to the surface of ``shape`` (≤ 0: they meet)."""
    if shape.kind == "circle":
        return _dist_poly_poly(p, shape.pts) - shape.r
    return _dist_poly_poly(p, shape.pts)
