"""A run's robot (config field ``robot``): the envs' action ranges, the simulator's robot and the
field's scenes follow the profile; the default, fetch, leaves every parameter as it was; the
setting round-trips config.json; a policy is refused under another robot; the CLI takes
``--robot`` (and ``follow`` also ``--realism``, ``--pedestrians`` and every shipped set by name)."""

import dataclasses
import json
import shutil

import numpy as np
import pytest

from alongside import sim
from alongside.cli import main
from alongside.envs.attending import AttendingTask, AttendParams
from alongside.envs.navigation import SPEEDS, NavigationTask, NavParams
from alongside.integration.field_metrics import episode_result
from alongside.integration.following import FollowingTask, FollowParams
from alongside.sim.field import FieldScene
from alongside.sim.maps import load_map
from alongside.sim.procgen import eval_rooms
from alongside.sim.robots import load_robot
from alongside.tasks.nav import NavTrainConfig
from alongside.tasks.policy_sets import load_policy_set, load_subpolicies, shipped_policy_set
from alongside.tasks.robot import robot_eval_rooms, robot_sim_params
from alongside.tasks.runs import eval_run
from alongside.training.config import config_from_json

ROBOTS = ("fetch", "fast")


def _corners(task) -> np.ndarray:
    """The commands of actions (−1, −1) and (+1, +1) in world 0 and 1: (v_min, ω_min), (v_max, ω_max)."""
    return task.commands(np.array([[-1.0, -1.0], [1.0, 1.0]]))


@pytest.mark.parametrize("name", ROBOTS)
def test_every_env_drives_within_the_profile(name):
    robot = load_robot(name)
    v_min, v_max, w_min, w_max = robot.bounds
    sp = robot_sim_params(name)
    assert sp.robot == robot.robot_params()
    # navigation: speed D is the profile's top, forward only; the others scale with it
    nav = NavigationTask(2, "nav-train", NavParams.for_robot(robot, speed="D"), sim_params=sp)
    assert np.allclose(_corners(nav), [[0.0, w_min], [v_max, w_max]])
    a = NavParams.for_robot(robot).speed_range("A")
    assert np.allclose(a.as_array(), [0.0, 0.4 * v_max / 0.75, -w_max, w_max])  # A: 0.4 m/s, ±1.2 rad/s for fetch
    assert nav.observation_space.high[-2:] == pytest.approx([v_max, w_max])
    # attending and following (continuous): the profile's whole range, the observation's bounds with it
    att = AttendingTask(2, "attend", AttendParams.for_robot(robot, side="left"), sim_params=sp)
    assert np.allclose(_corners(att), [[v_min, w_min], [v_max, w_max]])
    assert att.observation_space.high[664:666] == pytest.approx([v_max, w_max])
    assert att.params.robot_radius == pytest.approx(robot.footprint.circumscribed)
    fol = FollowingTask(2, "follow", FollowParams.for_robot(robot, interface="continuous"), sim_params=sp)
    assert np.allclose(_corners(fol), [[v_min, w_min], [v_max, w_max]])
    assert fol.sim_params.robot.max_accel_v == robot.accel_v and fol.params.robot_radius == att.params.robot_radius


def test_fetch_is_every_default_unchanged():
    fetch = load_robot("fetch")
    assert NavParams.for_robot(fetch) == NavParams()
    assert AttendParams.for_robot(fetch) == AttendParams()
    assert FollowParams.for_robot(fetch) == FollowParams()
    assert robot_sim_params("fetch") == sim.SimParams() and robot_sim_params("fetch", "gazebo") != sim.SimParams()
    for s in "ABCD":
        assert NavParams.for_robot(fetch).speed_range(s) is SPEEDS[s]
    assert AttendParams().bounds.tolist() == [-0.75, 0.75, -1.2, 1.2]
    assert FollowParams().bounds.tolist() == [-0.75, 0.75, -1.2, 1.2]


def test_field_suites_draw_the_target_for_the_robot():
    fetch = eval_rooms("suite:field/doorway", "follow", 4)
    assert robot_eval_rooms("suite:field/doorway", "follow", 4, "fetch") == fetch
    fast = robot_eval_rooms("suite:field/doorway", "follow", 4, "fast")
    speed = [dict(s.drawn)["speed"] for s in fast]
    assert [s.seed for s in fast] == [s.seed for s in fetch] and max(speed) <= 1.60 + 1e-9
    assert max(speed) > max(dict(s.drawn)["speed"] for s in fetch)


