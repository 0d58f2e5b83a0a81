"""Grids over a map: clearances of many points at once, reachability, shortest-path distance
fields and the waypoints read off them (compiled: numba). Procedural rooms check their paths
with these; navigation reads its progress and waypoints from the distance fields."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from alongside.sim.maps import MapSpec

__all__ = ["clearance", "reachable", "distance_field", "DistanceField", "path_waypoints", "spec_arrays", "Grid"]


# ---- geometry: clearances of many points at once -----------------------------------------------
def clearance(points: np.ndarray, circles: np.ndarray, boxes: np.ndarray, segments: np.ndarray,
              discs: np.ndarray | None = None) -> np.ndarray:
    """Distance (m) from each point (P, 2) to the nearest surface: circles (C, 3) x, y, r; boxes
    (K, 5) x, y, w, h, yaw (full extents); segments (S, 4); discs (H, 3) x, y, r. Negative inside
    a body. (P,)."""
    p = np.asarray(points, np.float64).reshape(-1, 2)
    d = np.full(len(p), np.inf)
    for disc_set in (circles, discs):
        if disc_set is not None and len(disc_set):
            c = np.asarray(disc_set, np.float64)
            d = np.minimum(d, (np.hypot(p[:, None, 0] - c[None, :, 0], p[:, None, 1] - c[None, :, 1]) - c[None, :, 2]).min(1))
    if len(boxes):
        b = np.asarray(boxes, np.float64)
        dx, dy = p[:, None, 0] - b[None, :, 0], p[:, None, 1] - b[None, :, 1]
        c, s = np.cos(b[:, 4]), np.sin(b[:, 4])
        u, v = c * dx + s * dy, c * dy - s * dx
        qx, qy = np.abs(u) - b[:, 2] / 2, np.abs(v) - b[:, 3] / 2
        out = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)
        d = np.minimum(d, out.min(1))
    if len(segments):
        sg = np.asarray(segments, np.float64)
        e = sg[:, 2:] - sg[:, :2]
        rel = p[:, None, :] - sg[None, :, :2]
        t = np.clip((rel * e[None]).sum(-1) / np.maximum((e**2).sum(-1), 1e-12), 0.0, 1.0)
        near = sg[None, :, :2] + t[..., None] * e[None]
        d = np.minimum(d, np.hypot(*(p[:, None, :] - near).transpose(2, 0, 1)).min(1))
    return d


@numba.njit(cache=True)
def _free_cells(nx, ny, cx, cy, discs, boxes, segs, reach):
    """(ny, nx) bool: grid cells whose centre is at least ``reach`` from every surface (the
    compiled form of ``clearance(cells) >= reach``, stopping at the first surface too near)."""
    free = np.ones((ny, nx), np.bool_)
    cb, sb = np.cos(boxes[:, 4]), np.sin(boxes[:, 4])
    for i in range(ny):
        y = (i + 0.5) * cy
        for j in range(nx):
            x = (j + 0.5) * cx
            ok = True
            for k in range(discs.shape[0]):
                if math.hypot(x - discs[k, 0], y - discs[k, 1]) - discs[k, 2] < reach:
                    ok = False
                    break
            if ok:
                for k in range(boxes.shape[0]):
                    dx, dy = x - boxes[k, 0], y - boxes[k, 1]
                    qx = abs(cb[k] * dx + sb[k] * dy) - boxes[k, 2] / 2
                    qy = abs(cb[k] * dy - sb[k] * dx) - boxes[k, 3] / 2
                    d = math.hypot(max(qx, 0.0), max(qy, 0.0)) + min(max(qx, qy), 0.0)
                    if d < reach:
                        ok = False
                        break
            if ok:
                for k in range(segs.shape[0]):
                    ex, ey = segs[k, 2] - segs[k, 0], segs[k, 3] - segs[k, 1]
                    t = ((x - segs[k, 0]) * ex + (y - segs[k, 1]) * ey) / max(ex * ex + ey * ey, 1e-12)
                    t = min(max(t, 0.0), 1.0)
                    if math.hypot(segs[k, 0] + t * ex - x, segs[k, 1] + t * ey - y) < reach:
                        ok = False
                        break
            free[i, j] = ok
    return free


@numba.njit(cache=True)
def _flood(free: np.ndarray, start: int) -> np.ndarray:
    """Cells (flat indices of an (ny, nx) grid) reachable from ``start`` through free cells (4-connected)."""
    ny, nx = free.shape
    seen = np.zeros(ny * nx, np.bool_)
    if start < 0 or not free.ravel()[start]:
        return seen
    queue = np.empty(ny * nx, np.int64)
    head, tail = 0, 1
    queue[0] = start
    seen[start] = True
    flat = free.ravel()
    while head < tail:
        k = queue[head]
        head += 1
        i, j = k // nx, k % nx
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            a, b = i + di, j + dj
            if 0 <= a < ny and 0 <= b < nx:
                m = a * nx + b
                if flat[m] and not seen[m]:
                    seen[m] = True
                    queue[tail] = m
                    tail += 1
    return seen


class Grid:
    """The reachability grid of a room: cells that keep ``path_clearance`` from every surface,
    and flood fills over them (4-connected)."""

    def __init__(self, arrays: tuple, width: float, height: float, path_clearance: float, cell: float) -> None:
        self.nx, self.ny = max(1, int(width / cell)), max(1, int(height / cell))
        self.cx, self.cy = width / self.nx, height / self.ny
        circles, boxes, segments, discs = (np.ascontiguousarray(np.asarray(a, np.float64).reshape(-1, k))
                                           for a, k in zip(arrays, (3, 5, 4, 3)))
        self.free = _free_cells(self.nx, self.ny, self.cx, self.cy, np.concatenate([circles, discs]), boxes,
                                segments, float(path_clearance))

    def cell(self, p: np.ndarray) -> int:
        """The free cell nearest the point, at most two cells away (−1: none). Starts and goals
        are checked clear by the robot's radius, which may be less than path_clearance."""
        j = min(max(int(p[0] / self.cx), 0), self.nx - 1)
        i = min(max(int(p[1] / self.cy), 0), self.ny - 1)
        for di in (0, -1, 1, -2, 2):
            for dj in (0, -1, 1, -2, 2):
                a, b = i + di, j + dj
                if 0 <= a < self.ny and 0 <= b < self.nx and self.free[a, b]:
                    return a * self.nx + b
        return -1

    def nearest_free(self, p: np.ndarray) -> int:
        """The free cell whose centre is nearest the point, however far (−1: no free cell)."""
        i, j = np.nonzero(self.free)
        if len(i) == 0:
            return -1
        k = int(np.argmin(((j + 0.5) * self.cx - p[0]) ** 2 + ((i + 0.5) * self.cy - p[1]) ** 2))
        return int(i[k] * self.nx + j[k])

    def reached_from(self, source: np.ndarray) -> np.ndarray:
        """(ny·nx,) bool: the cells reachable from the point ``source``."""
        return _flood(self.free, self.cell(np.asarray(source, np.float64)))

    def hits(self, seen: np.ndarray, points: np.ndarray) -> np.ndarray:
        cells = [self.cell(q) for q in np.asarray(points, np.float64).reshape(-1, 2)]
        return np.array([c >= 0 and bool(seen[c]) for c in cells], bool)


