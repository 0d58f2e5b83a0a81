"""SAC (v1 thesis / v2 modern): maths known values, config guards, determinism, checkpoint
round trip, and a sanity task both variants must learn in seconds."""

import math

import numpy as np
import pytest
import torch
from gymnasium import spaces
from torch.distributions import Normal, TransformedDistribution
from torch.distributions.transforms import TanhTransform

from alongside.agents import SAC, Batch, ObsLayout, ReplayBuffer, SACConfig, squashed_gaussian
from alongside.agents._common import Adam
from alongside.agents.sac import (
    critic_loss,
    policy_loss,
    soft_q_target_v1,
    soft_q_target_v2,
    soft_value_target,
    temperature_loss,
)

D, A = 3, 2
OBS = spaces.Box(-1.0, 1.0, (D,), np.float32)
ACT = spaces.Box(-1.0, 1.0, (A,), np.float32)
SMALL = dict(hidden=32, batch_size=16)


def _batch(seed: int = 0, n: int = 16, terminated=None, truncated=None) -> Batch:
    g = torch.Generator().manual_seed(seed)
    rand = lambda *s: torch.rand(*s, generator=g) * 2 - 1  # noqa: E731
    term = torch.zeros(n) if terminated is None else terminated
    trunc = torch.zeros(n) if truncated is None else truncated
    return Batch(rand(n, D), rand(n, A), rand(n), rand(n, D), term, trunc)


# ------------------------------------------------------------------------------ known values
def test_squashed_gaussian_log_prob_matches_torch_distributions():
    torch.manual_seed(0)
    mean, log_std, noise = torch.randn(64, A), torch.randn(64, A) * 0.5, torch.randn(64, A)
    a, logp = squashed_gaussian(mean, log_std, noise)
    ref = TransformedDistribution(Normal(mean, log_std.exp()), TanhTransform())
    torch.testing.assert_close(a, torch.tanh(mean + log_std.exp() * noise))
    torch.testing.assert_close(logp, ref.log_prob(a).sum(-1), rtol=1e-4, atol=1e-4)
    assert torch.all(a.abs() < 1)


def test_squashed_gaussian_gradient_matches_autograd_reference():
    torch.manual_seed(1)
    mean = torch.randn(8, A, dtype=torch.float64, requires_grad=True)
    log_std = (torch.randn(8, A, dtype=torch.float64) * 0.5).requires_grad_()
    noise = torch.randn(8, A, dtype=torch.float64)
    assert torch.autograd.gradcheck(lambda m, s: squashed_gaussian(m, s, noise), (mean, log_std))


def test_deterministic_action_is_tanh_mean():
    mean = torch.tensor([[0.5, -2.0]])
    a, _ = squashed_gaussian(mean, torch.zeros(1, 2), None)
    torch.testing.assert_close(a, torch.tanh(mean))


def test_critic_targets_bootstrap_on_truncation_not_on_termination():
    r = torch.tensor([1.0, 1.0, 1.0])
    terminated = torch.tensor([0.0, 1.0, 0.0])  # row 2: truncated by the time limit only
    v_next = torch.tensor([10.0, 10.0, 10.0])
    # v1, 2018 Eq. 8: r + γ (1 − d) V̄(s').
    torch.testing.assert_close(
        soft_q_target_v1(r, terminated, v_next, 0.9), torch.tensor([10.0, 1.0, 10.0])
    )
    # v2: r + γ (1 − d) (min Q̄ − α log π) = 1 + 0.9 (10 − 0.5·(−2)) = 10.9.
    logp = torch.tensor([-2.0, -2.0, -2.0])
    torch.testing.assert_close(
        soft_q_target_v2(r, terminated, v_next, logp, 0.5, 0.9), torch.tensor([10.9, 1.0, 10.9])
    )


def test_loss_known_values():
    q = torch.tensor([[1.0, 2.0], [3.0, 2.0]])  # 2 critics, B = 2
    y = torch.tensor([0.0, 2.0])
    # Σ_i ½ mean (Q_i − y)²  = ½(1 + 0)/2 + ½(9 + 0)/2 = 2.5
    assert critic_loss(q, y).item() == pytest.approx(2.5)
    assert soft_value_target(torch.tensor([3.0]), torch.tensor([-1.0]), 0.2).item() == (
        pytest.approx(3.2)
    )
    assert policy_loss(torch.tensor([1.0, 3.0]), torch.tensor([0.0, -1.0]), 0.5).item() == (
        pytest.approx(-2.25)
    )
    log_alpha = torch.tensor(math.log(0.5))
    # −log α · (log π + H̄) with log π = −1, H̄ = −2 → −log 0.5 · (−3)
    assert temperature_loss(log_alpha, torch.tensor([-1.0]), -2.0).item() == pytest.approx(
        3 * math.log(0.5)
    )


