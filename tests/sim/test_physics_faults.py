"""The simulator does not pass off a state MuJoCo had to reset as the robot's, and refuses start
states beyond config/sim.yaml start_limits (real MuJoCo, the embedded runner, the `flap run` CLI)."""
import math

import pytest

from flap_msgs_py.config import ConfigError
from flap_sim.scenario import load_sim_settings
from flap_sim.simulator import EndReason, Simulator
from flap_tools.runner import run_scenario

FREE = {'name': 'free', 'duration': 0.05, 'ground': {'enabled': False}}      # nothing else ends it early


def _unlimited():
    """config/sim.yaml with the start limits lifted: lets a start state MuJoCo cannot integrate through."""
    st = load_sim_settings()
    st['start_limits'] = {k: math.inf for k in st['start_limits']}
    return st


@pytest.mark.parametrize('start, warning', [({'angular_velocity': [1e5, 0.0, 0.0]}, 'mjWARN_BADQACC'),
                                            ({'velocity': [1e6, 0.0, 0.0]}, 'mjWARN_BADQACC')])
def test_a_mujoco_reset_at_the_first_step_ends_the_run(start, warning):
    """MuJoCo resets mjData (robot back at the origin, clock consistent with the step count) when the
    first step's qacc is huge; before, the run then went on and, without ground, reported success."""
    sim = Simulator(scenario=dict(FREE, start=start), settings=_unlimited())
    sim.run(50)
    assert sim.end_reason == EndReason.PHYSICS_RESET and not sim.success
    assert sim.step_count == 1
    assert warning in sim.end_detail and 'joint' in sim.end_detail


def test_a_mujoco_reset_mid_run_ends_the_run_and_the_runner_reports_it(tmp_path):
    sim = Simulator(scenario=FREE)
    sim.run(10)
    assert sim.end_reason is None
    sim.data.qvel[sim.root.vadr + 3] = 1e11           # beyond MuJoCo's mjMAXVAL: it resets the data
    sim.step()
    assert sim.end_reason == EndReason.PHYSICS_RESET and 'mjWARN_BADQVEL' in sim.end_detail
    # the embedded runner, closed loop, on a start that MuJoCo resets: a failed run naming the reset
    sc = dict(FREE, start={'angular_velocity': [1e5, 0.0, 0.0]}, task='hover', attitude_controller='tau3',
              trajectory_controller='u_t1')
    res = run_scenario(None, out_dir=tmp_path / 'bag', simulator=Simulator(scenario=sc, settings=_unlimited()))
    assert res.end_reason == 'physics_reset' and not res.success and 'mjWARN_BADQACC' in res.end_detail


@pytest.mark.parametrize('key, value, limit', [('position', [0.0, 0.0, 1e6], 'max_position'),
                                               ('velocity', [1e6, 0.0, 0.0], 'max_speed'),
                                               ('angular_velocity', [1e5, 0.0, 0.0], 'max_rate')])
def test_a_start_state_beyond_start_limits_is_refused(key, value, limit):
    with pytest.raises(ConfigError) as exc:
        Simulator(scenario=dict(FREE, start={key: value}))
    text = str(exc.value)
    assert '\n' not in text
    assert f"'scenario.start.{key}'" in text and f'start_limits.{limit}' in text and 'sim.yaml' in text
    assert str([float(x) for x in value]) in text and 'Fix:' in text


def test_flap_run_refuses_such_a_scenario_in_one_line(tmp_path, capsys):
    from flap_tools.cli import main             # `flap run`: a user error is exit 2 and one line
    path = tmp_path / 'spin.yaml'
    path.write_text('scenario:\n  name: spin\n  duration: 0.1\n  start: {angular_velocity: [100000.0, 0.0, 0.0]}\n')
    assert main(['run', str(path), '--out', str(tmp_path / 'bag'), '--no-progress']) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert str(path) in err and 'scenario.start.angular_velocity' in err and '100000' in err and 'Fix:' in err
    assert not (tmp_path / 'bag').exists()
