"""Draw the attending rewards (thesis Fig. 4.2 analogue) and the WSAS schedule into
docs/img/rewards/ (the pictures in docs/rewards.md; never drawn by hand):

- position_both.png, position_left.png, position_right.png: the position reward r_pos around the
  person for each ``side``, in the person frame drawn with his heading up;
- orientation.png: the orientation reward r_ori against α;
- wsas.png: the smoothing weights (Δ_v, Δ_ω) of WSAS and the two baselines over the episodes.

The values come from the functions the environment uses (``alongside.envs.attending``,
``alongside.envs.smoothing``) with their default parameters, so the plots cannot drift from the code.

Run from the repository root:  .venv/bin/python scripts/plot_rewards.py [--out docs/img/rewards]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))  # works from a plain checkout, installed or not

from alongside.envs.attending import SIDES, AttendParams, orientation_reward, position_reward  # noqa: E402
from alongside.envs.smoothing import SmoothingParams, smoothing_weights  # noqa: E402
from alongside.sim.maps import HUMAN_RADIUS  # noqa: E402
from alongside.sim.world import RobotParams  # noqa: E402

EXTENT = 4.0  # m, half width of the position plots


def plot_position(side: str, path: Path) -> None:
    """Heat map of r_pos with the person's heading up: screen right is his right (−y)."""
    p = AttendParams(side=side)
    g = np.linspace(-EXTENT, EXTENT, 401)
    sx, sy = np.meshgrid(g, g)  # screen coordinates
    pts = np.stack([sy, -sx], -1)  # person frame: x = screen up, y = screen left
    r = position_reward(pts, p)
    fig, ax = plt.subplots(figsize=(5.6, 4.8), dpi=120)
    im = ax.imshow(r, extent=(-EXTENT, EXTENT, -EXTENT, EXTENT), origin="lower", cmap="viridis", vmin=-1, vmax=1)
    cs = ax.contour(sx, sy, r, levels=np.linspace(-0.75, 0.75, 7), colors="white", linewidths=0.6, alpha=0.7)
    ax.clabel(cs, fontsize=6, fmt="%.2f")
    ax.add_patch(plt.Circle((0, 0), HUMAN_RADIUS, color="tab:blue", zorder=5))
    ax.annotate("", xy=(0, 0.8), xytext=(0, 0), arrowprops=dict(arrowstyle="->", color="white", lw=1.5), zorder=6)
    # the collision boundary: the laser reads ε_obs at the person's surface
    ax.add_patch(plt.Circle((0, 0), HUMAN_RADIUS + p.eps_obs, fill=False, ls="--", color="white", lw=0.8, zorder=5))
    for name, sxy in (("left", (-p.spot_offset, 0.0)), ("right", (p.spot_offset, 0.0))):
        rewarded = side in (name, "both")
        # the robot's footprint at the spot: solid where rewarded, dashed where not
        ax.add_patch(plt.Circle(sxy, RobotParams().radius, fill=False, color="limegreen", lw=1.5,
                                ls="-" if rewarded else "--", zorder=5))
        ax.plot(*sxy, "+", color="limegreen", ms=8, zorder=6)
        ax.text(sxy[0], sxy[1] - 0.5, name, color="white", ha="center", fontsize=8, zorder=6)
    ax.set_xlabel("his left  ←  lateral (m)  →  his right")
    ax.set_ylabel("behind  ←  along his heading (m)  →  ahead")
    ax.set_title(f'position reward r_pos, side="{side}"')
    fig.colorbar(im, ax=ax, label="r_pos")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_orientation(path: Path) -> None:
    p = AttendParams()
    a = np.linspace(-180, 180, 721)
    fig, ax = plt.subplots(figsize=(5.6, 3.2), dpi=120)
    eps = np.rad2deg(p.eps_orient)
    ax.axvspan(-eps, eps, color="limegreen", alpha=0.25, label=f"|α| ≤ ε = {eps:.0f}°")
    ax.plot(a, orientation_reward(np.deg2rad(a), p.eps_orient), color="tab:blue")
    ax.set_xlabel("α, person's heading relative to the robot's (°)")
    ax.set_ylabel("r_ori")
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.set_ylim(-1.1, 1.1)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center")
    ax.set_title("orientation reward")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_wsas(path: Path) -> None:
    n = SmoothingParams().episodes
    eps = np.arange(0, int(1.2 * n) + 1)
    fig, ax = plt.subplots(figsize=(5.6, 3.8), dpi=120)
    for kind, ls in (("wsas", "-"), ("fixed", "--"), ("none", ":")):
        w = smoothing_weights(SmoothingParams(kind), eps)
        ax.plot(eps, w[:, 0], ls, color="tab:orange", label=f"{kind}: Δ_v")
        ax.plot(eps, w[:, 1], ls, color="tab:purple", label=f"{kind}: Δ_ω")
    ax.axvline(n, color="grey", lw=0.8)
    ax.text(n, 0.02, " N", color="grey")
    ax.set_xlabel("episode")
    ax.set_ylabel("weight of the previous action")
    ax.set_ylim(-0.05, 1.0)
    ax.legend(ncol=3, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.22))
    ax.set_title("action smoothing weights (Eq. 4.1)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "rewards", help="output folder")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for side in SIDES:
        path = args.out / f"position_{side}.png"
        plot_position(side, path)
        print(path)
    for name, fn in (("orientation", plot_orientation), ("wsas", plot_wsas)):
        path = args.out / f"{name}.png"
        fn(path)
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
