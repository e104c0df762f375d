"""The robot's URDF and its /flap/tf frames: every body and joint, meshes on disk, the same
kinematics as MuJoCo, and in an embedded bag world->base_link equal to the ground truth."""
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from urllib.parse import unquote, urlparse

import mujoco
import numpy as np
import pytest

from flap_msgs_py import contract
from flap_msgs_py.conversions import quat_to_rot, rot_from_euler_zyx
from flap_sim.robot import build_model, load_robot
from flap_sim.urdf import FrameTree, robot_urdf


def _pose(el):
    o = el.find('origin')
    return np.array([float(v) for v in o.get('xyz').split()]), rot_from_euler_zyx(*(float(v) for v in o.get('rpy').split()))


@pytest.mark.parametrize('name', [None, 'hummingbird'])
def test_urdf_has_every_body_and_joint_and_its_origins_are_mujocos_frames(name):
    robot = load_robot(name)
    model = build_model(robot, ground=False)
    root = ET.fromstring(robot_urdf(robot))
    links = {el.get('name'): el for el in root.findall('link')}
    joints = {el.get('name'): el for el in root.findall('joint')}
    bodies = [model.body(b).name for b in range(1, model.nbody)]
    assert set(links) == set(bodies) | {contract.FRAME_BODY, contract.FRAME_IMU}
    hinges = [model.joint(j).name for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert set(hinges) <= set(joints) and all(joints[j].get('type') == 'continuous' for j in hinges)
    children = [j.find('child').get('link') for j in joints.values()]
    assert sorted(children) == sorted(set(links) - {contract.FRAME_BODY})       # a tree rooted at base_link
    meshes = [m.get('filename') for m in root.iter('mesh')]
    assert len(meshes) == sum(1 for b in robot.raw['multibody']['bodies'] if b['mesh'])
    for uri in meshes:
        assert Path(unquote(urlparse(uri).path)).is_file(), uri
    # chain the URDF origins at zero joint angles (root at the world origin): MuJoCo's body frames
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    pose = {contract.FRAME_BODY: (np.zeros(3), np.eye(3))}
    for j in joints.values():                      # parents come first
        p0, R0 = pose[j.find('parent').get('link')]
        p, R = _pose(j)
        pose[j.find('child').get('link')] = (p0 + R0 @ p, R0 @ R)
    for b, body in enumerate(bodies, start=1):
        assert np.allclose(pose[body][0], data.xpos[b], atol=1e-9), body
        assert np.allclose(pose[body][1], data.xmat[b].reshape(3, 3), atol=1e-9), body


def test_frame_tree_follows_the_joint_angles_as_mujoco_does():
    robot = load_robot(None)
    model = build_model(robot, ground=False)
    tree = FrameTree(model, robot)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(4)
    data.qpos[:] = model.qpos0 + rng.uniform(-1.0, 1.0, model.nq)
    data.qpos[3:7] /= np.linalg.norm(data.qpos[3:7])
    mujoco.mj_kinematics(model, data)
    world = {contract.FRAME_WORLD: (np.zeros(3), np.eye(3))}
    for parent, child, p, q in tree.transforms(data.qpos):
        p0, R0 = world[parent]
        world[child] = (p0 + R0 @ np.asarray(p), R0 @ quat_to_rot(q))
    for b in range(1, model.nbody):
        name = model.body(b).name
        assert np.allclose(world[name][0], data.xpos[b], atol=1e-9), name
        assert np.allclose(world[name][1], data.xmat[b].reshape(3, 3), atol=1e-9), name


def test_flap_urdf_writes_the_file(tmp_path):
    out = tmp_path / 'hummingbird.urdf'
    proc = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'urdf', '--robot', 'hummingbird', '--out', str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert ET.parse(out).getroot().get('name') == 'hummingbird'


def test_embedded_bag_holds_the_description_and_tf_equal_to_ground_truth(tmp_path):
    from flap_msgs_py.bag import open_bag
    from flap_tools.runner import run_scenario
    res = run_scenario('hover', out_dir=tmp_path / 'bag', seed=1, duration_s=0.3)
    assert res.success
    bag = open_bag(res.bag_path)
    topics = bag.topics()
    assert topics[contract.TF.name] == contract.TF.type
    (_, _, desc), = list(bag.messages([contract.ROBOT_DESCRIPTION.name]))
    assert ET.fromstring(desc.data).get('name') == 'xwing'
    truth = {}
    for _, t, m in bag.messages([contract.GROUND_TRUTH.name]):
        p, o = m.pose.pose.position, m.pose.pose.orientation
        truth[t] = (p.x, p.y, p.z, o.x, o.y, o.z, o.w)
    base, frames = {}, set()
    for _, t, m in bag.messages([contract.TF.name]):
        tr, r = m.transform.translation, m.transform.rotation
        v = (tr.x, tr.y, tr.z, r.x, r.y, r.z, r.w)
        assert np.all(np.isfinite(v)) and m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t
        frames.add(m.child_frame_id)
        if m.header.frame_id == contract.FRAME_WORLD:
            base[t] = v
    assert frames == {el.get('name') for el in ET.fromstring(desc.data).findall('link')}   # base_link: from world
    from flap_sim.scenario import load_scenario, load_sim_settings
    rate = load_sim_settings(scenario=load_scenario('hover'))['publish']['tf']
    assert rate > 0
    assert abs(len(base) - 0.3 * rate) <= 1
    common = sorted(set(base) & set(truth))
    assert len(common) >= 0.3 * rate - 1
    for t in common:
        assert base[t] == truth[t], t
