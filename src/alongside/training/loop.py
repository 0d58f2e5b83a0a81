"""The one training loop of every task (a :class:`~alongside.training.spec.TaskSpec`): vector
envs, curricula, periodic evaluation, CSV and TensorBoard logs, a progress bar, atomic
checkpoints and resume after a kill.

A run lives in one folder:
    config.json      the task's training config (a rerun with other values is refused)
    meta.json        seed, git revision, start time
    episodes.csv     one row per finished training episode
    eval.csv         one row per evaluation round
    checkpoint.pt    everything needed to resume (agent, optimizers, replay, curriculum, RNGs)
    policy.pt        the final agent (what ``alongside eval`` and ``render`` load)
    summary.json     the run's figures when it ends
    tb/              TensorBoard scalars
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

from alongside.agents import SAC, NStepWriter, ReplayBuffer
from alongside.limits import check_count
from alongside.training.agents import init_actor_delay, load_agent_state
from alongside.training.checkpoint import atomic_write_json, atomic_write_text, load_checkpoint, np_to_torch, save_checkpoint, torch_to_np
from alongside.training.config import config_from_json
from alongside.training.learner import Learner, stack_group
from alongside.training.lock import folder_lock
from alongside.training.logs import EVAL_COLUMNS, CsvLog, LogProgress
from alongside.training.process import StopRequest, TrainingInterrupted, git_revision, use_threads
from alongside.training.spec import TaskSpec

__all__ = ["train", "train_many", "Probe"]



def _random_actions(space, rng: np.random.Generator, n: int) -> np.ndarray:
    """n uniform random actions of a single-world space: Box(-1, 1, (A,)) or Discrete(k)."""
    if isinstance(space, gym.spaces.Discrete):
        return rng.integers(0, int(space.n), n).astype(np.int64)
    return rng.uniform(-1, 1, (n, *space.shape)).astype(np.float32)


def train(spec: TaskSpec, cfg, out: str | Path, *, progress: bool = True, tensorboard: bool = True,
          stop_after_episodes: int | None = None, probe: "Probe | None" = None) -> dict[str, Any]:
    """Train (or resume) a run of ``spec``'s task in ``out``; returns the summary.

    ``stop_after_episodes`` ends this call early (a checkpoint is written), as a kill would; the
    run resumes on the next call. ``probe`` looks at the policy every so often with the clock
    stopped and may end the run (:class:`Probe`).
    """
    return train_many(spec, [cfg], [out], progress=progress, tensorboard=tensorboard,
                      stop_after_episodes=stop_after_episodes, probes=[probe])[0]


@dataclass(frozen=True)
class Probe:
    """Every ``every_s`` seconds of a run's training time (its ``charged_s``), ``check(agent,
    counters)`` is called with the run's clock stopped, so neither its wall time nor its time limit
    counts the check; a true result ends the run there, as its last episode would (policy.pt and
    summary.json are written). The episodes in flight go on across checks, unlike a run resumed in
    slices. In ``train_many`` a check stops only its own run's clock. ``bench train`` checks a
    policy against its bar this way."""

    every_s: float
    check: Callable[[Any, dict], bool]


def train_many(spec: TaskSpec, cfgs: list, outs: list, *, progress: bool = True, tensorboard: bool = True,
               stop_after_episodes: int | None = None, stack: bool = True,
               probes: list["Probe | None"] | None = None) -> list[dict[str, Any]]:
    """Train (or resume) several runs of ``spec``'s task in one process; returns their summaries.

    Every run keeps its own folder, envs, replay buffer, generators, logs and checkpoints, exactly
    as ``train`` alone would write them. Runs of one :func:`stack_group` (the seeds of a row, the
    rows of a table) step in lockstep and their SAC agents update as one stacked model
    (:class:`~alongside.agents.stack.SACStack`): one batched pass of every network for all of
    them. ``stack=False`` steps the runs in lockstep but updates each agent on its own (for
    comparison). ``probes``: one :class:`Probe` (or None) per run.

    A run's time limit counts its share of the process: the wall time divided by the number of
    runs training in it at the moment (``charged_s`` in its counters), so a run in a stack gets
    at least the compute it would get alone within its limit; ``wall_s`` stays the wall time."""
    if len(cfgs) != len(outs) or not cfgs:
        raise ValueError("train_many: give one out folder per config (and at least one run)")
    probes = probes or [None] * len(cfgs)
    if len(probes) != len(cfgs):
        raise ValueError("train_many: give one probe (or None) per config")
    if len({str(Path(o).resolve()) for o in outs}) != len(outs):
        raise ValueError(f"train_many: two runs share a folder ({[str(o) for o in outs]}). Fix: one --out per run.")
    threads = {c.threads for c in cfgs}
    if len(threads) > 1:
        raise ValueError(f"train_many: the runs ask for different thread counts {sorted(map(str, threads))}; one "
                         "process has one. Fix: give them the same 'threads'.")
    stop = StopRequest().install()
    try:
        return _drive(spec, cfgs, [Path(o) for o in outs], stop, progress=progress, tensorboard=tensorboard,
                      stop_after_episodes=stop_after_episodes, stack=stack, probes=probes)
    finally:
        stop.uninstall()


def _drive(spec: TaskSpec, cfgs: list, outs: list[Path], stop: "StopRequest", *, progress: bool,
           tensorboard: bool, stop_after_episodes: int | None, stack: bool,
           probes: list) -> list[dict[str, Any]]:
    """Step every run's loop (``_run_loop``, a generator) in lockstep: each vector step a run asks
    for actions, then for updates; the runs of one group are served together."""
    use_threads(cfgs[0].threads)
    results: dict[int, dict[str, Any]] = {}
    agents: dict[int, Any] = {}
    loops: dict[int, Any] = {}
    requests: dict[int, tuple] = {}
    groups: dict[tuple, list[int]] = {}
    learners: dict[int, Learner] = {}  # run → its group's learner
    position = 0
    for i, (cfg, out) in enumerate(zip(cfgs, outs)):
        loop = _run_loop(spec, cfg, out, stop, progress=progress, tensorboard=tensorboard,
                         stop_after_episodes=stop_after_episodes, position=position,
                         sync=lambda i=i: learners[i].sync(), share=lambda: max(1, len(loops)),
                         probe=probes[i])
        first = next(loop)
        if first[0] == "done":  # finished before: nothing to train
            results[i] = first[1]
            continue
        agents[i] = first[1]
        learners[i] = Learner([i], agents, False)  # alone until the groups are formed
        try:
            requests[i] = next(loop)
        except StopIteration as end:  # nothing left to train (e.g. resumed at its last episode)
            results[i] = end.value
            continue
        loops[i] = loop
        position += 1
        groups.setdefault((stack_group(cfg), agents[i].updates if isinstance(agents[i], SAC) else 0), []).append(i)
    for runs in groups.values():
        learner = Learner(runs, agents, stack)
        for i in runs:
            learners[i] = learner
    last_ckpt = time.perf_counter()
    interrupted: TrainingInterrupted | None = None

    def send(i: int, value: Any) -> None:
        """Hand run i its answer; a run that ends leaves its group's stack."""
        nonlocal interrupted
        try:
            requests[i] = loops[i].send(value)
            return
        except StopIteration as end:
            results[i] = end.value
        except TrainingInterrupted as exc:  # the others still write their checkpoints
            interrupted = interrupted or exc
            results[i] = {"interrupted": True}
        loops.pop(i)
        requests.pop(i, None)
        learners[i].set_runs([r for r in learners[i].runs if r != i])

    def active_learners() -> list[Learner]:
        return list({id(lr): lr for i, lr in learners.items() if i in loops}.values())

    while loops:
        # 1) actions: every run is at its "act" request
        for learner in active_learners():
            want = {i: requests[i][1] for i in learner.runs if requests[i][1] is not None}
            acts = learner.act(want) if want else {}
            for i in list(learner.runs):
                send(i, acts.get(i))
        if not loops:
            break
        # 2) updates: every run still going is at its "update" request
        due = time.perf_counter() - last_ckpt >= min(cfgs[i].checkpoint_every for i in loops)
        if due:
            last_ckpt = time.perf_counter()
        for learner in active_learners():
            asked = {i: requests[i][1:] for i in learner.runs if requests[i][1] > 0}
            served = learner.update(asked) if asked else {}
            for i in list(learner.runs):
                send(i, (*served.get(i, (0, {})), due))
    if interrupted is not None:
        raise interrupted
    return [results[i] for i in range(len(cfgs))]


