"""Robot profiles: the shipped ones, known footprint distances, and one-line refusals."""

import math

import numpy as np
import pytest

from alongside.limits import InputError
from alongside.sim.robots import Footprint, load_robot


def test_the_shipped_profiles_hold_the_issue_numbers():
    fetch, fast = load_robot("fetch"), load_robot("fast")
    assert (fetch.v_max, fetch.w_max, fetch.footprint.shape, fetch.footprint.radius) == (0.75, 1.2, "disc", 0.30)
    assert fetch.robot_params().radius == 0.30 and fetch.robot_params().max_accel_v == 1.0
    assert (fast.v_max, fast.w_max, fast.footprint.shape) == (1.8, 2.0, "rectangle")
    assert math.isclose(fetch.target_speed_cap, 0.65) and math.isclose(fast.target_speed_cap, 1.60)
    np.testing.assert_allclose(fast.bounds, [-0.5, 1.8, -2.0, 2.0])


def test_rectangle_distances_at_known_points():
    fp = Footprint("rectangle", length=0.7, width=0.55, front=0.6)  # rear edge 0.1 m behind the turning point
    pts = np.array([[0.6, 0.0], [0.8, 0.0], [-0.1, 0.0], [0.0, 0.275], [0.0, 0.0], [0.9, 0.675], [-0.4, 0.0]])
    np.testing.assert_allclose(fp.distance(pts), [0.0, 0.2, 0.0, 0.0, -0.1, 0.5, 0.3], atol=1e-12)
    assert math.isclose(fp.circumscribed, math.hypot(0.6, 0.275)) and math.isclose(fp.inscribed, 0.1)


def test_disc_distance_and_radii():
    fp = Footprint("disc", radius=0.3)
    np.testing.assert_allclose(fp.distance(np.array([[0.0, 0.0], [0.3, 0.0], [0.0, -1.0]])), [-0.3, 0.0, 0.7])
    assert fp.circumscribed == fp.inscribed == fp.rear == 0.3


def _write(tmp_path, text):
    f = tmp_path / "base.yaml"
    f.write_text(text)
    return f


GOOD = ("version: 1\nname: b\nv_max: 1.0\nv_min: 0.0\nw_max: 1.0\naccel_v: 1.0\naccel_w: 2.0\n"
        "footprint: {shape: disc, radius: 0.25}\n")


def test_a_user_profile_loads(tmp_path):
    r = load_robot(_write(tmp_path, GOOD))
    assert r.name == "b" and r.footprint.radius == 0.25 and r.laser_x == 0.0


@pytest.mark.parametrize("change, field", [
    (("v_max: 1.0", "v_max: -1"), "v_max"),
    (("v_max: 1.0", "v_max: fast"), "v_max"),
    (("v_max: 1.0", "v_max: .inf"), "v_max"),
    (("v_min: 0.0", "v_min: 0.5"), "v_min"),
    (("version: 1", "version: 2"), "version"),
    (("name: b", "name: ''"), "name"),
    (("footprint: {shape: disc, radius: 0.25}", "footprint: {shape: disc, radius: 0.25, width: 1}"), "footprint.width"),
    (("footprint: {shape: disc, radius: 0.25}", "footprint: {shape: triangle}"), "footprint"),
    (("footprint: {shape: disc, radius: 0.25}", "footprint: {shape: rectangle, length: 0.5, width: 0.4, front: 0.5}"),
     "footprint.front"),
    (("accel_w: 2.0", "accel_w: 2.0\nwheels: 4"), "wheels"),
])
def test_bad_fields_are_one_line_naming_the_field(tmp_path, change, field):
    with pytest.raises(InputError) as err:
        load_robot(_write(tmp_path, GOOD.replace(*change)))
    msg = str(err.value)
    assert "\n" not in msg and f"field '{field}'" in msg and "Fix:" in msg and str(tmp_path) in msg


def test_unknown_names_and_missing_files(tmp_path):
    with pytest.raises(InputError, match="neither a shipped profile"):
        load_robot("turtle")
    with pytest.raises(InputError, match="no such robot profile"):
        load_robot(tmp_path / "none.yaml")
    with pytest.raises(InputError, match="missing"):
        load_robot(_write(tmp_path, GOOD.replace("w_max: 1.0\n", "")))


def test_a_laser_off_the_turning_point_is_refused_until_simulated(tmp_path):
    from pathlib import Path

    text = (Path(__file__).parents[2] / "src/alongside/robots/fast.yaml").read_text()
    f = tmp_path / "b.yaml"
    f.write_text(text.replace("laser_x: 0.0 ", "laser_x: 0.2 "))
    with pytest.raises(InputError, match=r"laser_x.*not simulated yet.*laser_x: 0"):
        load_robot(f)