def test_a_field_scene_sets_the_step_limit_and_the_lost_rule():
    scenes = robot_eval_rooms("suite:field/corridor", "follow", 2, "fetch")
    task = FollowingTask(3, [*scenes, load_map("follow")], FollowParams(interface="continuous", max_steps=5000))
    task.reset(np.arange(3))
    assert task.max_steps.tolist() == [scenes[0].max_steps, scenes[1].max_steps, 5000]
    assert task.lost_steps.tolist() == [scenes[0].lost_steps, scenes[1].lost_steps, 5000 // 4]
    assert all(isinstance(s, FieldScene) and s.lost_steps == s.budget_steps // 2 for s in scenes)
    # SR: out of sight for lost_steps steps in a row passes, one more fails
    task.field.max_lost[:] = task.lost_steps + np.array([0, 1, 0])
    assert episode_result(task, np.zeros(3, bool))["sr"].tolist() == [True, False, True]


def test_robot_round_trips_config_json_and_old_runs_read_as_fetch(tmp_path):
    cfg = NavTrainConfig(robot="fast")
    (tmp_path / "config.json").write_text(json.dumps(dataclasses.asdict(cfg)))
    assert config_from_json(tmp_path / "config.json", NavTrainConfig) == cfg
    old = {k: v for k, v in dataclasses.asdict(NavTrainConfig()).items() if k != "robot"}
    (tmp_path / "config.json").write_text(json.dumps(old))
    assert config_from_json(tmp_path / "config.json", NavTrainConfig).robot == "fetch"


def test_a_policy_of_another_robot_is_refused(tmp_path):
    run = tmp_path / "nav"
    shutil.copytree(shipped_policy_set() / "nav", run)
    with pytest.raises(ValueError, match=r"trained for robot 'fetch', not 'fast'\. Fix: evaluate it with --robot fetch"):
        eval_run(run, "nav-val", episodes=1, robot="fast")
    with pytest.raises(ValueError, match=r"--nav .*trained for robot 'fetch', not 'fast'"):
        load_subpolicies(robot="fast")
    with pytest.raises(ValueError, match=r"policy set crowd: .*'fetch', not 'fast'.*--robot fetch"):
        load_policy_set("crowd", robot="fast")


def test_follow_takes_robot_realism_pedestrians_and_shipped_sets(tmp_path, capsys):
    out = tmp_path / "fast"
    assert main(["follow", "--robot", "fast", "--policies", "dwa", "--map", "suite:field/doorway", "--episodes", "1",
                 "--max-steps", "20", "--realism", "gazebo", "--pedestrians", "2", "--no-gif", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert (m["robot"], m["realism"], m["pedestrians"]) == ("fast", "gazebo", 2) and m["steps"] <= 20
    assert main(["follow", "--policies", "crowd", "--episodes", "1", "--max-steps", "3", "--no-gif",
                 "--out", str(tmp_path / "crowd")]) == 0
    capsys.readouterr()
    for argv in (["follow", "--robot", "nope", "--out", str(tmp_path / "x")],
                 ["train", "nav", "--robot", "nope.yaml", "--out", str(tmp_path / "y")],
                 ["follow", "--robot", "fast", "--policies", "switch", "--out", str(tmp_path / "z")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert ("'fetch', not 'fast'" if "switch" in argv else "nope") in err, err


def test_procedural_rooms_keep_starts_clear_by_the_robots_own_disc():
    import numpy as np

    from alongside.sim.procgen import generate_room, room_params
    from alongside.sim.robots import load_robot
    from alongside.tasks.robot import robot_map, rooms_for

    base = room_params("clutter", "nav")
    assert rooms_for(base, load_robot("fetch")) is base  # fetch: the rooms as they were
    fast = rooms_for(base, load_robot("fast"))
    assert fast.robot_radius == pytest.approx(load_robot("fast").footprint.circumscribed)
    assert robot_map("random:clutter", "nav", "fast").robot_radius == fast.robot_radius
    from alongside.sim.grid import clearance, spec_arrays

    for seed in range(4):
        room = generate_room(fast, np.random.default_rng(seed))
        start = np.array([[room.robot_starts[0].x, room.robot_starts[0].y]])
        assert clearance(start, *spec_arrays(room)[:3]).min() >= fast.robot_radius + fast.clearance - 1e-6
