"""Double DQN: the target's known value, ε schedule, target copies, determinism, resume, and a
5-state chain it must learn."""

import numpy as np
import pytest
import torch
from gymnasium import spaces

from alongside.agents import DoubleDQN, DQNConfig, ReplayBuffer, double_dqn_target
from alongside.agents.dqn import linear_epsilon, td_loss

S = 5  # chain states, one-hot observations
OBS = spaces.Box(0.0, 1.0, (S,), np.float32)
ACT = spaces.Discrete(2)  # 0: left, 1: right
SMALL = dict(hidden=32, batch_size=16)


def test_double_dqn_target_known_value_differs_from_plain_max():
    r = torch.tensor([1.0, 1.0])
    terminated = torch.tensor([0.0, 1.0])
    q_next_online = torch.tensor([[1.0, 5.0, 2.0], [1.0, 5.0, 2.0]])  # online picks a' = 1
    q_next_target = torch.tensor([[10.0, 3.0, 20.0], [10.0, 3.0, 20.0]])
    y = double_dqn_target(r, terminated, q_next_online, q_next_target, gamma=0.5)
    torch.testing.assert_close(y, torch.tensor([1.0 + 0.5 * 3.0, 1.0]))
    plain_max = r + 0.5 * (1 - terminated) * q_next_target.max(1).values
    assert plain_max[0].item() == 11.0 != y[0].item()


def test_td_losses():
    q, y = torch.tensor([0.0, 3.0]), torch.tensor([0.5, 0.0])
    assert td_loss(q, y, "mse").item() == pytest.approx((0.25 + 9.0) / 2)
    assert td_loss(q, y, "huber").item() == pytest.approx((0.5 * 0.25 + 2.5) / 2)


def test_linear_epsilon_schedule():
    assert linear_epsilon(0, 1.0, 0.1, 100) == 1.0
    assert linear_epsilon(50, 1.0, 0.1, 100) == pytest.approx(0.55)
    assert linear_epsilon(10_000, 1.0, 0.1, 100) == pytest.approx(0.1)


def test_act_is_epsilon_greedy_and_advances_the_schedule():
    agent = DoubleDQN(OBS, ACT, DQNConfig(eps_start=1.0, eps_end=0.0, eps_decay_steps=100,
                                          **SMALL), seed=0)  # fmt: skip
    obs = np.tile(np.eye(S, dtype=np.float32)[:1], (100, 1))
    greedy = agent.act(obs, deterministic=True)
    assert agent.env_steps == 0 and np.all(greedy == greedy[0])
    explored = agent.act(obs)  # ε = 1: uniform random actions
    assert agent.env_steps == 100 and agent.epsilon == 0.0
    assert 20 < (explored == 1).sum() < 80
    np.testing.assert_array_equal(agent.act(obs), greedy)  # ε = 0: greedy


def test_target_net_is_hard_copied_every_c_updates():
    agent = DoubleDQN(OBS, ACT, DQNConfig(target_update_every=3, lr=1e-2, **SMALL), seed=0)
    buf = _chain_buffer()

    def same() -> bool:
        return all(torch.equal(a, b) for a, b in zip(agent.q_net.parameters(),
                                                       agent.q_target.parameters()))  # fmt: skip

    assert same()
    agent.update(buf.sample(16))
    agent.update(buf.sample(16))
    assert not same()
    agent.update(buf.sample(16))
    assert same()


@pytest.mark.parametrize(
    "kwargs,field",
    [(dict(lr=0.0), "lr"), (dict(batch_size=0), "batch_size"), (dict(loss="l1"), "loss"),
     (dict(eps_end=0.5, eps_start=0.2), "eps_end"), (dict(target_update_every=0),
                                                     "target_update_every")],
)  # fmt: skip
def test_bad_config_raises_naming_field_and_fix(kwargs, field):
    with pytest.raises(ValueError, match=rf"DQNConfig\.{field}=.*invalid: use"):
        DQNConfig(**kwargs)


def test_needs_discrete_actions():
    with pytest.raises(ValueError, match="Discrete"):
        DoubleDQN(OBS, spaces.Box(-1, 1, (2,), np.float32))


