"""SACStack: R runs as one stacked model take the same steps as R separate agents."""

import numpy as np
import pytest
import torch
from gymnasium import spaces

from alongside.agents import SAC, ObsLayout, SACConfig, SACStack
from alongside.agents.replay import Batch

CNN = ObsLayout(laser=662, extra=5)


def agent(variant, layout, obs_dim, seed, encoder="cnn", **kw):
    cfg = SACConfig(variant=variant, matmul_dtype="float32", laser_encoder=encoder, hidden=64,
                    laser_features=32 if encoder == "cnn" else 30, **kw)
    return SAC(spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32), spaces.Box(-1, 1, (2,), np.float32), cfg,
               layout=layout, seed=seed)


def batches(obs_dim, seed, n=4, size=24):
    g = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        arrays = (g.uniform(0, 5, (size, obs_dim)), g.uniform(-1, 1, (size, 2)), g.normal(size=size),
                  g.uniform(0, 5, (size, obs_dim)), g.random(size) < 0.2, np.zeros(size))
        out.append(Batch(*(torch.from_numpy(np.asarray(a, np.float32)) for a in arrays)))
    return out


@pytest.mark.parametrize("variant", ["v1", "v2"])
@pytest.mark.parametrize("layout,obs_dim,encoder", [(None, 14, "cnn"), (CNN, 667, "cnn"), (CNN, 667, "sectors")],
                         ids=["mlp", "laser-cnn", "sectors"])
def test_runs_in_a_stack_take_the_steps_they_take_alone(variant, layout, obs_dim, encoder):
    seeds = (3, 4, 5)
    alone = [agent(variant, layout, obs_dim, s, encoder) for s in seeds]
    stacked = [agent(variant, layout, obs_dim, s, encoder) for s in seeds]
    stack = SACStack(stacked)
    data = [batches(obs_dim, 10 + i) for i in range(len(seeds))]
    losses_alone = [[a.update(b) for b in runs] for a, runs in zip(alone, data)]
    losses_stack = [stack.update([runs[k] for runs in data]) for k in range(len(data[0]))]
    for i in range(len(seeds)):
        for k, row in enumerate(losses_alone[i]):
            for key, value in row.items():
                assert losses_stack[k][i][key] == pytest.approx(value, rel=1e-4, abs=1e-5), (i, k, key)
    obs = np.random.default_rng(0).uniform(0, 5, (len(seeds), 7, obs_dim)).astype(np.float32)
    acts = stack.act(list(obs))  # acting noise from each run's own generator, as alone
    for i, a in enumerate(alone):
        np.testing.assert_allclose(acts[i], a.act(obs[i]), atol=1e-5)
    stack.sync()  # the weights, moments, α and counts go back into the agents
    for a, s in zip(alone, stacked):
        assert s.updates == a.updates == 4
        for (name, p), q in zip(a.critic.named_parameters(), s.critic.parameters()):
            torch.testing.assert_close(q, p, rtol=1e-4, atol=1e-5, msg=name)
        sd_a, sd_s = a.state_dict(), s.state_dict()
        for m_a, m_s in zip(sd_a["optimizers"]["actor"]["exp_avg_sq"], sd_s["optimizers"]["actor"]["exp_avg_sq"]):
            torch.testing.assert_close(m_s, m_a, rtol=1e-3, atol=1e-9)
        assert float(sd_s["log_alpha"]) == pytest.approx(float(sd_a["log_alpha"]), abs=1e-6)


def test_a_synced_stack_goes_on_where_it_stopped():
    """sync, then a new stack from the same agents, continues as the old one would have."""
    data = [batches(14, 20 + i, n=6) for i in range(2)]
    one = SACStack([agent("v2", None, 14, s) for s in (1, 2)])
    for k in range(6):
        ref = one.update([d[k] for d in data])
    agents = [agent("v2", None, 14, s) for s in (1, 2)]
    two = SACStack(agents)
    for k in range(3):
        two.update([d[k] for d in data])
    two.sync()
    three = SACStack(agents)
    for k in range(3, 6):
        out = three.update([d[k] for d in data])
    for r, o in zip(ref, out):
        assert o == pytest.approx(r, rel=1e-5, abs=1e-6)


def test_only_runs_of_one_architecture_stack():
    with pytest.raises(ValueError, match="same SACConfig"):
        SACStack([agent("v1", None, 14, 0), agent("v2", None, 14, 1)])
    with pytest.raises(ValueError, match="same SACConfig"):
        SACStack([agent("v2", None, 14, 0), agent("v2", None, 14, 1, lr=1e-3)])
    ahead = agent("v2", None, 14, 1)
    ahead.update(batches(14, 0, n=1)[0])
    with pytest.raises(ValueError, match="different numbers of updates"):
        SACStack([agent("v2", None, 14, 0), ahead])
    stack = SACStack([agent("v2", None, 14, 0), agent("v2", None, 14, 1)])
    with pytest.raises(ValueError, match="one batch per run"):
        stack.update(batches(14, 0, n=1))
