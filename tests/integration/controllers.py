"""Scripted sub-policies with the agents' ``act`` interface, vectorized over worlds: stand-ins for
trained policies in the integration tests (they know the observation layouts, nothing else)."""

import numpy as np

from alongside.envs.attending import wrap_angle

N_BEAMS = 662


def _norm(v, lo, hi):
    return np.clip(2.0 * (v - lo) / (hi - lo) - 1.0, -1.0, 1.0)


class NavToGoal:
    """Navigation observation (10 sectors, goal x, y, previous v, ω) → drive at the goal, slow
    down and turn away where a sector reads near; normalised to speed D (v [0, 0.75], ω ±1.2)."""

    def act(self, obs, deterministic=True):
        o = np.atleast_2d(obs).astype(np.float64)
        sectors, gx, gy = o[:, :10], o[:, 10], o[:, 11]
        err = np.arctan2(gy, gx)
        front = sectors[:, 3:7].min(-1)
        v = 0.6 * np.clip(np.cos(err), 0, 1) ** 2 * np.clip((front - 0.4) / 1.0, 0.1, 1.0)
        w = np.clip(1.5 * err, -1.2, 1.2)
        return np.stack([_norm(v, 0.0, 0.75), _norm(w, -1.2, 1.2)], -1).astype(np.float32)


class ToSpot:
    """Attending observation (beams, person x, y, previous v, ω, α) → drive to the spot on the
    person's ``side`` (+1 left, −1 right) and face his way; normalised to v ±0.75, ω ±1.2."""

    def __init__(self, side: int) -> None:
        self.side = side

    def act(self, obs, deterministic=True):
        o = np.atleast_2d(obs).astype(np.float64)
        px, py, alpha = o[:, N_BEAMS], o[:, N_BEAMS + 1], o[:, N_BEAMS + 4]
        sx = px - self.side * np.sin(alpha)  # the spot 1 m to his side, in the robot frame
        sy = py + self.side * np.cos(alpha)
        d = np.hypot(sx, sy)
        err = np.arctan2(sy, sx)
        far = d > 0.15
        v = np.where(far, 0.5 * np.clip(d, 0, 1) * np.clip(np.cos(err), 0, 1), 0.0)
        w = np.where(far & (d > 0.4), 1.5 * err, 1.5 * wrap_angle(alpha))
        return np.stack([_norm(v, -0.75, 0.75), _norm(np.clip(w, -1.2, 1.2), -1.2, 1.2)], -1).astype(np.float32)


def scripted_subpolicies():
    from alongside.integration import SubPolicies
    from alongside.envs.navigation import SPEEDS

    return SubPolicies(left=ToSpot(+1), nav=NavToGoal(), right=ToSpot(-1), nav_bounds=SPEEDS["D"].as_array(),
                       att_bounds=np.array([-0.75, 0.75, -1.2, 1.2]))
