"""Update schedules: pure counting, known values."""

import pytest

from alongside.agents import UpdateSchedule


def test_episode_end_runs_one_update_per_episode_step():
    sched = UpdateSchedule.episode_end()
    assert [sched.step(1) for _ in range(4)] == [0, 0, 0, 0]
    assert sched.step(1, finished_episode_lengths=[5]) == 5
    # Vector env: two episodes end in the same step.
    assert sched.step(4, finished_episode_lengths=[7, 3]) == 10


def test_episode_end_waits_for_learning_starts():
    sched = UpdateSchedule.episode_end(learning_starts=10)
    assert sched.step(5, [5]) == 0
    assert sched.step(5, [5]) == 5


def test_every_k_with_update_to_data_ratio():
    sched = UpdateSchedule.every(4, ratio=0.5)  # 2 updates per 4 transitions
    got = [sched.step(1) for _ in range(12)]
    assert got == [0, 0, 0, 2] * 3
    vec = UpdateSchedule.every(8, ratio=1.0)
    assert [vec.step(16) for _ in range(3)] == [16, 16, 16]  # 16 envs, k = 8


def test_fractional_ratio_carries_over_exactly():
    sched = UpdateSchedule.every(1, ratio=0.25)
    assert sum(sched.step(1) for _ in range(100)) == 25


def test_state_round_trip():
    a = UpdateSchedule.every(3, ratio=0.5)
    for _ in range(4):
        a.step(1)
    b = UpdateSchedule.every(3, ratio=0.5)
    b.load_state_dict(a.state_dict())
    assert [a.step(1) for _ in range(9)] == [b.step(1) for _ in range(9)]


@pytest.mark.parametrize(
    "kwargs,field",
    [(dict(mode="sometimes"), "mode"), (dict(mode="every", every=0), "every"),
     (dict(mode="every", ratio=-1.0), "ratio"), (dict(mode="every", learning_starts=-1),
                                                 "learning_starts")],
)  # fmt: skip
def test_bad_arguments_raise(kwargs, field):
    with pytest.raises(ValueError, match=rf"UpdateSchedule\.{field}="):
        UpdateSchedule(**kwargs)
