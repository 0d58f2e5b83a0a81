"""ONNX export of trained policies: ``alongside export RUN --onnx OUT.onnx``.

Every graph is written op by op from the trained weights (no tracing), so it reads like the
torch forward it mirrors and needs nothing from ``torch.onnx``:

========== ============================== ==================================================
kind       input                          outputs
========== ============================== ==================================================
nav        ``obs`` (B, sectors + 4)       ``action`` (B, 2) tanh(μ) ∈ [−1, 1]
attend     ``obs`` (B, 662 + 5)           ``action`` (B, 2)
mirrored   ``obs`` (B, 662 + 5)           ``action`` (B, 2): M_a(π(M_o(o))) (thesis ch. 6.1)
meta       ``obs`` (B, 662 + 5)           ``q`` (B, 3), ``choice`` (B,) int64 argmax
follower   ``union`` (B, 662 + 5)         ``cmd`` (B, 2) m/s, rad/s; ``choice`` (B,);
           [``extras`` (B, k)]            ``q`` (B, 3); ``candidates`` (B, 3, 2)
           [``sighting`` (B, 3)]
========== ============================== ==================================================

The follower graph is the whole deployed decision of thesis ch. 5: the meta-agent's view (the
person clipped to ``person_clip``), its greedy choice, σ_nav and σ_att (the action generator's
state conversions), the three sub-policies each scaled to its own velocity range, the smoothing
of Fig. 5.3 (Eq. 5.10–5.11) with the previous command read from the union state, and the clip to
the following range. Its input is the *unclipped* union state of Eq. 5.6:
``[662 ranges (m), person x, y in the robot frame (m), previous v (m/s), ω (rad/s), α (rad)]``.
A set whose sub-policies read more (``attend-robust``'s waypoint and the person's velocity,
``nav-planner``'s waypoint) takes them as a second input, ``extras``, laid out as
:class:`alongside.deploy.extras.DeployExtras` computes them (metadata ``alongside.extras``). A set
that sees the person in line of sight only (``alongside.target_obs`` visible) takes a third,
``sighting``: τ and his last seen velocity (:class:`alongside.deploy.extras.DeploySighting`).

Each file carries its observation layout, units and ranges as metadata (``metadata_props``:
``alongside.kind``, ``alongside.inputs`` JSON, ``alongside.bounds`` JSON, ...);
:func:`alongside.deploy.onnx_runtime.read_metadata` reads them back. ``alongside.robot`` names
the robot profile the policy was trained for (config field ``robot``: ``fetch``, ``fast`` or a
profile file), whose range the bounds are; a file written before it existed reads as ``fetch``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from alongside.deploy.shield import shield_options
from alongside.integration.generator import UNION_EXTRA, WIDEN_FROM
from alongside.integration.visibility import SIGHTING_EXTRA, TAU_CAP, VEL_CAP

__all__ = ["OPSET", "KINDS", "export_onnx", "policy_graph_kind"]

OPSET = 17
KINDS = ("nav", "attend", "mirrored", "meta", "follower")


# ---- a small graph builder --------------------------------------------------------------------
class _Graph:
    """Nodes and constants of one ONNX graph; every op returns the name of its output."""

    def __init__(self) -> None:
        self.nodes: list[Any] = []
        self.inits: list[Any] = []
        self._n = 0

    def _name(self, hint: str) -> str:
        self._n += 1
        return f"{hint}_{self._n}"

    def const(self, value: Any, dtype: Any = np.float32, hint: str = "c") -> str:
        from onnx import numpy_helper

        name = self._name(hint)
        self.inits.append(numpy_helper.from_array(np.ascontiguousarray(np.asarray(value, dtype)), name))
        return name

    def op(self, kind: str, *inputs: str, out: str | None = None, **attrs: Any) -> str:
        from onnx import helper

        name = out or self._name(kind.lower())
        self.nodes.append(helper.make_node(kind, list(inputs), [name], **attrs))
        return name

    def cols(self, x: str, start: int, stop: int) -> str:
        """x[:, start:stop]."""
        return self.op("Slice", x, self.const([start], np.int64), self.const([stop], np.int64),
                       self.const([1], np.int64))


def _t(p: Any) -> np.ndarray:
    return p.detach().cpu().numpy().astype(np.float32)


def _mlp(g: _Graph, mlp: Any, obs: str) -> str:
    """The forward of a one-member :class:`~alongside.agents.networks.MLP` (B, obs_dim) → (B, out)."""
    if mlp.members != 1:
        raise ValueError(f"export: an MLP of {mlp.members} members; only acting networks (one member) are exported.")
    n = mlp.layout.laser
    if mlp.skip_laser:  # laser_encoder 'none': the extras only
        x, w1 = g.cols(obs, n, mlp.layout.obs_dim), _t(mlp.w1)
    elif n > 0:
        clip = float(mlp.pool.clip if mlp.pool is not None else mlp.encoder.clip)
        laser = g.cols(obs, 0, n)
        x = g.op("Mul", g.op("Min", laser, g.const(clip)), g.const(1.0 / clip))  # min(r, clip)/clip ∈ [0, 1]
        if mlp.pool is not None:  # SectorPool: nearest range of each sector
            feats = g.op("ReduceMin", g.op("Gather", x, g.const(mlp.pool.index.cpu().numpy(), np.int64), axis=1),
                         axes=[2], keepdims=0)
            w1 = _t(mlp.w1)
        else:
            feats, w1 = _encoder(g, mlp.encoder, x), _t(mlp.w1)[0]
        x = g.op("Concat", feats, g.cols(obs, n, mlp.layout.obs_dim), axis=1)
    else:
        x, w1 = obs, _t(mlp.w1)
    h = g.op("Relu", g.op("Add", g.op("MatMul", x, g.const(w1)), g.const(_t(mlp.b1)[0])))
    h = g.op("Relu", g.op("Add", g.op("MatMul", h, g.const(_t(mlp.w2)[0])), g.const(_t(mlp.b2)[0])))
    return g.op("Add", g.op("MatMul", h, g.const(_t(mlp.w3)[0])), g.const(_t(mlp.b3)[0]))


def _encoder(g: _Graph, e: Any, x: str) -> str:
    """LaserEncoder (thesis Fig. 4.3) on scaled beams x (B, n): conv → ReLU → conv → ReLU →
    flatten → linear → ReLU, (B, features)."""
    h = g.op("Unsqueeze", x, g.const([1], np.int64))
    if e.pad:  # cover="all": free space (1.0 after the clip) beyond both ends of the scan
        h = g.op("Pad", h, g.const([0, 0, e.pad, 0, 0, e.pad], np.int64), g.const(1.0), mode="constant")
    h = g.op("Relu", g.op("Conv", h, g.const(_t(e.conv1_w)), g.const(_t(e.conv1_b)),
                          kernel_shape=[e.K1], strides=[e.S1]))
    h = g.op("Relu", g.op("Conv", h, g.const(_t(e.conv2_w)), g.const(_t(e.conv2_b)),
                          kernel_shape=[e.K2], strides=[e.S2]))
    h = g.op("Flatten", h, axis=1)  # channel-major, as torch's reshape
    return g.op("Relu", g.op("Add", g.op("MatMul", h, g.const(_t(e.w)[0])), g.const(_t(e.b)[0])))


def _actor(g: _Graph, sac: Any, obs: str) -> str:
    """SAC's deterministic action tanh(μ) (B, A) ∈ (−1, 1)."""
    if sac.encoder is not None:  # laser_shared: the one CNN's features and the extras, then the actor
        n, e = sac.layout.laser, sac.encoder
        x = g.op("Mul", g.op("Min", g.cols(obs, 0, n), g.const(e.clip)), g.const(1.0 / e.clip))
        obs = g.op("Concat", _encoder(g, e, x), g.cols(obs, n, sac.layout.obs_dim), axis=1)
    out = _mlp(g, sac.actor, obs)
    return g.op("Tanh", g.cols(out, 0, sac.act_dim))


