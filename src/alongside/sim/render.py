"""Rendering: fast RGB frames of a world, trajectory plots, map pictures and GIF export.

Two back ends, each for what it is good at:

* :func:`draw_scene` draws one ``(H, W, 3)`` uint8 frame with PIL. The static part of a map
  (floor, walls, cylinders, boxes, static human models) is drawn once per (map, scale) and
  cached, so a frame costs a copy plus the moving things: 1–2 ms for 400 × 400 px with a full
  662-beam scan on one core (target < 5 ms). This is what ``render_mode="rgb_array"`` returns.
* :func:`plot_trajectories` and :func:`draw_map` draw matplotlib figures (Agg, no pyplot
  state), for papers and docs. matplotlib and imageio are imported only when used.

Colours follow the thesis' figures: the robot red, the target person blue, goals green.
World frame: x right, y up (image rows are flipped).
"""

from __future__ import annotations

import functools
import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from PIL import Image, ImageDraw

from alongside.sim.maps import ROBOT_RADIUS, HumanSpec, MapSpec
from alongside.sim.world import RobotParams

if TYPE_CHECKING:  # matplotlib is imported lazily: frames must not pay for it
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "GOAL_RGB",
    "HUMAN_RGB",
    "PERSON_RGB",
    "ROBOT_RGB",
    "draw_map",
    "draw_scene",
    "plot_trajectories",
    "save_gif",
]

# Colours (RGB). Public so that tests and users can find things in a frame.
ROBOT_RGB = (214, 39, 40)  # red, as the thesis draws the robot
PERSON_RGB = (31, 119, 180)  # blue, the target person
HUMAN_RGB = (255, 152, 48)  # orange, other humans (static models, walkers, pedestrians)
GOAL_RGB = (44, 160, 44)  # green
FLOOR_RGB = (250, 250, 250)
OUTSIDE_RGB = (200, 200, 200)  # beyond the world rectangle
WALL_RGB = (40, 40, 40)
OBSTACLE_RGB = (120, 120, 120)
OUTLINE_RGB = (60, 60, 60)
SCAN_RGB = (255, 205, 205)  # laser rays
HIT_RGB = (190, 20, 20)  # laser returns (beams shorter than the maximum range)
TRAIL_RGB = (150, 40, 40)
TICK_RGB = (255, 255, 255)  # heading tick on the robot and the humans

LASER_FOV = math.radians(220.0)  # rad, beams spread evenly over −110°…+110° (SPEC §1)
LASER_RANGE_MAX = 25.0  # m; beams at or beyond it are drawn without a return
_BG_MAX_PIXELS = 16_000_000  # larger padded maps are drawn per frame instead of cached


# --------------------------------------------------------------------------------------------
# Fast frames (PIL)
# --------------------------------------------------------------------------------------------


class _View(NamedTuple):
    """World → pixel transform: pixel (u, v) of world (x, y) is ((x − x0)·s, (y1 − y)·s)."""

    x0: float  # m, world x at the left image edge
    y1: float  # m, world y at the top image edge
    s: float  # px / m

    def px(self, x: float, y: float) -> tuple[float, float]:
        return (x - self.x0) * self.s, (self.y1 - y) * self.s


def _disc(draw: ImageDraw.ImageDraw, view: _View, x: float, y: float, r: float, fill, outline=None) -> None:
    u, v = view.px(x, y)
    rp = max(1.5, r * view.s)
    draw.ellipse((u - rp, v - rp, u + rp, v + rp), fill=fill, outline=outline)


def _body(draw, view: _View, x: float, y: float, heading: float, r: float, fill) -> None:
    """A disc with a heading tick from its centre to its rim."""
    _disc(draw, view, x, y, r, fill, OUTLINE_RGB)
    u, v = view.px(x, y)
    rp = max(1.5, r * view.s)
    draw.line((u, v, u + rp * math.cos(heading), v - rp * math.sin(heading)), fill=TICK_RGB,
              width=max(1, round(rp / 4)))


