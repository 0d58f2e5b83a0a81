"""Replay buffer: batched add, ring overwrite, seeded sampling, checkpoint round trip."""

import numpy as np
import pytest
import torch
from gymnasium import spaces

from alongside.agents import Batch, ReplayBuffer

OBS = spaces.Box(-np.inf, np.inf, (3,), np.float32)
ACT = spaces.Box(-1.0, 1.0, (2,), np.float32)


def _fill(buf: ReplayBuffer, n: int, start: int = 0) -> None:
    i = np.arange(start, start + n, dtype=np.float32)
    buf.add(
        obs=np.stack([i, i, i], 1), act=np.stack([i, -i], 1), rew=i,
        next_obs=np.stack([i + 1, i + 1, i + 1], 1), terminated=(i % 2 == 0),
        truncated=(i % 3 == 0),
    )  # fmt: skip


def test_add_batch_and_sample_shapes_dtypes():
    buf = ReplayBuffer(OBS, ACT, 10, rng=np.random.default_rng(0))
    _fill(buf, 4)
    assert len(buf) == 4
    b = buf.sample(6)
    assert isinstance(b, Batch)
    assert b.obs.shape == (6, 3) and b.next_obs.shape == (6, 3) and b.act.shape == (6, 2)
    assert b.rew.shape == b.terminated.shape == b.truncated.shape == (6,)
    assert all(t.dtype == torch.float32 for t in b)
    # Each sampled row is one stored transition: fields stay aligned.
    torch.testing.assert_close(b.next_obs[:, 0], b.obs[:, 0] + 1)
    torch.testing.assert_close(b.rew, b.obs[:, 0])


def test_terminated_and_truncated_stay_apart():
    buf = ReplayBuffer(OBS, ACT, 10, rng=np.random.default_rng(0))
    _fill(buf, 6)
    b = buf.sample(64)
    i = b.rew
    torch.testing.assert_close(b.terminated, (i % 2 == 0).float())
    torch.testing.assert_close(b.truncated, (i % 3 == 0).float())


def test_ring_overwrites_oldest():
    buf = ReplayBuffer(OBS, ACT, 5, rng=np.random.default_rng(0))
    _fill(buf, 4)
    _fill(buf, 3, start=4)  # wraps: 0..6 written into 5 slots
    assert len(buf) == 5 and buf.pos == 2
    assert sorted(buf.rew.tolist()) == [2, 3, 4, 5, 6]


def test_discrete_actions_are_int64():
    buf = ReplayBuffer(OBS, spaces.Discrete(3), 8, rng=np.random.default_rng(0))
    buf.add(np.zeros((2, 3)), np.array([0, 2]), np.zeros(2), np.zeros((2, 3)), np.zeros(2),
            np.zeros(2))  # fmt: skip
    assert buf.sample(4).act.dtype == torch.int64


def test_same_rng_seed_same_samples():
    a = ReplayBuffer(OBS, ACT, 50, rng=np.random.default_rng(7))
    b = ReplayBuffer(OBS, ACT, 50, rng=np.random.default_rng(7))
    _fill(a, 30)
    _fill(b, 30)
    for _ in range(3):
        torch.testing.assert_close(a.sample(8).obs, b.sample(8).obs)


def test_state_dict_round_trip_through_torch_weights_only(tmp_path):
    buf = ReplayBuffer(OBS, ACT, 20, rng=np.random.default_rng(3))
    _fill(buf, 12)
    buf.sample(5)
    sd = buf.state_dict()
    arrays = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in sd.items()
              if isinstance(v, np.ndarray)}  # fmt: skip
    torch.save({**sd, **arrays}, tmp_path / "buf.pt")
    loaded = torch.load(tmp_path / "buf.pt", weights_only=True)
    other = ReplayBuffer(OBS, ACT, 20, rng=np.random.default_rng(99))
    other.load_state_dict(loaded)
    assert len(other) == 12 and other.pos == buf.pos
    for _ in range(3):  # same contents and same RNG state → same future samples
        x, y = buf.sample(6), other.sample(6)
        for tx, ty in zip(x, y):
            torch.testing.assert_close(tx, ty)


def test_bad_inputs_raise_with_the_fix():
    buf = ReplayBuffer(OBS, ACT, 4, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="empty"):
        buf.sample(2)
    with pytest.raises(ValueError, match=r"obs has shape \(3,\).*x\[None\]"):
        buf.add(np.zeros(3), np.zeros(2), 0.0, np.zeros(3), False, False)
    with pytest.raises(ValueError, match="act has shape"):
        buf.add(np.zeros((1, 3)), np.zeros((1, 5)), np.zeros(1), np.zeros((1, 3)), np.zeros(1),
                np.zeros(1))  # fmt: skip
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(OBS, ACT, 0, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="numpy.random.Generator"):
        ReplayBuffer(OBS, ACT, 4, rng=np.random)  # the global RNG is refused