@numba.njit(cache=True)
def _dijkstra(free: np.ndarray, start: int, cx: float, cy: float, weight: np.ndarray) -> np.ndarray:
    """Path cost from the cell ``start`` to every cell over free cells, 8-connected: a step costs
    its length (m) times the mean ``weight`` of its two cells (all ones: the path length); inf
    where unreachable. A binary heap of (dist, cell)."""
    ny, nx = free.shape
    n = ny * nx
    dist = np.full(n, np.inf)
    if start < 0:
        return dist
    flat = free.ravel()
    wflat = weight.ravel()
    heap_d = np.empty(8 * n + 8)
    heap_c = np.empty(8 * n + 8, np.int64)
    size = 0
    dist[start] = 0.0
    heap_d[0], heap_c[0], size = 0.0, start, 1
    diag = math.hypot(cx, cy)
    steps = ((1, 0, cy), (-1, 0, cy), (0, 1, cx), (0, -1, cx), (1, 1, diag), (1, -1, diag), (-1, 1, diag), (-1, -1, diag))
    while size > 0:
        d, k = heap_d[0], heap_c[0]
        size -= 1  # pop: move the last to the root and sift down
        heap_d[0], heap_c[0] = heap_d[size], heap_c[size]
        i = 0
        while True:
            l, r, m = 2 * i + 1, 2 * i + 2, i
            if l < size and heap_d[l] < heap_d[m]:
                m = l
            if r < size and heap_d[r] < heap_d[m]:
                m = r
            if m == i:
                break
            heap_d[i], heap_d[m] = heap_d[m], heap_d[i]
            heap_c[i], heap_c[m] = heap_c[m], heap_c[i]
            i = m
        if d > dist[k]:
            continue
        a0, b0 = k // nx, k % nx
        for da, db, w in steps:
            a, b = a0 + da, b0 + db
            if 0 <= a < ny and 0 <= b < nx:
                q = a * nx + b
                dq = d + w * 0.5 * (wflat[k] + wflat[q])
                if flat[q] and dq < dist[q]:
                    dist[q] = dq
                    j = size  # push and sift up
                    size += 1
                    heap_d[j], heap_c[j] = dq, q
                    while j > 0:
                        parent = (j - 1) // 2
                        if heap_d[parent] <= heap_d[j]:
                            break
                        heap_d[parent], heap_d[j] = heap_d[j], heap_d[parent]
                        heap_c[parent], heap_c[j] = heap_c[j], heap_c[parent]
                        j = parent
    return dist