def _run_loop(spec: TaskSpec, cfg, out: Path, stop: "StopRequest", *, progress: bool, tensorboard: bool,
              stop_after_episodes: int | None, position: int, sync: Callable[[], None],
              share: Callable[[], int] = lambda: 1, probe: "Probe | None" = None):
    """One run's training loop as a generator (driven by ``_drive``). Yields ("agent", agent)
    once, then per vector step ("act", obs or None) — sent back the actions (None: the run drew
    random ones itself) — and ("update", k, updates so far, buffer, batch size, stop check) —
    sent back (updates done, last losses, checkpoint due). Returns the summary; yields
    ("done", summary) first when the run had finished before. ``sync`` brings the agent's
    weights up to date (a stacked learner trains them elsewhere) before it is read; ``share``
    says how many runs share the process now (the time limit counts wall time / share);
    ``probe``: see :class:`Probe`."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file. Fix: choose a folder for the run.")
    ckpt_path, summary_path = out / "checkpoint.pt", out / "summary.json"
    saved = _saved_config(spec, cfg, out)
    if saved == cfg and summary_path.exists():
        done = json.loads(summary_path.read_text())
        print(f"{out}: this run finished before ({done.get('episodes_run')} episodes); nothing to do. To train it "
              "longer, give a higher --episodes or --time-limit.", file=sys.stderr)
        yield ("done", done)
        return done
    seeds = np.random.SeedSequence(cfg.seed).spawn(4)
    # everything that can refuse the settings runs before anything is written: the env (a bad map
    # or sub-policy), the evaluation map, the agent and its replay buffer (their sizes), its start
    env = spec.make_env(cfg)
    _check_eval_map(spec, cfg)
    agent = spec.make_agent(cfg, env.single_observation_space, env.single_action_space,
                            int(seeds[0].generate_state(1)[0]))
    check_count("--buffer-size", cfg.buffer_size, per_item=4 * (2 * env.single_observation_space.shape[0] + 8),
                what="transitions", example=100_000)
    buffer = ReplayBuffer(env.single_observation_space, env.single_action_space, cfg.buffer_size,
                          rng=np.random.Generator(np.random.PCG64(seeds[1])))
    if not ckpt_path.exists() and spec.init_agent is not None:
        spec.init_agent(cfg, agent)
    with folder_lock(out, f"train {spec.kind}"):
        # another process may have started this run between the check above and the lock
        return (yield from _train_locked(spec, cfg, out, stop, env, agent, buffer, seeds, _saved_config(spec, cfg, out),
                                         progress=progress, tensorboard=tensorboard,
                                         stop_after_episodes=stop_after_episodes, position=position, sync=sync,
                                         share=share, probe=probe))


def _saved_config(spec: TaskSpec, cfg, out: Path):
    """The config a run folder holds (None: none yet); refused when it is another run's."""
    cfg_path = out / "config.json"
    saved = config_from_json(cfg_path, spec.config_cls) if cfg_path.exists() else None
    if saved is not None and saved != cfg:
        diff = {f.name: (getattr(saved, f.name), getattr(cfg, f.name)) for f in dataclasses.fields(cfg)
                if getattr(saved, f.name) != getattr(cfg, f.name)}
        if not _continues(saved, cfg, diff, out / "summary.json", out / "checkpoint.pt"):
            raise ValueError(f"{cfg_path}: the run folder holds a run with other settings {diff} (saved, asked). "
                             "Fix: use a new --out, or the same settings to resume (a finished run continues when "
                             "only --episodes or --time-limit is raised).")
    return saved