def _chain_buffer(seed: int = 0) -> ReplayBuffer:
    buf = ReplayBuffer(OBS, ACT, 100, rng=np.random.default_rng(seed))
    eye = np.eye(S, dtype=np.float32)
    s = np.tile(np.arange(S - 1), 8)
    a = np.tile([0, 1], len(s) // 2)
    s2 = np.clip(s + np.where(a == 1, 1, -1), 0, S - 1)
    buf.add(eye[s], a, (s2 == S - 1).astype(np.float32), eye[s2], s2 == S - 1, np.zeros(len(s)))
    return buf


def _run(agent: DoubleDQN, buf: ReplayBuffer, n: int) -> list:
    out = []
    for _ in range(n):
        out.append(agent.act(np.eye(S, dtype=np.float32)).tolist())
        out.append(agent.update(buf.sample(16)))
    return out


def test_same_seed_same_actions_and_losses():
    runs = [_run(DoubleDQN(OBS, ACT, DQNConfig(**SMALL), seed=4), _chain_buffer(), 5)
            for _ in range(2)]  # fmt: skip
    assert runs[0] == runs[1]


def test_checkpoint_round_trip_resumes_exactly(tmp_path):
    cfg = DQNConfig(target_update_every=2, **SMALL)
    agent, buf = DoubleDQN(OBS, ACT, cfg, seed=1), _chain_buffer(3)
    _run(agent, buf, 3)
    torch.save(agent.state_dict(), tmp_path / "dqn.pt")
    buf_sd = buf.state_dict()
    expected = _run(agent, buf, 4)
    resumed = DoubleDQN(OBS, ACT, cfg, seed=123)
    resumed.load_state_dict(torch.load(tmp_path / "dqn.pt", weights_only=True))
    buf2 = _chain_buffer(9)
    buf2.load_state_dict(buf_sd)
    assert _run(resumed, buf2, 4) == expected


def test_learns_five_state_chain():
    """Start at 0, 'right' moves +1; reward 1 and termination on reaching state 4; episodes are
    truncated after 10 steps. Optimal: always right, Q*(3, right) = 1, Q*(2, right) = γ."""
    envs, steps = 16, 200
    agent = DoubleDQN(OBS, ACT, DQNConfig(hidden=64, lr=1e-3, batch_size=64, gamma=0.9,
                                          eps_decay_steps=envs * steps // 2,
                                          target_update_every=50), seed=0)  # fmt: skip
    buf = ReplayBuffer(OBS, ACT, 10_000, rng=np.random.default_rng(0))
    eye = np.eye(S, dtype=np.float32)
    s, t = np.zeros(envs, int), np.zeros(envs, int)
    for _ in range(steps):
        a = agent.act(eye[s])
        s2 = np.clip(s + np.where(a == 1, 1, -1), 0, S - 1)
        terminated = s2 == S - 1
        t += 1
        truncated = (t >= 10) & ~terminated
        buf.add(eye[s], a, terminated.astype(np.float32), eye[s2], terminated, truncated)
        done = terminated | truncated
        s, t = np.where(done, 0, s2), np.where(done, 0, t)
        if len(buf) >= 64:
            for _ in range(2):
                agent.update(buf.sample(64))
    q = agent.q_values(eye[: S - 1])
    np.testing.assert_array_equal(q.argmax(1), [1, 1, 1, 1])
    assert 0.7 < q[3, 1] < 1.3 and 0.55 < q[2, 1] < 1.25


def test_action_mask_limits_greedy_random_and_target_choices():
    """An action mask (options' initiation sets): never an inadmissible action, greedy or
    random, and the Double-DQN target's argmax a' runs over the admissible actions of s'."""
    agent = DoubleDQN(OBS, spaces.Discrete(3), DQNConfig(eps_start=1.0, eps_end=1.0, **SMALL), seed=0)

    def mask(obs):  # state 0 (first one-hot entry) admits only action 2; the others all
        first = obs[:, 0] > 0.5
        if isinstance(obs, np.ndarray):
            return np.stack([~first, ~first, np.ones_like(first)], -1)
        return torch.stack([~first, ~first, torch.ones_like(first)], -1)

    agent.admissible = mask
    eye = np.eye(S, dtype=np.float32)
    obs = np.concatenate([np.tile(eye[:1], (200, 1)), np.tile(eye[1:2], (200, 1))])
    random_a = agent.act(obs)  # ε = 1
    assert (random_a[:200] == 2).all() and set(random_a[200:].tolist()) == {0, 1, 2}
    assert (agent.act(obs[:200], deterministic=True) == 2).all()
    # the target: s' = state 0 admits only action 2, however high Q(s', 0) is (biased to 100)
    buf = ReplayBuffer(OBS, spaces.Discrete(3), 100, rng=np.random.default_rng(0))
    buf.add(eye[[1] * 16], np.zeros(16, int), np.zeros(16, np.float32), eye[[0] * 16], np.zeros(16, bool),
            np.zeros(16, bool))

    def learned_q(masked):
        a = DoubleDQN(OBS, spaces.Discrete(3), DQNConfig(lr=1e-2, target_update_every=10**6, **SMALL), seed=0)
        a.admissible = mask if masked else None
        with torch.no_grad():
            for net in (a.q_net, a.q_target):
                net.b3[0, 0] += torch.tensor([100.0, 0.0, 0.0])
                net.mark_updated()
        for _ in range(300):
            a.update(buf.sample(16))
        return float(a.q_values(eye[1:2])[0, 0])

    assert learned_q(masked=True) < 30.0 < 60.0 < learned_q(masked=False)