def _mirror_obs(g: _Graph, obs: str, n: int, variant: str, vectors: int = 0) -> str:
    """M_o of :func:`alongside.envs.mirror.mirror_observation` (``vectors`` (x, y) values after α,
    each y negated)."""
    laser = g.cols(obs, 0, n)
    sign = [1.0, -1.0, 1.0, 1.0, -1.0] + [1.0, -1.0] * vectors  # person y, α, each vector's y
    if variant == "full":
        laser = g.op("Gather", laser, g.const(np.arange(n - 1, -1, -1), np.int64), axis=1)  # beam θ ↔ −θ
        sign[3] = -1.0  # previous ω
    extra = g.op("Mul", g.cols(obs, n, n + len(sign)), g.const(sign))
    return g.op("Concat", laser, extra, axis=1)


def _policy(g: _Graph, policy: Any, obs: str, n: int) -> str:
    """A SAC actor or a :class:`~alongside.envs.mirror.MirroredPolicy` around one: (B, 2) ∈ [−1, 1]."""
    from alongside.envs.mirror import MirroredPolicy

    if not isinstance(policy, MirroredPolicy):
        return _actor(g, policy, obs)
    for v in reversed(policy.variants):  # outermost first, as MirroredPolicy._act
        obs = _mirror_obs(g, obs, n, v, policy.vectors)
    a = _actor(g, policy.policy, obs)
    if len(policy.variants) % 2:
        a = g.op("Mul", a, g.const([1.0, -1.0]))  # M_a: ω negated
    return a


