"""``alongside demo``: a scripted robot drives the navigation map to each of its goals with the
stc step procedure; writes a GIF, a trajectory plot and a JSON summary.

The controller is a plain artificial-potential-field rule on the raw laser (no learning): steer
toward the goal, pushed away from every beam closer than 1.2 m.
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

__all__ = ["apf_action", "run_demo"]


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


def run_demo(out: str | os.PathLike = "runs/demo", seed: int = 0, map_name: str = "nav-train", speed: str = "C") -> dict:
    """Drive to every goal of the map once; returns and writes the summary."""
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
