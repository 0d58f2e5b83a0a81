"""Learning agents (torch): networks, replay, SAC (thesis v1 / modern v2), Double DQN.

Knows torch, numpy and ``gymnasium.spaces`` only — never ``alongside.sim`` or ``alongside.envs``.
See docs/agents.md for the algorithms, the config fields and the speed measurements.
"""

from .dqn import DoubleDQN, DQNConfig, double_dqn_target
from .networks import MLP, LaserEncoder, ObsLayout
from .replay import Batch, NStepWriter, ReplayBuffer
from .sac import SAC, SACConfig, squashed_gaussian
from .schedule import UpdateSchedule
from .stack import SACStack

__all__ = [
    "SAC",
    "SACConfig",
    "SACStack",
    "DoubleDQN",
    "DQNConfig",
    "NStepWriter",
    "ReplayBuffer",
    "Batch",
    "UpdateSchedule",
    "ObsLayout",
    "MLP",
    "LaserEncoder",
    "double_dqn_target",
    "squashed_gaussian",
]
