"""Simulator behaviour: sensors, seeding, determinism of the embedded runner, commands, fixed body, end conditions."""
import math

import numpy as np
import pytest

from flap_msgs_py.bag import open_bag
from flap_msgs_py.config import ConfigError
from flap_tools.runner import run_scenario
from flap_sim.scenario import load_scenario, load_sim_settings
from flap_sim.sensors import ImuSensor, MocapSensor
from flap_sim.simulator import EndReason, Simulator

HOLD = {'name': 'hold', 'duration': 0.2, 'fixed_body': True, 'ground': {'enabled': False},
        'start': {'position': [0.0, 0.0, 1.5]}}


def _settings():
    return load_sim_settings()


def test_mocap_rate_latency_and_noise_statistics():
    cfg = dict(_settings()['sensors']['mocap'], rate=100.0, latency=0.005, position_noise=0.001)
    rng = np.random.Generator(np.random.PCG64(3))
    s = MocapSensor(cfg, 0.001, rng, noise=True)
    p, q = np.array([1.0, 2.0, 3.0]), np.array([1.0, 0.0, 0.0, 0.0])
    got = []
    for k in range(20000):
        if s.due_sample(k):
            s.sample(k, p, q)
        for stamp, pm, q in s.pop_ready(k):
            got.append((k, stamp, pm))
    steps = np.array([g[0] for g in got])
    stamps = np.array([g[1] for g in got])
    assert np.all(np.diff(stamps) == 10_000_000)                 # 100 Hz
    assert np.all(steps * 1_000_000 - stamps == 5_000_000)       # delivered 5 ms after sampling
    err = np.array([g[2] for g in got]) - p
    assert abs(err.mean()) < 3 * 0.001 / math.sqrt(err.size)
    assert err.std() == pytest.approx(0.001, rel=0.05)


def test_imu_noise_bias_and_seeding():
    cfg = dict(_settings()['sensors']['imu'], gyro_noise=0.01, gyro_bias_sigma=0.02, gyro_bias_walk=0.0)

    def samples(seed, noise=True):
        s = ImuSensor(cfg, 0.001, np.random.Generator(np.random.PCG64(seed)), noise=noise)
        out = []
        for k in range(5000):
            if s.due_sample(k):
                s.sample(k, np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, 9.81]))
            out += s.pop_ready(k)
        return s, np.array([o[1] for o in out]), np.array([o[2] for o in out])

    s, g, a = samples(7)
    assert len(g) == 5000                                        # 1 kHz
    assert np.allclose(g.mean(axis=0), s.gyro_bias, atol=4 * 0.01 / math.sqrt(5000))
    assert (g - s.gyro_bias).std() == pytest.approx(0.01, rel=0.05)
    assert np.allclose(samples(7)[1], g)                         # same seed, same samples
    assert not np.allclose(samples(8)[1], g)
    _, g0, a0 = samples(7, noise=False)
    assert np.all(g0 == 0.0) and np.allclose(a0, [0.0, 0.0, 9.81])


def test_orientation_noise_is_a_body_frame_rotation():
    from scipy.spatial.transform import Rotation
    from flap_sim.sensors import perturbed_quat_xyzw
    rng = np.random.default_rng(2)
    for _ in range(20):
        q_xyzw = Rotation.random(random_state=rng).as_quat()
        n = rng.normal(0.0, 0.3, 3)
        got = perturbed_quat_xyzw([q_xyzw[3], *q_xyzw[:3]], *n)
        want = (Rotation.from_quat(q_xyzw) * Rotation.from_rotvec(n)).as_matrix()
        assert np.allclose(Rotation.from_quat(got).as_matrix(), want, atol=1e-12) and got[3] >= 0


def test_fixed_body_holds_the_pose_while_flapping():
    sim = Simulator(scenario=HOLD)
    phis = []
    while not sim.done:
        sim.step()
        phis.append(sim.stroke_angles()['stroke'])
    st = sim.true_state()
    assert sim.end_reason == EndReason.DURATION
    assert np.allclose(st.position_m, [0.0, 0.0, 1.5], atol=1e-6)
    assert np.allclose(st.R, np.eye(3), atol=1e-6)
    assert max(phis) - min(phis) > 0.7                           # the wings did flap (pi/4 peak to peak)
    # passive pitch stays near its stoppers' range (+-pi/4 about zero bias)
    names, q, _ = sim.joint_positions()
    for n, v in zip(names, q):
        if n.startswith('pitch_'):
            assert abs(v) < math.pi / 4 + 0.15


def test_commands_merge_by_name_reject_unknown_and_nan():
    sim = Simulator(scenario=HOLD)
    rej = sim.set_commands({'wing_bias_left': 0.2, 'bogus': 1.0, 'rudder': float('nan')})
    assert set(rej) == {'bogus', 'rudder'}
    assert sim.commands['wing_bias_left'] == 0.2 and sim.commands['rudder'] == 0.0
    sim.run(50)
    # the bias servo slews at pi/3 per 0.1 s towards 0.2 rad
    assert sim.servo_value('wing_bias_left') == pytest.approx(min(0.2, 50 * 1e-3 * math.pi / 3 / 0.1))


