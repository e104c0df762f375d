"""robot_model.* changes: a per-run robot file the simulator loads, the nominal robot untouched."""
from __future__ import annotations

import pytest

from flap_msgs_py.config import ConfigError

from flap_sim import robot
from flap_tools.sweep.robot_model import write_changed_robot


def test_mass_scale_scales_every_body_and_keeps_the_rest(tmp_path):
    nominal = robot.load_robot('default')
    path = write_changed_robot('default', {'mass_scale': 1.1, 'flight': {'f_hover': 15.5}}, tmp_path)
    changed = robot.load_robot(str(path))
    assert changed.total_mass_kg == pytest.approx(1.1 * nominal.total_mass_kg, rel=1e-12)
    for a, b in zip(nominal.raw['multibody']['bodies'], changed.raw['multibody']['bodies']):
        assert b['mass'] == pytest.approx(1.1 * a['mass'], rel=1e-12)
        assert b['inertia'] == pytest.approx([1.1 * x for x in a['inertia']], rel=1e-12)
        assert b['com'] == a['com'] and b['pos'] == a['pos']
    assert changed.raw['flight']['f_hover'] == 15.5
    assert robot.load_robot('default').total_mass_kg == nominal.total_mass_kg  # config untouched


def test_bad_mass_scale(tmp_path):
    with pytest.raises(ConfigError, match='mass_scale.*Fix'):
        write_changed_robot('default', {'mass_scale': 0.0}, tmp_path)


def test_named_list_items_resize_and_move_the_rudder(tmp_path):
    """robot_model paths pick bodies, surfaces and servos by name (config/sweeps/rudder_authority_a.yaml):
    the rudder's strip table is scaled about its hinge (area x s^2) and its body moved."""
    import numpy as np

    from flap_sim.build import build_aero
    from flap_sim.scenario import scenario_from_dict
    path = write_changed_robot('default', {'surfaces': {'rudder': {'scale': 1.5}},
                                           'multibody': {'bodies': {'rudder': {'pos': [0.0, 0.0, -0.25]}}},
                                           'drives': {'servos': {'rudder': {'kp': 1.0}}}}, tmp_path)
    changed, nominal = robot.load_robot(str(path)), robot.load_robot('default')
    assert changed.surface('rudder').scale == 1.5 and changed.surface('wing_LU').scale == 1.0
    body = {b['name']: b for b in changed.raw['multibody']['bodies']}['rudder']
    assert body['pos'] == [0.0, 0.0, -0.25]
    assert {s.name: s.kp for s in changed.servos}['rudder'] == 1.0
    sc = scenario_from_dict({'name': 't', 'duration': 1.0})

    def area(r, name):
        _p, geoms, _sys = build_aero(r, sc, None)
        g = geoms[[s.name for s in r.surfaces].index(name)]
        return float(np.sum(g.chord_m * g.width_m))
    assert area(changed, 'rudder') == pytest.approx(1.5 ** 2 * area(nominal, 'rudder'), rel=1e-12)
    assert area(changed, 'wing_LU') == area(nominal, 'wing_LU')
    with pytest.raises(ConfigError, match=r"no item named 'ruder' \(did you mean 'rudder'\?\)"):
        write_changed_robot('default', {'surfaces': {'ruder': {'scale': 2.0}}}, tmp_path)
