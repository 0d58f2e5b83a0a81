"""``alongside eval`` and ``alongside render``: a trained run's policy on a map.

``--map`` takes what every map option takes: a shipped name, a map file, ``random`` or
``random:<preset>`` (a new procedural room per episode, drawn from ``--seed``) or a suite
(``suite:generated``, ``suite:select``, one room per episode). Results go to
``RUN/eval-<map>/`` with the map's name made safe for a folder (``MapSpec.slug``); a folder that
holds another map file's results of the same name is refused, not overwritten. Both take the
run folder's lock (``alongside.training.lock``): no evaluation while the run trains.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from alongside.envs.attending import AttendingTask
from alongside.envs.navigation import NavigationTask
from alongside.training.checkpoint import atomic_write_json
from alongside.tasks.attend import ATTEND_EVAL_STARTS, attend_params, evaluate_attend
from alongside.tasks.nav import evaluate_nav, nav_params
from alongside.envs.core import WORLD_BYTES
from alongside.limits import check_count
from alongside.training.config import check_robot
from alongside.training.lock import folder_lock
from alongside.training.policies import load_policy, policy_kind, trained_episodes
from alongside.sim.maps import MapSpec, available_maps, folder_name, load_map
from alongside.sim.procgen import generate_room, room_params
from alongside.sim.realism import realism_fields, realism_tag
from alongside.sim.robots import load_robot
from alongside.tasks.robot import robot_eval_rooms, robot_sim_params
from alongside.sim.render import draw_scene, plot_trajectories, save_gif

__all__ = ["eval_run", "render_run"]


def eval_run(run: str | Path, map_name: str | None = None, episodes: int = 100, seed: int = 0,
             out: str | Path | None = None, realism: str | None = None, robot: str | None = None) -> dict:
    """Deterministic episodes of the run's final policy at the run's final speed; writes
    ``eval-<map>/metrics.json`` and ``eval-<map>/trajectories.png`` in the run folder
    (``eval-<map>-<realism>/`` under another realism profile than the run's own). ``robot``: the
    robot it drives (None: the run's own); a policy trained for another robot is refused."""
    check_count("--episodes", episodes, per_item=WORLD_BYTES, what="episodes (one world each)", example=100)
    if realism is not None:
        realism_fields(realism)  # a bad profile is refused before any work
    if robot is not None:
        load_robot(robot)  # likewise a bad robot profile
    kind = policy_kind(run)  # a missing run or policy is refused before the lock makes anything
    with folder_lock(run, "eval", flag="run folder"):
        if kind == "attend":
            return _eval_attend(run, map_name, episodes, seed, out, realism, robot)
        if kind == "follow":
            return _eval_follow(run, map_name, episodes, seed, out, realism, robot)
        return _eval_nav(run, map_name, episodes, seed, out, realism, robot)


def _check_robot(run, cfg, robot: str | None) -> None:
    """The run's policy drives the robot it was trained for, or is refused."""
    if robot is not None:
        check_robot(f"run folder {run}", cfg.robot, robot,
                    f"evaluate it with --robot {cfg.robot} (or leave --robot out), or train a run with --robot {robot}")


def _eval_nav(run, map_name, episodes, seed, out, realism=None, robot=None) -> dict:
    agent, cfg = load_policy(run)
    _check_robot(run, cfg, robot)
    name = map_name or cfg.eval_map
    maps, spec = _eval_maps(name, "nav", episodes, seed, cfg.robot)
    realism = realism or cfg.realism
    out = _out(run, name, spec, out, realism, cfg)
    result = evaluate_nav(agent, maps, nav_params(cfg, final_speed=True), episodes, seed, trajectories=True,
                          sim_params=robot_sim_params(cfg.robot, realism))
    out.mkdir(parents=True, exist_ok=True)
    trajs = result.pop("trajectories")
    shown = trajs[: 3 * max(1, len(spec.goals))]
    fig = plot_trajectories(spec, [np.array(t["xy"]) for t in shown], goals=spec.goals,
                            title=f"{Path(run).name} on {spec.name}: success {result['success']:.0%}",
                            path=out / "trajectories.png", extent="world")
    del fig
    result.update({"run": str(run), "map": spec.name if isinstance(maps, str) else name, "map_source": _source(name),
                   "seed": seed, "speed": cfg.to or cfg.speed, "step": cfg.step, "realism": realism,
                   "robot": cfg.robot})
    atomic_write_json(out / "metrics.json", result)
    atomic_write_json(out / "trajectories.json", trajs, indent=None)
    return result


def _eval_maps(name, task: str, episodes: int, seed: int, robot: str = "fetch"):
    """What an evaluation runs on: (the map's name, or one room per episode; a map to draw
    and to name the results by). ``random``/``random:<preset>``: ``episodes`` rooms drawn from
    ``seed``; ``suite:...``: the seeded suite's rooms; else a shipped map or a map file."""
    if isinstance(name, str) and (name == "random" or name.startswith("random:")):
        params = room_params(name.partition(":")[2] or "random", task=task)
        rng = np.random.default_rng([seed, 0x0E7A1])
        rooms = [generate_room(params, rng, params.density(10**9), name=f"random-{i}") for i in range(episodes)]
        return rooms, rooms[0]
    rooms = robot_eval_rooms(name, task, episodes, robot)
    if isinstance(rooms, (list, tuple)):
        return list(rooms), rooms[0]
    return name, load_map(name)


def _source(name) -> str:
    """Which map a results folder holds: a shipped map, rooms or a suite by name, a file by path."""
    if not isinstance(name, str) or name in available_maps() or name.startswith(("random", "suite:")):
        return str(name)
    return str(Path(name).resolve())


def _out(run, name, spec: MapSpec, out, realism: str, cfg) -> Path:
    """RUN/eval-<map>[-<realism>]/, inside the run whatever the map calls itself; refused where
    another map file's results of the same name are."""
    if out is not None:
        return Path(out)
    label = spec.slug if isinstance(name, str) and not name.startswith(("random", "suite:")) else folder_name(name)
    tag = "" if realism == cfg.realism else "-" + folder_name(realism_tag(realism))
    folder = Path(run) / f"eval-{label}{tag}"
    held = folder / "metrics.json"
    if held.is_file():
        try:
            before = json.loads(held.read_text(encoding="utf-8")).get("map_source")
        except (OSError, ValueError, AttributeError):
            before = None
        if before is not None and before != _source(name):
            raise ValueError(f"--map {name}: {folder} holds the results of another map of the same name "
                             f"({before}). Fix: give this map another 'name:' in its file, or move {folder} away.")
    return folder  # made once the evaluation has run: a refused map leaves no empty folder


def _eval_attend(run, map_name, episodes, seed, out, realism=None, robot=None) -> dict:
    """Attending: deterministic episodes from the grid of starts behind the person (cycled), or
    one per room of ``random`` / a suite from each room's own start."""
    agent, cfg = load_policy(run, "attend")
    _check_robot(run, cfg, robot)
    name = map_name or cfg.map
    maps, spec = _eval_maps(name, "attend", episodes, seed, cfg.robot)
    if spec.person is None:
        raise ValueError(f"--map {spec.source}: has no target person. Fix: give a map with a person (docs/maps.md).")
    starts = ATTEND_EVAL_STARTS[np.arange(episodes) % len(ATTEND_EVAL_STARTS)] if isinstance(maps, str) else None
    params = attend_params(cfg, final=True, episodes_run=trained_episodes(run))
    realism = realism or cfg.realism
    out = _out(run, name, spec, out, realism, cfg)
    result = evaluate_attend(agent, params, starts, seed, maps, trajectories=True,
                             sim_params=robot_sim_params(cfg.robot, realism))
    out.mkdir(parents=True, exist_ok=True)
    trajs = result.pop("trajectories")
    plot_trajectories(spec, [np.array(t["pose"])[:, :2] for t in trajs[: len(ATTEND_EVAL_STARTS)]],
                      person=spec.person, title=f"{Path(run).name}: left {result['success_left']:.0%}, "
                      f"right {result['success_right']:.0%}", path=out / "trajectories.png")
    result.update({"run": str(run), "map": spec.name if isinstance(maps, str) else name, "map_source": _source(name),
                   "seed": seed, "side": cfg.side, "smoothing": cfg.smoothing, "realism": realism,
                   "robot": cfg.robot})
    atomic_write_json(out / "metrics.json", result)
    atomic_write_json(out / "trajectories.json", trajs, indent=None)
    return result


def _eval_follow(run, map_name, episodes, seed, out, realism=None, robot=None) -> dict:
    """Following: the run's policy (its best round where it kept one) with its sub-policies, on
    its map or another with a person (or rooms, a suite); seeds ``seed`` + episode for the starts."""
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.follow_eval import evaluate_follow, scene_steps
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.training.policies import policy_file

    agent, cfg = load_policy(run, "follow", "auto")
    _check_robot(run, cfg, robot)
    name = map_name or cfg.map
    maps, spec = _eval_maps(name, "follow", episodes, seed, cfg.robot)
    if spec.person is None:
        raise ValueError(f"--map {spec.source}: has no target person. Fix: give a map with a person (docs/maps.md).")
    policies = load_subpolicies(cfg.nav, cfg.left, cfg.right, robot=cfg.robot) if cfg.meta else None
    realism = realism or cfg.realism
    out = _out(run, name, spec, out, realism, cfg)
    params = follow_params(cfg)
    params = dataclasses.replace(params, max_steps=scene_steps(maps, params.max_steps))  # a field scene's budget
    result = evaluate_follow(agent, params, episodes, seed, spec if isinstance(maps, str) else maps,
                             policies, trajectories=True, sim_params=robot_sim_params(cfg.robot, realism))
    out.mkdir(parents=True, exist_ok=True)
    trajs = result.pop("trajectories")
    result.update({"run": str(run), "policy_file": policy_file(run, "auto").name, "method": cfg.method,
                   "map_source": _source(name), "realism": realism, "robot": cfg.robot})
    atomic_write_json(out / "metrics.json", result)
    atomic_write_json(out / "trajectories.json", trajs, indent=None)
    return result


def render_run(run: str | Path, map_name: str | None = None, seed: int = 0, out: str | Path | None = None) -> Path:
    """A GIF of one deterministic episode to each goal of the map."""
    if out is not None and Path(out).is_dir():  # before minutes of rendering, not after
        raise ValueError(f"--out {out}: is a folder. Fix: give the GIF's file path, e.g. {Path(out) / 'run.gif'}.")
    if out is not None and Path(out).suffix.lower() != ".gif":
        raise ValueError(f"--out {out}: render writes a GIF, and the name says {Path(out).suffix or 'no format'}. "
                         f"Fix: give a path ending in .gif, e.g. {Path(out).with_suffix('.gif')}.")
    kind = policy_kind(run)
    with folder_lock(run, "render", flag="run folder"):
        if kind == "attend":
            return _render_attend(run, map_name, seed, out)
        if kind == "follow":
            return _render_follow(run, map_name, seed, out)
        return _render_nav(run, map_name, seed, out)


def _render_nav(run, map_name, seed, out) -> Path:
    agent, cfg = load_policy(run)
    map_name = map_name or cfg.eval_map
    spec = load_map(map_name)
    task = NavigationTask(num_worlds=1, map=map_name, params=nav_params(cfg, final_speed=True),
                          sim_params=robot_sim_params(cfg.robot))
    task.seed([seed])
    frames = []
    for goal in spec.goals:
        task.reset(np.array([0]))
        task.goal[0] = goal
        task.potential[:] = task._potential()
        trail = [task.state.robot.pose[0, :2].copy()]
        while True:
            _, _, term, trunc, _ = task.step(agent.act(task.observe(), deterministic=True))
            trail.append(task.state.robot.pose[0, :2].copy())
            frames.append(draw_scene(spec, tuple(task.state.robot.pose[0]), scan=task.scan[0], goal=tuple(goal),
                                     trail=np.array(trail), size_px=360, footprint=task.sim_params.robot))
            if term[0] or trunc[0]:
                break
    path = Path(out) if out is not None else Path(run) / f"render-{spec.slug}.gif"
    save_gif(frames, path, fps=15)
    return path


def _render_attend(run, map_name, seed, out) -> Path:
    agent, cfg = load_policy(run, "attend")
    spec = load_map(map_name or cfg.map)
    task = AttendingTask(num_worlds=1, map=spec, params=attend_params(cfg, final=True, episodes_run=trained_episodes(run)),
                         sim_params=robot_sim_params(cfg.robot))
    task.seed([seed])
    frames = []
    for _ in range(3):
        task.reset(np.array([0]))
        trail = [task.state.robot.pose[0, :2].copy()]
        for _ in range(min(cfg.max_steps, 400)):
            _, _, term, trunc, _ = task.step(agent.act(task.observe(), deterministic=True))
            trail.append(task.state.robot.pose[0, :2].copy())
            person = tuple(task.state.humans.pose[0, 0]) + (float(task.state.humans.radius[0, 0]),)
            frames.append(draw_scene(spec, tuple(task.state.robot.pose[0]), person=person, scan=task.scan[0],
                                     goal=task.render_goal(0), trail=np.array(trail), size_px=360, view=8.0,
                                     footprint=task.sim_params.robot))
            if term[0] or trunc[0]:
                break
    path = Path(out) if out is not None else Path(run) / f"render-{spec.slug}.gif"
    save_gif(frames, path, fps=15)
    return path


def _render_follow(run, map_name, seed, out) -> Path:
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.policy_sets import load_subpolicies
    from alongside.tasks.follow_eval import render_episode

    agent, cfg = load_policy(run, "follow", "auto")
    if not cfg.meta:
        raise ValueError(f"{run}: a '{cfg.method}' baseline; render draws the meta-agent's runs. Fix: use `alongside "
                         "eval` for its figures, or render a proposed/full/half run.")
    spec = load_map(map_name or cfg.map)
    frames = render_episode(agent, load_subpolicies(cfg.nav, cfg.left, cfg.right, robot=cfg.robot), follow_params(cfg),
                            spec, seed, sim_params=robot_sim_params(cfg.robot))
    path = Path(out) if out is not None else Path(run) / f"render-{spec.slug}.gif"
    save_gif(frames, path, fps=15)
    return path