@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_update_reads_terminated_and_ignores_truncated(variant):
    """Flipping `truncated` leaves the update unchanged; flipping `terminated` changes it."""

    def losses(batch):
        agent = SAC(OBS, ACT, SACConfig(variant=variant, **SMALL), seed=3)
        return agent.update(batch)["loss_q"]

    ones, zeros = torch.ones(16), torch.zeros(16)
    base = losses(_batch(terminated=zeros, truncated=zeros))
    assert losses(_batch(terminated=zeros, truncated=ones)) == base
    assert losses(_batch(terminated=ones, truncated=zeros)) != base


@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_k_step_transitions_bootstrap_with_gamma_to_the_k(variant):
    """A batch of 2-step transitions (Batch.steps = 2) under γ updates exactly as the same batch
    of one-step ones under γ²; one-step steps (all 1) as no steps at all."""

    def update(batch, gamma):
        agent = SAC(OBS, ACT, SACConfig(variant=variant, gamma=gamma, **SMALL), seed=3)
        return [agent.update(batch) for _ in range(3)]

    def close(x, y):  # float32 0.9² and 0.81 differ in the last bit
        return all(u == pytest.approx(v, rel=1e-5, abs=1e-7) for du, dv in zip(x, y) for u, v in
                   zip(du.values(), dv.values()))

    b = _batch()
    two = b._replace(steps=torch.full((16,), 2.0))
    assert close(update(two, 0.9), update(b, 0.81))
    assert update(b._replace(steps=torch.ones(16)), 0.9) == update(b, 0.9)
    assert not close(update(two, 0.9), update(b, 0.9))


def test_fused_adam_matches_torch_optim_adam():
    torch.manual_seed(0)
    p1 = [torch.randn(5, 3), torch.randn(4)]
    p2 = [t.clone().requires_grad_() for t in p1]
    ours, ref = Adam(p1, lr=1e-2), torch.optim.Adam(p2, lr=1e-2)
    for _ in range(5):
        grads = [torch.randn_like(t) for t in p1]
        ours.step(grads)
        for p, g in zip(p2, grads):
            p.grad = g.clone()
        ref.step()
    for a, b in zip(p1, p2):
        torch.testing.assert_close(a, b.detach(), rtol=1e-6, atol=1e-7)


# ------------------------------------------------------------------------------------ guards
@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(lr=-1e-3), "lr"),
        (dict(batch_size=0), "batch_size"),
        (dict(variant="v3"), "variant"),
        (dict(tau=0.0), "tau"),
        (dict(gamma=1.5), "gamma"),
        (dict(alpha=0.0), "alpha"),
        (dict(buffer_size=10, batch_size=128), "buffer_size"),
        (dict(matmul_dtype="fp8"), "matmul_dtype"),
    ],
)
def test_bad_config_raises_naming_field_and_fix(kwargs, field):
    with pytest.raises(ValueError, match=rf"SACConfig\.{field}=.*invalid: use"):
        SACConfig(**kwargs)


def test_bad_spaces_and_obs_raise():
    with pytest.raises(ValueError, match="RescaleAction"):
        SAC(OBS, spaces.Box(-2.0, 2.0, (A,), np.float32))
    with pytest.raises(ValueError, match="laser \\+ extra"):
        SAC(OBS, ACT, layout=ObsLayout(laser=662, extra=5))
    agent = SAC(OBS, ACT, SACConfig(**SMALL))
    with pytest.raises(ValueError, match=r"obs\[None\]"):
        agent.act(np.zeros(D))


# ------------------------------------------------------------------------- acting & shapes
@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_act_shapes_bounds_and_cnn_layout(variant):
    obs_space = spaces.Box(-np.inf, np.inf, (667,), np.float32)
    for layout in (None, ObsLayout(laser=662, extra=5)):
        agent = SAC(obs_space, ACT, SACConfig(variant=variant, **SMALL), layout=layout, seed=0)
        obs = np.random.default_rng(0).uniform(0, 5, (4, 667)).astype(np.float32)
        for det in (True, False):
            a = agent.act(obs, deterministic=det)
            assert a.shape == (4, A) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
        b = Batch(*(torch.as_tensor(x) for x in (obs, a, np.zeros(4, np.float32), obs,
                                                  np.zeros(4, np.float32),
                                                  np.zeros(4, np.float32))))  # fmt: skip
        stats = agent.update(b)
        assert all(math.isfinite(v) for v in stats.values())