def _draw_static(draw: ImageDraw.ImageDraw, spec: MapSpec, view: _View) -> None:
    """Floor, walls, cylinders, boxes and the static human models of ``spec``."""
    u0, v0 = view.px(0.0, spec.height)
    u1, v1 = view.px(spec.width, 0.0)
    draw.rectangle((u0, v0, u1, v1), fill=FLOOR_RGB)
    for b in spec.boxes:
        draw.polygon([view.px(x, y) for x, y in b.corners()], fill=OBSTACLE_RGB, outline=OUTLINE_RGB)
    for c in spec.cylinders:
        _disc(draw, view, c.x, c.y, c.r, OBSTACLE_RGB, OUTLINE_RGB)
    width = max(3, round(0.08 * view.s))  # border walls lie on the picture edge: half shows
    for s in spec.border_segments():
        draw.line((*view.px(s.x0, s.y0), *view.px(s.x1, s.y1)), fill=WALL_RGB, width=width)
    for h in spec.humans:
        if h.kind == "static":  # moving ones are drawn from the caller's current poses
            _body(draw, view, h.x, h.y, h.heading, h.radius, HUMAN_RGB)


@functools.lru_cache(maxsize=16)
def _background(spec: MapSpec, s: float, pad: float) -> Image.Image:
    """The static layer of ``spec`` at ``s`` px/m with ``pad`` m of outside around the world."""
    w = max(1, math.ceil((spec.width + 2 * pad) * s))
    h = max(1, math.ceil((spec.height + 2 * pad) * s))
    img = Image.new("RGB", (w, h), OUTSIDE_RGB)
    _draw_static(ImageDraw.Draw(img), spec, _View(-pad, spec.height + pad, s))
    return img


def _as_bodies(items: Any, what: str) -> list[tuple[float, float, float, float]]:
    out = []
    for k, it in enumerate(items):
        t = tuple(float(v) for v in it)
        if len(t) == 3:
            t = (*t, 0.25)
        if len(t) != 4:
            raise ValueError(f"draw_scene: {what}[{k}] must be (x, y, heading) or (x, y, heading, radius) "
                             f"in m, m, rad, m; got {len(t)} values. Fix: pass 3 or 4 numbers")
        out.append(t)
    return out


