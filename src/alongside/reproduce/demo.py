"""``alongside demo``: the short end-to-end demo of person following.

1. The shipped follower (navigation, left and right attending, and the Double-DQN meta-agent
   that picks one of them each step) runs on ``follow`` (a room with obstacles, the person at
   rest) and on ``corridor`` (a narrow corridor, the person walking): GIFs and metrics.
   Then, beside them, on one scene it was never trained for: the first validation scene of the
   field's doorways (``suite:field/doorway``: a wall with a door, people walking, the person
   walking through it), the person seen only in the laser's line of sight (``target_obs:
   visible``), for the first ``field_steps`` steps of the scene's budget (400: 46 s): a GIF and
   ``metrics.json`` in ``field/``, and a line with Follow-Bench's metrics (SR, TVR, TinT, TinP;
   docs/following.md, "Field metrics") — the thesis-room follower on the Fetch base, out of its
   rooms.
2. A new meta-agent starts learning to integrate the shipped sub-policies for a minute or two
   and is run beside random choices on the episodes of step 1, with the shipped meta-agent's
   figures from there: the closing lines say whether the short run differs from random choices
   beyond the noise of those episodes (an exact test), and what random choices already score
   through the sub-policies' domains and the shield — a minute and a half is a start of the
   preset's 1,000 episodes, not a trained follower.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from alongside.stats import ALPHA, fisher_greater
from alongside.tasks.follow_eval import RandomChoices
from alongside.training.checkpoint import atomic_write_json

__all__ = ["FIELD_MAP", "FIELD_STEPS", "run_demo", "verdict"]

FIELD_MAP = "suite:field/doorway"  # the field scene of step 1: its first validation scene
FIELD_STEPS = 400  # env steps (46 s): he walks through the door, the follower after him (17 s of wall time here)


def _line(name: str, m: dict) -> str:
    t = m["time_to_spot_s"]
    return (f"{name}: {m['episodes']} episodes, collision {m['collision']:.0%}, reached a side {m['reached']:.0%}"
            + (f" after {t:.1f} s" if t is not None else "") + f"; reached and held one (0.3 m, 15°, ≥ 75 % of the "
            f"time after) in {m['reached_and_held']:.0%}; {m['time_at_spot']:.0%} of the time at a spot")


def _field_line(m: dict, shipped: bool) -> str:
    f, who = m["field"], ("the thesis-room follower on the Fetch base" if shipped else "this follower")
    return (f"field ({FIELD_MAP}, its first validation scene, the person seen only in line of sight, "
            f"{m['steps']:.0f} steps, {m['duration_s']:.0f} s): SR {f['sr']:.0%}, TVR {f['tvr']:.0%}, "
            f"TinT {f['tint']:.0%}, TinP {f['tinp']:.0%} (Follow-Bench's metrics, {m['episodes']} episode); "
            f"collision {m['collision']:.0%} — {who}, in a scene it was never trained for")


def _held(m: dict) -> int:
    return int(round(sum(m["per_episode"]["reached_and_held"])))


def verdict(trained: dict, untrained: dict, seconds: float) -> str:
    """The closing line: whether the short run reaches and holds a side in more of the episodes
    than random choices beyond their noise (Fisher's exact test, one-sided, p < 0.05), and what
    random choices score there."""
    n, k_t, k_r = trained["episodes"], _held(trained), _held(untrained)
    p = fisher_greater(k_t, n, k_r, n)
    if p < ALPHA:
        head = (f"after {seconds:.0f} s the new meta-agent reaches and holds a side in more of these episodes than "
                f"random choices ({k_t} vs {k_r} of {n}, Fisher's exact p = {p:.3f})")
    else:
        head = (f"after {seconds:.0f} s the new meta-agent is a start, not yet a follower that beats random choices on "
                f"these episodes ({k_t} vs {k_r} of {n} reached and held, Fisher's exact p = {p:.2f})")
    return (head + f"; with the sub-policies' domains and the shield, random choices already reach and hold a side in "
            f"{k_r} of {n}: on `follow` the sub-policies and their domains do most of the work "
            "(docs/results/following.md compares the trained meta-agent, random choices and the distance switch "
            "over 3 seeds × 100 episodes)")


def run_demo(out: str | Path = "runs/demo", seed: int = 0, train_seconds: float = 90.0,
             policies: str | Path = "shipped", field_steps: int = FIELD_STEPS) -> dict:
    """The demo: the shipped follower on follow and corridor (``follow/``, ``corridor/``) and for
    ``field_steps`` steps on the field scene (``field/``; 0 skips it), then, unless
    ``train_seconds`` is 0, a meta-agent trained for that long (``train/``) and validated beside
    random choices. Writes ``summary.json``."""
    from alongside.tasks.follow_eval import evaluate_follow, follow_run
    from alongside.tasks.follow_config import follow_params
    from alongside.tasks.policy_sets import load_policy_set, load_subpolicies
    from alongside.tasks.follow import train_follow
    from alongside.tasks.follow_config import FOLLOW_PRESETS
    from alongside.training.policies import load_policy
    from alongside.training.process import use_threads

    if not (np.isfinite(train_seconds) and train_seconds >= 0):
        raise ValueError(f"--train-seconds={train_seconds}: must be a finite number ≥ 0. Fix: use e.g. 90, or 0 to skip.")
    if isinstance(field_steps, bool) or not isinstance(field_steps, int) or field_steps < 0:
        raise ValueError(f"field_steps={field_steps!r}: must be a whole number ≥ 0. Fix: use e.g. {FIELD_STEPS}, "
                         "or 0 to skip the field scene.")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file. Fix: choose a folder.")
    start = time.perf_counter()
    use_threads(1)
    summary: dict = {"policies": str(policies)}
    print("the shipped follower: navigation, left and right attending, and the meta-agent choosing among them", flush=True)
    for name, map_name, episodes in (("follow", "follow", 16), ("corridor", "corridor", 2)):
        m = follow_run(map_name, policies, out / name, episodes=episodes, seed=seed, gif=True)
        summary[name] = {k: m[k] for k in ("episodes", "collision", "reached", "reached_and_held", "time_to_spot_s",
                                           "time_at_spot", "duration_s", "choice", "per_episode")}
        print(_line(map_name, m) + f"; wrote {m['gif']}", flush=True)
    if field_steps > 0:
        t0 = time.perf_counter()
        m = follow_run(FIELD_MAP, policies, out / "field", episodes=1, seed=seed, gif=True, max_steps=field_steps,
                       target_obs="visible")
        summary["field"] = {"map": FIELD_MAP, "target_obs": "visible", "steps": m["steps"], "episodes": m["episodes"],
                            "collision": m["collision"], **{k: m["field"][k] for k in ("sr", "tvr", "tint", "tinp")},
                            "wall_s": time.perf_counter() - t0}
        print(_field_line(m, str(policies) == "shipped") + f"; wrote {m['gif']}", flush=True)
    if train_seconds > 0:
        trained_with = load_policy_set(policies)[2]  # behind the shield the set trained behind, if any
        cfg = dataclasses.replace(FOLLOW_PRESETS["follow-quick"], time_limit=train_seconds, seed=seed, threads=1,
                                  shield=trained_with.shield,
                                  nav=None if str(policies) == "shipped" else str(Path(policies) / "nav"),
                                  left=None if str(policies) == "shipped" else str(Path(policies) / "left"),
                                  right=None if str(policies) == "shipped" else str(Path(policies) / "right"))
        print(f"training a new meta-agent (Double DQN over the sub-policies) on follow for up to {train_seconds:.0f} s ...",
              flush=True)
        train = train_follow(cfg, out / "train", progress=True, tensorboard=False)
        meta, _ = load_policy(out / "train", "follow", "auto")  # its best evaluation round, if it had one
        sub = load_subpolicies(cfg.nav, cfg.left, cfg.right)
        params = follow_params(cfg)
        # the episodes of step 1 (world b seeded seed + b), beside the shipped meta-agent's figures there
        episodes = summary["follow"]["episodes"]
        trained = evaluate_follow(meta, params, episodes, seed, "follow", sub)
        untrained = evaluate_follow(RandomChoices(seed), params, episodes, seed, "follow", sub)
        print(f"after {train['episodes_run']} episodes ({train['wall_s']:.0f} s): " + _line("trained", trained), flush=True)
        print(_line("untrained (random choices)", untrained), flush=True)
        print(_line("the shipped meta-agent (above)", summary["follow"]), flush=True)
        summary["verdict"] = verdict(trained, untrained, train["wall_s"])
        print(summary["verdict"], flush=True)
        if train["episodes_run"] < cfg.episodes:
            print(f"({train['episodes_run']} of the {cfg.episodes} episodes of follow-quick; the whole preset: "
                  "`alongside train follow --preset follow-quick" + (f" --shield {cfg.shield:g}" if cfg.shield else "")
                  + " --out runs/meta`, docs/following.md)", flush=True)
        summary["train"] = {k: train[k] for k in ("episodes_run", "env_steps", "updates", "wall_s")}
        summary["validation"] = {name: {k: m[k] for k in ("episodes", "seed", "collision", "reached", "reached_and_held",
                                                          "time_at_spot", "choice", "per_episode")}
                                 for name, m in (("trained", trained), ("untrained", untrained))}
    summary["wall_s"] = time.perf_counter() - start
    atomic_write_json(out / "summary.json", summary)
    print(f"wrote {out / 'summary.json'} ({summary['wall_s']:.0f} s)", flush=True)
    return summary
