"""The attending velocity shield (alongside.envs.shield): it keeps a command whose roll-out is
clear, and where it is not, it keeps the robot off what its laser sees, what lies behind it,
and a person who walks into it."""
import numpy as np
import pytest

from alongside.envs.attending import AttendingTask, AttendParams
from alongside.envs.shield import FAR, ScanMemory, ShieldParams, shield_commands
from tests.envs.test_attending import person_map


def run(start, action, steps, cylinders=(), person_step=None, **kw):
    """Drive the same action for ``steps`` steps; returns (collided, min distance to the person, task)."""
    task = AttendingTask(num_worlds=1, map=person_map(start, cylinders=cylinders), step="fixed", side="left", **kw)
    task.reset(np.arange(1))
    d_min = np.inf
    for _ in range(steps):
        if person_step is not None:
            task.state.humans.pose[0, 0, :2] += person_step
        _, _, term, _, info = task.step(np.asarray([action], np.float64))
        d_min = min(d_min, float(info["d_person"][0]))
        if term[0]:
            return True, d_min, task
    return False, d_min, task


def test_a_clear_command_is_kept():
    pts = np.full((1, 3, 2), 50.0)  # nothing within reach
    cmd = np.array([[0.6, -0.4]])
    out = shield_commands(cmd, np.zeros((1, 2)), pts, np.array([[5.0, 5.0]]), np.zeros((1, 2)),
                          np.array([-0.75, 0.75, -1.2, 1.2]), ShieldParams(), 1.0, 3.0)
    np.testing.assert_array_equal(out, cmd)


def test_full_speed_at_a_pillar_ahead_stops_short_of_it():
    # a pillar 2 m straight ahead, off the person's side; full speed forward for 10 s
    pillar = [(7.0, 7.0, 0.3)]
    hit, *_ = run((5.0, 7.0, 0.0), (1.0, 0.0), 100, cylinders=pillar)
    assert hit  # without the shield it drives into it
    hit, _, task = run((5.0, 7.0, 0.0), (1.0, 0.0), 100, cylinders=pillar, shield=1.5)
    assert not hit
    assert task.nearest_range(1.0)[0] >= 0.4  # it stays clear of it


def test_backing_into_a_pillar_behind_is_stopped_by_what_the_robot_saw_at_the_start():
    # the laser sees ±110°: a pillar 1.5 m straight behind the robot is never in its scan
    pillar = [(3.5, 7.0, 0.3)]
    hit, *_ = run((5.0, 7.0, 0.0), (-1.0, 0.0), 100, cylinders=pillar)
    assert hit
    hit, *_ = run((5.0, 7.0, 0.0), (-1.0, 0.0), 100, cylinders=pillar, shield=1.5)
    assert not hit


def test_a_person_walking_into_the_standing_robot_is_avoided():
    # 1.5 m in front of him, facing him; he walks at it at 0.5 m/s while the policy commands stillness
    start, still = (11.5, 10.0, np.pi), (0.0, 0.0)
    stride = np.array([0.5 * 0.1, 0.0])  # 0.5 m/s over the fixed step's 0.1 s
    hit, d_min, _ = run(start, still, 60, person_step=stride)
    assert hit and d_min < 0.66  # he walks into it
    hit, d_min, _ = run(start, still, 60, person_step=stride, shield=1.5)
    assert not hit and d_min > 0.65