@dataclass(frozen=True)
class DistanceField:
    """Shortest-path distance (m) to a goal over a room's grid, for the geodesic navigation
    reward: ``at(points)`` looks up the cells of points (the robot may stand in any cell its laser
    does not read a collision from)."""

    values: np.ndarray  # (ny, nx) m, inf where the goal cannot be reached from
    cx: float  # m, cell width
    cy: float  # m, cell height

    def at(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, np.float64).reshape(-1, 2)
        ny, nx = self.values.shape
        j = np.clip((p[:, 0] / self.cx).astype(np.int64), 0, nx - 1)
        i = np.clip((p[:, 1] / self.cy).astype(np.int64), 0, ny - 1)
        return self.values[i, j]


def distance_field(spec: MapSpec, goal: tuple[float, float], clearance_m: float = 0.4, cell: float = 0.1,
                   margin: float = 0.0, margin_cost: float = 3.0, snap_goal: bool = False) -> DistanceField:
    """The geodesic distance to ``goal`` over the cells of ``spec`` whose centre keeps
    ``clearance_m`` (ε_obs) from every surface: only gaps the robot can pass without its laser
    reading a collision connect. The band of cells just inside the clearance (where a robot still
    alive may sit, a cell being 0.1 m) takes the value of the free cells beside it plus the step;
    cells cut off from the goal keep the straight-line distance plus the room's diagonal, so the
    field stays finite and still falls toward the goal. ``margin`` > 0 m: a path cost instead, a
    step through cells nearer a surface than ``clearance_m + margin`` costing ``margin_cost``
    times its length (a planner's inflated costmap: paths keep away from bodies where the room
    lets them, and still pass narrower gaps). ``snap_goal``: a goal with no free cell within two
    cells (inside a wall or the border's clearance) is planned to from the free cell nearest it,
    instead of leaving every cell cut off (the straight-line field, which leads into the wall)."""
    arrays = spec_arrays(spec)
    grid = Grid(arrays, spec.width, spec.height, clearance_m, cell)
    weight = np.ones((grid.ny, grid.nx))
    if margin > 0:
        roomy = Grid(arrays, spec.width, spec.height, clearance_m + margin, cell).free
        weight = np.where(roomy, 1.0, float(margin_cost))
    start = grid.cell(np.asarray(goal, np.float64))
    if start < 0 and snap_goal:
        start = grid.nearest_free(np.asarray(goal, np.float64))
    d = _dijkstra(grid.free, start, grid.cx, grid.cy, weight).reshape(grid.ny, grid.nx)
    diag = math.hypot(grid.cx, grid.cy)
    for _ in range(2):  # two cells of the band: value of the best neighbour + the step to it
        pad = np.pad(d, 1, constant_values=np.inf)
        best = d.copy()
        for di, dj, w in ((0, 1, grid.cx), (0, -1, grid.cx), (1, 0, grid.cy), (-1, 0, grid.cy),
                          (1, 1, diag), (1, -1, diag), (-1, 1, diag), (-1, -1, diag)):
            best = np.minimum(best, pad[1 + di:1 + di + grid.ny, 1 + dj:1 + dj + grid.nx] + w)
        d = np.where(grid.free, d, best)
    xs, ys = (np.arange(grid.nx) + 0.5) * grid.cx, (np.arange(grid.ny) + 0.5) * grid.cy
    straight = np.hypot(xs[None, :] - goal[0], ys[:, None] - goal[1])
    far = straight + float(np.hypot(spec.width, spec.height))
    return DistanceField(np.where(np.isfinite(d), d, far), grid.cx, grid.cy)


