"""``alongside bench train``: wall time until a policy first passes a quality bar, ours against
Stable-Baselines3's SAC on the same env, the same machine, one thread each.

What a user waits for is minutes until a policy works, not updates/s. Each (impl, task, seed)
trains in slices of ``slice_s`` seconds of training wall time; after every slice its current
policy is evaluated — outside the timed training, with the same evaluator and episodes for both
implementations — and the first slice whose policy passes the bar gives ``wall_s_to_bar`` (the
training wall time so far; null when the budget ran out first).

- ``nav``: `Navigation-v0` on nav-train at speed A, stc steps (the env SB3 reached 100 % on in
  docs/navigation.md); bar: ≥ 90 % success over ``nav_episodes`` nav-val episodes (goals cycling,
  starts jittered ±0.2 m / ±10°). Ours: the training loop (``train_nav``) with 8 worlds, SAC v2,
  with the learner settings of ``OURS["nav"]`` (two hidden layers of 64, lr 1e-3, one update per
  transition: docs/benchmarks.md measures why); SB3: ``SAC("MlpPolicy")`` on one env with the
  Table 3.1 hyperparameters (batch 128, lr 3e-4, γ 0.99, τ 0.01, 256 × 256, 2,000 random steps).
- ``attend``: the attending task of ``attend-fast`` (300-step episodes, collision −100, WSAS, each
  step at the spot earning 2 more); bar: ≥ 90 % of the 20 validation starts
  (``alongside.tasks.attend.VAL_STARTS``). Ours: ``train_attend`` with the laser CNN and ``OURS["attend"]``
  (attend-fast's lr 1e-3 and 3-step returns: ours is ``alongside train attend --preset
  attend-fast``); SB3: ``SAC("MlpPolicy")`` with the Table 3.1 hyperparameters and the same 1D
  CNN (``LaserEncoder``) as its features extractor. ``attend_budget`` (``--attend-budget S``): training seconds per
  attending case (default 2,400). ``attend_shield`` (``--attend-shield T``): both train, and are checked,
  behind the safety shield of that horizon (docs/attending.md).

Ours trains as one run whose policy is checked every ``slice_s`` of training time with its
clock stopped (``train.Probe``), its episodes going on across checks, as SB3's ``learn`` calls
continue theirs. ``sb3_ours_hp`` (``--sb3-ours-hp``) adds SB3 trained with ours' learner
settings (net width, lr, n-step returns through SB3's ``NStepReplayBuffer``; its update ratio is
one already), rows ``impl`` = ``sb3-ours-hp``: what
of the ratio is the settings and what the implementation.
Rows: ``impl`` (``alongside`` | ``sb3`` | ``sb3-ours-hp``), ``task``, ``seed``,
``wall_s_to_bar``, ``env_steps``, ``updates``, ``evaluations`` (success after each slice),
``hidden``, ``lr`` and ``n_step`` (the learner's);
``ratio_vs_sb3`` = {task: SB3's median time ÷ ours}, a missed bar counting as the budget (then
``ratio_is_lower_bound`` says so for that task; null when ours missed it too); with
``sb3_ours_hp`` also ``ratio_vs_sb3_ours_hp``, the same for that row.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import multiprocessing as mp

import numpy as np

__all__ = ["Budget", "BUDGETS", "run", "BAR"]

BAR = 0.9
IMPLS = ("alongside", "sb3")
# Ours' learner settings per task, on top of the Table 3.1 config both start from: a learning rate
# of 1e-3 (both tasks), for navigation's small task a narrow, fast network and one update per
# transition, for attending 3-step returns (docs/benchmarks.md, "bench train", and docs/agents.md
# measure each); SB3 keeps Table 3.1.
OURS: dict[str, dict[str, Any]] = {"nav": {"hidden": 64, "lr": 1e-3, "utd": 1.0}, "attend": {"lr": 1e-3, "n_step": 3}}
ATTEND_PRESET = "attend-fast"  # the attending task: its env; its learner settings are OURS["attend"]
TASKS = ("nav", "attend")


@dataclass(frozen=True)
class Budget:
    """How long each (impl, task, seed) may train, and how its bar is checked."""

    slice_s: dict  # task → training seconds between two checks
    budget_s: dict  # task → training seconds before giving up
    nav_episodes: int  # nav-val episodes per check
    attend_starts: int  # validation starts per check (the first n of VAL_STARTS)


BUDGETS = {
    "full": Budget(slice_s={"nav": 5.0, "attend": 60.0}, budget_s={"nav": 900.0, "attend": 2_400.0},
                   nav_episodes=30, attend_starts=20),
    # seconds: checks that the whole benchmark runs (tests); its numbers mean nothing
    "quick": Budget(slice_s={"nav": 3.0, "attend": 3.0}, budget_s={"nav": 6.0, "attend": 3.0},
                    nav_episodes=3, attend_starts=2),
}


def _nav_config(seed: int):
    from alongside.tasks.nav import NavTrainConfig

    return NavTrainConfig(speed="A", to=None, step="stc", episodes=1_000_000, num_envs=8, utd=0.5, algo="sac-v2",
                          eval_every=0, threads=1, seed=seed)


def _attend_config(seed: int, **changes):
    from alongside.tasks.attend import ATTEND_PRESETS, AttendTrainConfig

    # the preset's env with Table 3.1's learner (SB3's); ours sets OURS["attend"] on top
    return dataclasses.replace(ATTEND_PRESETS[ATTEND_PRESET], eval_every=0, threads=1, seed=seed,
                               **{"lr": AttendTrainConfig.lr, "hidden": AttendTrainConfig.hidden,
                                  "n_step": AttendTrainConfig.n_step, **changes})


def _check(task: str, agent, cfg, budget: Budget, episodes_run: int) -> float:
    """The bar's quantity for a policy ``agent`` (anything with ``act(obs, deterministic)``)."""
    from alongside.tasks.attend import attend_params, evaluate_attend
    from alongside.tasks.nav import evaluate_nav, nav_params

    if task == "nav":
        return evaluate_nav(agent, "nav-val", nav_params(cfg, final_speed=True), budget.nav_episodes,
                            seed=20_000)["success"]
    from alongside.tasks.attend import VAL_STARTS

    params = attend_params(cfg, final=True, episodes_run=episodes_run)
    return evaluate_attend(agent, params, VAL_STARTS[: budget.attend_starts], seed=20_000)["success"]


