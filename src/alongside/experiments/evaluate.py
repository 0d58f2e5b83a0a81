"""``alongside eval`` and ``alongside render``: a trained run's policy on a map."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from alongside.envs.navigation import NavigationTask
from alongside.experiments.checkpoint import atomic_write_text
from alongside.experiments.train import evaluate_nav, load_policy, nav_params
from alongside.sim.maps import load_map
from alongside.sim.render import draw_scene, plot_trajectories, save_gif

__all__ = ["eval_run", "render_run"]


def eval_run(run: str | Path, map_name: str | None = None, episodes: int = 100, seed: int = 0,
             out: str | Path | None = None) -> dict:
    """Deterministic episodes of the run's final policy at the run's final speed; writes
    ``eval-<map>/metrics.json`` and ``eval-<map>/trajectories.png`` in the run folder."""
    if episodes < 1:
        raise ValueError(f"--episodes={episodes}: must be ≥ 1.")
    agent, cfg = load_policy(run)
    map_name = map_name or cfg.eval_map
    spec = load_map(map_name)
    result = evaluate_nav(agent, map_name, nav_params(cfg, final_speed=True), episodes, seed, trajectories=True)
    out = Path(out) if out is not None else Path(run) / f"eval-{spec.name}"
    out.mkdir(parents=True, exist_ok=True)
    trajs = result.pop("trajectories")
    shown = trajs[: 3 * max(1, len(spec.goals))]
    fig = plot_trajectories(spec, [np.array(t["xy"]) for t in shown], goals=spec.goals,
                            title=f"{Path(run).name} on {spec.name}: success {result['success']:.0%}",
                            path=out / "trajectories.png", extent="world")
    del fig
    result.update({"run": str(run), "map": spec.name, "seed": seed, "speed": cfg.to or cfg.speed, "step": cfg.step})
    atomic_write_text(out / "metrics.json", json.dumps(result, indent=2))
    atomic_write_text(out / "trajectories.json", json.dumps(trajs))
    return result


def render_run(run: str | Path, map_name: str | None = None, seed: int = 0, out: str | Path | None = None) -> Path:
    """A GIF of one deterministic episode to each goal of the map."""
    agent, cfg = load_policy(run)
    map_name = map_name or cfg.eval_map
    spec = load_map(map_name)
    task = NavigationTask(num_worlds=1, map=map_name, params=nav_params(cfg, final_speed=True))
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
                                     trail=np.array(trail), size_px=360))
            if term[0] or trunc[0]:
                break
    path = Path(out) if out is not None else Path(run) / f"render-{spec.name}.gif"
    save_gif(frames, path, fps=15)
    return path