def draw_scene(
    spec: MapSpec,
    robot: tuple[float, float, float],
    *,
    humans: Sequence[Sequence[float]] = (),
    person: Sequence[float] | None = None,
    scan: np.ndarray | None = None,
    goal: tuple[float, float] | None = None,
    trail: np.ndarray | None = None,
    size_px: int = 400,
    view: float | None = None,
    footprint: RobotParams | None = None,
) -> np.ndarray:
    """Draw one frame of the world; returns an ``(H, W, 3)`` uint8 RGB array.

    Args:
        spec: the map; its static part (walls, cylinders, boxes, static human models) is cached.
        robot: (x, y, yaw) in m, m, rad of its turning point; drawn with a heading tick.
        humans: current (x, y, heading[, radius]) of moving humans (radius defaults to 0.25 m).
            Static human models come from ``spec``; passing them here as well is harmless.
        person: (x, y, heading[, radius]) of the target person, or None.
        scan: (n,) laser ranges in m (n = 662 for the SICK TIM571); beam j points at
            −110° + j·220°/(n − 1) from the robot's heading. Non-finite or ≥ 25 m: no return.
        goal: (x, y) in m, drawn as a green marker.
        trail: (T, 2) past robot positions in m, drawn as a line.
        size_px: pixels along the longer side of the picture.
        view: None draws the whole world (H × W follows its aspect ratio, longer side
            ``size_px``); a side length in m draws a ``size_px`` square window of that size
            centred on the robot (for long maps such as the corridor).
        footprint: the robot's ``RobotParams``: a rectangle footprint is drawn as its
            rectangle about the turning point (a disc: of its radius); None draws the 0.30 m disc.
    """
    if size_px < 16:
        raise ValueError(f"draw_scene: size_px must be >= 16, got {size_px}. Fix: pass e.g. size_px=400")
    rx, ry, ryaw = (float(v) for v in robot)
    if view is None:
        s = size_px / max(spec.width, spec.height)
        pad = 0.0
        w_px = max(1, round(spec.width * s))
        h_px = max(1, round(spec.height * s))
        ox = oy = 0
    else:
        if not view > 0:
            raise ValueError(f"draw_scene: view must be a positive size in m, got {view}. Fix: pass e.g. view=8.0")
        s = size_px / float(view)
        pad = 0.5 * float(view)
        w_px = h_px = size_px
        # window's top-left pixel in the padded background, snapped to whole pixels
        ox = round((rx - 0.5 * view + pad) * s)
        oy = round((spec.height + pad - (ry + 0.5 * view)) * s)
    cached = (spec.width + 2 * pad) * (spec.height + 2 * pad) * s * s <= _BG_MAX_PIXELS
    if cached:
        bg = _background(spec, s, pad)
        img = bg.crop((ox, oy, ox + w_px, oy + h_px)) if view is not None else bg.copy()
        if img.size != (w_px, h_px):  # ceil in the cache vs round here: trim or pad by ≤ 1 px
            canvas = Image.new("RGB", (w_px, h_px), OUTSIDE_RGB)
            canvas.paste(img, (0, 0))
            img = canvas
    else:
        img = Image.new("RGB", (w_px, h_px), OUTSIDE_RGB)
    vw = _View(-pad + ox / s, spec.height + pad - oy / s, s)
    draw = ImageDraw.Draw(img)
    if not cached:
        _draw_static(draw, spec, vw)

    if scan is not None:
        ranges = np.asarray(scan, dtype=np.float64).ravel()
        if ranges.size < 2:
            raise ValueError(f"draw_scene: scan must hold >= 2 ranges, got {ranges.size}. Fix: pass the (662,) scan")
        hit = np.isfinite(ranges) & (ranges < LASER_RANGE_MAX)
        ranges = np.where(hit, np.clip(ranges, 0.0, LASER_RANGE_MAX), LASER_RANGE_MAX)
        ang = ryaw - 0.5 * LASER_FOV + np.arange(ranges.size) * (LASER_FOV / (ranges.size - 1))
        # rays longer than the farthest picture corner look the same cut there, and draw faster
        corners_m = np.array([[vw.x0, vw.y1], [vw.x0 + w_px / s, vw.y1 - h_px / s]])
        reach = math.hypot(max(abs(corners_m[:, 0] - rx)), max(abs(corners_m[:, 1] - ry)))
        ranges = np.minimum(ranges, reach)
        eu = (rx + ranges * np.cos(ang) - vw.x0) * s
        ev = (vw.y1 - (ry + ranges * np.sin(ang))) * s
        cu, cv = vw.px(rx, ry)
        # one zig-zag polyline centre → end0 → centre → end1 … draws every ray in one C call
        zz = np.empty((2 * ranges.size, 2))
        zz[0::2] = (cu, cv)
        zz[1::2, 0], zz[1::2, 1] = eu, ev
        draw.line(zz.ravel().tolist(), fill=SCAN_RGB, width=1)
        if hit.any():
            draw.point(np.column_stack((eu[hit], ev[hit])).ravel().tolist(), fill=HIT_RGB)
    if trail is not None:
        tr = np.asarray(trail, dtype=np.float64)
        if tr.ndim != 2 or tr.shape[1] < 2:
            raise ValueError(f"draw_scene: trail must be (T, 2) positions in m, got shape {tr.shape}")
        if len(tr) >= 2:
            uv = np.column_stack(((tr[:, 0] - vw.x0) * s, (vw.y1 - tr[:, 1]) * s))
            draw.line(uv.ravel().tolist(), fill=TRAIL_RGB, width=max(1, round(0.04 * s)))
    if goal is not None:
        gx, gy = float(goal[0]), float(goal[1])
        _disc(draw, vw, gx, gy, 0.15, GOAL_RGB, OUTLINE_RGB)
        u, v = vw.px(gx, gy)
        a = max(3.0, 0.25 * s)
        draw.line((u - a, v, u + a, v), fill=GOAL_RGB, width=2)
        draw.line((u, v - a, u, v + a), fill=GOAL_RGB, width=2)
    for hx, hy, hh, hr in _as_bodies(humans, "humans"):
        _body(draw, vw, hx, hy, hh, hr, HUMAN_RGB)
    if person is not None:
        (px_, py_, ph, pr), = _as_bodies([person], "person")
        _body(draw, vw, px_, py_, ph, pr, PERSON_RGB)
    if footprint is not None and footprint.length > 0.0:
        c, sn = math.cos(ryaw), math.sin(ryaw)
        rear, half = footprint.front - footprint.length, 0.5 * footprint.width
        corners = [(rx + c * u - sn * v, ry + sn * u + c * v)
                   for u, v in ((footprint.front, half), (rear, half), (rear, -half), (footprint.front, -half))]
        draw.polygon([vw.px(px_, py_) for px_, py_ in corners], fill=ROBOT_RGB, outline=OUTLINE_RGB)
        u, v = vw.px(rx, ry)
        tip = footprint.front * s
        draw.line((u, v, u + tip * c, v - tip * sn), fill=TICK_RGB, width=max(1, round(0.25 * half * s)))
    else:
        _body(draw, vw, rx, ry, ryaw, ROBOT_RADIUS if footprint is None else footprint.radius, ROBOT_RGB)
    return np.array(img, dtype=np.uint8)


