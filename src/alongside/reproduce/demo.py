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
2. A navigation policy, the follower's first sub-policy, learns from scratch: SAC on the
   thesis' navigation room (ch. 3, speed A, the stc step) with the learner settings ``alongside
   bench train`` measured to reach its bar soonest (two hidden layers of 64, lr 10⁻³, one update
   per transition, 8 worlds), until it reaches the goal in ≥ 90 % of 20 ``nav-val`` selection
   episodes (checked every 2,000 env steps, the clock stopped) or ``train_steps`` env steps are
   spent (30,000 by default; about a minute here). It is then run beside random actions on 30
   other ``nav-val`` episodes: the closing line says whether it reaches the goal
   in more of them than random actions beyond the noise (Fisher's exact test, one-sided,
   p < 0.05). Random actions never reach it: learning is what a user sees here. (A meta-agent
   trained for a minute on ``follow`` does not differ from random choices there: its
   sub-policies' domains and the shield do most of the work; docs/results/following.md.)
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from alongside.stats import ALPHA, fisher_greater
from alongside.training.checkpoint import atomic_write_json

__all__ = ["FIELD_MAP", "FIELD_STEPS", "TRAIN_STEPS", "NAV_EPISODES", "RandomActions", "run_demo", "verdict"]

FIELD_MAP = "suite:field/doorway"  # the field scene of step 1: its first validation scene
FIELD_STEPS = 400  # env steps (46 s): he walks through the door, the follower after him (17 s of wall time here)
TRAIN_STEPS = 30_000  # most env steps of step 2's navigation run (bench train: its bar after 5,000–9,000)
CHECK_EVERY = 2_000  # env steps between two checks of step 2's run on its selection episodes
CHECK_EPISODES, CHECK_SEED, BAR = 20, 20_000, 0.9  # the checks: nav-val episodes, their starts, the bar
NAV_EPISODES = 30  # nav-val episodes of step 2's before/after
NAV_SEED = 30_000  # their starts: apart from training's and from the checks'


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


def _successes(m: dict) -> int:
    return int(round(m["success"] * m["episodes"]))


class RandomActions:
    """Uniform random commands in [−1, 1]² from a seeded generator: the untrained robot."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, (obs.shape[0], 2))


def verdict(trained: dict, untrained: dict, steps: int, seconds: float) -> str:
    """The closing line: whether the navigation policy trained for ``steps`` env steps reaches the
    goal in more of the episodes than random actions beyond their noise (Fisher's exact test,
    one-sided, p < 0.05)."""
    n, k_t, k_r = trained["episodes"], _successes(trained), _successes(untrained)
    p = fisher_greater(k_t, n, k_r, n)
    after = f"after {steps:,} env steps ({seconds:.0f} s of training) the navigation policy"
    if p < ALPHA:
        return (f"{after} reaches the goal in more of these episodes than random actions ({k_t} vs {k_r} of {n}, "
                f"Fisher's exact p = {p:.2g}): it learned")
    return (f"{after} does not yet reach the goal in more of these episodes than random actions beyond the noise "
            f"({k_t} vs {k_r} of {n}, Fisher's exact p = {p:.2f}): train longer (--train-steps)")


def run_demo(out: str | Path = "runs/demo", seed: int = 0, train_steps: int = TRAIN_STEPS,
             policies: str | Path = "shipped", field_steps: int = FIELD_STEPS) -> dict:
    """The demo: the shipped follower on follow and corridor (``follow/``, ``corridor/``) and for
    ``field_steps`` steps on the field scene (``field/``; 0 skips it), then, unless
    ``train_steps`` is 0, a navigation policy trained from scratch until its bar or for that
    many env steps (``train/``) and run beside random actions. Writes ``summary.json``."""
    from alongside.tasks.follow_eval import follow_run
    from alongside.tasks.nav import NavTrainConfig, evaluate_nav, nav_params, train_nav
    from alongside.training.loop import Probe
    from alongside.training.policies import load_policy
    from alongside.training.process import use_threads

    if isinstance(train_steps, bool) or not isinstance(train_steps, int) or train_steps < 0:
        raise ValueError(f"--train-steps={train_steps!r}: must be a whole number ≥ 0. Fix: use e.g. {TRAIN_STEPS:,}, "
                         "or 0 to skip the training.")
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
    if train_steps > 0:
        # bench train's fastest learner on the thesis' room (alongside.bench.train: _nav_config with OURS["nav"];
        # bench sits beside reproduce, not below it, so the demo writes the same config out)
        cfg = NavTrainConfig(speed="A", to=None, step="stc", episodes=1_000_000, num_envs=8, algo="sac-v2", hidden=64,
                             lr=1e-3, utd=1.0, eval_every=0, threads=1, seed=seed, time_limit=None)
        params = nav_params(cfg, final_speed=True)
        checks: list[dict] = []

        def check(agent, counters: dict) -> bool:  # the clock is stopped while this runs
            steps = counters["env_steps"]
            if steps >= train_steps:
                return True
            if steps - (checks[-1]["env_steps"] if checks else 0) < CHECK_EVERY:
                return False
            ok = evaluate_nav(agent, "nav-val", params, CHECK_EPISODES, seed=CHECK_SEED + seed)["success"]
            checks.append({"env_steps": steps, "success": ok})
            print(f"  {steps:,} env steps: reaches the goal in {ok:.0%} of {CHECK_EPISODES} selection episodes",
                  flush=True)
            return ok >= BAR

        print(f"training a navigation policy from scratch (SAC, the thesis' room, speed A) until it reaches the goal "
              f"in ≥ {BAR:.0%} of {CHECK_EPISODES} selection episodes, at most {train_steps:,} env steps ...", flush=True)
        train = train_nav(cfg, out / "train", progress=False, tensorboard=False, probe=Probe(0.0, check))
        agent, _ = load_policy(out / "train", "nav")
        trained = evaluate_nav(agent, "nav-val", params, NAV_EPISODES, seed=NAV_SEED + seed)
        untrained = evaluate_nav(RandomActions(seed), "nav-val", params, NAV_EPISODES, seed=NAV_SEED + seed)
        for name, m in (("trained", trained), ("untrained (random actions)", untrained)):
            print(f"{name}: {NAV_EPISODES} nav-val episodes, reached the goal in {m['success']:.0%}, "
                  f"collision {m['collision']:.0%}", flush=True)
        summary["verdict"] = verdict(trained, untrained, train["env_steps"], train["wall_s"])
        print(summary["verdict"], flush=True)
        summary["train"] = {**{k: train[k] for k in ("episodes_run", "env_steps", "updates", "wall_s")}, "checks": checks}
        summary["validation"] = {name: {"map": "nav-val", "episodes": NAV_EPISODES, "seed": NAV_SEED + seed,
                                        **{k: m[k] for k in ("success", "collision")}}
                                 for name, m in (("trained", trained), ("untrained", untrained))}
    summary["wall_s"] = time.perf_counter() - start
    atomic_write_json(out / "summary.json", summary)
    print(f"wrote {out / 'summary.json'} ({summary['wall_s']:.0f} s)", flush=True)
    return summary