def _scale(g: _Graph, a: str, bounds: np.ndarray) -> str:
    """:func:`alongside.envs.core.scale_action`: [−1, 1] → [lo, hi] linearly, clipped."""
    b = np.asarray(bounds, np.float64)
    lo, hi = b[[0, 2]], b[[1, 3]]
    x = g.op("Add", g.op("Mul", g.op("Add", a, g.const(1.0)), g.const((hi - lo) / 2.0)), g.const(lo))
    return g.op("Max", g.op("Min", x, g.const(hi)), g.const(lo))


def _clip_dist(g: _Graph, xy: str, d: str, clip: float | None) -> str:
    """xy (B, 2) scaled to at most ``clip`` m away, same direction (``FollowingTask.observe``, σ_nav)."""
    if clip is None:
        return xy
    return g.op("Mul", xy, g.op("Min", g.const(1.0), g.op("Div", g.const(float(clip)), g.op("Max", d, g.const(1e-9)))))


def _sectors(g: _Graph, laser: str, n: int, view: Any) -> str:
    """The navigation observation's sectors (:class:`alongside.envs.navigation.SectorView`)."""
    x = g.op("Min", laser, g.const(float(view.l_max)))
    starts = (np.arange(view.n) * n) // view.n
    ends = np.append(starts[1:], n)
    if view.stat == "mean":  # Eq. 3.3: a (n, sectors) averaging matrix
        avg = np.zeros((n, view.n), np.float32)
        for s, (a, b) in enumerate(zip(starts, ends)):
            avg[a:b, s] = 1.0 / (b - a)
        return g.op("MatMul", x, g.const(avg))
    width = int((ends - starts).max())
    idx = np.array([list(range(a, b)) + [a] * (width - (b - a)) for a, b in zip(starts, ends)], np.int64)
    return g.op("ReduceMin", g.op("Gather", x, g.const(idx, np.int64), axis=1), axes=[2], keepdims=0)


def _norm(g: _Graph, xy: str) -> str:
    """(B, 1) the length of each row of ``xy`` (B, 2)."""
    return g.op("Sqrt", g.op("ReduceSum", g.op("Mul", xy, xy), g.const([1], np.int64), keepdims=1))


def _on_left(g: _Graph, union: str, n: int) -> str:
    """(B, 1) bool: the robot is on the person's left (``generator.robot_side``: x sin α − y cos α ≥ 0)."""
    alpha = g.cols(union, n + 4, n + 5)
    lhs = g.op("Sub", g.op("Mul", g.cols(union, n, n + 1), g.op("Sin", alpha)),
               g.op("Mul", g.cols(union, n + 1, n + 2), g.op("Cos", alpha)))
    return g.op("GreaterOrEqual", lhs, g.const([[0.0]]))


