"""When to run gradient updates, computed from counts only (no env, no agent).

Two schedules (SPEC §5):

- ``UpdateSchedule.episode_end()`` — the thesis' (§3.2.2, Fig. 3.3): "at the end of each training
  episode, the policy network and all of the critic networks are updated"; we run as many
  updates as the finished episode had steps, so the update-to-data ratio is 1 overall.
- ``UpdateSchedule.every(k, ratio)`` — for vector envs: after every k collected transitions
  (summed over envs) run ``k · ratio`` updates (``ratio`` = update-to-data ratio; a fractional
  remainder carries over, so the long-run ratio is exact).

The training loop calls :meth:`UpdateSchedule.step` once per env step with the number of new
transitions and the lengths of the episodes that just ended, and runs the returned number of
updates. No updates are due before ``learning_starts`` transitions were collected.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

__all__ = ["UpdateSchedule"]


class UpdateSchedule:
    """Counts transitions and finished episodes; says how many updates are due."""

    def __init__(
        self, mode: str, every: int = 1, ratio: float = 1.0, learning_starts: int = 0
    ) -> None:
        if mode not in ("episode_end", "every"):
            raise ValueError(f"UpdateSchedule.mode={mode!r}: use 'episode_end' or 'every'")
        if not isinstance(every, int) or isinstance(every, bool) or every < 1:
            raise ValueError(f"UpdateSchedule.every={every!r}: use an int >= 1, e.g. 1")
        if not (isinstance(ratio, (int, float)) and math.isfinite(ratio) and ratio > 0):
            raise ValueError(f"UpdateSchedule.ratio={ratio!r}: use a finite ratio > 0, e.g. 1.0")
        if not isinstance(learning_starts, int) or learning_starts < 0:
            raise ValueError(
                f"UpdateSchedule.learning_starts={learning_starts!r}: use an int >= 0, "
                "e.g. the batch size"
            )
        self.mode, self.every_k, self.ratio = mode, every, float(ratio)
        self.learning_starts = learning_starts
        self.transitions = 0  # collected so far
        self._since = 0  # transitions since the last 'every' tick
        self._credit = 0.0  # fractional updates carried over

    @classmethod
    def episode_end(cls, learning_starts: int = 0) -> UpdateSchedule:
        """The thesis' schedule: at each episode end, one update per step of that episode."""
        return cls("episode_end", learning_starts=learning_starts)

    @classmethod
    def every(cls, k: int, ratio: float = 1.0, learning_starts: int = 0) -> UpdateSchedule:
        """Every ``k`` transitions, ``k · ratio`` updates (update-to-data ratio ``ratio``)."""
        return cls("every", every=k, ratio=ratio, learning_starts=learning_starts)

    def step(self, new_transitions: int, finished_episode_lengths: Sequence[int] = ()) -> int:
        """Record ``new_transitions`` (e.g. the number of envs) and the lengths (in steps) of
        the episodes that ended in this env step; return how many updates to run now."""
        if new_transitions < 0:
            raise ValueError(f"UpdateSchedule.step: new_transitions={new_transitions} < 0")
        self.transitions += new_transitions
        ready = self.transitions >= self.learning_starts
        if self.mode == "episode_end":
            return int(sum(finished_episode_lengths)) if ready else 0
        self._since += new_transitions
        ticks, self._since = divmod(self._since, self.every_k)
        if not ready:
            return 0
        self._credit += ticks * self.every_k * self.ratio
        n = math.floor(self._credit + 1e-9)
        self._credit -= n
        return n

    def state_dict(self) -> dict[str, Any]:
        return {"transitions": self.transitions, "since": self._since, "credit": self._credit}

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        self.transitions, self._since = int(sd["transitions"]), int(sd["since"])
        self._credit = float(sd["credit"])