# ---------------------------------------------------------------------- determinism & resume
def _run(agent: SAC, buf: ReplayBuffer, n: int) -> list:
    out = []
    for _ in range(n):
        out.append(agent.act(np.full((2, D), 0.3, np.float32)).tolist())
        out.append(agent.update(buf.sample(16)))
    return out


def _buffer(seed: int) -> ReplayBuffer:
    buf = ReplayBuffer(OBS, ACT, 200, rng=np.random.default_rng(seed))
    g = np.random.default_rng(100)
    buf.add(g.uniform(-1, 1, (64, D)), g.uniform(-1, 1, (64, A)), g.normal(size=64),
            g.uniform(-1, 1, (64, D)), g.random(64) < 0.1, g.random(64) < 0.1)  # fmt: skip
    return buf


@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_same_seed_same_actions_and_losses(variant):
    cfg = SACConfig(variant=variant, **SMALL)
    runs = [_run(SAC(OBS, ACT, cfg, seed=5), _buffer(1), 5) for _ in range(2)]
    assert runs[0] == runs[1]
    other = _run(SAC(OBS, ACT, cfg, seed=6), _buffer(1), 5)
    assert other != runs[0]


@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_checkpoint_round_trip_resumes_exactly(variant, tmp_path):
    cfg = SACConfig(variant=variant, **SMALL)
    agent, buf = SAC(OBS, ACT, cfg, seed=11), _buffer(2)
    _run(agent, buf, 3)
    torch.save(agent.state_dict(), tmp_path / "agent.pt")
    buf_sd = buf.state_dict()
    expected = _run(agent, buf, 4)  # the uninterrupted run

    resumed = SAC(OBS, ACT, cfg, seed=999)  # a different seed: everything must come from disk
    resumed.load_state_dict(torch.load(tmp_path / "agent.pt", weights_only=True))
    buf2 = _buffer(77)
    buf2.load_state_dict(buf_sd)
    assert _run(resumed, buf2, 4) == expected
    assert resumed.updates == agent.updates


def test_load_refuses_other_architecture():
    sd = SAC(OBS, ACT, SACConfig(variant="v1", **SMALL)).state_dict()
    with pytest.raises(ValueError, match="variant"):
        SAC(OBS, ACT, SACConfig(variant="v2", **SMALL)).load_state_dict(sd)


# ----------------------------------------------------------------------------- learning
@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_learns_one_step_identity_task(variant):
    """obs ~ U[−1, 1]³, reward −‖a − obs[:2]‖², one step: a random policy scores −4/3."""
    cfg = SACConfig(variant=variant, hidden=64, lr=1e-3, batch_size=64)
    agent = SAC(OBS, ACT, cfg, seed=0)
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(OBS, ACT, 10_000, rng=np.random.default_rng(1))
    for _ in range(40):
        obs = rng.uniform(-1, 1, (32, D)).astype(np.float32)
        act = agent.act(obs)
        rew = -((act - obs[:, :A]) ** 2).sum(1)
        buf.add(obs, act, rew, rng.uniform(-1, 1, (32, D)), np.ones(32), np.zeros(32))
        for _ in range(10):
            agent.update(buf.sample(64))
    obs = rng.uniform(-1, 1, (500, D)).astype(np.float32)
    score = -((agent.act(obs, deterministic=True) - obs[:, :A]) ** 2).sum(1).mean()
    assert score > -0.06, score


@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_cached_low_precision_weights_track_every_update(variant):
    """Fused Adam writes in place without bumping Tensor._version: the agent must mark its
    networks updated, or the bf16 copies used by the next update would be stale."""
    agent = SAC(OBS, ACT, SACConfig(variant=variant, matmul_dtype="bfloat16", **SMALL), seed=0)
    buf = _buffer(0)
    nets = [agent.actor, agent.critic] + (
        [agent.value, agent.value_target] if variant == "v1" else [agent.critic_target]
    )
    for _ in range(3):
        agent.update(buf.sample(16))
        for net in nets:
            w1_lp, b1_lp, w2_lp = net._low_precision_weights(torch.bfloat16)
            for lp, w in ((w1_lp, net.w1), (b1_lp, net.b1), (w2_lp, net.w2)):
                assert torch.equal(lp, w.detach().to(torch.bfloat16))


def test_seed_may_be_an_int_or_a_generator_and_never_touches_global_rng():
    torch.manual_seed(123)
    before = torch.get_rng_state()
    np_state = np.random.get_state()[1].copy()
    obs = np.zeros((2, D), np.float32)
    acts = [
        SAC(OBS, ACT, SACConfig(**SMALL), seed=s).act(obs)
        for s in (7, np.random.default_rng(7), torch.Generator().manual_seed(7))
    ]
    assert all(a.shape == (2, A) for a in acts)
    assert torch.equal(torch.get_rng_state(), before)
    assert np.array_equal(np.random.get_state()[1], np_state)
    with pytest.raises(ValueError, match="seed"):
        SAC(OBS, ACT, SACConfig(**SMALL), seed=-1)