# --------------------------------------------------------------------------------------------
# Figures (matplotlib, Agg)
# --------------------------------------------------------------------------------------------


def _rgb(c: tuple[int, int, int]) -> tuple[float, float, float]:
    return (c[0] / 255, c[1] / 255, c[2] / 255)


def _new_figure(spec: MapSpec) -> tuple[Figure, Axes]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    aspect = spec.height / spec.width
    w_in = 7.0 if aspect >= 0.5 else 13.0
    h_in = min(8.0, max(2.6, w_in * aspect + 1.0))
    fig = Figure(figsize=(w_in, h_in), dpi=110)
    FigureCanvasAgg(fig)  # Agg, without touching pyplot's global state
    ax = fig.add_subplot(1, 1, 1)
    ax.set_aspect("equal")
    ax.set_xlim(-0.3, spec.width + 0.3)
    ax.set_ylim(-0.3, spec.height + 0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, color="0.9", linewidth=0.6, zorder=0)
    return fig, ax


def _arrow(ax: Axes, x: float, y: float, heading: float, length: float, color, zorder: int = 6) -> None:
    ax.annotate("", xy=(x + length * math.cos(heading), y + length * math.sin(heading)), xytext=(x, y),
                arrowprops=dict(arrowstyle="-|>", color=color, lw=1.2, mutation_scale=9), zorder=zorder)


def _plot_human(ax: Axes, h: HumanSpec | Sequence[float], color, label: str | None, zorder: int = 5) -> None:
    from matplotlib.patches import Circle

    if isinstance(h, HumanSpec):
        x, y, heading, r = h.x, h.y, h.heading, h.radius
    else:
        x, y, heading, *rest = (float(v) for v in h)
        r = rest[0] if rest else 0.25
    ax.add_patch(Circle((x, y), r, facecolor=color, edgecolor="0.2", lw=0.8, zorder=zorder, label=label))
    _arrow(ax, x, y, heading, 2.4 * r, "0.15", zorder + 1)


# Figures tell the kinds of humans apart (frames draw them all in HUMAN_RGB).
_HUMAN_KIND_COLOURS = {"static": _rgb(HUMAN_RGB), "path": _rgb((227, 119, 194)), "apf": _rgb((148, 103, 189)),
                       "sfm": _rgb((44, 160, 44)), "orca": _rgb((23, 190, 207))}
_HUMAN_KIND_LABELS = {"static": "human (static)", "path": "human (path)", "apf": "human (APF)",
                      "sfm": "human (social force)", "orca": "human (ORCA)"}