def test_the_memory_forgets_only_what_the_current_scan_sees_past():
    # three remembered points, the robot at the origin facing +x with a laser of ±110°: 2 m
    # ahead where the scan now reads 5 m (gone), 2 m to the left where it reads 2 m (still
    # there), 2 m behind (out of view: kept)
    angles = np.linspace(-np.deg2rad(110), np.deg2rad(110), 221)
    scan = np.full((1, 221), 5.0)
    scan[0, 200] = 2.0  # the beam at +90°
    pose = np.zeros((1, 3))
    points = np.array([[[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]])
    for clear, kept in ((None, [True, True, True]), (0.3, [False, True, True])):
        mem = ScanMemory(1, 3, ShieldParams(memory=1, stride=1, clear=clear))
        mem.add(np.arange(1), points, pose)
        mem.forget_seen(scan, pose, angles, 0.0)
        np.testing.assert_array_equal(mem.points[0, 0, :, 0] < 0.5 * FAR, kept)


def test_a_pillar_gone_from_where_it_stood_at_the_start_blocks_only_without_clearing():
    # a pillar 2 m ahead at the start (the look round keeps it all episode) is taken away, as a
    # person walks on; full speed ahead: the phantom holds the robot back unless the scan clears it
    def drive(**kw):
        task = AttendingTask(num_worlds=1, map=person_map((5.0, 7.0, 0.0), cylinders=[(7.0, 7.0, 0.3)]), step="fixed",
                             side="left", shield=1.5, **kw)
        task.reset(np.arange(1))
        task.state.geometry.circles[0, 0, :2] = (-50.0, -50.0)
        for _ in range(60):
            task.step(np.asarray([(1.0, 0.0)], np.float64))
        return float(task.state.robot.pose[0, 0])
    assert drive() < 6.2  # stopped short of where the pillar stood (6.0)
    assert drive(shield_clear=0.3) > 8.0  # drove past it (as in an empty room: 8.85)


@pytest.mark.parametrize("foot", [None, "fast"])
def test_a_person_walking_at_the_robot_is_given_way_to_over_his_own_longer_horizon(foot):
    # he is 4.5 m ahead walking at it at 1.3 m/s, the robot drives at 1.0 m/s toward him: over 1 s
    # (and a stop) they close 2.3-3 m (clear), over 2.5 s they meet; a wall of returns 1.5 m to its right
    from alongside.sim.robots import load_robot

    fp = None if foot is None else load_robot(foot).footprint
    base = dict(radius=0.45 if fp is None else 0.2, person_radius=0.70 if fp is None else 0.45, footprint=fp)
    wall = np.stack([np.linspace(-2.0, 6.0, 40), np.full(40, -1.5)], -1)[None]
    cmd, vel = np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]])
    args = (cmd, vel, wall, np.array([[4.5, 0.0]]), np.array([[-1.3, 0.0]]), np.array([-1.8, 1.8, -2.0, 2.0]))
    np.testing.assert_array_equal(shield_commands(*args, ShieldParams(horizon=1.0, **base), 2.0, 4.0), cmd)
    same = shield_commands(*args, ShieldParams(horizon=1.0, person_horizon=1.0, **base), 2.0, 4.0)
    np.testing.assert_array_equal(same, cmd)  # his horizon the shield's own: as without it
    out = shield_commands(*args, ShieldParams(horizon=1.0, person_horizon=2.5, **base), 2.0, 4.0)
    assert not np.array_equal(out, cmd)  # given way to: slower, or turned off his path
    assert out[0, 0] < 1.0 or abs(out[0, 1]) > 0.5
    # the wall stays on the short horizon: a command clear of him for 2.5 s that drives at the wall
    # within 1 s is not taken (its returns block it), one that reaches it only after 1 s may be
    assert not (out[0, 1] < -1.0 and out[0, 0] > 1.0)


@pytest.mark.parametrize("foot", [None, "fast"])
def test_a_walking_persons_margin_grows_along_the_roll_out_with_a_spread(foot):
    # he is 3 m ahead and 1.1 m to the left, walking past at 1 m/s, the robot drives at 1 m/s: on
    # the straight line he is predicted on they pass 1.1 m apart (clear); a margin growing by half
    # of the way he walks (0.75 m by then) does not let them pass so near
    from alongside.sim.robots import load_robot

    fp = None if foot is None else load_robot(foot).footprint
    base = dict(horizon=2.0, radius=0.45 if fp is None else 0.2, person_radius=0.70 if fp is None else 0.45,
                footprint=fp)
    none = np.full((1, 1, 2), FAR)
    cmd, vel = np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]])
    bounds = np.array([-0.5, 1.8, -2.0, 2.0])
    walking = (cmd, vel, none, np.array([[3.0, 1.1]]), np.array([[-1.0, 0.0]]), bounds)
    np.testing.assert_array_equal(shield_commands(*walking, ShieldParams(**base), 2.0, 4.0), cmd)
    out = shield_commands(*walking, ShieldParams(person_spread=0.5, **base), 2.0, 4.0)
    assert out[0, 0] < 1.0 or out[0, 1] < -0.5  # slower, or turned away from him
    standing = (cmd, vel, none, np.array([[3.0, 1.1]]), np.zeros((1, 2)), bounds)  # a standing person: no growth
    np.testing.assert_array_equal(shield_commands(*standing, ShieldParams(person_spread=0.5, **base), 2.0, 4.0), cmd)


def test_shield_options_are_checked():
    with pytest.raises(ValueError, match="shield"):
        AttendParams(shield=0.0)
    with pytest.raises(ValueError, match="horizon"):
        ShieldParams(horizon=-1.0)
    with pytest.raises(ValueError, match="grid"):
        ShieldParams(grid=1)
    with pytest.raises(ValueError, match="shield_clear"):
        AttendParams(shield=1.0, shield_clear=0.0)
    with pytest.raises(ValueError, match="clear"):
        ShieldParams(clear=-1.0)
    with pytest.raises(ValueError, match="person_horizon.*≥ horizon"):
        ShieldParams(horizon=1.5, person_horizon=1.0)
    with pytest.raises(ValueError, match="shield_person.*needs a shield"):
        AttendParams(shield_person=2.5)
    with pytest.raises(ValueError, match="shield_person"):
        AttendParams(shield=1.5, shield_person=1.0)
    with pytest.raises(ValueError, match="person_spread.*in \\[0, 1\\]"):
        ShieldParams(person_spread=-0.1)
    with pytest.raises(ValueError, match="shield_spread.*needs a shield"):
        AttendParams(shield_spread=0.25)


def test_an_env_behind_the_shield_is_a_conforming_deterministic_env():
    from gymnasium.utils.env_checker import check_env

    from alongside.envs.attending import AttendingEnv

    check_env(AttendingEnv(map="random", side="left", shield=1.5, obs_waypoint=1.5, obs_person_velocity=True),
              skip_render_check=True)