def _choice(g: _Graph, q: str, d: str, gp: Any, union: str | None = None, n: int = 0) -> str:
    """The meta-agent's greedy choice (B,): argmax Q over the sub-policies whose domain holds at
    the person's distance d (B, 1) (``GeneratorParams.attend_within``, ``nav_beyond``; all of
    them where none is set) and, with ``own_side_within``, on the robot's side of him (from the
    union state ``union``, n beams), the first maximum as numpy's argmax."""
    if (gp.attend_within, gp.nav_beyond, gp.own_side_within) != (None, None, None):
        yes = g.op("Equal", d, d)  # (B, 1) true
        att = g.op("LessOrEqual", d, g.const(gp.attend_within)) if gp.attend_within is not None else yes
        nav = g.op("GreaterOrEqual", d, g.const(gp.nav_beyond)) if gp.nav_beyond is not None else yes
        left = right = att
        if gp.own_side_within is not None:
            on_left = _on_left(g, union, n)
            near = g.op("Less", d, g.const(gp.own_side_within))
            left = g.op("And", att, g.op("Not", g.op("And", near, g.op("Not", on_left))))
            right = g.op("And", att, g.op("Not", g.op("And", near, on_left)))
        q = g.op("Where", g.op("Concat", left, nav, right, axis=1), q, g.const(-np.inf))
    return g.op("ArgMax", q, axis=1, keepdims=0)


def _robot_side(g: _Graph, union: str, n: int) -> str:
    """(B,) int64 :func:`~alongside.integration.generator.robot_side`: 0 (his left), else 2."""
    side = g.op("Where", _on_left(g, union, n), g.const([[0]], np.int64), g.const([[2]], np.int64))
    return g.op("Squeeze", side, g.const([1], np.int64))


def _executed(g: _Graph, choice: str, d: str, gp: Any, union: str, n: int) -> str:
    """(B,) :func:`~alongside.integration.generator.executed_choice`: navigation for an attending
    choice beyond ``attend_within``, the robot's side for navigation within ``nav_beyond`` and
    for the other side within ``own_side_within``; the choice itself elsewhere."""
    dd = g.op("Squeeze", d, g.const([1], np.int64))  # (B,)
    nav = g.const([1], np.int64)
    if gp.attend_within is not None:
        far = g.op("And", g.op("Not", g.op("Equal", choice, nav)), g.op("Greater", dd, g.const([gp.attend_within])))
        choice = g.op("Where", far, nav, choice)
    if gp.nav_beyond is None and gp.own_side_within is None:
        return choice
    is_nav = g.op("Equal", choice, nav)
    no = g.op("Not", g.op("Equal", dd, dd))  # (B,) false
    near_nav = g.op("And", is_nav, g.op("Less", dd, g.const([gp.nav_beyond]))) if gp.nav_beyond is not None else no
    near_att = (g.op("And", g.op("Not", is_nav), g.op("Less", dd, g.const([gp.own_side_within])))
                if gp.own_side_within is not None else no)
    return g.op("Where", g.op("Or", near_nav, near_att), _robot_side(g, union, n), choice)