def _plot_map(ax: Axes, spec: MapSpec, *, starts: bool, person: bool, goals: bool) -> None:
    """Walls, obstacles, humans (with heading, path or goals) and, as asked, starts/person/goals."""
    from matplotlib.patches import Circle, Polygon, Rectangle, Wedge

    ax.add_patch(Rectangle((0, 0), spec.width, spec.height, facecolor=_rgb(FLOOR_RGB), edgecolor="none", zorder=0))
    for k, s in enumerate(spec.border_segments()):
        ax.plot([s.x0, s.x1], [s.y0, s.y1], color=_rgb(WALL_RGB), lw=2.5, solid_capstyle="round",
                zorder=3, label="wall" if k == 0 else None)
    for k, c in enumerate(spec.cylinders):
        ax.add_patch(Circle((c.x, c.y), c.r, facecolor=_rgb(OBSTACLE_RGB), edgecolor="0.25", lw=0.8, zorder=3,
                            label="cylinder" if k == 0 else None))
    for k, b in enumerate(spec.boxes):
        ax.add_patch(Polygon(b.corners(), closed=True, facecolor="0.62", edgecolor="0.25", lw=0.8, zorder=3,
                             label="box" if k == 0 else None))
    labelled: set[str] = set()
    for h in spec.humans:
        lab = _HUMAN_KIND_LABELS[h.kind] + ("" if h.yields or h.kind in ("static", "path") else ", ignores the robot")
        human_c = _HUMAN_KIND_COLOURS[h.kind]
        _plot_human(ax, h, human_c, None if lab in labelled else lab)
        labelled.add(lab)
        if h.kind == "path":
            pts = [(h.x, h.y), *h.path] + ([h.path[0]] if h.loop else [])
            ax.plot(*zip(*pts), ls="--", lw=1.0, color=human_c, zorder=2)
            ax.plot(*zip(*h.path), ls="none", marker=".", color=human_c, zorder=2)
        elif h.goals:  # apf, sfm, orca
            ax.plot(*zip((h.x, h.y), *h.goals, *(h.goals[:1] if h.loop else ())), ls=":", lw=1.0, color=human_c,
                    zorder=2)
            ax.plot(*zip(*h.goals), ls="none", marker="x", ms=6, color=human_c, zorder=2)
    if person and spec.person is not None:
        p = spec.person
        person_c = _rgb(PERSON_RGB)
        if p.kind == "path":
            pts = [(p.x, p.y), *p.path] + ([p.path[0]] if p.loop else [])
            ax.plot(*zip(*pts), ls="--", lw=1.2, color=person_c, zorder=2,
                    label=f"person path ({p.speed:g} m/s)")
            ax.plot(*p.path[-1], marker="o", mfc="none", mec=person_c, ms=9, zorder=2)
        elif p.goals:  # an sfm or orca person walks to goals
            ax.plot(*zip((p.x, p.y), *p.goals), ls="--", lw=1.2, color=person_c, zorder=2,
                    label=f"person goals ({p.speed:g} m/s)")
            ax.plot(*p.goals[-1], marker="o", mfc="none", mec=person_c, ms=9, zorder=2)
        _plot_human(ax, p, person_c, "target person", zorder=7)
    if starts:
        robot_c = _rgb(ROBOT_RGB)
        for k, st in enumerate(spec.robot_starts):
            ax.add_patch(Circle((st.x, st.y), ROBOT_RADIUS, facecolor=robot_c, edgecolor="0.2", lw=0.8, zorder=6,
                                label="robot start" if k == 0 else None))
            _arrow(ax, st.x, st.y, st.yaw, 2.2 * ROBOT_RADIUS, "0.15", 7)
        rg = spec.robot_start_region
        if rg is not None:
            ax.add_patch(Rectangle((rg.x[0], rg.y[0]), rg.x[1] - rg.x[0], rg.y[1] - rg.y[0], facecolor=(*robot_c, 0.15),
                                   edgecolor=robot_c, hatch="//", lw=1.0, zorder=2, label="robot start region"))
            cx, cy = 0.5 * (rg.x[0] + rg.x[1]), 0.5 * (rg.y[0] + rg.y[1])
            rad = 0.25 * max(0.8, min(rg.x[1] - rg.x[0], rg.y[1] - rg.y[0]) + 1.0)
            ax.add_patch(Wedge((cx, cy), rad, math.degrees(rg.yaw[0]), math.degrees(rg.yaw[1]),
                               facecolor=(*robot_c, 0.45), edgecolor=robot_c, zorder=4,
                               label="start headings"))
    if goals and spec.goals:
        gx, gy = zip(*spec.goals)
        ax.plot(gx, gy, ls="none", marker="*", ms=15, mfc=_rgb(GOAL_RGB), mec="0.2", zorder=6, label="goal")
        for x, y in spec.goals:
            ax.annotate(f"({x:g}, {y:g})", (x, y), textcoords="offset points", xytext=(0, 9), ha="center",
                        fontsize=7, zorder=8)