def _ours(task: str, seed: int, budget: Budget, folder: Path, **changes) -> dict[str, Any]:
    """Our training loop until the bar (``changes``: config fields to set): one run, its policy
    checked every ``slice_s`` of training time with the clock stopped (a :class:`Probe`), so
    its episodes go on across checks as SB3's do."""
    from alongside.training.loop import Probe
    from alongside.tasks.attend import train_attend
    from alongside.tasks.nav import train_nav

    changes = {**OURS[task], **changes, "time_limit": budget.budget_s[task]}  # a field given wins over OURS
    cfg = dataclasses.replace(_nav_config(seed), **changes) if task == "nav" else _attend_config(seed, **changes)
    evaluations: list[float] = []
    at_bar: list[float] = []

    def check(agent, counters: dict) -> bool:
        evaluations.append(_check(task, agent, cfg, budget, counters["episodes"]))
        if evaluations[-1] >= BAR:
            at_bar.append(counters["wall_s"])
        return bool(at_bar)

    train_fn = train_nav if task == "nav" else train_attend
    summary = train_fn(cfg, folder, progress=False, tensorboard=False, probe=Probe(budget.slice_s[task], check))
    if not at_bar and (not evaluations or summary["wall_s"] > budget.budget_s[task] - 1.0):
        from alongside.training.policies import load_policy

        agent, _ = load_policy(folder, task)  # the budget's last policy, checked like the others
        check(agent, {"episodes": summary["episodes_run"], "wall_s": summary["wall_s"]})
    return _row("alongside", task, seed, at_bar[0] if at_bar else None, summary, evaluations, cfg)


class _SB3Policy:
    """An SB3 model behind the ``act(obs, deterministic)`` the evaluators call."""

    def __init__(self, model) -> None:
        self.model = model

    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        return self.model.predict(obs, deterministic=deterministic)[0]


