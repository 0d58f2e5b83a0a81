"""Networks: shapes, the fused stacked-MLP backward against autograd, low-precision path."""

import ast
import pathlib

import pytest
import torch

from alongside.agents import MLP, LaserEncoder, ObsLayout
from alongside.agents.networks import _StackedMLPFn

AGENTS_DIR = pathlib.Path(__file__).parents[2] / "src" / "alongside" / "agents"


def _gen(seed: int = 0) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def test_agents_import_only_torch_numpy_gymnasium_spaces():
    """STYLE: agents knows torch and gymnasium.spaces, never alongside.sim / alongside.envs; of
    alongside only the bottom layer, alongside.limits (file and memory bounds)."""
    allowed_roots = {"torch", "numpy", "gymnasium", "__future__", "math", "dataclasses",
                     "typing", "copy", "functools", "collections"}  # fmt: skip
    for path in AGENTS_DIR.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                roots = {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                if node.module == "alongside.limits":
                    continue
                roots = {node.module.split(".")[0]}
                if node.module == "gymnasium":
                    assert {a.name for a in node.names} <= {"spaces"}, path
            else:
                continue
            assert roots <= allowed_roots, f"{path.name} imports {roots - allowed_roots}"


@pytest.mark.parametrize("sectors", [2, 20, 30, 331])
def test_sector_pool_is_the_nearest_clipped_range_of_each_sector(sectors):
    """The pooled features equal clipping every beam and taking the minimum over each sector's
    beam indices (the ONNX export's gather), NaN and beyond-clip ranges included."""
    from alongside.agents.networks import SectorPool

    pool = SectorPool(662, sectors)
    x = torch.rand(7, 662, generator=torch.Generator().manual_seed(sectors)) * 8.0
    x[0, 0], x[1] = float("nan"), 9.0
    want = (x.clamp(max=pool.clip) * (1.0 / pool.clip))[:, pool.index].amin(-1)
    got = pool(x)
    assert got.shape == (7, sectors) and torch.equal(torch.nan_to_num(got, 7.0), torch.nan_to_num(want, 7.0))
    assert torch.isnan(got[0, 0]) and torch.all(got[1] == 1.0)
    assert torch.equal(pool(x[:, :])[2:], pool(x[2:].contiguous()))  # a view or a copy alike


def test_laser_encoder_shapes():
    enc = LaserEncoder(662, members=2, features=64, generator=_gen())
    out = enc(torch.rand(5, 662) * 25.0)
    assert out.shape == (2, 5, 64)
    assert torch.all(out >= 0)  # ReLU features


def test_laser_encoder_reads_ranges_clipped_and_scaled():
    enc = LaserEncoder(662, members=1, features=16, clip=5.0, generator=_gen())
    near = torch.rand(3, 662) * 4.0
    far_a, far_b = near.clone(), near.clone()
    far_a[:, 300:] = 6.0
    far_b[:, 300:] = 25.0  # beyond the clip: reads the same as 6 m
    assert torch.equal(enc(far_a), enc(far_b))
    assert not torch.equal(enc(near), enc(far_a))  # inside the clip ranges matter
    twice = LaserEncoder(662, members=1, features=16, clip=10.0, generator=_gen())
    assert torch.allclose(twice(2 * near), enc(near), atol=1e-6)  # the input is r / clip
    with pytest.raises(ValueError, match="clip"):
        LaserEncoder(662, clip=0.0, generator=_gen())


@pytest.mark.parametrize("members,act_dim,out_dim", [(1, 0, 4), (2, 2, 1)])
def test_mlp_shapes_for_both_layouts(members, act_dim, out_dim):
    for layout in (ObsLayout(extra=667), ObsLayout(laser=662, extra=5), ObsLayout(extra=14)):
        net = MLP(layout, out_dim, act_dim=act_dim, hidden=32, members=members, generator=_gen())
        act = torch.rand(7, act_dim) * 2 - 1 if act_dim else None
        out = net(torch.rand(7, layout.obs_dim), act)
        assert out.shape == (members, 7, out_dim)


def test_members_are_independent_networks():
    """Stacked member i equals an MLP built from member i's weights alone."""
    layout = ObsLayout(extra=6)
    net = MLP(layout, 1, act_dim=2, hidden=8, members=2, generator=_gen())
    obs, act = torch.randn(4, 6), torch.randn(4, 2)
    out = net(obs, act)
    xa = torch.cat([obs, act], 1)
    for i in range(2):
        w1 = net.w1[:, i * 8 : (i + 1) * 8]
        h1 = torch.relu(xa @ w1 + net.b1[i])
        h2 = torch.relu(h1 @ net.w2[i] + net.b2[i])
        torch.testing.assert_close(out[i], h2 @ net.w3[i] + net.b3[i])


def _reference(x, act, w1, b1, w2, b2, w3, b3):
    n, h = w2.shape[0], w2.shape[1]
    if x.dim() == 2:
        xa = torch.cat([x, act], 1) if act is not None else x
        z1 = (xa @ w1).view(x.shape[0], n, h).transpose(0, 1) + b1
    else:
        xa = torch.cat([x, act.expand(n, *act.shape)], 2) if act is not None else x
        z1 = torch.bmm(xa, w1) + b1
    h2 = torch.relu(torch.bmm(torch.relu(z1), w2) + b2)
    return torch.bmm(h2, w3) + b3


@pytest.mark.parametrize("shared", [True, False])
@pytest.mark.parametrize("with_act", [True, False])
@pytest.mark.parametrize("out_dim", [1, 3])
def test_stacked_mlp_backward_matches_autograd(shared, with_act, out_dim):
    torch.manual_seed(0)
    n, b, dx, a, h = 2, 5, 7, 2, 6
    f64 = dict(dtype=torch.float64, requires_grad=True)
    x = torch.randn((b, dx) if shared else (n, b, dx), dtype=torch.float64)
    x.requires_grad_(not shared)
    act = torch.randn(b, a, **f64) if with_act else None
    din = dx + (a if with_act else 0)
    w1 = torch.randn((din, n * h) if shared else (n, din, h), **f64)
    rest = [torch.randn(s, **f64) for s in [(n, 1, h), (n, h, h), (n, 1, h), (n, h, out_dim),
                                             (n, 1, out_dim)]]  # fmt: skip
    inputs = (x, act, w1, *rest)
    assert torch.autograd.gradcheck(
        lambda *t: _StackedMLPFn.apply(*t, None, None, None, None, None), inputs
    )
    torch.testing.assert_close(
        _StackedMLPFn.apply(*inputs, None, None, None, None, None), _reference(*inputs)
    )


def test_grad_rows_split_treats_tail_as_constant():
    net = MLP(ObsLayout(extra=5), 3, hidden=8, generator=_gen())
    obs = torch.randn(6, 5)
    head, tail = net(obs, grad_rows=4)
    assert head.shape == (1, 4, 3) and tail.shape == (1, 2, 3)
    assert head.requires_grad and not tail.requires_grad
    torch.testing.assert_close(torch.cat([head, tail], 1), net(obs))
    g_split = torch.autograd.grad(head.square().sum(), list(net.parameters()))
    g_ref = torch.autograd.grad(net(obs[:4]).square().sum(), list(net.parameters()))
    for gs, gr in zip(g_split, g_ref):
        torch.testing.assert_close(gs, gr)


def test_frozen_forward_gives_no_weight_gradients():
    net = MLP(ObsLayout(extra=5), 1, act_dim=2, hidden=8, members=2, generator=_gen())
    act = torch.randn(3, 2, requires_grad=True)
    out = net(torch.randn(3, 5), act, frozen=True)
    out.sum().backward()
    assert act.grad is not None and all(p.grad is None for p in net.parameters())


def test_bfloat16_matmuls_stay_close_to_float32():
    net = MLP(ObsLayout(extra=667), 1, act_dim=2, hidden=256, members=2, generator=_gen())
    obs, act = torch.rand(128, 667) * 5, torch.rand(128, 2) * 2 - 1
    ref = net(obs, act)
    low = net(obs, act, matmul_dtype=torch.bfloat16)
    assert low.dtype == torch.float32
    assert ((low - ref).norm() / ref.norm()).item() < 1e-2


def test_low_precision_copies_follow_weight_updates():
    net = MLP(ObsLayout(extra=5), 1, hidden=8, generator=_gen())
    obs = torch.randn(4, 5)
    before = net(obs, matmul_dtype=torch.bfloat16)
    with torch.no_grad():
        net.w2.mul_(2.0)  # an in-place edit (bumps the version counter)
    after = net(obs, matmul_dtype=torch.bfloat16)
    assert not torch.allclose(before, after)
    torch.testing.assert_close(after, net(obs), rtol=2e-2, atol=2e-2)


def test_obs_layout_validation():
    with pytest.raises(ValueError, match="laser"):
        ObsLayout(laser=5, extra=2)
    with pytest.raises(ValueError, match="extra"):
        ObsLayout(extra=-1)
    assert ObsLayout(laser=662, extra=5).obs_dim == 667


def test_laser_cnn_covering_all_beams_reads_every_beam_mirror_symmetrically():
    """cover="all": the scan is padded so that both convolutions tile it; every beam moves the
    features, and reversing the beams equals the encoder with every window reversed."""
    import torch

    from alongside.agents.networks import LaserEncoder

    g = torch.Generator().manual_seed(0)
    old = LaserEncoder(662, 1, 16, generator=g)
    enc = LaserEncoder(662, 1, 16, generator=torch.Generator().manual_seed(0), cover="all")
    assert old.pad == 0 and old.flat == 16 * 40 and enc.pad == 5 and enc.flat == 16 * 41
    x = torch.rand(3, 662) * 4
    for e, reads_last in ((old, False), (enc, True)):
        y = x.clone()
        y[:, 658] = 0.1  # one of the last 6 beams
        assert bool((e(x) - e(y)).abs().max() > 0) is reads_last
    # the mirror image: reversed kernels, and the linear layer reading the positions reversed
    mirror = LaserEncoder(662, 1, 16, generator=torch.Generator().manual_seed(1), cover="all")
    with torch.no_grad():
        mirror.conv1_w.copy_(enc.conv1_w.flip(-1))
        mirror.conv1_b.copy_(enc.conv1_b)
        mirror.conv2_w.copy_(enc.conv2_w.flip(-1))
        mirror.conv2_b.copy_(enc.conv2_b)
        w = enc.w.view(1, 16, 41, 16)  # (member, channel, position, feature)
        mirror.w.copy_(w.flip(2).reshape(1, 16 * 41, 16))
        mirror.b.copy_(enc.b)
    torch.testing.assert_close(mirror(x.flip(-1)), enc(x), rtol=1e-5, atol=1e-5)