def _atomic_write(path: str | os.PathLike[str], suffix: str, write) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then move it into place, so a
    reader never sees a half-written file. The file gets the usual permissions (0666 & ~umask)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as exc:  # named by the file it was for, not by the temporary one
        Path(tmp).unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _save_atomic(fig: Figure, path: str | os.PathLike[str]) -> None:
    fmt = Path(path).suffix[1:] or "png"
    _atomic_write(path, f".{fmt}", lambda tmp: fig.savefig(tmp, bbox_inches="tight", format=fmt))


def _legend(ax: Axes, spec: MapSpec) -> None:
    if spec.height / spec.width >= 0.5:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    else:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.75), fontsize=8, frameon=False, ncol=6)


def _set_extent(ax: Axes, spec: MapSpec, extent, trajectories, goals, person) -> None:
    if isinstance(extent, str):
        if extent == "world":
            return  # _new_figure already shows the whole world
        if extent != "auto":
            raise ValueError(f"plot_trajectories: extent must be 'auto', 'world' or (x_min, x_max, y_min, "
                             f"y_max), got {extent!r}. Fix: pass one of those")
        pts = [np.asarray(t, dtype=np.float64)[:, :2] for t in trajectories if len(t)]
        if goals is not None and len(goals):
            pts.append(np.asarray(goals, dtype=np.float64).reshape(-1, 2))
        p = person if person is not None else spec.person
        if p is not None:
            pts.append(np.array([[p.x, p.y]] if isinstance(p, HumanSpec) else [list(p)[:2]], dtype=np.float64))
        if not pts:
            return
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0) - 1.5, allp.max(axis=0) + 1.5
        grow = np.maximum(0.0, 6.0 - (hi - lo)) / 2  # at least 6 m across
        lo, hi = lo - grow, hi + grow
        world_lo, world_hi = np.array([-0.3, -0.3]), np.array([spec.width + 0.3, spec.height + 0.3])
        lo, hi = np.maximum(lo, world_lo), np.minimum(hi, world_hi)
        extent = (lo[0], hi[0], lo[1], hi[1])
    x0, x1, y0, y1 = (float(v) for v in extent)
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"plot_trajectories: extent {extent} is empty. Fix: pass x_min < x_max, y_min < y_max")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def plot_trajectories(
    spec: MapSpec,
    trajectories: Sequence[np.ndarray],
    *,
    labels: Sequence[str] | None = None,
    goals: Sequence[tuple[float, float]] | None = None,
    person: HumanSpec | Sequence[float] | None = None,
    title: str | None = None,
    path: str | os.PathLike[str] | None = None,
    extent: tuple[float, float, float, float] | str = "auto",
) -> Figure:
    """Plot robot trajectories over the map, in the style of thesis Fig. 3.9, 4.5 and 5.6.

    Args:
        trajectories: each a (T, >= 2) array whose first two columns are x, y in m; its start is
            a red circle (the thesis' "initial position") and its end a small dot.
        labels: one legend label per trajectory, or None.
        goals: (x, y) points drawn as green circles (e.g. the attending spots); None draws the
            map's goal candidates as green stars.
        person: the target person as a HumanSpec or (x, y, heading[, radius]); None draws the
            map's person, if it has one.
        title: figure title; defaults to the map's name.
        path: when given, the figure is also saved there (atomically; format from the suffix).
        extent: the area shown, (x_min, x_max, y_min, y_max) in m; "world" for the whole map;
            "auto" (default) for the trajectories, goals and person with a 1.5 m margin (at
            least 6 m across), within the world: the attending runs fill only the middle of
            their 20 m world.

    Returns the matplotlib Figure (not registered with pyplot: no need to close it).
    """
    if labels is not None and len(labels) != len(trajectories):
        raise ValueError(f"plot_trajectories: {len(labels)} labels for {len(trajectories)} trajectories. "
                         "Fix: pass one label per trajectory, or labels=None")
    fig, ax = _new_figure(spec)
    _plot_map(ax, spec, starts=False, person=person is None, goals=goals is None)
    if person is not None:
        _plot_human(ax, person, _rgb(PERSON_RGB), "target person", zorder=7)
    if goals is not None and len(goals):
        from matplotlib.patches import Circle

        for k, (x, y) in enumerate(goals):
            ax.add_patch(Circle((x, y), 0.15, facecolor=_rgb(GOAL_RGB), edgecolor="0.2", zorder=6,
                                label="goal" if k == 0 else None))
    colors = [f"C{k % 10}" for k in range(len(trajectories))]
    for k, tr in enumerate(trajectories):
        xy = np.asarray(tr, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] < 2:
            raise ValueError(f"plot_trajectories: trajectories[{k}] must be (T, >= 2) with x, y columns, "
                             f"got shape {xy.shape}")
        if len(xy) == 0:
            continue
        ax.plot(xy[:, 0], xy[:, 1], color=colors[k], lw=1.4, zorder=4, label=labels[k] if labels else None)
        ax.plot(xy[0, 0], xy[0, 1], ls="none", marker="o", ms=7, mfc=_rgb(ROBOT_RGB), mec="0.2", zorder=6,
                label="robot start" if k == 0 else None)
        ax.plot(xy[-1, 0], xy[-1, 1], marker="o", ms=3, color=colors[k], zorder=6)
    ax.set_title(title if title is not None else spec.name)
    _set_extent(ax, spec, extent, trajectories, goals, person)
    _legend(ax, spec)
    if path is not None:
        _save_atomic(fig, path)
    return fig


