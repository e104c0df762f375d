"""The compiled X-wing model against its config; crank kinematics and slew limits; bad robot files."""
import math

import mujoco
import numpy as np
import pytest

from flap_msgs_py.config import ConfigError
from flap_sim.drives import crank_step, new_cranks, new_slew, slew_step
from flap_sim.robot import build_model, load_robot


@pytest.fixture(scope='module')
def robot():
    return load_robot()


def test_masses_and_inertias_match_config(robot):
    m = build_model(robot, ground=False)
    for b in robot.raw['multibody']['bodies']:
        bid = m.body(b['name']).id
        assert m.body_mass[bid] == pytest.approx(b['mass'], rel=1e-12)
        assert np.allclose(m.body_ipos[bid], b['com'], atol=1e-12)
        # full inertia tensor about the com in body axes, rebuilt from MuJoCo's principal form
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.body_iquat[bid])
        R = R.reshape(3, 3)
        I = R @ np.diag(m.body_inertia[bid]) @ R.T
        ixx, iyy, izz, ixy, ixz, iyz = b['inertia']
        want = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        assert np.allclose(I, want, rtol=1e-6, atol=1e-6 * np.abs(want).max())
    assert m.body_subtreemass[m.body(robot.root).id] == pytest.approx(0.026985, rel=1e-9)   # docs/model.md total
    assert m.opt.timestep * robot.raw['physics']['substeps'] == pytest.approx(0.001)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_joint_axes_follow_the_proto_and_springs(robot):
    m = build_model(robot, ground=False)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for b in robot.raw['multibody']['bodies']:
        if b['joint'] is None:
            continue
        j = m.joint(b['joint']['name']).id
        parent = m.body(b['parent']).id
        want = d.xmat[parent].reshape(3, 3) @ np.asarray(b['joint']['axis']) / np.linalg.norm(b['joint']['axis'])
        assert np.allclose(d.xaxis[j], want, atol=1e-6), b['name']
    for h in robot.passive_hinges:
        j = m.joint(h.joint).id
        assert m.jnt_stiffness[j] == pytest.approx(0.025)
        assert np.allclose(m.jnt_range[j], [-math.pi / 4, math.pi / 4])


def test_positive_bias_moves_trailing_edges_dorsally(robot):
    """docs/model.md 4.7: positive bias = dorsal (towards body -X) for every wing."""
    m = build_model(robot, ground=False)
    d = mujoco.MjData(m)
    for h in robot.passive_hinges:
        surf = robot.surface(h.joint.replace('pitch_', 'wing_'))
        bid = m.body(surf.body).id
        te = []
        for bias in (0.0, 0.1):
            d.qpos[:] = m.qpos0
            d.qpos[m.jnt_qposadr[m.joint(h.joint).id]] = h.bias_sign * bias
            mujoco.mj_kinematics(m, d)
            R = d.xmat[bid].reshape(3, 3)
            mid_chord = np.asarray(surf.chord_axis) * 0.05 + np.asarray(surf.span_axis) * 0.07
            te.append(d.xpos[bid] + R @ mid_chord)
        assert te[1][0] < te[0][0] - 1e-3, h.joint


def test_crank_phase_integrates_frequency_with_slew():
    cr = new_cranks([math.pi / 8], [math.pi / 8], [(0.0, 40.0)], [40.0], [0.0], [0.0])
    dt = 1e-3
    theta = 0.0
    for k in range(1000):
        crank_step(cr, 0, 20.0, dt)
        # frequency ramps at 40 Hz/s, never faster
        assert cr.freq.value[0] == pytest.approx(min(20.0, 40.0 * (k + 1) * dt))
        theta = (theta + 2 * math.pi * cr.freq.value[0] * dt) % (2 * math.pi)
    assert cr.theta[0] == pytest.approx(theta)
    assert cr.phi[0] == pytest.approx(math.pi / 8 * math.sin(theta) + math.pi / 8)
    assert cr.phi_dot[0] == pytest.approx(math.pi / 8 * math.cos(theta) * 2 * math.pi * 20.0)
    assert 0.0 <= cr.phi[0] <= math.pi / 4
    crank_step(cr, 0, 100.0, dt)
    assert cr.freq.value[0] <= 40.0                  # clamped to the crank's range