@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_one_shared_laser_cnn_learns_from_the_critics_only(variant):
    """laser_shared: one CNN; a step moves it (the critics' losses), its target copy follows by
    Polyak; only the critics' optimizer steps it; checkpoints and acting-only files carry it."""
    import copy

    from alongside.agents.replay import Batch

    layout = ObsLayout(laser=662, extra=5)
    cfg = SACConfig(variant=variant, hidden=32, laser_features=16, laser_shared=True, laser_cover="all",
                    matmul_dtype="float32")
    make = lambda: SAC(spaces.Box(-np.inf, np.inf, (667,), np.float32), spaces.Box(-1, 1, (2,), np.float32),  # noqa: E731
                       cfg, layout=layout, seed=0)
    agent = make()
    assert agent.encoder is not None and agent.actor.encoder is None and agent.critic.encoder is None
    g = np.random.default_rng(0)
    batch = Batch(*(torch.from_numpy(np.asarray(a, np.float32)) for a in (
        g.uniform(0, 5, (16, 667)), g.uniform(-1, 1, (16, 2)), g.normal(size=16), g.uniform(0, 5, (16, 667)),
        np.zeros(16), np.zeros(16))))
    before, target_before = copy.deepcopy(agent.encoder.state_dict()), copy.deepcopy(agent.encoder_target.state_dict())
    agent.update(batch)
    moved = any(not torch.equal(before[k], v) for k, v in agent.encoder.state_dict().items())
    followed = all(torch.allclose(agent.encoder_target.state_dict()[k],
                                  (1 - cfg.tau) * target_before[k] + cfg.tau * agent.encoder.state_dict()[k])
                   for k in before)
    assert moved and followed
    # the CNN's parameters are the critics' optimizer's, not the actor's
    enc = {id(p) for p in agent.encoder.parameters()}
    assert enc <= {id(p) for p in agent.critic_opt.params} and not enc & {id(p) for p in agent.actor_opt.params}
    twin = make()
    twin.load_state_dict(agent.state_dict())
    obs = batch.obs.numpy()
    np.testing.assert_allclose(twin.act(obs, deterministic=True), agent.act(obs, deterministic=True), atol=1e-6)
    shipped = make()
    shipped.load_state_dict(agent.state_dict(acting_only=True))
    np.testing.assert_allclose(shipped.act(obs, deterministic=True), agent.act(obs, deterministic=True), atol=1e-6)


@pytest.mark.parametrize("variant", ["v1", "v2"])
def test_actor_delay_holds_the_actor_and_alpha_while_the_critics_learn(variant):
    import copy

    agent = SAC(OBS, ACT, SACConfig(variant=variant, actor_delay=2, **SMALL), seed=1)
    actor, critic = copy.deepcopy(agent.actor.state_dict()), copy.deepcopy(agent.critic.state_dict())
    alpha = agent.alpha
    for i in range(2):
        agent.update(_batch(i))
    assert all(torch.equal(actor[k], v) for k, v in agent.actor.state_dict().items()) and agent.alpha == alpha
    assert any(not torch.equal(critic[k], v) for k, v in agent.critic.state_dict().items())
    agent.update(_batch(2))  # the third update steps the actor
    assert any(not torch.equal(actor[k], v) for k, v in agent.actor.state_dict().items())
    with pytest.raises(ValueError, match="actor_delay"):
        SACConfig(actor_delay=-1)


def test_auto_matmul_dtype_takes_bf16_only_for_wide_layers_on_a_bf16_cpu(monkeypatch):
    from alongside.agents import _common

    cpu = torch.device("cpu")
    monkeypatch.setattr(_common, "_cpu_has_fast_bf16", lambda: True)
    assert _common.resolve_matmul_dtype("auto", cpu, 256) is torch.bfloat16
    assert _common.resolve_matmul_dtype("auto", cpu, 64) is None  # casts cost more than bf16 saves
    assert _common.resolve_matmul_dtype("bfloat16", cpu, 64) is torch.bfloat16  # asked for: given
    small = SAC(OBS, ACT, SACConfig(hidden=64), seed=0)
    wide = SAC(OBS, ACT, SACConfig(hidden=256), seed=0)
    assert small._mm_dtype is None and wide._mm_dtype is torch.bfloat16
    monkeypatch.setattr(_common, "_cpu_has_fast_bf16", lambda: False)
    assert _common.resolve_matmul_dtype("auto", cpu, 256) is None
