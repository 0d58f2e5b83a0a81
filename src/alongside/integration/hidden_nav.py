"""Navigation toward a person out of sight (``FollowParams.hidden_nav``).

Under ``target_obs="visible"`` the follower believes a hidden person at the prediction from his
last sighting (``integration.visibility``). Left to the meta-agent's choice, a robot that lost
him beside a door attends a person it cannot see, and navigation heads down the straight line to
the belief, into the wall he walked round. With ``hidden_nav`` set, once he has been out of sight
that long, navigation acts whatever was chosen and at any distance (the sub-policies' domains
give way), and its goal is a point ``AHEAD`` m along a grid planner's path to the belief on the
scene's map (walls, boxes, pillars; people are not in it), or the belief itself once the path
reaches it. A belief inside a body's clearance (his prediction ran on into a wall or the
border) is planned to from the free cell nearest it. The believed point is snapped to
``GOAL_CELL`` so a world's distance field is remade only when the belief moves that far (it
stops at the prediction's horizon).
"""

from __future__ import annotations

import numpy as np

from alongside.envs.attend_maths import to_frame
from alongside.envs.navigation import WAYPOINT_MARGIN, GoalFields
from alongside.sim.procgen import path_waypoints

__all__ = ["AHEAD", "GOAL_CELL", "HiddenNav"]

AHEAD = 1.5  # m: the navigation goal this far along the planner's path
GOAL_CELL = 0.25  # m: the belief snapped to this grid before a field is made for it


class HiddenNav:
    """Per world: whether navigation takes over (the person out of sight for longer than
    ``after`` s) and its goal then (world frame)."""

    def __init__(self, maps, batch: int, after: float) -> None:
        self.after = float(after)
        # a belief in a wall or the border (a prediction runs on through them): from the free cell nearest it
        self.planner = GoalFields(maps, batch, WAYPOINT_MARGIN, snap_goal=True)

    def reset(self, worlds: np.ndarray) -> None:
        self.planner.goal[worlds] = np.nan  # a new scene: its field is made anew

    def __call__(self, task, union: np.ndarray, believed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(hidden (B,) bool, the union state navigation reads (B, n + 5)) for ``task`` (a
        ``FollowingTask``: its sighting, robot poses and maps), ``union`` its union state and
        ``believed`` (B, 2) where it believes him: where he is hidden, the goal (the union's
        person) is the planner's point, in the robot frame."""
        hidden = task.sighting.tau(task.time) > self.after
        nav_union = union
        idx = np.nonzero(hidden)[0]
        if len(idx):
            want = self.planner.goal.copy()
            want[idx] = np.round(believed[idx] / GOAL_CELL) * GOAL_CELL
            f = self.planner.refresh(task, want, lambda b: task.maps[b], only=hidden)
            # every world's walk (a few cells each; the others' are dropped) instead of copying the
            # hidden worlds' fields out of the padded array at every step
            pose = task.state.robot.pose
            pts, arrived = path_waypoints(f.values, f.shape, f.cell, np.ascontiguousarray(pose[:, :2]), AHEAD)
            goal = np.where(arrived[:, None], believed, pts)
            n = union.shape[1] - 5
            nav_union = union.copy()
            nav_union[idx, n:n + 2] = to_frame(goal[idx], pose[idx])
        return hidden, nav_union