def _follower(g: _Graph, union: str, sub: Any, meta: Any, fp: Any, extras: Any = None, n: int = 662,
              shifted: bool = False) -> dict[str, str]:
    """The follower's decision from the union state of ``n`` beams; ``extras``: the
    :class:`~alongside.deploy.extras.DeployExtras` its sub-policies read, from the graph's
    ``extras`` input (None: the union state only); under ``fp.target_obs`` visible the meta-agent
    also reads the ``sighting`` input (τ, his last seen velocity) after the union state, and with
    ``shifted`` (a run of ``meta_layout`` shifted) its own domain mask reads the person from the
    meta-agent's view three columns on, as it was trained; the choice then acts as
    ``executed_choice`` has it."""
    cut = {} if extras is None else {k: g.cols("extras", a, b) for k, (a, b) in extras.slices.items()}
    laser = g.cols(union, 0, n)
    person = g.cols(union, n, n + 2)
    prev = g.cols(union, n + 2, n + 4)
    d = _norm(g, person)  # (B, 1)
    # the meta-agent's view: the union state with the person clipped (FollowingTask.observe)
    meta_obs = g.op("Concat", laser, _clip_dist(g, person, d, fp.person_clip), g.cols(union, n + 2, n + UNION_EXTRA),
                    *(["sighting"] if fp.target_obs == "visible" else []), axis=1)
    q = _mlp(g, meta.q_net, meta_obs)
    gp = fp.generator
    if shifted:  # the mask it trained with: the "person" from the previous ω and α (FollowTrainConfig.meta_layout)
        k = n + SIGHTING_EXTRA
        choice = _choice(g, q, _norm(g, g.cols(meta_obs, k, k + 2)), gp, meta_obs, k)
    else:
        choice = _choice(g, q, d, gp, union, n)
    choice = _executed(g, choice, d, gp, union, n)
    # σ_att is the identity; σ_nav: sectors, the person as the goal (clipped), the previous (v, ω)
    # (with a planner's waypoint after the goal, as NavigationTask.observe lays it out)
    nav_obs = g.op("Concat", _sectors(g, laser, n, sub.nav_view), _clip_dist(g, person, d, sub.nav_goal_clip),
                   *([cut["nav"]] if "nav" in cut else []), prev, axis=1)
    att = {"left": union, "right": union}
    if gp.side_widen is not None:  # generator.widened_person: him shown further out, by his speed
        width = extras.slices["left"][1] - extras.slices["left"][0]  # his velocity: its last two values
        w = g.op("Max", g.op("Min", g.op("Sub", _norm(g, g.cols(cut["left"], width - 2, width)), g.const(WIDEN_FROM)), g.const(float(gp.side_widen))),
                 g.const(0.0))  # (B, 1) m
        alpha = g.cols(union, n + 4, n + 5)
        away = g.op("Mul", w, g.op("Concat", g.op("Sin", alpha), g.op("Neg", g.op("Cos", alpha)), axis=1))  # his right
        rest = g.cols(union, n + 2, n + UNION_EXTRA)
        att = {"left": g.op("Concat", laser, g.op("Add", person, away), rest, axis=1),
               "right": g.op("Concat", laser, g.op("Sub", person, away), rest, axis=1)}
    left, right = [g.op("Concat", att[k], cut[k], axis=1) if k in cut else att[k] for k in ("left", "right")]
    cands = [_scale(g, _policy(g, sub.left, left, n), sub.att_bounds),
             _scale(g, _policy(g, sub.nav, nav_obs, n), sub.nav_bounds),
             _scale(g, _policy(g, sub.right, right, n), sub.att_bounds)]
    one = g.const([1], np.int64)
    candidates = g.op("Concat", *[g.op("Unsqueeze", c, one) for c in cands], axis=1)  # (B, 3, 2)
    # the chosen candidate through a one-hot mask (no dynamic shapes)
    onehot = g.op("Cast", g.op("Equal", g.op("Unsqueeze", choice, one), g.const([[0, 1, 2]], np.int64)), to=1)
    a_t = g.op("ReduceSum", g.op("Mul", candidates, g.op("Unsqueeze", onehot, g.const([2], np.int64))), one, keepdims=0)
    smoothed = g.op("Add", g.op("Mul", a_t, g.const(gp.k1)), g.op("Mul", prev, g.const(gp.k2)))  # Eq. 5.10
    attending = g.op("Not", g.op("Equal", g.op("Unsqueeze", choice, one), g.const([[1]], np.int64)))  # (B, 1)
    if gp.variant == "full":
        mask = g.op("Or", attending, g.op("Not", attending))
    elif gp.variant == "half":
        mask = attending
    else:  # "proposed" (Fig. 5.3): an attending choice, or the person nearer than ξ
        mask = g.op("Or", attending, g.op("Less", d, g.const([[gp.xi]])))
    b = fp.bounds
    cmd = g.op("Max", g.op("Min", g.op("Where", mask, smoothed, a_t), g.const(b[[1, 3]])), g.const(b[[0, 2]]))
    return {"cmd": g.op("Identity", cmd, out="cmd"), "choice": g.op("Identity", choice, out="choice"),
            "q": g.op("Identity", q, out="q"), "candidates": g.op("Identity", candidates, out="candidates")}


# ---- layouts (metadata) -----------------------------------------------------------------------
def _laser_meta() -> dict[str, Any]:
    from alongside.sim.world import LaserParams

    lp = LaserParams()
    return {"n_beams": lp.n_beams, "angle_min_rad": -lp.fov / 2, "angle_max_rad": lp.fov / 2,
            "range_min_m": lp.range_min, "range_max_m": lp.range_max,
            "frame": "robot: x forward, y left, at the centre"}


# a follower that sees the person in line of sight only: its "sighting" input (DeploySighting.extra)
SIGHTING_LAYOUT = [
    {"name": "tau", "start": 0, "size": 1, "unit": "s", "note": f"since the person was last seen (0: now), at most {TAU_CAP:g}"},
    {"name": "last_seen_velocity", "start": 1, "size": 2, "unit": "m/s",
     "note": f"his velocity when last seen, robot frame, within ±{VEL_CAP:g}"}]


