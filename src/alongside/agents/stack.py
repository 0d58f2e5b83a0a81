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

from ._common import Adam, soft_update_
from .networks import MLP
from .replay import Batch
from .sac import LOG_STD_MAX, LOG_STD_MIN, SAC, squashed_gaussian

__all__ = ["SACStack", "stack_key"]


def stack_key(agent: SAC) -> tuple:
    """Agents with equal keys can share a stack: same hyperparameters, layout and action size."""
    return (tuple(sorted(dataclasses.asdict(agent.config).items())), agent.layout, agent.act_dim)


def _member_w1(w: torch.Tensor, members: int) -> torch.Tensor:
    """A first-layer weight of one agent as (members, in, H): the shared layout (in, m·H) split."""
    if w.dim() == 3:
        return w
    fan_in = w.shape[0]
    return w.view(fan_in, members, -1).permute(1, 0, 2)


def _agent_w1(w: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """(members, in, H) back to the agent's own layout ``like`` (shared (in, m·H) or per member)."""
    if like.dim() == 3:
        return w
    return w.permute(1, 0, 2).reshape(like.shape)


class SACStack:
    """R SAC agents of one :func:`stack_key`, trained as one stacked model.

    Args:
        agents: the runs, each a full (trainable) :class:`SAC`; they must all have made the same
            number of updates (a fresh set, or runs resumed from one stack's checkpoints).
    """

    def __init__(self, agents: list[SAC]) -> None:
        if not agents:
            raise ValueError("SACStack: give at least one agent")
        key = stack_key(agents[0])
        for a in agents:
            if stack_key(a) != key:
                raise ValueError("SACStack: every agent needs the same SACConfig, ObsLayout and action size "
                                 f"(got {a.config} beside {agents[0].config}); stack runs of one architecture")
            if a._update_fn == a._acting_only:
                raise ValueError("SACStack: an acting-only agent (a shipped policy) cannot be trained")
            if a.encoder is not None:
                raise ValueError("SACStack: agents with one shared laser CNN (laser_shared) are not stacked yet; "
                                 "train them apart")
        if len({a.updates for a in agents}) > 1 or len({float(a.actor_opt.step_count) for a in agents}) > 1:
            raise ValueError("SACStack: the agents have made different numbers of updates; stack runs that "
                             "started together (or train them apart)")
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
    def _stack_params(self, per_agent: list[list[torch.Tensor]], module: MLP, names: list[str]) -> list[torch.Tensor]:
        """Per-agent tensors of one module (in ``names`` order) → the stacked module's tensors."""
        out = []
        for j, name in enumerate(names):
            parts = [p[j] for p in per_agent]
            if name == "w1":
                parts = [_member_w1(t, t.shape[-1] // module.hidden if t.dim() == 2 else t.shape[0]) for t in parts]
            out.append(torch.cat(parts, dim=0))
        return out

    def _pieces(self, name: str) -> tuple[list[str], list[torch.nn.Parameter]]:
        module = self.nets[name]
        names, params = zip(*module.named_parameters())
        return [n.rsplit(".", 1)[-1] if n.startswith("encoder.") else n for n in names], list(params)

    def _split(self, stacked: torch.Tensor, name: str, like: list[torch.Tensor]) -> list[torch.Tensor]:
        """The stacked tensor ``stacked`` cut back into one piece per agent, in each agent's layout."""
        sizes = [t.shape[0] if name != "w1" or t.dim() == 3 else t.shape[1] // self.config.hidden for t in like]
        if name == "w1":
            return [_agent_w1(piece, t) for piece, t in zip(stacked.split(sizes, dim=0), like)]
        return list(stacked.split([t.shape[0] for t in like], dim=0))

    def _load_from_agents(self) -> None:
        with torch.no_grad():
            for name, module in self.nets.items():
                pnames, params = self._pieces(name)
                per_agent = [list(getattr(a, name).parameters()) for a in self.agents]
                for dst, src in zip(params, self._stack_params(per_agent, module, pnames)):
                    dst.copy_(src)
                module.mark_updated()
            self.log_alpha.copy_(torch.stack([a.log_alpha.detach() for a in self.agents]))
            for opt_name, opt in (("critic", self.critic_opt), ("actor", self.actor_opt)):
                agent_opts = [getattr(a, f"{opt_name}_opt") for a in self.agents]
                opt.step_count.copy_(agent_opts[0].step_count)
                for moment in ("exp_avg", "exp_avg_sq"):
                    stacked = self._stack_moments([getattr(o, moment) for o in agent_opts], opt_name)
                    for dst, src in zip(getattr(opt, moment), stacked):
                        dst.copy_(src)

    def _opt_layout(self, opt_name: str) -> list[tuple[str, str]]:
        """(module, parameter name) of every tensor of one optimizer, in its order."""
        out = []
        for mod in self._opt_modules[opt_name]:
            if mod == "log_alpha":
                out.append(("log_alpha", "log_alpha"))
            else:
                out += [(mod, n) for n in self._pieces(mod)[0]]
        return out

    def _stack_moments(self, per_agent: list[list[torch.Tensor]], opt_name: str) -> list[torch.Tensor]:
        out = []
        for j, (mod, name) in enumerate(self._opt_layout(opt_name)):
            parts = [p[j] for p in per_agent]
            if mod == "log_alpha":
                out.append(torch.stack(parts))
            elif name == "w1":
                h = self.config.hidden
                out.append(torch.cat([_member_w1(t, t.shape[-1] // h if t.dim() == 2 else t.shape[0]) for t in parts]))
            else:
                out.append(torch.cat(parts, dim=0))
        return out

    def sync(self) -> None:
        """Write the stacked state back into every agent (weights, Adam moments, α, update count)."""
        with torch.no_grad():
            for name in self.nets:
                pnames, params = self._pieces(name)
                agent_params = [list(getattr(a, name).parameters()) for a in self.agents]
                for j, (pname, p) in enumerate(zip(pnames, params)):
                    for dst, piece in zip([ap[j] for ap in agent_params], self._split(p, pname, [ap[j] for ap in agent_params])):
                        dst.copy_(piece)
                for a in self.agents:
                    getattr(a, name).mark_updated()
            for i, a in enumerate(self.agents):
                a.log_alpha.copy_(self.log_alpha[i])
                a.updates = self.updates
            for opt_name, opt in (("critic", self.critic_opt), ("actor", self.actor_opt)):
                agent_opts = [getattr(a, f"{opt_name}_opt") for a in self.agents]
                for o in agent_opts:
                    o.step_count.copy_(opt.step_count)
                for moment in ("exp_avg", "exp_avg_sq"):
                    for j, ((mod, pname), stacked) in enumerate(zip(self._opt_layout(opt_name), getattr(opt, moment))):
                        like = [getattr(o, moment)[j] for o in agent_opts]
                        pieces = list(stacked) if mod == "log_alpha" else self._split(stacked, pname, like)
                        for dst, piece in zip(like, pieces):
                            dst.copy_(piece)

    @property
    def updates(self) -> int:
        return self._updates

    @updates.setter
    def updates(self, n: int) -> None:
        self._updates = int(n)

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

    def _obs_for_mlp(self, obs: torch.Tensor) -> torch.Tensor:
        if self._mm_dtype is None or self.layout.laser > 0:
            return obs
        return obs.to(self._mm_dtype)

    def _noise(self, shape: tuple[int, ...]) -> torch.Tensor:
        return torch.stack([torch.randn(shape, generator=a._gen_update, device=self.device) for a in self.agents])

    # ---------------------------------------------------------------------------- update
    def update(self, batches: list[Batch]) -> list[dict[str, float]]:
        """One gradient step of every run on its own minibatch; returns each run's diagnostics."""
        if len(batches) != self.runs:
            raise ValueError(f"SACStack.update: give one batch per run ({self.runs}), got {len(batches)}")
        b = Batch(*(torch.stack(f) for f in zip(*batches)))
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
            q_hat = b.rew + cfg.gamma * (1.0 - b.terminated) * v_next  # 2018 Eq. 8, per run
        mean, log_std = self._policy(obs, dt)
        a_pi, logp = squashed_gaussian(mean, log_std, self._noise(mean.shape[1:]))
        q, q_pi = self._q(self.critic, torch.cat([obs, obs], 1), torch.cat([b.act, a_pi.detach()], 1), grad_rows=n)
        q = q[..., 0].view(r, 2, n)
        with torch.no_grad():
            v_hat = q_pi[..., 0].view(r, 2, n).min(1).values - alpha * logp.detach()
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
            y = b.rew + cfg.gamma * (1.0 - b.terminated) * (q_next - alpha * logp_all[:, n:])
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
