"""Stop-and-go walkers (HumanSpec ``dwell``, docs/maps.md "Humans"): a scripted walker stands
for its dwell at a waypoint and then walks on, every lap when looping; no dwell and zero dwell
move him bit for bit alike, in a world alone or in a batch; a map's dwell survives the YAML
round trip, bad ones are refused in one line; episodes start with no stand left."""

import copy
import dataclasses

import numpy as np
import pytest
import yaml

from alongside import sim
from alongside.sim.build import load_world, reset_humans, state_from_maps
from alongside.sim.maps import MapError, map_yaml, parse_map

from .test_maps import FORMAT

P = sim.SimParams()
BASE = {
    "version": 1, "name": "stops", "width": 12.0, "height": 8.0,
    "humans": [{"kind": "path", "path": [[1.0, 2.0], [3.0, 2.0], [6.0, 2.0]], "speed": 1.0, "dwell": [0, 1.5, 0]},
               {"kind": "path", "path": [[8.0, 6.0], [10.0, 6.0]], "speed": 0.5, "loop": True, "dwell": [0.7, 0.3]}],
    "robot_starts": [{"x": 1.0, "y": 7.0, "yaw_deg": 0}],
}


def _text(edit=None) -> str:
    doc = copy.deepcopy(BASE)
    if edit is not None:
        edit(doc)
    return yaml.safe_dump(doc, sort_keys=False)


def _walk(specs, ticks: int):
    """Poses (ticks, B, NH, 3) and hvel (ticks, B, NH, 2) of the maps' humans, tick by tick."""
    state, _ = state_from_maps(specs)
    poses, vels = [], []
    for _ in range(ticks):
        sim.tick(state, P)
        poses.append(state.humans.pose.copy())
        vels.append(state.humans.vel.copy())
    return np.array(poses), np.array(vels), state


def test_a_walker_stands_for_his_dwell_then_walks_on():
    poses, vels, _ = _walk([parse_map(_text())], 400)
    at = np.hypot(*(poses[:, 0, 0, :2] - (3.0, 2.0)).T) < 1e-12
    first = int(np.argmax(at))
    assert first + 1 == 1 + 100  # ticks: one onto path[0], then 2 m at 0.02 m a tick
    # on the waypoint for the arrival tick and 1.5 s more (75 ticks), within a tick, standing still
    assert at.sum() == 1 + 75 and at[first:first + 76].all()
    assert (vels[first + 1:first + 76, 0, 0] == 0.0).all() and (poses[first:first + 76, 0, 0, 2] == 0.0).all()
    assert vels[first + 76, 0, 0, 0] == pytest.approx(1.0)  # then on at his speed
    # and he reaches the end 1.5 s later than without the stop
    no_stop, _, _ = _walk([parse_map(_text(lambda d: d["humans"][0].pop("dwell")))], 400)
    end = [int(np.argmax(np.hypot(*(p[:, 0, 0, :2] - (6.0, 2.0)).T) < 1e-12)) for p in (poses, no_stop)]
    assert end[0] - end[1] == 75


def test_a_looping_walker_stands_every_lap():
    _, vels, _ = _walk([parse_map(_text())], 1000)  # 20 s: two laps of 2 × 4 s and the stands
    still = (vels[:, 0, 1] == 0.0).all(axis=1).astype(int)
    edges = np.diff(np.concatenate([[0], still, [0]]))
    runs = (np.nonzero(edges == -1)[0] - np.nonzero(edges == 1)[0]).tolist()
    # he starts on path[0]: a tick onto it and 0.7 s (35 ticks) there, then 0.3 s (15) at the far
    # end and 0.7 s at path[0] again, every lap
    assert runs[:5] == [1 + 35, 15, 35, 15, 35]


def test_zero_dwell_is_no_dwell_bit_for_bit_and_batches_change_nothing():
    zero = parse_map(_text(lambda d: [h.update(dwell=[0.0] * len(h["path"])) for h in d["humans"]]))
    none = parse_map(_text(lambda d: [h.pop("dwell") for h in d["humans"]]))
    assert zero.humans[0].dwell == (0.0, 0.0, 0.0) and none.humans[0].dwell == ()
    a, b = _walk([zero], 300)[0], _walk([none], 300)[0]
    assert np.array_equal(a, b)
    stops = parse_map(_text())
    alone = _walk([stops], 300)[0]
    batch = _walk([none, stops, zero, stops], 300)[0]
    assert np.array_equal(batch[:, 1], alone[:, 0]) and np.array_equal(batch[:, 3], alone[:, 0])
    assert np.array_equal(batch[:, 0], b[:, 0]) and not np.array_equal(alone, b)


def test_the_dwell_survives_the_yaml_round_trip():
    spec = parse_map(_text(), "stops.yaml")
    again = parse_map(map_yaml(spec), "again.yaml")
    assert again.humans == spec.humans and again.humans[1].dwell == (0.7, 0.3)


def test_an_episode_starts_with_no_stand_left():
    spec = parse_map(_text())
    state, _ = state_from_maps([spec, spec])
    for _ in range(110):  # both stand at (3, 2) now
        sim.tick(state, P)
    h = state.humans
    assert (h.wait[:, 0] > 1.0).all()
    reset_humans(state, [spec, spec], np.array([0]))
    assert h.wait[0, 0] == 0.0 and h.wait[1, 0] > 1.0
    load_world(state, 1, dataclasses.replace(spec, humans=spec.humans[::-1]))
    assert h.wait[1, 0] == 0.0 and np.array_equal(h.dwell[1, 0, :2], (0.7, 0.3)) and h.dwell[1, 0, 2] == 0.0


ERRORS = [
    (lambda d: d["humans"][0].update(dwell=[0, -1.0, 0]), "humans[0].dwell[1]", "a negative standing time"),
    (lambda d: d["humans"][0].update(dwell=[0, float("inf"), 0]), "humans[0].dwell[1]", "must be a finite number"),
    (lambda d: d["humans"][0].update(dwell=[0, 1e5, 0]), "humans[0].dwell[1]", "3600 s at most"),
    (lambda d: d["humans"][0].update(dwell=[0, "2s", 0]), "humans[0].dwell[1]", "expected a number"),
    (lambda d: d["humans"][0].update(dwell=[1.0, 2.0]), "humans[0].dwell", "2 values for 3 waypoints"),
    (lambda d: d["humans"][0].update(dwell=3.0), "humans[0].dwell", "expected a list of seconds"),
    (lambda d: d["humans"].append({"kind": "apf", "x": 5, "y": 5, "goals": [[6, 6]], "speed": 1, "dwell": [1]}),
     "humans[2].dwell", "only applies to kind path"),
]


@pytest.mark.parametrize(("edit", "field", "phrase"), ERRORS, ids=[e[1] + ":" + e[2] for e in ERRORS])
def test_a_bad_dwell_is_one_line_naming_file_field_and_fix(edit, field, phrase):
    with pytest.raises(MapError) as info:
        parse_map(_text(edit), "stops.yaml")
    msg = str(info.value)
    assert "\n" not in msg and phrase in msg, msg
    m = FORMAT.match(msg)
    assert m is not None and m["src"] == "stops.yaml" and m["field"] == field and m["fix"].strip(), msg