def _union_layout(n: int) -> list[dict[str, Any]]:
    def entry(name: str, start: int, size: int, unit: str, note: str) -> dict[str, Any]:
        return {"name": name, "start": start, "size": size, "unit": unit, "note": note}

    return [entry("laser", 0, n, "m", "ranges, beams evenly from angle_min to angle_max"),
            entry("person_x", n, 1, "m", "target in the robot frame (x forward)"),
            entry("person_y", n + 1, 1, "m", "target in the robot frame (y left)"),
            entry("prev_v", n + 2, 1, "m/s", "previous commanded linear velocity"),
            entry("prev_w", n + 3, 1, "rad/s", "previous commanded angular velocity"),
            entry("alpha", n + 4, 1, "rad", "target heading minus robot heading, (-pi, pi]")]


def _attend_layout(n: int, cfg: Any) -> list[dict[str, Any]]:
    """An attending run's observation: the union state, then its waypoint and the person's velocity where read."""
    out, at = _union_layout(n), n + UNION_EXTRA
    for name, unit, note, read in (("waypoint", "m", "where the path to the spot leads obs_waypoint m on, robot frame",
                                    cfg.obs_waypoint is not None),
                                   ("person_velocity", "m/s", "the target's velocity, robot frame", cfg.obs_person_velocity)):
        if read:
            out.append({"name": name, "start": at, "size": 2, "unit": unit, "note": note})
            at += 2
    return out


def _nav_layout(view: Any, waypoint: float | None = None) -> list[dict[str, Any]]:
    s = view.n
    out = [{"name": "sectors", "start": 0, "size": s, "unit": "m",
            "note": f"{view.stat} of the 662 ranges clipped at {view.l_max} m over {s} consecutive sectors"},
           {"name": "goal_x", "start": s, "size": 1, "unit": "m", "note": "goal in the robot frame"},
           {"name": "goal_y", "start": s + 1, "size": 1, "unit": "m", "note": "goal in the robot frame"}]
    if waypoint is not None:
        out.append({"name": "waypoint", "start": s + 2, "size": 2, "unit": "m",
                    "note": f"where the path to the goal leads {waypoint} m on, robot frame"})
        s += 2
    return out + [{"name": "prev_v", "start": s + 2, "size": 1, "unit": "m/s", "note": "previous command"},
                  {"name": "prev_w", "start": s + 3, "size": 1, "unit": "rad/s", "note": "previous command"}]


def _width(layout: list[dict[str, Any]]) -> int:
    """The input width a layout describes."""
    return layout[-1]["start"] + layout[-1]["size"]


def _bounds(v_min: float, v_max: float, w_min: float, w_max: float) -> dict[str, float]:
    return {"v_min_mps": v_min, "v_max_mps": v_max, "w_min_radps": w_min, "w_max_radps": w_max}


# ---- what a folder holds ----------------------------------------------------------------------
def policy_graph_kind(run: str | Path) -> str:
    """Which graph ``run`` exports to: "follower" for a policy set (a folder with nav/, left/,
    right/, meta/, or "shipped"), else the run's own kind (nav, attend, mirrored, meta)."""
    from alongside.training.checkpoint import load_checkpoint
    from alongside.tasks.policy_sets import SHIPPED, policy_set_folder, shipped_sets
    from alongside.training.policies import policy_file, policy_kind

    path = policy_set_folder(run)  # "shipped" or a shipped set's name: the package's folder
    if all((path / p / "policy.pt").exists() for p in ("nav", "left", "right", "meta")):
        return "follower"
    if not (path / "policy.pt").exists():
        raise ValueError(f"export {path}: no policy.pt and no policy set (nav/, left/, right/, meta/) there. Fix: give "
                         f"a finished run folder, a policy set folder, or a shipped set: {', '.join([SHIPPED, *shipped_sets()])}.")
    kind = policy_kind(path)
    if kind == "attend" and load_checkpoint(policy_file(path, "auto")).get("mirror"):
        return "mirrored"
    if kind == "follow":
        return "meta"
    if kind not in ("nav", "attend"):
        raise ValueError(f"export {path}/policy.pt: kind {kind or 'unknown'!r} is not a policy. Fix: give a run of "
                         "`alongside train nav|attend|follow` or `alongside mirror`.")
    return kind