def test_servo_slew_limit_and_range():
    s = new_slew([0.0], [math.pi / 3 / 0.1], [-math.pi / 4], [math.pi / 4])
    n = 0
    while s.value[0] < math.pi / 4 - 1e-12:
        slew_step(s, 0, 10.0, 1e-3)
        n += 1
    assert s.value[0] == pytest.approx(math.pi / 4) and s.rate[0] >= 0.0
    assert n == math.ceil((math.pi / 4) / (math.pi / 3 / 0.1 * 1e-3))   # pi/3 per 0.1 s


def test_bad_robot_file_names_key_and_fix(tmp_path, robot):
    import yaml
    data = yaml.safe_load(open(robot.source))
    data['robot']['passive_hinges'][0]['stiffness'] = 'a lot'
    p = tmp_path / 'bad.yaml'
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"passive_hinges\[0\].stiffness.*Fix"):
        load_robot(p)
    data = yaml.safe_load(open(robot.source))
    data['robot']['passive_hinges'][0]['bias_servo'] = 'nope'
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r'bias_servo.*Fix'):
        load_robot(p)
    with pytest.raises(ConfigError, match='no such robot'):
        load_robot('no_such_robot_name')


def test_a_robot_from_an_mjcf_file_needs_config_only(tmp_path, robot):
    """source: mjcf: the multibody comes from a file; hinges, drives and surfaces from the config."""
    import yaml
    from flap_msgs_py.config import config_dir
    from flap_sim.robot import build_spec
    from flap_sim.simulator import Simulator
    # an MJCF of the X-wing's bodies and joints only (no actuators, springs or sites: the config adds them)
    spec = build_spec(robot, ground=False, visual=False)
    for a in list(spec.actuators):
        spec.delete(a)
    for s in list(spec.sites):
        spec.delete(s)
    for lt in list(spec.lights):
        spec.delete(lt)
    root = spec.body(robot.root)
    for j in list(root.joints):
        spec.delete(j)
    xml = tmp_path / 'xwing_bodies.xml'
    xml.write_text(spec.to_xml())
    data = yaml.safe_load(open(robot.source))
    mb = data['robot']['multibody']
    mb.update(source='mjcf', file=str(xml))
    mb.pop('bodies')
    for s in data['robot']['surfaces']:                # tables relative to config/ as before
        s['table'] = [str(config_dir() / t) for t in s['table']]
    p = tmp_path / 'xwing_mjcf.yaml'
    p.write_text(yaml.safe_dump(data))
    r = load_robot(p)
    m = build_model(r, ground=False)
    assert m.body_subtreemass[m.body(r.root).id] == pytest.approx(0.026985, rel=1e-6)
    assert m.nu == 3 and m.jnt_stiffness[m.joint('pitch_LU').id] == pytest.approx(0.025)
    sim = Simulator(r, scenario={'name': 'mjcf', 'duration': 0.02, 'fixed_body': True, 'sensor_noise': False})
    sim.run(20)
    assert sim.end_reason == 'duration' and abs(sim.aero.force_total).sum() > 0


def test_direct_drive_offsets_move_each_wings_stroke(tmp_path):
    """The hummingbird's cranks share flap_frequency (one phase) and take stroke_mean (both wings,
    same sign) and stroke_amplitude_difference (opposite signs), each clipped to its range; a command
    name with two roles is refused."""
    import yaml

    from flap_sim.simulator import Simulator
    hb = load_robot('hummingbird')
    assert hb.command_names == ('flap_frequency', 'stroke_mean', 'stroke_amplitude_difference')
    sc = {'name': 'dd', 'robot': 'hummingbird', 'duration': 0.01, 'fixed_body': True, 'ground': {'enabled': False},
          'start': {'position': [0.0, 0.0, 1.5]}}
    sim = Simulator(scenario=sc)
    sim.set_commands({'stroke_mean': 0.1, 'stroke_amplitude_difference': 9.0})     # beyond its 0.2 range
    sim.step()
    cr = sim.drives.cranks
    (left, right) = hb.cranks
    assert list(cr.mean) == [left.mean_rad + 0.1, right.mean_rad + 0.1]
    assert list(cr.amplitude) == [left.amplitude_rad + 0.2, right.amplitude_rad - 0.2]
    assert cr.theta[0] == cr.theta[1]
    data = yaml.safe_load(hb.source.read_text())
    data['robot']['drives']['cranks'][0]['mean_offset']['command'] = 'flap_frequency'
    for b in data['robot']['multibody']['bodies']:
        b['mesh'] = str(hb.source.parent.parent / b['mesh']) if b.get('mesh') else ''
    p = tmp_path / 'two_roles.yaml'
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"robot.drives: command names \['flap_frequency'\] used twice"):
        load_robot(p)