def draw_map(spec: MapSpec, path: str | os.PathLike[str]) -> None:
    """Save a PNG of the map: walls, cylinders, boxes, humans (heading, paths, APF goals), the
    robot's starts or start region (with the heading range), the goals, the person and his path."""
    fig, ax = _new_figure(spec)
    _plot_map(ax, spec, starts=True, person=True, goals=True)
    ax.set_title(f"{spec.name}: {spec.width:g} m × {spec.height:g} m")
    _legend(ax, spec)
    _save_atomic(fig, path)


# --------------------------------------------------------------------------------------------
# Animation export
# --------------------------------------------------------------------------------------------


def save_gif(frames: Sequence[np.ndarray], path: str | os.PathLike[str], fps: int = 20) -> None:
    """Write ``frames`` (each (H, W, 3) uint8, all the same shape) as a looping GIF at ``fps``.

    Written to a temporary file beside ``path`` and moved into place, so a reader never sees a
    half-written GIF. GIF stores frame times in 1/100 s, so fps above 50 are not kept exactly.
    """
    import imageio.v3 as iio

    if fps <= 0:
        raise ValueError(f"save_gif: fps must be > 0, got {fps}. Fix: pass e.g. fps=20")
    if len(frames) == 0:
        raise ValueError("save_gif: no frames. Fix: pass at least one (H, W, 3) uint8 frame")
    first = np.asarray(frames[0])
    for k, f in enumerate(frames):
        f = np.asarray(f)
        if f.shape != first.shape or f.dtype != np.uint8 or f.ndim != 3 or f.shape[2] != 3:
            raise ValueError(f"save_gif: frames[{k}] is {f.dtype} {f.shape}; all frames must be uint8 "
                             f"(H, W, 3) of one shape, like frames[0] {first.dtype} {first.shape}. "
                             "Fix: draw every frame with the same draw_scene size")
    stack = np.stack([np.asarray(f) for f in frames])
    # encoded in memory first: the encoder never holds a file that a full disk could fail under it
    # (its own clean-up then raised again from a finaliser, a second traceback after the error)
    data = iio.imwrite("<bytes>", stack, extension=".gif", plugin="pillow", duration=1000.0 / fps, loop=0)
    _atomic_write(path, ".gif", lambda tmp: _write_bytes(tmp, data))


def _write_bytes(path: str, data: bytes) -> None:
    """``data`` into ``path`` and onto the disk, unbuffered: a full disk fails one write call,
    with nothing left in a buffer for a later close to fail on again."""
    fd = os.open(path, os.O_WRONLY | os.O_TRUNC)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)