def _check_eval_map(spec: TaskSpec, cfg) -> None:
    """The periodic evaluation's map loads (a bad --eval-map fails now, not at the first round)."""
    name = getattr(cfg, "eval_map", None)
    if not isinstance(name, str) or not getattr(cfg, "eval_every", 0):
        return
    from alongside.sim.maps import load_map
    from alongside.sim.procgen import eval_rooms

    try:
        rooms = eval_rooms(name, spec.kind, 1)
        if isinstance(rooms, str):
            load_map(rooms)
    except ValueError as exc:
        raise ValueError(f"--eval-map {name}: {exc}") from None


def _train_locked(spec: TaskSpec, cfg, out: Path, stop: "StopRequest", env, agent, buffer, seeds, saved, *,
                  progress: bool, tensorboard: bool, stop_after_episodes: int | None, position: int,
                  sync: Callable[[], None], share: Callable[[], int], probe: "Probe | None"):
    """The rest of ``_run_loop``, with the run folder's lock held: the files are written here."""
    cfg_path, ckpt_path, summary_path = out / "config.json", out / "checkpoint.pt", out / "summary.json"
    if saved != cfg:
        atomic_write_json(cfg_path, dataclasses.asdict(cfg))
    if not (out / "meta.json").exists():
        atomic_write_text(out / "meta.json", json.dumps({"seed": cfg.seed, "git": git_revision(),
                                                         "started": time.strftime("%Y-%m-%dT%H:%M:%S")}, indent=2))
    summary_path.unlink(missing_ok=True)  # a continued run is not finished any more
    nstep = NStepWriter(buffer, cfg.n_step, cfg.gamma, cfg.num_envs)  # n = 1: straight into the buffer
    explore = np.random.Generator(np.random.PCG64(seeds[2]))
    counters = {"episodes": 0, "env_steps": 0, "updates": 0, "wall_s": 0.0, "charged_s": 0.0, "evals": 0,
                "stalled": False, "best_score": -math.inf}
    recent: deque = deque(maxlen=100)
    ep_rows = eval_rows = None
    if ckpt_path.exists():
        ck = load_checkpoint(ckpt_path, kind=f"{spec.kind}-train")
        load_agent_state(agent, ck, ckpt_path)
        buffer.load_state_dict(torch_to_np(ck["buffer"]))
        if "nstep" in ck:  # the transitions waiting for their n steps, stored as cut: their episodes restart
            nstep.load_state_dict(torch_to_np(ck["nstep"]))
            nstep.flush()
        explore.bit_generator.state = ck["explore_rng"]
        counters.update({"charged_s": ck["counters"]["wall_s"], **ck["counters"]})  # older files: wall time
        recent.extend(ck["recent"])
        env.task.load_curriculum_state(ck["curriculum"])
        env.task.episode_count -= cfg.num_envs  # the episodes in flight at the checkpoint restart now
        for b, st in enumerate(ck["world_rngs"]):
            env.task.gens[b].bit_generator.state = st
        env.task.state.rng[:] = torch_to_np(ck["kernel_rng"])
        ep_rows, eval_rows = ck["csv_rows"], ck["eval_rows"]
        obs, _ = env.reset()
    else:
        obs, _ = env.reset(seed=int(seeds[3].generate_state(1)[0] % 2**31))
    episodes_csv = CsvLog(out / "episodes.csv", spec.columns, ep_rows)
    eval_csv = CsvLog(out / "eval.csv", EVAL_COLUMNS, eval_rows)
    writer = None
    if tensorboard:
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(str(out / "tb"), purge_step=counters["episodes"])

    def checkpoint() -> None:
        sync()
        episodes_csv.flush()
        eval_csv.flush()
        save_checkpoint(ckpt_path, {
            "kind": f"{spec.kind}-train", "config": json.dumps(dataclasses.asdict(cfg)),
            "agent": agent.state_dict(), "buffer": np_to_torch(buffer.state_dict()),
            "nstep": np_to_torch(nstep.state_dict()),
            "explore_rng": explore.bit_generator.state, "counters": dict(counters), "recent": list(recent),
            "curriculum": env.task.curriculum_state(),
            "world_rngs": [g.bit_generator.state for g in env.task.gens],
            "kernel_rng": np_to_torch(env.task.state.rng.copy()),
            "csv_rows": episodes_csv.rows, "eval_rows": eval_csv.rows,
        })

    def close() -> None:
        for f in (episodes_csv, eval_csv, bar, writer):
            if f is not None:
                f.close()

    bar = None
    if progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=cfg.episodes, initial=counters["episodes"], unit="ep", dynamic_ncols=True,
                   position=position, desc=out.name if position else None)
    elif progress:  # a log file, not a terminal: a plain line now and then, not a redrawn bar
        bar = LogProgress(cfg.episodes, counters["episodes"], label=out.name if position else "")
    start_wall = time.perf_counter() - counters["wall_s"]
    pending_updates = 0.0
    next_eval = (counters["evals"] + 1) * cfg.eval_every if cfg.eval_every else None
    stop_at = None if stop_after_episodes is None else counters["episodes"] + stop_after_episodes
    losses: dict[str, float] = {}
    stop.running = True  # from here a signal asks for a checkpoint at the next step
    yield ("agent", agent)

    clock = [time.perf_counter()]
    next_probe = None if probe is None else counters["charged_s"] + probe.every_s

    def out_of_time() -> bool:
        now = time.perf_counter()
        counters["charged_s"] += (now - clock[0]) / share()
        clock[0] = now
        return cfg.time_limit is not None and counters["charged_s"] >= cfg.time_limit

    def stop_check() -> bool:
        return out_of_time() or stop.signal is not None

    while counters["episodes"] < cfg.episodes and not counters["stalled"]:
        if stop.signal is not None:  # Ctrl-C or SIGTERM: keep everything, say how to resume
            counters["wall_s"] = time.perf_counter() - start_wall
            checkpoint()
            close()
            raise TrainingInterrupted(stop.signal, out, counters["episodes"])
        learning = len(buffer) >= cfg.learning_starts
        # a run started from another's networks collects with that policy from the first step
        actions = yield ("act", obs if learning or getattr(cfg, "init", None) else None)
        if actions is None:
            actions = _random_actions(env.single_action_space, explore, cfg.num_envs)
        elif getattr(cfg, "init_noise", 0.0) and counters["updates"] < init_actor_delay(cfg):
            # while only the critics learn: actions round the loaded policy's, so that they learn how
            # the value changes with the action there (the actor then follows that slope)
            actions = np.clip(actions + explore.normal(0.0, cfg.init_noise, np.shape(actions)), -1.0, 1.0)
        next_obs, reward, term, trunc, info = env.step(actions)
        done = term | trunc
        real_next = np.where(done[:, None], info["final_obs"], next_obs) if done.any() else next_obs
        nstep.add(obs, actions, reward, real_next, term, trunc)
        obs = next_obs
        counters["env_steps"] += cfg.num_envs
        ended_steps = 0
        if done.any():
            ep = info["episode"]
            for b in np.nonzero(done)[0]:
                counters["episodes"] += 1
                ended_steps += int(ep["steps"][b])
                episodes_csv.write({"episode": counters["episodes"], "world": b, "env_steps": counters["env_steps"],
                                    "wall_s": time.perf_counter() - start_wall, **spec.row(env, ep, b)})
                recent.append((bool(ep["success"][b]), float(ep["time_to_goal"][b])))
                if ep["stall"][b] and spec.stall_ends_run(cfg):
                    counters["stalled"] = True
            rate = float(np.mean([s for s, _ in recent]))
            ttg = [t for s, t in recent if s]
            if bar is not None:
                bar.update(int(done.sum()))
                bar.set_postfix(success=f"{rate:.2f}", ttg=f"{np.mean(ttg):.1f}s" if ttg else "-")
            if writer is not None:
                writer.add_scalar("train/success_rate_100", rate, counters["episodes"])
                writer.add_scalar("train/return", float(ep["return"][done].mean()), counters["episodes"])
                if ttg:
                    writer.add_scalar("train/time_to_goal_100", float(np.mean(ttg)), counters["episodes"])
        # Updates (SPEC §5): the thesis' schedule, or every k vector steps at a chosen ratio.
        asked = 0
        if len(buffer) >= max(cfg.learning_starts, cfg.batch_size):
            if cfg.schedule == "episode":
                pending_updates += ended_steps
            elif counters["env_steps"] // cfg.num_envs % cfg.update_every == 0:
                pending_updates += cfg.utd * cfg.num_envs * cfg.update_every
            asked = int(pending_updates)
        # the time limit (and a stop request) hold inside a long round of updates too
        n_done, new_losses, ckpt_due = yield ("update", asked, counters["updates"], buffer, cfg.batch_size, stop_check)
        if asked:
            counters["updates"] += n_done
            pending_updates = pending_updates - n_done if n_done == asked else 0.0
            losses = new_losses or losses
            if writer is not None and losses and counters["updates"] % 1000 < 8:
                for k, v in losses.items():
                    writer.add_scalar(f"loss/{k}", v, counters["updates"])
        if next_eval is not None and counters["episodes"] >= next_eval:
            sync()
            counters["evals"] += 1
            next_eval = (counters["evals"] + 1) * cfg.eval_every
            ev = spec.evaluate(agent, cfg, env, 10_000 + counters["evals"])
            eval_csv.write({"episode": counters["episodes"], "env_steps": counters["env_steps"],
                            "wall_s": time.perf_counter() - start_wall, **ev})
            if writer is not None:
                writer.add_scalar("eval/success", ev["success"], counters["episodes"])
            # keep the best policy so far (SB3's EvalCallback keeps best_model): judged on the
            # periodic rounds' selection episodes, never on the set a report quotes; only once the
            # curricula that change the task (VIS, clutter) are complete
            score = ev["success"] - ev["collision"]
            if counters["episodes"] >= spec.best_from(cfg) and score > counters["best_score"]:
                counters["best_score"] = score
                save_checkpoint(out / "best.pt", {"kind": f"{spec.kind}-policy", "config": json.dumps(dataclasses.asdict(cfg)),
                                                  "agent": agent.state_dict(), "episodes_run": counters["episodes"],
                                                  "eval": {k: float(v) for k, v in ev.items() if isinstance(v, (int, float))}})
        counters["wall_s"] = time.perf_counter() - start_wall
        if out_of_time():
            break
        if next_probe is not None and counters["charged_s"] >= next_probe:
            sync()
            paused = time.perf_counter()
            passed = probe.check(agent, dict(counters))
            paused = time.perf_counter() - paused
            start_wall += paused  # the check is not training time
            clock[0] += paused
            next_probe += probe.every_s
            if passed:
                break
        if ckpt_due:
            checkpoint()
        if stop_at is not None and counters["episodes"] >= stop_at:
            checkpoint()
            close()
            return {"interrupted": True, **counters}
    checkpoint()  # kept: a finished run can be continued with a higher --episodes or --time-limit
    close()
    save_checkpoint(out / "policy.pt", {"kind": f"{spec.kind}-policy", "config": json.dumps(dataclasses.asdict(cfg)),
                                        "agent": agent.state_dict(), "episodes_run": counters["episodes"]})
    rate = float(np.mean([s for s, _ in recent])) if recent else 0.0
    ttg = [t for s, t in recent if s]
    summary = {"episodes_run": counters["episodes"], "env_steps": counters["env_steps"], "updates": counters["updates"],
               "wall_s": counters["wall_s"], "stalled": bool(counters["stalled"]),
               "train_success_last100": rate, "train_time_to_goal_last100_s": float(np.mean(ttg)) if ttg else None,
               "git": git_revision(), "seed": cfg.seed}
    atomic_write_json(out / "summary.json", summary)
    return summary


def _continues(saved, cfg, diff: dict, summary_path: Path, ckpt_path: Path) -> bool:
    """A finished run asked for more episodes or a longer time limit, nothing else changed."""
    if not (summary_path.exists() and ckpt_path.exists()) or not set(diff) <= {"episodes", "time_limit"}:
        return False
    if "episodes" in diff and cfg.episodes < saved.episodes:
        return False
    if "time_limit" in diff and cfg.time_limit is not None and (saved.time_limit is None
                                                                 or cfg.time_limit < saved.time_limit):
        return False
    return True