def _laser_extractor():
    """SB3 features extractor: the project's 1D laser CNN (Fig. 4.3) + the extra values."""
    import torch
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    from alongside.agents.networks import LaserEncoder

    class LaserCNN(BaseFeaturesExtractor):
        def __init__(self, observation_space, laser: int = 662, features: int = 64, seed: int = 0) -> None:
            extra = observation_space.shape[0] - laser
            super().__init__(observation_space, features + extra)
            g = torch.Generator().manual_seed(seed)
            self.laser, self.encoder = laser, LaserEncoder(laser, 1, features, generator=g)

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            return torch.cat([self.encoder(obs[:, : self.laser])[0], obs[:, self.laser:]], dim=1)

    return LaserCNN


def _sb3(task: str, seed: int, budget: Budget, ours_hp: bool = False, **changes) -> dict[str, Any]:
    """SB3's SAC in slices until the bar; ``ours_hp``: with ours' net width and learning rate."""
    import torch
    from stable_baselines3 import SAC as SB3SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger

    from alongside.envs.attending import AttendingEnv
    from alongside.envs.navigation import NavigationEnv
    from alongside.tasks.attend import attend_params
    from alongside.tasks.nav import nav_params

    torch.set_num_threads(1)
    cfg = _nav_config(seed) if task == "nav" else _attend_config(seed, **changes)
    if ours_hp:
        cfg = dataclasses.replace(cfg, **{k: v for k, v in OURS[task].items() if k in ("hidden", "lr", "n_step")})
    kwargs: dict[str, Any] = {"net_arch": [cfg.hidden, cfg.hidden]}  # Table 3.1: 256 × 256
    extra: dict[str, Any] = {}
    if cfg.n_step > 1:  # ours' n-step returns, through SB3's own n-step buffer
        from stable_baselines3.common.buffers import NStepReplayBuffer

        extra = {"replay_buffer_class": NStepReplayBuffer,
                 "replay_buffer_kwargs": {"n_steps": cfg.n_step, "gamma": cfg.gamma}}
    if task == "nav":
        env = NavigationEnv(map="nav-train", params=nav_params(cfg))
    else:
        env = AttendingEnv(map=cfg.map, params=attend_params(cfg))
        kwargs.update({"features_extractor_class": _laser_extractor(), "features_extractor_kwargs": {"seed": seed}})
    model = SB3SAC("MlpPolicy", env, batch_size=cfg.batch_size, learning_rate=cfg.lr, gamma=cfg.gamma, tau=cfg.tau,
                   buffer_size=cfg.buffer_size, learning_starts=cfg.learning_starts, policy_kwargs=kwargs,
                   seed=seed, device="cpu", verbose=0, **extra)
    model.set_logger(Logger(None, []))  # learn() would otherwise log to a new folder in /tmp

    class WallStop(BaseCallback):
        def __init__(self, seconds: float) -> None:
            super().__init__()
            self.seconds = seconds

        def _on_training_start(self) -> None:
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            return time.perf_counter() - self.t0 < self.seconds

    trained, evaluations = 0.0, []
    while trained < budget.budget_s[task]:
        step = min(budget.slice_s[task], budget.budget_s[task] - trained)
        start = time.perf_counter()
        model.learn(total_timesteps=10**9, callback=WallStop(step), reset_num_timesteps=False)
        trained += time.perf_counter() - start
        evaluations.append(_check(task, _SB3Policy(model), cfg, budget, env.task.episode_count))
        if evaluations[-1] >= BAR:
            break
    counts = {"env_steps": int(model.num_timesteps), "updates": int(model._n_updates)}
    passed = bool(evaluations) and evaluations[-1] >= BAR
    return _row("sb3-ours-hp" if ours_hp else "sb3", task, seed, trained if passed else None, counts, evaluations, cfg)


def _row(impl: str, task: str, seed: int, wall: float | None, counts: dict, evaluations: list, cfg) -> dict[str, Any]:
    return {"impl": impl, "task": task, "seed": seed, "wall_s_to_bar": None if wall is None else round(float(wall), 1),
            "env_steps": int(counts.get("env_steps", 0)), "updates": int(counts.get("updates", 0)),
            "evaluations": [round(float(e), 3) for e in evaluations], "hidden": cfg.hidden, "lr": cfg.lr,
            "n_step": cfg.n_step}