def test_ground_contact_and_nan_end_the_run_with_a_reason():
    sim = Simulator(scenario='drop_to_ground')
    sim.run(2000)
    assert sim.end_reason == EndReason.GROUND and 'ground contact' in sim.end_detail
    sim = Simulator(scenario=dict(HOLD, fixed_body=False))
    sim.run(3)
    sim.data.qvel[sim.root.vadr + 2] = float('nan')
    sim.step()
    # MuJoCo meets the NaN velocity in the step and resets its data: the run ends naming that
    assert sim.end_reason == EndReason.PHYSICS_RESET and not sim.success and 'mjWARN_BADQVEL' in sim.end_detail
    fast = dict(HOLD, fixed_body=False, start={'position': [0.0, 0.0, 1.5], 'velocity': [0.0, 60.0, 0.0]})
    sim = Simulator(scenario=fast)
    sim.step()
    assert sim.end_reason == EndReason.RUNAWAY and 'speed' in sim.end_detail


def test_bad_scenario_names_the_key():
    with pytest.raises(ConfigError, match=r'scenario.duration.*Fix'):
        load_scenario({'name': 'x', 'duration': 'long'})
    with pytest.raises(ConfigError, match='not found'):
        load_scenario('no_such_scenario')


def _decoded(bag):
    r = open_bag(bag)
    return [(topic, t, bytes(str(msg), 'utf8')) for topic, t, msg in r.messages()]


def test_same_seed_gives_identical_bag_contents(tmp_path):
    sc = load_scenario('hover_open_loop', duration_s=0.15)
    a = run_scenario(sc, tmp_path / 'a', seed=5)
    b = run_scenario(sc, tmp_path / 'b', seed=5)
    c = run_scenario(sc, tmp_path / 'c', seed=6)
    assert a.success and b.success
    da, db, dc = _decoded(a.bag_path), _decoded(b.bag_path), _decoded(c.bag_path)
    topics = {t for t, _, _ in da}
    assert {'/flap/pose', '/flap/imu', '/clock', '/flap/joint_states', '/flap/aero/wrench',
            '/flap/ground_truth/odom', '/flap/sim/status', '/flap/aero/elements'} <= topics
    assert len(da) == len(db) and da == db                       # every decoded message equal
    imu = lambda d: [m for t, _, m in d if t == '/flap/imu']
    assert imu(da) != imu(dc)                                    # another seed, other noise


def test_closed_loop_runner_is_deterministic_and_applies_commands(tmp_path):
    sc = load_scenario('hover', duration_s=0.1)
    a = run_scenario(sc, tmp_path / 'a', seed=2)
    b = run_scenario(sc, tmp_path / 'b', seed=2)
    da, db = _decoded(a.bag_path), _decoded(b.bag_path)
    cmds = [m for t, _, m in da if t == '/flap/actuators/command']
    assert len(cmds) >= 9                                        # one per 10 ms control tick
    assert da == db
    status = [m for t, _, m in da if t == '/flap/sim/status'][-1]
    assert b'command.flap_frequency' in status                   # the simulator reports the merged commands


def test_wind_models():
    from flap_sim.wind import WIND_SCHEMA, WindModel
    from flap_msgs_py.config import validate
    rng = np.random.default_rng(0)
    cfg = validate({'constant': [1.0, 0.0, 0.0], 'gust': {'type': 'one_minus_cos', 'amplitude': [0.0, 2.0, 0.0],
                                                         'start': 1.0, 'duration': 0.5}}, WIND_SCHEMA)
    w = WindModel(cfg, rng, 1e-3)
    assert np.allclose(w.wind(0.5), [1.0, 0.0, 0.0])
    assert np.allclose(w.wind(1.25), [1.0, 2.0, 0.0])            # gust peak at mid-duration
    assert np.allclose(w.wind(1.6), [1.0, 0.0, 0.0])
    cfg = validate({'gust': {'type': 'gauss_markov', 'sigma': [0.5, 0.5, 0.5], 'tau': 0.2}}, WIND_SCHEMA)
    w = WindModel(cfg, rng, 1e-3)
    xs = np.array([w.wind(k * 1e-3).copy() for k in range(200000)])
    assert xs.std(axis=0) == pytest.approx([0.5, 0.5, 0.5], rel=0.15)   # stationary sigma
    lag = int(0.2 / 1e-3)
    r = np.corrcoef(xs[:-lag, 0], xs[lag:, 0])[0, 1]
    assert r == pytest.approx(math.exp(-1.0), abs=0.1)            # correlation time tau


