"""Rendering: frame geometry (where things land in the picture), plots and GIF export."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image

from alongside.sim.maps import load_map, parse_map
from alongside.sim.render import (
    GOAL_RGB,
    HUMAN_RGB,
    PERSON_RGB,
    ROBOT_RGB,
    draw_map,
    draw_scene,
    plot_trajectories,
    save_gif,
)
from alongside.sim import render

EMPTY = parse_map("version: 1\nname: empty\nwidth: 10\nheight: 10\nrobot_starts: [{x: 5, y: 5, yaw_deg: 0}]\n")
S = 40.0  # px/m for a 10 m map at the default 400 px


def _px(x: float, y: float, s: float = S, height: float = 10.0) -> tuple[int, int]:
    """(row, col) of world (x, y): y up, so rows count down from the top edge."""
    return int((height - y) * s), int(x * s)


def _is(frame: np.ndarray, rc: tuple[int, int], rgb) -> bool:
    return tuple(int(v) for v in frame[rc]) == tuple(rgb)


def test_frame_shape_and_dtype():
    f = draw_scene(EMPTY, (5.0, 5.0, 0.0))
    assert f.shape == (400, 400, 3) and f.dtype == np.uint8
    assert draw_scene(EMPTY, (5.0, 5.0, 0.0), size_px=200).shape == (200, 200, 3)
    corridor = load_map("corridor")
    wide = draw_scene(corridor, (48.0, 2.0, math.pi), size_px=540)
    assert wide.shape == (40, 540, 3)  # the aspect ratio of the 54 m × 4 m world
    window = draw_scene(corridor, (48.0, 2.0, math.pi), view=8.0)
    assert window.shape == (400, 400, 3) and window.dtype == np.uint8


def test_robot_colour_is_where_the_robot_is_and_y_points_up():
    f = draw_scene(EMPTY, (3.0, 8.0, 0.0))
    # the heading tick runs from the centre to the right (+x); sample 0.15 m below the centre
    assert _is(f, _px(3.0, 7.85), ROBOT_RGB)
    assert not _is(f, _px(7.0, 2.0), ROBOT_RGB)
    rows, cols = np.nonzero(np.all(f == ROBOT_RGB, axis=-1))
    assert rows.mean() < 200  # y = 8 is in the top half of the picture
    assert abs(cols.mean() - 3.0 * S) < 3 and abs(rows.mean() - 2.0 * S) < 3
    area = math.pi * (0.30 * S) ** 2
    assert 0.75 * area < len(rows) < 1.05 * area


def test_heading_tick_follows_the_yaw():
    f = draw_scene(EMPTY, (5.0, 5.0, math.pi / 2))  # facing +y: tick goes up, i.e. to smaller rows
    assert _is(f, _px(5.0, 5.2), render.TICK_RGB)
    assert _is(f, _px(5.0, 4.8), ROBOT_RGB)


def test_person_humans_goal_and_static_models():
    f = draw_scene(EMPTY, (2.0, 2.0, 0.0), person=(7.0, 7.0, 0.0), humans=[(3.0, 8.0, 0.0, 0.4)], goal=(8.0, 2.0))
    assert _is(f, _px(7.0, 6.9), PERSON_RGB)
    assert _is(f, _px(3.0, 7.7), HUMAN_RGB)  # radius 0.4 m: 0.3 m below the centre is still him
    assert _is(f, _px(8.0, 2.0), GOAL_RGB)
    nav_val = load_map("nav-val")
    g = draw_scene(nav_val, (5.0, 1.0, math.pi / 2))
    h = nav_val.humans[0]
    assert _is(g, _px(h.x + 0.1, h.y), HUMAN_RGB)  # static models come from the map


def test_obstacles_are_drawn_where_the_map_puts_them():
    spec = load_map("nav-train")
    f = draw_scene(spec, (5.0, 1.0, math.pi / 2))
    for c in spec.cylinders:
        assert _is(f, _px(c.x, c.y), render.OBSTACLE_RGB)
    assert _is(f, _px(2.0, 2.0), render.FLOOR_RGB)
    assert _is(f, (0, 200), render.WALL_RGB) and _is(f, (1, 200), render.WALL_RGB)  # top border


def test_scan_beams_spread_from_minus_to_plus_110_degrees():
    scan = np.full(662, 0.01)  # hidden under the robot
    scan[0] = 3.0  # beam 0 at −110° from the heading
    yaw = 0.3
    f = draw_scene(EMPTY, (5.0, 5.0, yaw), scan=scan)
    for d in (1.0, 2.0):
        a = yaw - math.radians(110)
        assert _is(f, _px(5.0 + d * math.cos(a), 5.0 + d * math.sin(a)), render.SCAN_RGB)
        b = yaw + math.radians(110)
        assert _is(f, _px(5.0 + d * math.cos(b), 5.0 + d * math.sin(b)), render.FLOOR_RGB)
    a = yaw - math.radians(110)
    assert _is(f, _px(5.0 + 3.0 * math.cos(a), 5.0 + 3.0 * math.sin(a)), render.HIT_RGB)
    last = np.full(662, 0.01)
    last[661] = 3.0  # beam 661 at +110°
    g = draw_scene(EMPTY, (5.0, 5.0, yaw), scan=last)
    b = yaw + math.radians(110)
    assert _is(g, _px(5.0 + 2.0 * math.cos(b), 5.0 + 2.0 * math.sin(b)), render.SCAN_RGB)


def test_scan_without_returns_has_no_hit_points():
    f = draw_scene(EMPTY, (5.0, 5.0, 0.0), scan=np.full(662, np.inf))
    assert not np.all(f == render.HIT_RGB, axis=-1).any()
    assert np.all(f == render.SCAN_RGB, axis=-1).sum() > 10_000


def test_trail_is_drawn():
    trail = np.column_stack((np.linspace(1.0, 4.0, 50), np.full(50, 3.0)))
    f = draw_scene(EMPTY, (8.0, 8.0, 0.0), trail=trail)
    assert _is(f, _px(2.5, 3.0), render.TRAIL_RGB)


def test_view_window_is_centred_on_the_robot():
    corridor = load_map("corridor")
    f = draw_scene(corridor, (40.0, 2.0, math.pi), view=8.0)  # 50 px/m
    assert _is(f, (200 - 5, 200), ROBOT_RGB)  # 0.1 m above the centre (the tick points −x)
    assert _is(f, (5, 200), render.OUTSIDE_RGB)  # 3.9 m above the robot is outside the 4 m corridor
    b = corridor.boxes[-4]  # the slalom box at x = 38, on the bottom wall
    assert _is(f, (round(200 + (2.0 - b.y) * 50), round(200 + (b.x - 40.0) * 50)), render.OBSTACLE_RGB)


def test_background_is_cached_per_map_and_scale():
    render._background.cache_clear()
    for _ in range(3):
        draw_scene(EMPTY, (5.0, 5.0, 0.0))
    info = render._background.cache_info()
    assert info.misses == 1 and info.hits == 2


def test_bad_arguments_raise_with_a_fix():
    with pytest.raises(ValueError, match="Fix"):
        draw_scene(EMPTY, (5.0, 5.0, 0.0), humans=[(1.0, 2.0)])
    with pytest.raises(ValueError, match="Fix"):
        draw_scene(EMPTY, (5.0, 5.0, 0.0), size_px=4)


def test_gif_written_atomically_and_readable(tmp_path):
    frames = [draw_scene(EMPTY, (2.0 + 0.5 * k, 5.0, 0.0), size_px=120) for k in range(6)]
    path = tmp_path / "sub" / "run.gif"
    save_gif(frames, path, fps=10)
    back = iio.imread(path, index=None)
    assert back.shape[:3] == (6, 120, 120)
    assert os.listdir(path.parent) == ["run.gif"]  # no temporary file left behind
    # robot moved right between frames: its red pixels moved too
    cols = [np.nonzero(np.all(np.abs(fr[..., :3].astype(int) - ROBOT_RGB) < 30, axis=-1))[1].mean() for fr in back]
    assert cols == sorted(cols)


def test_gif_rejects_bad_input(tmp_path):
    f = draw_scene(EMPTY, (5.0, 5.0, 0.0), size_px=64)
    with pytest.raises(ValueError, match="fps"):
        save_gif([f], tmp_path / "a.gif", fps=0)
    with pytest.raises(ValueError, match="no frames"):
        save_gif([], tmp_path / "a.gif")
    with pytest.raises(ValueError, match=r"frames\[1\]"):
        save_gif([f, f[:10]], tmp_path / "a.gif")
    assert not list(tmp_path.iterdir())


def test_trajectory_plot_saved(tmp_path):
    spec = load_map("attend")
    t = np.linspace(0.0, 1.0, 40)[:, None]
    trajs = [np.hstack((7.0 + 3.0 * t, 9.0 + 0.0 * t)), np.hstack((7.5 + 3.5 * t, 11.0 - 0.0 * t, t))]
    path = tmp_path / "traj.png"
    fig = plot_trajectories(spec, trajs, labels=["left", "right"], goals=[(10.0, 11.0), (10.0, 9.0)],
                            title="attending", path=path)
    assert fig.axes[0].get_title() == "attending"
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size[0] > 300
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.png"]
    fig2 = plot_trajectories(load_map("nav-train"), [np.zeros((0, 2))], person=(5.0, 5.0, 0.0))
    assert fig2 is not None
    with pytest.raises(ValueError, match="labels"):
        plot_trajectories(spec, trajs, labels=["one"])
    with pytest.raises(ValueError, match=r"trajectories\[0\]"):
        plot_trajectories(spec, [np.zeros(5)])


def test_trajectory_plot_extent():
    spec = load_map("attend")
    traj = [np.array([[7.0, 9.0], [10.0, 9.0]])]
    lo, hi = plot_trajectories(spec, traj).axes[0].get_xlim()
    assert lo == pytest.approx(5.5) and hi == pytest.approx(11.5)  # content ± 1.5 m, not the 20 m world
    lo, hi = plot_trajectories(spec, traj, extent="world").axes[0].get_xlim()
    assert lo < 0.0 and hi > 20.0
    assert plot_trajectories(spec, traj, extent=(1, 4, 2, 5)).axes[0].get_ylim() == (2.0, 5.0)
    with pytest.raises(ValueError, match="extent"):
        plot_trajectories(spec, traj, extent="tight")


@pytest.mark.parametrize("name", ["corridor", "follow"])
def test_draw_map_writes_a_png(tmp_path, name):
    path = tmp_path / f"{name}.png"
    draw_map(load_map(name), path)
    with Image.open(path) as im:
        assert im.format == "PNG"


def test_sim_imports_neither_torch_nor_gymnasium_nor_matplotlib_for_frames():
    code = (
        "import sys; import alongside.sim.maps, alongside.sim.render as r; "
        "from alongside.sim.maps import load_map; r.draw_scene(load_map('nav-train'), (5, 1, 0)); "
        "bad = [m for m in ('torch', 'gymnasium', 'matplotlib') if m in sys.modules]; "
        "assert not bad, bad"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=60)
