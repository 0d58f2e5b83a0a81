"""Recording a simulated following run as deployment must reproduce it."""

import numpy as np


def record_steps(task, meta, snap, keys, steps: int, every: int) -> dict:
    """Every ``every``-th of ``steps`` steps of ``task`` driven by the meta-agent's greedy choice
    (until an episode ends): ``snap()``'s values before the step, then the command it executed,
    concatenated under ``keys`` (the last one the command's)."""
    rec = {k: [] for k in keys}
    obs = task.observe()
    for t in range(steps):
        idx = meta.act(obs, deterministic=True)
        before = snap()
        obs, _, term, trunc, _ = task.step(idx)
        if t % every == 0:
            for k, v in zip(keys, (*before, task.prev_cmd.copy())):
                rec[k].append(v)
        if (term | trunc).any():
            break
    return {k: np.concatenate(v) for k, v in rec.items()}
