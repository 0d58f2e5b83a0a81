"""What combines trained skills (thesis ch. 5): the action generator (state conversion, action
smoothing of Fig. 5.3) and the person-following task the meta-agent is trained on."""

from alongside.integration.following import FollowingEnv, FollowingTask, FollowingVectorEnv, FollowParams
from alongside.integration.generator import (
    LEFT,
    NAV,
    POLICY_NAMES,
    RIGHT,
    ActionGenerator,
    GeneratorParams,
    SubPolicies,
    adjust_action,
    admissible,
    executed_choice,
    robot_side,
    sigma_att,
    sigma_nav,
    smoothing_mask,
)

__all__ = ["FollowingEnv", "FollowingTask", "FollowingVectorEnv", "FollowParams", "LEFT", "NAV", "RIGHT",
           "POLICY_NAMES", "ActionGenerator", "GeneratorParams", "SubPolicies", "adjust_action", "admissible",
           "executed_choice", "robot_side", "sigma_att", "sigma_nav", "smoothing_mask"]