def _case(args: tuple) -> dict[str, Any]:
    impl, task, seed, budget, root, attend_shield = args
    from alongside.training.process import use_threads

    use_threads(1)
    changes = {"shield": attend_shield} if task == "attend" and attend_shield is not None else {}
    if impl in ("sb3", "sb3-ours-hp"):
        return _sb3(task, seed, budget, ours_hp=impl == "sb3-ours-hp", **changes)
    return _ours(task, seed, budget, Path(root) / f"{task}_s{seed}", **changes)


def run(quick: bool = False, seeds: int = 3, tasks: tuple[str, ...] = TASKS, jobs: int = 2,
        attend_shield: float | None = None, sb3_ours_hp: bool = False,
        attend_budget: float | None = None) -> dict[str, Any]:
    """Every (impl, task, seed), ``jobs`` at once (each pair of ours and SB3 side by side, so a
    neighbour's load hits both alike); returns the JSON-able result. ``attend_shield``: the
    attending cases train and are checked behind the safety shield of that horizon (s);
    ``sb3_ours_hp``: SB3 also trains with ours' learner settings (rows ``sb3-ours-hp``);
    ``attend_budget``: training seconds per attending case (None: the budget's)."""
    unknown = sorted(set(tasks) - set(TASKS))
    if unknown:
        raise ValueError(f"bench train --tasks {','.join(tasks)}: unknown {unknown}. Fix: use nav, attend or both.")
    if seeds < 1 or jobs < 1:
        raise ValueError("bench train: --seeds and --jobs must be ≥ 1.")
    if attend_shield is not None and not (math.isfinite(attend_shield) and attend_shield > 0):
        raise ValueError(f"bench train --attend-shield {attend_shield}: must be > 0 s. Fix: use e.g. 1.5, or leave it out.")
    if attend_budget is not None and not (math.isfinite(attend_budget) and attend_budget > 0):
        raise ValueError(f"bench train --attend-budget {attend_budget}: must be > 0 s. Fix: use e.g. 1200, or leave it out.")
    budget = BUDGETS["quick" if quick else "full"]
    if attend_budget is not None:
        budget = dataclasses.replace(budget, budget_s={**budget.budget_s, "attend": float(attend_budget)})
    with tempfile.TemporaryDirectory(prefix="bench-train-") as root:
        impls = IMPLS + (("sb3-ours-hp",) if sb3_ours_hp else ())
        cases = [(impl, task, seed, budget, root, attend_shield) for task in tasks for seed in range(seeds)
                 for impl in impls]
        start = time.perf_counter()
        if jobs == 1:
            rows = [_case(c) for c in cases]
        else:
            with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
                rows = list(pool.map(_case, cases))

    def ratios(baseline: str) -> tuple[dict, dict]:
        ratio, lower = {}, {}
        for task in tasks:
            def median(impl: str) -> float:  # a missed bar counts as never (inf)
                return statistics.median([math.inf if r["wall_s_to_bar"] is None else r["wall_s_to_bar"]
                                          for r in rows if r["impl"] == impl and r["task"] == task])

            ours, sb3 = median("alongside"), median(baseline)
            lower[task] = math.isinf(sb3)  # SB3 missed it: its budget stands for its time
            ratio[task] = None if math.isinf(ours) else round(min(sb3, budget.budget_s[task]) / ours, 2)
        return ratio, lower

    ratio, lower = ratios("sb3")
    extra = {}
    if sb3_ours_hp:
        extra["ratio_vs_sb3_ours_hp"], extra["ratio_vs_sb3_ours_hp_is_lower_bound"] = ratios("sb3-ours-hp")
    return {"benchmark": "train", "bar": BAR, "quick": quick, "attend_shield": attend_shield,
            "budget": dataclasses.asdict(budget),
            "wall_s": round(time.perf_counter() - start, 1), "rows": rows, "ratio_vs_sb3": ratio,
            "ratio_is_lower_bound": lower, **extra}


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--tasks", default="nav,attend")
    parser.add_argument("--jobs", type=int, default=2)
    a = parser.parse_args()
    print(json.dumps(run(a.quick, a.seeds, tuple(t for t in a.tasks.split(",") if t), a.jobs), indent=2))