def _build(run: str | Path) -> tuple[_Graph, dict[str, Any], list[tuple[str, int]], dict[str, Any]]:
    """The graph of ``run``, its metadata, its inputs (name, width) and the torch objects it came from."""
    from alongside.deploy.extras import DeployExtras
    from alongside.tasks.attend import attend_params
    from alongside.tasks.policy_sets import load_policy_set, policy_set_folder
    from alongside.tasks.follow_config import follow_params
    from alongside.training.policies import load_policy, policy_file
    from alongside.tasks.nav import nav_params

    kind = policy_graph_kind(run)
    g = _Graph()
    n = _laser_meta()["n_beams"]
    if kind == "follower":
        sub, meta, cfg = load_policy_set(run)
        fp = follow_params(cfg)
        extras = DeployExtras.of(sub, fp.generator.side_widen)
        _follower(g, "union", sub, meta, fp, extras, n, cfg.meta_layout == "shifted")  # shifted: visible only
        inputs = {"union": _union_layout(n)}
        if extras is not None:
            inputs["extras"] = extras.meta()["layout"]
        if fp.target_obs == "visible":
            inputs["sighting"] = SIGHTING_LAYOUT
        md = {"kind": kind, "source": str(policy_set_folder(run)),
              "inputs": inputs,
              "outputs": {"cmd": "(B, 2) v m/s, w rad/s: the command to send", "choice": "(B,) 0 left, 1 nav, 2 right",
                          "q": "(B, 3) meta-agent Q values", "candidates": "(B, 3, 2) each sub-policy's (v, w)"},
              "bounds": _bounds(fp.v_min, fp.v_max, fp.w_min, fp.w_max),
              "smoothing": {"variant": fp.smoothing, "k1": list(fp.k1), "k2": list(fp.k2), "xi_m": fp.xi},
              "domains_m": {"attend_within": fp.attend_within, "nav_beyond": fp.nav_beyond,
                            "own_side_within": fp.own_side_within},
              "person_clip_m": fp.person_clip, "nav_goal_clip_m": sub.nav_goal_clip,
              "nav_view": {"n": sub.nav_view.n, "l_max_m": sub.nav_view.l_max, "stat": sub.nav_view.stat},
              "nav_bounds": sub.nav_bounds.tolist(), "att_bounds": sub.att_bounds.tolist(),
              "sources": sub.sources,
              "control": {"step": "stc: hold each command >= 0.1 s, until odometry (v, w) is within 0.3 of it",
                          "stop": "zero Twist on stale or invalid inputs (alongside.deploy.core)"}}
        md["shield_s"] = fp.attend.shield  # the safety shield it trained behind (FollowerCore runs it)
        md["shield_options"] = shield_options(fp.attend)  # its options, those set (DeployShield takes them)
        if extras is not None:  # what the robust sub-policies read beyond the union state
            md["extras"] = {**extras.meta(), "note": "robot frame: each waypoint that far along the straight line to "
                            "the person (nav) or his left/right spot, then his velocity m/s (DeployExtras)"}
        # the person always known (oracle), or seen in line of sight only (visible: FollowerCore's
        # DeploySighting gives the "sighting" input and the belief, predict_horizon_s past a sighting)
        md["target_obs"], md["predict_horizon_s"] = fp.target_obs, fp.predict_horizon
        md["robot"] = cfg.robot  # the profile the set drives: FollowerCore's shield and range come from it
        widths = [("union", n + UNION_EXTRA)] + ([("extras", extras.width)] if extras is not None else []) + (
            [("sighting", SIGHTING_EXTRA)] if fp.target_obs == "visible" else [])
        return g, md, widths, {"sub": sub, "meta": meta, "params": fp}
    path = Path(run)
    src = str(policy_file(path, "auto"))
    if kind == "nav":
        agent, cfg = load_policy(path, "nav", "auto")
        view = nav_params(cfg).view
        g.op("Identity", _actor(g, agent, "obs"), out="action")
        p = nav_params(cfg, final_speed=True)  # the speed the run ends at, scaled to its robot
        b = p.speed_range(p.speed)
        layout = _nav_layout(view, cfg.obs_waypoint)
        md = {"kind": kind, "source": src, "inputs": {"obs": layout},
              "outputs": {"action": "(B, 2) in [-1, 1], linear onto bounds"},
              "bounds": _bounds(b.v_min, b.v_max, b.w_min, b.w_max), "robot": cfg.robot}
        return g, md, [("obs", _width(layout))], {"policy": agent}
    if kind in ("attend", "mirrored"):
        agent, cfg = load_policy(path, "attend", "auto")
        g.op("Identity", _policy(g, agent, "obs", n), out="action")
        a = attend_params(cfg)  # its robot's range, reversing at most as fast as the run's v_min
        layout = _attend_layout(n, cfg)
        md = {"kind": kind, "source": src, "side": cfg.side, "inputs": {"obs": layout},
              "outputs": {"action": "(B, 2) in [-1, 1], linear onto bounds"},
              "bounds": _bounds(a.v_min, a.v_max, a.w_min, a.w_max)}
        if kind == "mirrored":
            md["mirror_variants"] = list(agent.variants)
        md["robot"] = cfg.robot
        return g, md, [("obs", _width(layout))], {"policy": agent}
    agent, cfg = load_policy(path, "follow")  # the meta-agent alone
    if not cfg.meta:
        raise ValueError(f"export {path}: a '{cfg.method}' SAC baseline, not a meta-agent. Fix: export its policy set.")
    q = _mlp(g, agent.q_net, "obs")
    g.op("Identity", q, out="q")
    person = g.cols("obs", n, n + 2)
    d = g.op("Sqrt", g.op("ReduceSum", g.op("Mul", person, person), g.const([1], np.int64), keepdims=1))
    gp = follow_params(cfg).generator
    g.op("Identity", _choice(g, q, d, gp, "obs", n), out="choice")
    md = {"kind": kind, "source": src, "inputs": {"obs": _union_layout(n)},
          "outputs": {"q": "(B, 3) Q values", "choice": "(B,) 0 left, 1 nav, 2 right, among the admissible ones"},
          "person_clip_m": cfg.person_clip, "note": "obs: the union state with the person clipped to person_clip_m",
          "domains_m": {"attend_within": gp.attend_within, "nav_beyond": gp.nav_beyond,
                        "own_side_within": gp.own_side_within}, "robot": cfg.robot}
    return g, md, [("obs", n + UNION_EXTRA)], {"policy": agent}


