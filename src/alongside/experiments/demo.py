"""``alongside demo``: the short end-to-end demo.

1. A scripted robot drives the navigation map to each of its goals with the stc step procedure
   (a plain artificial-potential-field rule on the raw laser: steer toward the goal, pushed away
   from every beam closer than 1.2 m): GIF, trajectory plot, summary.
2. SAC learns the same task for a couple of minutes, is validated on nav-val, and a GIF of the
   trained policy is written.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from alongside import sim
from alongside.envs.navigation import NavigationTask
from alongside.sim.render import draw_scene, plot_trajectories, save_gif

__all__ = ["apf_action", "run_demo", "run_scripted"]


def apf_action(scan: np.ndarray, goal_robot: np.ndarray, bounds: np.ndarray, influence: float = 1.2) -> np.ndarray:
    """Normalised (v, ω) action in [−1, 1]² for one world from its scan (n,) and robot-frame goal."""
    angles = sim.beam_angles(sim.LaserParams())
    near = scan < influence
    push = ((1.0 / scan[near] - 1.0 / influence) * 0.6)[:, None] * np.stack([np.cos(angles[near]), np.sin(angles[near])], -1)
    desired = goal_robot / max(np.linalg.norm(goal_robot), 1e-6) - push.sum(0)
    err = np.arctan2(desired[1], desired[0])
    v_min, v_max, w_min, w_max = bounds
    v = v_max * max(0.0, np.cos(err)) ** 2 * min(1.0, float(scan.min()) / 1.0)
    w = np.clip(2.0 * err, w_min, w_max)
    return np.array([2 * (v - v_min) / (v_max - v_min) - 1, 2 * (w - w_min) / (w_max - w_min) - 1], np.float32)


def run_demo(out: str | os.PathLike = "runs/demo", seed: int = 0, map_name: str = "nav-train",
             train_seconds: float = 150.0) -> dict:
    """The end-to-end demo: the scripted drive (``scripted/``), then, unless ``train_seconds``
    is 0, a short SAC training run at speed A on nav-train (``train/``), its validation on
    nav-val and a GIF of the trained policy."""
    out = Path(out)
    summary = {"scripted": run_scripted(out / "scripted", seed, map_name)}
    if train_seconds > 0:
        import dataclasses

        from alongside.experiments.config import PRESETS
        from alongside.experiments.evaluate import eval_run, render_run
        from alongside.experiments.train import train_nav

        cfg = dataclasses.replace(PRESETS["nav-quick"], to=None, episodes=400, eval_every=0, utd=0.5,
                                  time_limit=train_seconds, seed=seed, map=map_name)
        print(f"training SAC (stc, speed A) on {map_name} for up to {train_seconds:.0f} s ...", flush=True)
        train = train_nav(cfg, out / "train", progress=True, tensorboard=False)
        val = eval_run(out / "train", "nav-val", episodes=30, seed=seed)
        gif = render_run(out / "train", "nav-val", seed=seed)
        print(f"trained {train['episodes_run']} episodes in {train['wall_s']:.0f} s: success over the last 100 "
              f"training episodes {train['train_success_last100']:.0%}; nav-val success {val['success']:.0%}, "
              f"time to goal {val['time_to_goal_s']:.1f} s; wrote {gif}")
        summary.update(train=train, validation={k: val[k] for k in ("success", "collision", "time_to_goal_s")})
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2))
    os.replace(tmp, out / "summary.json")
    return summary


def run_scripted(out: str | os.PathLike = "runs/demo/scripted", seed: int = 0, map_name: str = "nav-train",
                 speed: str = "C") -> dict:
    """Drive to every goal of the map once with the APF rule; returns and writes the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    task = NavigationTask(num_worlds=1, map=map_name, speed=speed, step="stc")
    task.seed([seed])
    spec = task.maps[0]
    frames, trajectories, episodes = [], [], []
    for goal in spec.goals:
        task.reset(np.array([0]))
        task.goal[0] = goal
        task.potential[:] = task._potential()
        trail = [task.state.robot.pose[0].copy()]
        while True:
            action = apf_action(task.scan[0], task.goal_in_robot_frame()[0], task.bounds[0])
            _, _, terminated, truncated, info = task.step(action[None])
            trail.append(task.state.robot.pose[0].copy())
            if len(trail) % 2 == 0 or terminated[0] or truncated[0]:
                frames.append(draw_scene(spec, tuple(trail[-1]), scan=task.scan[0], goal=tuple(goal),
                                         trail=np.array(trail)[:, :2], size_px=360))
            if terminated[0] or truncated[0]:
                ep = {k: float(v[0]) for k, v in info["episode"].items() if not k.startswith("_")}
                episodes.append({"goal": list(goal), **ep})
                break
        trajectories.append(np.array(trail))
    save_gif(frames, out / "demo.gif", fps=15)
    fig = plot_trajectories(spec, [t[:, :2] for t in trajectories], labels=[f"to {tuple(g)}" for g in spec.goals],
                            goals=spec.goals, title=f"Scripted APF drive on {spec.name} (stc step, speed {speed})",
                            path=out / "trajectories.png")
    import matplotlib.pyplot as plt

    plt.close(fig)
    summary = {"map": spec.name, "seed": seed, "speed": speed, "step": "stc", "episodes": episodes,
               "frames": len(frames), "wall_s": time.perf_counter() - start}
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2))
    os.replace(tmp, out / "summary.json")
    for ep in episodes:
        status = "reached" if ep["success"] else ("crashed" if ep["crash"] else "timed out")
        print(f"goal {tuple(ep['goal'])}: {status} after {ep['steps']:.0f} steps, {ep['time']:.1f} s simulated, "
              f"path {ep['path_length']:.1f} m")
    print(f"wrote {out / 'demo.gif'} ({len(frames)} frames), {out / 'trajectories.png'}, {out / 'summary.json'}")
    return summary