def test_fixed_body_moves_with_the_held_velocity_and_wind_changes_forces():
    moving = dict(HOLD, start={'position': [0.0, 0.0, 1.5], 'velocity': [1.0, 0.0, 0.0]}, duration=0.1)
    sim = Simulator(scenario=moving)
    sim.run(100)
    assert np.allclose(sim.true_state().position_m, [0.1, 0.0, 1.5], atol=1e-6)
    assert np.allclose(sim.true_state().velocity_m_s, [1.0, 0.0, 0.0], atol=1e-9)
    still = Simulator(scenario=dict(HOLD, duration=0.05))
    windy = Simulator(scenario=dict(HOLD, duration=0.05, wind={'constant': [0.0, 3.0, 0.0]}))
    for s in (still, windy):
        s.run(50)
    assert not np.allclose(still.aero.force_total, windy.aero.force_total, atol=1e-4)


def test_flap_run_cli_exit_codes_and_no_silent_overwrite(tmp_path, capsys):
    from flap_tools.cli import main             # `flap run`: a user error is exit 2 and one line
    out = str(tmp_path / 'drop')
    assert main(['run', 'drop_to_ground', '--out', out, '--no-progress']) == 1          # ended by ground contact
    assert 'ground_contact' in capsys.readouterr().out
    assert main(['run', 'drop_to_ground', '--out', out, '--no-progress']) == 2          # bag exists: refused
    assert '--overwrite' in capsys.readouterr().err
    assert main(['run', 'fixed_body_flapping', '--out', out, '--no-progress', '--overwrite', '--duration', '0.05']) == 0
    assert main(['run', 'no_such_scenario']) == 2


def _arrays(record, prefix=''):
    """{field path: bytes} of every array in a (nested) NamedTuple of the simulator's state."""
    out = {}
    for name, v in record._asdict().items():
        if hasattr(v, '_asdict'):
            out.update(_arrays(v, prefix + name + '.'))
        else:
            out[prefix + name] = np.asarray(v).tobytes()
    return out


def test_compiled_step_equals_the_python_step():
    """The compiled step (step.simulator_step, MuJoCo called from it) does the reference step's
    operations in its order: the same state bit for bit, with slewing servos, a frequency step,
    gusty wind and per-strip outputs on some steps."""
    sc = {'name': 'cmp', 'duration': 0.2, 'ground': {'enabled': False}, 'start': {'position': [0.0, 0.0, 1.5]},
          'wind': {'constant': [0.3, 0.0, 0.0], 'gust': {'type': 'sine', 'amplitude': [0.0, 0.5, 0.2], 'frequency': 20.0}},
          'command_steps': [{'t': 0.02, 'values': {'wing_bias_left': 0.3, 'rudder': -0.2}},
                            {'t': 0.05, 'values': {'flap_frequency': 16.0, 'wing_bias_right': -0.25}}]}
    sims = [Simulator(scenario=sc) for _ in range(2)]
    fast, ref = sims
    assert not fast.wind_model.steady
    assert fast._compiled is not None
    ref._compiled = None                       # the reference step
    for k in range(150):
        for s in sims:
            s.want_strips(k % 7 == 0)
            s.step()
        assert np.array_equal(fast.data.qpos, ref.data.qpos) and np.array_equal(fast.data.qvel, ref.data.qvel)
        assert np.array_equal(fast.data.qacc, ref.data.qacc)
        assert np.array_equal(fast.data.xfrc_applied, ref.data.xfrc_applied)
        assert np.array_equal(fast.aero.force_total, ref.aero.force_total)
        assert (fast.aero.alpha is None) == (ref.aero.alpha is None)
        if k % 7 == 0:
            assert np.array_equal(fast.aero.lift, ref.aero.lift)
        assert np.array_equal(fast.induced_velocity, ref.induced_velocity)
        assert np.array_equal(fast.tail_induced_velocity, ref.tail_induced_velocity)
        assert fast.wake_delay_s == ref.wake_delay_s or (math.isinf(fast.wake_delay_s) and math.isinf(ref.wake_delay_s))
        assert fast.stroke_angles() == ref.stroke_angles() and fast.crank_frequency_hz == ref.crank_frequency_hz
        assert all(fast.servo_value(s.name) == ref.servo_value(s.name) for s in fast.robot.servos)
        assert _arrays(fast.drives) == _arrays(ref.drives) and _arrays(fast.wake) == _arrays(ref.wake)
    assert fast.servo_value('rudder') != 0.0 and fast.crank_frequency_hz != ref.robot.f_hover_hz


def test_markers_hold_one_arrow_per_surface():
    from flap_sim.messages import SimOutputs
    sim = Simulator(scenario={'name': 'mk', 'duration': 0.01, 'fixed_body': True, 'sensor_noise': False})
    sim.record_strips = True
    sim.run(2)
    out = SimOutputs(sim)
    for _ in range(3):
        assert len(out.markers(1_000_000).markers) == len(sim.surface_names)