_OUTPUTS = {"nav": ("action",), "attend": ("action",), "mirrored": ("action",), "meta": ("q", "choice"),
            "follower": ("cmd", "choice", "q", "candidates")}


def export_onnx(run: str | Path, out: str | Path) -> dict[str, Any]:
    """Write the ONNX graph of ``run`` (a run folder, a policy set folder or "shipped") to
    ``out``; returns its metadata (also stored in the file). The file is checked by
    ``onnx.checker`` before it is written."""
    try:
        import onnx
        from onnx import TensorProto, helper
    except ImportError as exc:
        raise ValueError(f"export: {exc}. Fix: pip install -c constraints.txt -e '.[deploy]'.") from None
    out = Path(out)
    if out.suffix != ".onnx":
        raise ValueError(f"--onnx {out}: the file must end in .onnx. Fix: e.g. --onnx follower.onnx.")
    if out.is_dir():
        raise ValueError(f"--onnx {out}: is a folder. Fix: give a file path.")
    g, md, inputs, _ = _build(run)
    kind = md["kind"]
    dtypes = {"choice": TensorProto.INT64}
    shapes = {"cmd": ["B", 2], "action": ["B", 2], "q": ["B", 3], "choice": ["B"], "candidates": ["B", 3, 2]}
    graph = helper.make_graph(
        g.nodes, f"alongside_{kind}",
        [helper.make_tensor_value_info(name, TensorProto.FLOAT, ["B", width]) for name, width in inputs],
        [helper.make_tensor_value_info(o, dtypes.get(o, TensorProto.FLOAT), shapes[o]) for o in _OUTPUTS[kind]],
        initializer=g.inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="alongside")
    model.ir_version = 8  # readable by onnxruntime ≥ 1.14
    md = {**md, "opset": OPSET}
    helper.set_model_props(model, {f"alongside.{k}": json.dumps(v) for k, v in md.items()})
    onnx.checker.check_model(model, full_check=True)
    from alongside.training.checkpoint import atomic_write_bytes
    from alongside.training.lock import file_lock

    with file_lock(out, "export", flag="--onnx"):
        atomic_write_bytes(out, model.SerializeToString())  # a full disk leaves no out.tmp behind
    return md