@numba.njit(cache=True)
def path_waypoints(fields: np.ndarray, shapes: np.ndarray, cells: np.ndarray, xy: np.ndarray,
                   lookahead: float) -> tuple[np.ndarray, np.ndarray]:
    """Where the shortest path to each world's goal leads: from the cell of ``xy[b]`` follow the
    distance field ``fields[b]`` (its first ``shapes[b]`` = (ny, nx) cells of ``cells[b]`` =
    (cx, cy) m) downhill, each step to the neighbour on the shortest path (the least value + step
    length), until ``lookahead`` m of path lie behind or the goal's cell is reached. Returns the
    (B, 2) points (cell centres, m) and (B,) bool: the goal's cell was reached."""
    n = xy.shape[0]
    out = np.empty((n, 2))
    arrived = np.zeros(n, np.bool_)
    for b in range(n):
        ny, nx = shapes[b, 0], shapes[b, 1]
        cx, cy = cells[b, 0], cells[b, 1]
        diag = math.hypot(cx, cy)
        j = min(max(int(xy[b, 0] / cx), 0), nx - 1)
        i = min(max(int(xy[b, 1] / cy), 0), ny - 1)
        travelled = 0.0
        while travelled < lookahead:
            here = fields[b, i, j]
            score, bi, bj, bw = np.inf, i, j, 0.0
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    a, c = i + di, j + dj
                    if (di == 0 and dj == 0) or a < 0 or a >= ny or c < 0 or c >= nx:
                        continue
                    w = diag if di != 0 and dj != 0 else (cx if dj != 0 else cy)
                    v = fields[b, a, c]
                    if v < here and v + w < score:
                        score, bi, bj, bw = v + w, a, c, w
            if bw == 0.0:  # no neighbour nearer the goal: its cell
                arrived[b] = True
                break
            i, j = bi, bj
            travelled += bw
        out[b, 0], out[b, 1] = (j + 0.5) * cx, (i + 0.5) * cy
    return out, arrived


def spec_arrays(spec: MapSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return (np.array([(c.x, c.y, c.r) for c in spec.cylinders], np.float64).reshape(-1, 3),
            np.array([(b.x, b.y, b.w, b.h, b.yaw) for b in spec.boxes], np.float64).reshape(-1, 5),
            np.array([(w.x0, w.y0, w.x1, w.y1) for w in spec.border_segments()], np.float64).reshape(-1, 4),
            np.array([(h.x, h.y, h.radius) for h in spec.humans], np.float64).reshape(-1, 3))


def reachable(arrays: tuple, width: float, height: float, start: np.ndarray, targets: np.ndarray,
              path_clearance: float, cell: float = 0.1) -> np.ndarray:
    """(T,) bool: each target (T, 2) is reachable from ``start`` (2,) over the grid cells that keep
    ``path_clearance`` from every surface of ``arrays`` = (circles, boxes, segments, discs) (see
    :func:`clearance`)."""
    grid = Grid(arrays, width, height, path_clearance, cell)
    return grid.hits(grid.reached_from(start), targets)
