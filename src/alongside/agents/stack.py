"""Many SAC runs trained as one stacked model (docs/agents.md).

Runs that share an architecture and hyperparameters — the seeds of one row of a table, the rows
of one table — need not train one after the other. :class:`SACStack` takes R :class:`~.SAC`
agents and holds their networks with a leading run axis: the R actors are one
:class:`~.networks.MLP` of R members, the R twin critics one of 2R members (run r's twins are
members 2r and 2r + 1), and so on. One update is one forward/backward of every network for all
runs — a batched matmul per layer — and one fused Adam step, where R separate agents would
dispatch R times as many small kernels. Each run keeps its own replay buffer (the caller samples
one minibatch per run), its own acting and update noise (each agent's own torch generators, in
the same order as alone) and its own α.

The runs stay independent: no parameter is shared, each loss is a sum of per-run losses, Adam is
elementwise, so run r inside a stack takes the same steps as alone up to float rounding (tests).
The agents themselves are left untouched while the stack trains; :meth:`SACStack.sync` writes
the stacked weights, optimizer moments, α and update counts back into them (for checkpoints,
evaluation, or a new stack without a finished run).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import torch

from ._common import Adam, discount, soft_update_
from .networks import MLP
from .replay import Batch
from .sac import (LOG_STD_MAX, LOG_STD_MIN, SAC, soft_q_target_v1, soft_q_target_v2, soft_value_target,
                  squashed_gaussian)

__all__ = ["SACStack", "stack_key", "stack_refusal"]


def stack_key(agent: SAC) -> tuple:
    """Agents with equal keys can share a stack: same hyperparameters, layout and action size."""
    return (tuple(sorted(dataclasses.asdict(agent.config).items())), agent.layout, agent.act_dim)


def stack_refusal(agents: list[SAC]) -> str | None:
    """Why these agents cannot share one :class:`SACStack` (None: they can)."""
    if not agents:
        return "give at least one agent"
    key = stack_key(agents[0])
    for a in agents:
        if stack_key(a) != key:
            return (f"every agent needs the same SACConfig, ObsLayout and action size (got {a.config} beside "
                    f"{agents[0].config}); stack runs of one architecture")
        if a._update_fn == a._acting_only:
            return "an acting-only agent (a shipped policy) cannot be trained"
        if a.encoder is not None:
            return "agents with one shared laser CNN (laser_shared) are not stacked yet; train them apart"
    if len({a.updates for a in agents}) > 1 or len({float(a.actor_opt.step_count) for a in agents}) > 1:
        return "the agents have made different numbers of updates; stack runs that started together (or train them apart)"
    return None


def _join(name: str, parts: list[torch.Tensor], hidden: int) -> torch.Tensor:
    """One tensor (parameter or Adam moment) of every agent → the stacked one: a first-layer
    weight in the shared layout (in, m·H) is split into its members (m, in, H) first."""
    if name == "w1":
        parts = [t if t.dim() == 3 else t.view(t.shape[0], -1, hidden).permute(1, 0, 2) for t in parts]
    return torch.cat(parts, dim=0)


def _cut(name: str, stacked: torch.Tensor, like: list[torch.Tensor], hidden: int) -> list[torch.Tensor]:
    """The inverse of :func:`_join`: ``stacked`` cut into one piece per agent, each in the layout
    of its ``like`` tensor."""
    if name != "w1":
        return list(stacked.split([t.shape[0] for t in like], dim=0))
    sizes = [t.shape[0] if t.dim() == 3 else t.shape[1] // hidden for t in like]
    return [piece if t.dim() == 3 else piece.permute(1, 0, 2).reshape(t.shape)
            for piece, t in zip(stacked.split(sizes, dim=0), like)]


class SACStack:
    """R SAC agents of one :func:`stack_key`, trained as one stacked model.

    Args:
        agents: the runs, each a full (trainable) :class:`SAC`; they must all have made the same
            number of updates (a fresh set, or runs resumed from one stack's checkpoints).
    """

    def __init__(self, agents: list[SAC]) -> None:
        refusal = stack_refusal(agents)
        if refusal is not None:
            raise ValueError(f"SACStack: {refusal}")
        self.agents = list(agents)
        a0 = agents[0]
        self.updates = a0.updates
        self.config, self.layout, self.act_dim = a0.config, a0.layout, a0.act_dim
        self.runs = r = len(agents)
        self.device, self._mm_dtype, self.target_entropy = a0.device, a0._mm_dtype, a0.target_entropy
        cfg = self.config
        g = torch.Generator(device=self.device)  # placeholder init; the agents' weights are copied in

        def mlp(out_dim: int, act_dim: int, members: int) -> MLP:
            return MLP(self.layout, out_dim, act_dim=act_dim, hidden=cfg.hidden, members=members,
                       laser_features=cfg.laser_features, laser_clip=cfg.laser_clip,
                       laser_encoder=cfg.laser_encoder, generator=g, member_inputs=True,
                       laser_cover=cfg.laser_cover).to(self.device)

        names = ["actor", "critic"] + (["value", "value_target"] if cfg.variant == "v1" else ["critic_target"])
        self.nets: dict[str, MLP] = {}
        for name in names:
            one = getattr(a0, name)
            self.nets[name] = mlp(one.out_dim, one.act_dim, one.members * r)
        for name in ("value_target", "critic_target"):
            if name in self.nets:
                self.nets[name].requires_grad_(False)
        self.actor, self.critic = self.nets["actor"], self.nets["critic"]
        self.log_alpha = torch.zeros(r, device=self.device, requires_grad=cfg.variant == "v2")
        if cfg.variant == "v1":
            self.value, self.value_target = self.nets["value"], self.nets["value_target"]
            self._critic_params = [*self.value.parameters(), *self.critic.parameters()]
            self._actor_params = list(self.actor.parameters())
            # the agents' optimizers list the same modules in the same order
            self._opt_modules = {"critic": ("value", "critic"), "actor": ("actor",)}
        else:
            self.critic_target = self.nets["critic_target"]
            self._critic_params = list(self.critic.parameters())
            self._actor_params = [*self.actor.parameters(), self.log_alpha]
            self._opt_modules = {"critic": ("critic",), "actor": ("actor", "log_alpha")}
        self.critic_opt = Adam(self._critic_params, cfg.lr)
        self.actor_opt = Adam(self._actor_params, cfg.lr)
        self._load_from_agents()
        self._update_fn = self._update_v1 if cfg.variant == "v1" else self._update_v2

    # ------------------------------------------------------------------------ stacking
    def _names(self, name: str) -> list[str]:
        """The parameter names of one stacked module, in order (the encoder's without its prefix)."""
        return [n.rsplit(".", 1)[-1] for n, _ in self.nets[name].named_parameters()]

    def _opt_layout(self, opt_name: str) -> list[tuple[str, str]]:
        """(module, parameter name) of every tensor of one optimizer, in its order."""
        return [(mod, n) for mod in self._opt_modules[opt_name]
                for n in (["log_alpha"] if mod == "log_alpha" else self._names(mod))]

    def _pairs(self):
        """(name, the stacked tensor, each agent's tensor) for every parameter and Adam moment."""
        for name, module in self.nets.items():
            per_agent = [list(getattr(a, name).parameters()) for a in self.agents]
            for j, (pname, p) in enumerate(zip(self._names(name), module.parameters())):
                yield pname, p, [t[j] for t in per_agent]
        for opt_name, opt in (("critic", self.critic_opt), ("actor", self.actor_opt)):
            agent_opts = [getattr(a, f"{opt_name}_opt") for a in self.agents]
            for moment in ("exp_avg", "exp_avg_sq"):
                for j, (_, pname) in enumerate(self._opt_layout(opt_name)):
                    yield pname, getattr(opt, moment)[j], [getattr(o, moment)[j] for o in agent_opts]

    def _load_from_agents(self) -> None:
        h = self.config.hidden
        with torch.no_grad():
            for pname, stacked, parts in self._pairs():
                stacked.copy_(torch.stack(parts) if pname == "log_alpha" else _join(pname, parts, h))
            self.log_alpha.copy_(torch.stack([a.log_alpha.detach() for a in self.agents]))
            for opt_name, opt in (("critic", self.critic_opt), ("actor", self.actor_opt)):
                opt.step_count.copy_(getattr(self.agents[0], f"{opt_name}_opt").step_count)
        for module in self.nets.values():
            module.mark_updated()

    def sync(self) -> None:
        """Write the stacked state back into every agent (weights, Adam moments, α, update count)."""
        h = self.config.hidden
        with torch.no_grad():
            for pname, stacked, parts in self._pairs():
                pieces = list(stacked) if pname == "log_alpha" else _cut(pname, stacked, parts, h)
                for dst, piece in zip(parts, pieces):
                    dst.copy_(piece)
            for i, a in enumerate(self.agents):
                a.log_alpha.copy_(self.log_alpha[i])
                a.updates = self.updates
                a.critic_opt.step_count.copy_(self.critic_opt.step_count)
                a.actor_opt.step_count.copy_(self.actor_opt.step_count)
        for a in self.agents:
            for name in self.nets:
                getattr(a, name).mark_updated()

    # ---------------------------------------------------------------------------- acting
    def act(self, obs: list[np.ndarray] | np.ndarray, deterministic: bool = False,
            runs: list[int] | None = None) -> list[np.ndarray]:
        """Each run's observations (N, obs_dim) → its actions (N, A), one actor pass for all runs.

        ``runs``: the runs whose actions are wanted (default all); only they draw acting noise
        (from their own generators), so a run that still acts at random leaves its stream as a
        lone run would. The others' entries are None."""
        runs = list(range(self.runs)) if runs is None else list(runs)
        x = torch.from_numpy(np.stack([np.asarray(o, np.float32) for o in obs])).to(self.device)
        if x.shape[0] != self.runs or x.dim() != 3:
            raise ValueError(f"SACStack.act: give one (N, obs_dim) array per run ({self.runs}), got {tuple(x.shape)}")
        with torch.inference_mode():
            mean, log_std = self._policy(x)
            if deterministic:
                a, _ = squashed_gaussian(mean, log_std, None)
            else:
                noise = torch.zeros_like(mean)
                for i in runs:
                    noise[i] = torch.randn(mean.shape[1:], generator=self.agents[i]._gen_act, device=self.device)
                a, _ = squashed_gaussian(mean, log_std, noise)
        a = a.cpu().numpy()
        return [a[i] if i in runs else None for i in range(self.runs)]

    def _policy(self, obs: torch.Tensor, dtype=None, grad_rows=None) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.actor(obs, matmul_dtype=dtype, grad_rows=grad_rows)
        if grad_rows is not None:
            out = torch.cat(out, dim=1)
        mean, log_std = out.chunk(2, dim=-1)
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)

    _obs_for_mlp = SAC._obs_for_mlp  # reads only _mm_dtype and layout, which the stack has too

    def _noise(self, shape: tuple[int, ...]) -> torch.Tensor:
        return torch.stack([torch.randn(shape, generator=a._gen_update, device=self.device) for a in self.agents])

    # ---------------------------------------------------------------------------- update
    def update(self, batches: list[Batch]) -> list[dict[str, float]]:
        """One gradient step of every run on its own minibatch; returns each run's diagnostics."""
        if len(batches) != self.runs:
            raise ValueError(f"SACStack.update: give one batch per run ({self.runs}), got {len(batches)}")
        b = Batch(*(None if any(t is None for t in f) else torch.stack(f) for f in zip(*batches)))
        out = self._update_fn(b)
        self.updates += 1
        keys = list(out)
        rows = torch.stack([out[k] for k in keys], dim=1).tolist()  # (R, k)
        return [dict(zip(keys, row)) for row in rows]

    @staticmethod
    def _twins(x: torch.Tensor) -> torch.Tensor:
        """(R, ...) → (2R, ...): each run's input for both of its critics."""
        return x.repeat_interleave(2, dim=0)

    def _q(self, module: MLP, obs: torch.Tensor, act: torch.Tensor, **kw) -> Any:
        return module(self._twins(obs), self._twins(act), matmul_dtype=self._mm_dtype, **kw)

    def _update_v1(self, b: Batch) -> dict[str, torch.Tensor]:
        cfg, dt, r = self.config, self._mm_dtype, self.runs
        alpha = self.log_alpha.exp()[:, None]  # (R, 1), fixed in v1
        n = b.obs.shape[1]
        obs, next_obs = self._obs_for_mlp(b.obs), self._obs_for_mlp(b.next_obs)
        with torch.no_grad():
            v_next = self.value_target(next_obs, matmul_dtype=dt)[..., 0]
            q_hat = soft_q_target_v1(b.rew, b.terminated, v_next, discount(cfg.gamma, b.steps))  # (R, B)
        mean, log_std = self._policy(obs, dt)
        a_pi, logp = squashed_gaussian(mean, log_std, self._noise(mean.shape[1:]))
        q, q_pi = self._q(self.critic, torch.cat([obs, obs], 1), torch.cat([b.act, a_pi.detach()], 1), grad_rows=n)
        q = q[..., 0].view(r, 2, n)
        with torch.no_grad():
            v_hat = soft_value_target(q_pi[..., 0].view(r, 2, n).min(1).values, logp.detach(), alpha)
        v = self.value(obs, matmul_dtype=dt)[..., 0]
        loss_v = 0.5 * (v - v_hat).square().mean(-1)  # (R,)
        loss_q = 0.5 * (q - q_hat[:, None]).square().mean(-1).sum(-1)
        self.critic_opt.step(torch.autograd.grad((loss_v + loss_q).sum(), self._critic_params))
        self.value.mark_updated()
        self.critic.mark_updated()
        q_pi_new = self._q(self.critic, obs, a_pi, frozen=True)[..., 0].view(r, 2, n).min(1).values
        loss_pi = (alpha * logp - q_pi_new).mean(-1)
        self.actor_opt.step(torch.autograd.grad(loss_pi.sum(), self._actor_params))
        self.actor.mark_updated()
        soft_update_(list(self.value_target.parameters()), list(self.value.parameters()), cfg.tau)
        self.value_target.mark_updated()
        return {"loss_v": loss_v.detach(), "loss_q": loss_q.detach(), "loss_pi": loss_pi.detach(),
                "alpha": alpha[:, 0].detach(), "entropy": -logp.detach().mean(-1), "q": q.detach().mean((1, 2))}

    def _update_v2(self, b: Batch) -> dict[str, torch.Tensor]:
        cfg, dt, r = self.config, self._mm_dtype, self.runs
        alpha = self.log_alpha.detach().exp()[:, None]
        n = b.obs.shape[1]
        obs_all = self._obs_for_mlp(torch.cat([b.obs, b.next_obs], 1))
        obs, next_obs = obs_all[:, :n], obs_all[:, n:]
        mean, log_std = self._policy(obs_all, dt, grad_rows=n)
        a_all, logp_all = squashed_gaussian(mean, log_std, self._noise(mean.shape[1:]))
        a_pi, logp = a_all[:, :n], logp_all[:, :n]
        with torch.no_grad():
            q_next = self._q(self.critic_target, next_obs, a_all[:, n:])[..., 0].view(r, 2, n).min(1).values
            y = soft_q_target_v2(b.rew, b.terminated, q_next, logp_all[:, n:], alpha, discount(cfg.gamma, b.steps))
        q = self._q(self.critic, obs, b.act)[..., 0].view(r, 2, n)
        loss_q = 0.5 * (q - y[:, None]).square().mean(-1).sum(-1)
        self.critic_opt.step(torch.autograd.grad(loss_q.sum(), self._critic_params))
        self.critic.mark_updated()
        q_pi = self._q(self.critic, obs, a_pi, frozen=True)[..., 0].view(r, 2, n).min(1).values
        loss_pi = (alpha * logp - q_pi).mean(-1)
        loss_alpha = -(self.log_alpha[:, None] * (logp.detach() + self.target_entropy)).mean(-1)
        self.actor_opt.step(torch.autograd.grad((loss_pi + loss_alpha).sum(), self._actor_params))
        self.actor.mark_updated()
        soft_update_(list(self.critic_target.parameters()), self._critic_params, cfg.tau)
        self.critic_target.mark_updated()
        return {"loss_q": loss_q.detach(), "loss_pi": loss_pi.detach(), "loss_alpha": loss_alpha.detach(),
                "alpha": alpha[:, 0], "entropy": -logp.detach().mean(-1), "q": q.detach().mean((1, 2))}
