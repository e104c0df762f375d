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
