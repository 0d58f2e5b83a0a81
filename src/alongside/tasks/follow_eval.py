"""The following evaluation (validation episodes and their metrics), the distance switch, and
``alongside follow``: a policy set on any map, with metrics and a GIF."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np

from alongside import sim
from alongside.integration.following import FollowingTask, FollowParams
from alongside.integration.field_metrics import FIELD_KEYS
from alongside.integration.followers import FOLLOWERS, DistanceSwitch, RandomChoices, UnionView, make_follower
from alongside.integration.generator import NAV, SubPolicies
from alongside.sim.field import FieldScene
from alongside.sim.maps import load_map
from alongside.training.checkpoint import atomic_write_json
from alongside.training.config import check_robot
from alongside.tasks.follow_config import follow_params
from alongside.tasks.policy_sets import FOLLOW_OPTIONS, SHIPPED, load_policy_set
from alongside.tasks.robot import robot_eval_rooms, robot_sim_params

__all__ = ["DistanceSwitch", "RandomChoices", "VAL_SEED", "SELECT_SEED", "THESIS_STEP_S", "SUMMARY_KEYS", "EPISODE_KEYS",
           "evaluate_follow", "follow_run", "render_episode", "scene_steps"]


VAL_SEED = 1_000_000  # validation episodes: worlds seeded VAL_SEED + b (training draws elsewhere)
SELECT_SEED = 2_000_000  # selection and development episodes (choices, best seeds, design checks): never VAL_SEED's
# s per step at the thesis' pace: its proposed row's 1,500-step validation episodes lasted ~31 s
# in Gazebo (Table 5.2: 30.78 s with 14 % ending early), ~0.02 s a step; here an stc step lasts
# 0.1 s or more, so 1,500 steps are ~155 s. steps × THESIS_STEP_S is a duration comparable to
# the thesis' column.
THESIS_STEP_S = 31.0 / 1500
HOLD_SHARE = 0.75  # held: at a spot (0.3 m, |α| < 15°) for at least this share of the time after reaching one
FAR_M, NEAR_M = 2.5, 1.5  # Fig. 5.6: the choices at ≥ 2.5 m from the person and within 1.5 m


SUMMARY_KEYS = ("collision", "collision_obstacle", "hit_person", "time", "return", "reached", "reached_and_held",
                "time_to_spot", "time_at_spot", "held", "min_d_person", "min_gap", "choice_left", "choice_nav",
                "choice_right", "mean_abs_dv", "mean_abs_dw", "fb_success", "fb_visibility", "fb_gap_in_range",
                "fb_other_close", "fb_max_lost_s", "mean_jerk", "steps", "hit_other", "intrusions",
                "intrusions_per_min", "min_gap_other") + tuple(k for k in FIELD_KEYS if k not in ("max_lost_s",))
# the per-episode values an evaluation returns (``per_episode``): what a bootstrap over episodes
# grouped by seed reads
EPISODE_KEYS = ("collision", "reached_and_held", "reached_and_held_loose", "time_at_spot", "duration_s", "steps",
                "hit_person", "hit_other", "collision_obstacle", "intrusions_per_min", "sr", "tinp")


class _StrictHold:
    """Per world, the time after first reaching a spot and the time at a spot (0.3 m, |α| <
    15°, no collision: the attending task's success test) in it, from each step's flags."""

    def __init__(self, n: int) -> None:
        self.reached = np.zeros(n, bool)
        self.t_after = np.zeros(n)
        self.t_at = np.zeros(n)

    def add(self, info: dict[str, Any], active: np.ndarray) -> None:
        at = (info["at_left"] | info["at_right"]) & active
        self.reached |= at
        dt = np.where(active, info["step_time"], 0.0)
        self.t_after += dt * self.reached
        self.t_at += dt * at

    def held(self) -> np.ndarray:
        return self.reached & (self.t_at >= HOLD_SHARE * self.t_after)


def evaluate_follow(agent, params: FollowParams, episodes: int = 100, seed: int = SELECT_SEED,
                    map_name: str = "follow", policies: SubPolicies | None = None, trajectories: bool = False,
                    sim_params: sim.SimParams | None = None, groups: list[str] | None = None,
                    paths: list[str] | None = None) -> dict[str, Any]:
    """Deterministic episodes, one per world (starts from the map's start region, world b seeded
    ``seed + b``; the default is the selection seed: pass ``VAL_SEED`` for the validation
    episodes a report quotes): collision rates, duration, reward, reached / reached-and-held,
    time to a spot, time at a spot, distances, policy choices, smoothness and the Follow-Bench
    metrics.

    ``reached_and_held``: over all episodes, a collision counting as not held — a spot reached
    (0.3 m, |α| < 15°) and the robot at a spot for ≥ 75 % of the time after. The earlier, looser
    figure (within ``params.hold_radius`` = 0.5 m of a spot for ≥ 75 % of that time, no heading
    test, over the episodes without a collision) is ``reached_and_held_loose``. ``steps``, the
    mean steps per episode, and ``step_s``, the mean simulated length of one (≥ 0.1 s on stc),
    make ``duration_thesis_s`` (steps × the thesis' ~0.02 s). ``choices_by_distance``: steps at
    ≥ 2.5 m from the person and those choosing navigation, steps within 1.5 m and those choosing
    an attending policy (Fig. 5.6). ``per_episode``: the values of ``EPISODE_KEYS`` per episode.
    ``groups``: a label per episode (e.g. a suite room's category): ``by_group`` then holds the
    main rates per label; ``paths``, another (a field scene's target path kind): ``by_path``."""
    if episodes < 1:
        raise ValueError(f"episodes={episodes}: must be ≥ 1.")
    task = FollowingTask(num_worlds=episodes, map=map_name, params=params, policies=policies, sim_params=sim_params)
    task.seed([seed + b for b in range(episodes)])
    task.reset(np.arange(episodes))
    active = np.ones(episodes, bool)
    res = {k: np.zeros(episodes) for k in SUMMARY_KEYS}
    log: list[list[tuple]] | None = [[] for _ in range(episodes)] if trajectories else None
    hold = _StrictHold(episodes)
    by_d = dict.fromkeys(("far_steps", "far_nav", "near_steps", "near_attend"), 0)

    def record() -> None:
        r, h = task.state.robot.pose, task.state.humans.pose
        d = task.d_person()
        for b in np.nonzero(active)[0]:
            log[b].append((float(task.time[b]), *r[b].round(4).tolist(), *h[b, 0].round(4).tolist(),
                           round(float(d[b]), 4), int(task.choice[b])))

    if trajectories:
        record()
    obs = task.observe()
    while active.any():
        d_before = task.d_person()
        obs, _, term, trunc, info = task.step(agent.act(obs, deterministic=True), active=active)
        hold.add(info, active)
        if task.generator is not None:
            far, near = active & (d_before >= FAR_M), active & (d_before < NEAR_M)
            by_d["far_steps"] += int(far.sum())
            by_d["far_nav"] += int((far & (task.choice == NAV)).sum())
            by_d["near_steps"] += int(near.sum())
            by_d["near_attend"] += int((near & (task.choice != NAV)).sum())
        if trajectories:
            record()
        done = active & (term | trunc)
        if done.any():
            for k in SUMMARY_KEYS:
                res[k][done] = info["episode"][k][done]
            active &= ~done
    return _summarise(task, res, hold, by_d, episodes, seed, groups, log, paths)


def _summarise(task, res: dict[str, np.ndarray], hold: _StrictHold, by_d: dict[str, int], episodes: int, seed: int,
               groups: list[str] | None, log: list[list[tuple]] | None,
               paths: list[str] | None = None) -> dict[str, Any]:
    """The evaluation's summary from its per-episode values (see :func:`evaluate_follow`)."""
    collided = res["collision"] > 0
    ok = ~collided
    reached = ~np.isnan(res["time_to_spot"])
    held = hold.held() & ok
    steps = res["steps"]
    step_s = res["time"] / np.maximum(steps, 1)
    per_episode = {"collision": res["collision"], "reached_and_held": held.astype(float),
                   "reached_and_held_loose": res["reached_and_held"], "time_at_spot": res["time_at_spot"],
                   "duration_s": res["time"], "steps": steps, "hit_person": res["hit_person"],
                   "hit_other": res["hit_other"], "collision_obstacle": res["collision_obstacle"],
                   "intrusions_per_min": res["intrusions_per_min"], "sr": res["sr"].astype(float), "tinp": res["tinp"]}
    out = {
        "episodes": episodes, "map": task.maps[0].name, "seed": seed,
        "collision": float(res["collision"].mean()),
        "collision_obstacle": float(res["collision_obstacle"].mean()),
        "hit_person": float(res["hit_person"].mean()),
        "hit_other": float(res["hit_other"].mean()),  # collisions with a person other than the target
        "intrusions_per_min": float(res["intrusions_per_min"].mean()),  # entries < personal_space of another person
        "min_gap_other_m": (float(res["min_gap_other"].min()) if np.isfinite(res["min_gap_other"]).any() else None),
        "duration_s": float(res["time"].mean()),
        "steps": float(steps.mean()),
        "step_s": float(step_s.mean()),
        "duration_thesis_s": float(steps.mean() * THESIS_STEP_S),
        "return": float(res["return"].mean()),
        "reached": float(res["reached"].mean()),
        "reached_and_held": float(held.mean()),
        "reached_and_held_loose": float(res["reached_and_held"][ok].mean()) if ok.any() else 0.0,
        "time_to_spot_s": float(res["time_to_spot"][reached].mean()) if reached.any() else None,
        "time_at_spot": float(res["time_at_spot"].mean()),
        "min_d_person_m": float(res["min_d_person"].mean()),
        "min_gap_m": float(res["min_gap"].min()),
        "choice": {"left": float(res["choice_left"].mean()), "nav": float(res["choice_nav"].mean()),
                   "right": float(res["choice_right"].mean())},
        "choices_by_distance": {**by_d,
                                "nav_when_far": by_d["far_nav"] / by_d["far_steps"] if by_d["far_steps"] else None,
                                "attend_when_near": (by_d["near_attend"] / by_d["near_steps"]
                                                     if by_d["near_steps"] else None)},
        "mean_abs_dv": float(res["mean_abs_dv"].mean()), "mean_abs_dw": float(res["mean_abs_dw"].mean()),
        "follow_bench": {"success": float(res["fb_success"].mean()), "visibility": float(res["fb_visibility"].mean()),
                         "gap_in_range": float(res["fb_gap_in_range"].mean()),
                         "other_close": float(res["fb_other_close"].mean()),
                         "max_lost_s": float(res["fb_max_lost_s"].max()), "mean_jerk": float(res["mean_jerk"].mean())},
        # Follow-Bench's metrics exactly (docs/following.md, "Field metrics")
        "field": {**{k: float(res[k].mean()) for k in ("sr", "tvr", "tint", "tint_side", "tinp", "tinp_spot", "jerk")},
                  "max_lost_steps": float(res["max_lost_steps"].max())},
        "per_episode": {k: [round(float(x), 6) for x in v] for k, v in per_episode.items()},
    }
    for key, labels in (("by_group", groups), ("by_path", paths)):
        if labels is not None:
            out[key] = _by_label(res, np.asarray(labels), held, ok, reached)
    if log is not None:
        out["trajectories"] = [{"columns": ["t", "x", "y", "yaw", "px", "py", "pheading", "d_person", "choice"],
                                "collision": bool(res["collision"][b]), "reached_and_held": bool(held[b]),
                                "rows": log[b]} for b in range(episodes)]
    return out


def follow_run(map_name: str = "follow", policies: str | Path = SHIPPED, out: str | Path = "runs/follow",
               episodes: int = 20, seed: int = 0, gif: bool = True, max_steps: int | None = None,
               threads: int | None = 1, target_obs: str | None = None, robot: str | None = None,
               realism: str | None = None, pedestrians: int | None = None, predict_horizon: float | None = None,
               hidden_nav: float | None = None, shield: float | None = None,
               shield_clear: float | None = None, shield_person: float | None = None, shield_spread: float | None = None,
               side_widen: float | None = None) -> dict[str, Any]:
    """``alongside follow``: a policy set on a map: metrics.json over ``episodes`` episodes and a
    GIF of the first one. ``policies``: a policy-set folder, ``"shipped"`` or a shipped set's name
    (``crowd``), or a rule-based follower by name (``dwa``, ``sfm``, ``switch``, ``random``:
    ``alongside.integration.followers``; they take the shipped set's settings);
    ``target_obs``: ``oracle`` (the person's pose always known, the thesis' setting) or ``visible``
    (only while he is in the laser's line of sight); None: the set's own (a rule-based follower:
    the shipped set's, oracle). A set trained with ``visible`` reads what it last saw of him and
    is refused ``oracle``. ``robot`` (a profile; None: the set's own),
    ``realism`` (None: the set's own) and ``pedestrians`` (added to every world; None: the set's
    own), ``predict_horizon``, ``hidden_nav``, ``shield`` (the safety shield's horizon), ``shield_clear``,
    ``shield_person``, ``shield_spread`` and ``side_widen`` (None: the set's own) as ``train`` takes them; a set trained for another robot is refused (dwa and sfm drive
    any). On field scenes an episode lasts the scene's budget (``max_steps`` caps it).
    ``episodes`` is bounded by the memory its worlds take (checked before anything is built);
    ``out`` is held by its folder lock while the files are written."""
    from alongside.envs.core import WORLD_BYTES
    from alongside.limits import check_count
    from alongside.sim.render import save_gif
    from alongside.training.lock import folder_lock
    from alongside.training.process import use_threads

    check_count("--episodes", episodes, per_item=WORLD_BYTES, what="episodes (one world each)", example=20)
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"--max-steps={max_steps}: must be ≥ 1.")
    use_threads(threads)
    if target_obs not in (None, "oracle", "visible"):
        raise ValueError(f"--target-obs {target_obs!r}: unknown. Fix: use oracle or visible.")
    rule = str(policies) in FOLLOWERS
    if realism is not None:
        from alongside.sim.realism import realism_fields

        realism_fields(realism)  # a bad profile is refused before any work
    sub, meta, cfg = load_policy_set(SHIPPED if rule else policies, robot=None if rule else robot)
    if rule and robot is not None:  # the shipped set's settings for this robot; dwa and sfm drive any
        if str(policies) in ("switch", "random"):
            check_robot(f"--policies {policies} (the shipped set's sub-policies)", cfg.robot, robot,
                        f"use --policies dwa or sfm, or a policy set trained with --robot {robot}")
        cfg = dataclasses.replace(cfg, robot=robot)
    changes = {k: v for k, v in (("realism", realism), ("pedestrians", pedestrians), ("predict_horizon", predict_horizon),
                                 ("hidden_nav", hidden_nav), ("shield", shield), ("shield_clear", shield_clear),
                                 ("shield_person", shield_person), ("shield_spread", shield_spread),
                                 ("side_widen", side_widen)) if v is not None}
    cfg = dataclasses.replace(cfg, **changes) if changes else cfg
    if not rule and cfg.target_obs == "visible" and target_obs == "oracle":
        raise ValueError(f"--policies {policies}: trained with the target in line of sight (target_obs visible); its "
                         "meta-agent reads how long ago it last saw him, which oracle does not give. Fix: drop "
                         "--target-obs (the set's own) or pass --target-obs visible.")
    target_obs = cfg.target_obs if target_obs is None else target_obs
    if cfg.hidden_nav is not None and target_obs != "visible":
        raise ValueError(f"--hidden-nav {cfg.hidden_nav}: acts on a person out of sight; with --target-obs {target_obs} "
                         "he never is. Fix: add --target-obs visible, or drop --hidden-nav.")
    rooms, groups = _follow_rooms(map_name, episodes, cfg.robot)
    paths = [r.path_kind for r in rooms] if rooms and all(isinstance(r, FieldScene) for r in rooms) else None
    spec = rooms[0] if rooms else load_map(map_name)
    if spec.person is None:
        raise ValueError(f"--map {spec.source}: has no target person. Fix: add person: {{x: ..., y: ..., "
                         "heading_deg: ...}} (docs/maps.md).")
    params = dataclasses.replace(follow_params(cfg), max_steps=max_steps or scene_steps(rooms, cfg.max_steps),
                                 target_obs=target_obs)
    sim_params = robot_sim_params(cfg.robot, cfg.realism)
    if rule:  # the shipped set's settings (episode length, domains, ξ); the rule acts instead of its meta-agent
        meta, params = make_follower(str(policies), params, seed=seed, sim_params=sim_params)
        sub = sub if params.interface == "discrete" else None
    elif target_obs == "visible":  # the meta-agent reads the union state with the person as believed
        meta = UnionView(meta)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file. Fix: choose a folder.")
    with folder_lock(out, "follow"):
        start = time.perf_counter()
        result = evaluate_follow(meta, params, episodes, seed, rooms or spec, sub, trajectories=True, groups=groups,
                                 sim_params=sim_params, paths=paths)
        trajs = result.pop("trajectories")
        result.update({"policies": str(policies), "target_obs": target_obs, "robot": cfg.robot, "realism": cfg.realism,
                       "pedestrians": cfg.pedestrians, **{k: getattr(cfg, k) for k in FOLLOW_OPTIONS},
                       "wall_s": time.perf_counter() - start})
        if rooms:
            result["map"] = map_name
        atomic_write_json(out / "metrics.json", result)
        atomic_write_json(out / "trajectories.json", trajs, indent=None)
        if gif:
            frames = render_episode(meta, sub, params, spec, seed, sim_params=sim_params)
            save_gif(frames, out / "follow.gif", fps=15)
            result["gif"] = str(out / "follow.gif")
    return result


def _by_label(res: dict[str, np.ndarray], labels: np.ndarray, held: np.ndarray, ok: np.ndarray,
              reached: np.ndarray) -> dict[str, dict[str, Any]]:
    """The main rates of the episodes of each label, labels in their first order."""
    out = {}
    for g in dict.fromkeys(labels.tolist()):
        m = labels == g
        okm, rm = ok & m, reached & m
        out[str(g)] = {
            "episodes": int(m.sum()), "sr": float(res["sr"][m].mean()), "collision": float(res["collision"][m].mean()),
            "hit_person": float(res["hit_person"][m].mean()), "hit_other": float(res["hit_other"][m].mean()),
            "reached": float(res["reached"][m].mean()), "reached_and_held": float(held[m].mean()),
            "reached_and_held_loose": float(res["reached_and_held"][okm].mean()) if okm.any() else 0.0,
            "time_to_spot_s": float(res["time_to_spot"][rm].mean()) if rm.any() else None,
            "time_at_spot": float(res["time_at_spot"][m].mean())}
    return out


def scene_steps(rooms, default: int) -> int:
    """The step limit of an evaluation on ``rooms``: the longest field scene's budget
    (``FieldScene.max_steps``; each world then runs its own), else ``default``."""
    budgets = [r.max_steps for r in rooms or [] if isinstance(r, FieldScene)] if isinstance(rooms, list) else []
    return max(budgets) if budgets else default


def _follow_rooms(map_name: str, episodes: int, robot: str = "fetch") -> tuple[list | None, list[str] | None]:
    """``suite:generated`` / ``suite:select``: ``episodes`` rooms of the following suite (one per
    episode; open, clutter, doorways, walking) and their categories; ``suite:field…``: the field's
    scenes for ``robot`` and their families; a map name: (None, None)."""
    if not (isinstance(map_name, str) and map_name.startswith("suite:")):
        return None, None
    from alongside.sim.procgen import room_category

    try:
        rooms = robot_eval_rooms(map_name, "follow", episodes, robot)
    except ValueError as exc:
        raise ValueError(f"--map {map_name}: {exc}") from None
    return rooms, [room_category(r) for r in rooms]


def render_episode(meta, sub: SubPolicies, params: FollowParams, spec, seed: int, every: int = 3,
                   size_px: int = 360, sim_params: sim.SimParams | None = None) -> list[np.ndarray]:
    """Frames of one deterministic following episode (every ``every``-th step)."""
    from alongside.sim.render import draw_scene

    task = FollowingTask(num_worlds=1, map=spec, params=params, policies=sub, sim_params=sim_params)
    task.seed([seed])
    task.reset(np.array([0]))
    view = 10.0 if max(spec.width, spec.height) > 25 else None
    trail, frames = [task.state.robot.pose[0, :2].copy()], []
    obs = task.observe()
    for t in range(params.max_steps):
        obs, _, term, trunc, _ = task.step(meta.act(obs, deterministic=True))
        trail.append(task.state.robot.pose[0, :2].copy())
        if t % every == 0 or term[0] or trunc[0]:
            h = task.state.humans
            humans = [tuple(h.pose[0, k]) + (h.radius[0, k],) for k in range(1, h.n[0])]
            person = tuple(h.pose[0, 0]) + (float(h.radius[0, 0]),)
            frames.append(draw_scene(spec, tuple(task.state.robot.pose[0]), humans=humans, person=person,
                                     scan=task.scan[0], goal=task.render_goal(0), trail=np.array(trail),
                                     size_px=size_px, view=view, footprint=task.sim_params.robot))
        if term[0] or trunc[0]:
            break
    return frames
