"""The robot as a URDF (robot_description) and its frame tree as transforms (/flap/tf).

    flap urdf [--robot R] [--out FILE]          # the URDF of a robot (default: config/robot.yaml) to stdout/FILE
    urdf = robot_urdf('hummingbird')            # str
    tree = FrameTree(model, robot)              # from the compiled MuJoCo model
    tree.transforms(qpos)                       # [(parent, child, p, q_xyzw)] for world->base_link and each joint

Both come from the compiled MuJoCo model (flap_sim.robot.build_model), so a spec, MJCF or URDF
robot gives the same tree: one link per body (its name), base_link (contract.FRAME_BODY) the root
body's frame, joined to it by a fixed identity joint unless the root is named base_link, and
imu_link (contract.FRAME_IMU, which coincides with the body frame) fixed to base_link. A hinge is a
`continuous` joint (its passive stoppers move with a servo's bias, so fixed limits would mislead), a
slide a `prismatic` one with the model's range (0 0 when unlimited), a body without a joint a `fixed` one. Joint origins
are the body frames in their parents at zero joint angles, axes in the child frame, as URDF wants;
a joint must sit at its body's origin (MuJoCo allows an offset pivot, URDF does not). Visuals are the
bodies' mesh files as absolute file:// URIs (Foxglove and RViz load them from the local disk) with
the mesh scale and colour; inertials are the model's masses, centres of mass and principal inertias.
The transforms use the same origins and axes with the joint angles of qpos, and the root's free
joint for world->base_link, so they agree with /flap/ground_truth/odom exactly (same qpos, same
quaternion sign: w >= 0).
"""
from __future__ import annotations

import argparse
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from flap_msgs_py import contract
from flap_msgs_py.config import ConfigError
from flap_msgs_py.conversions import euler_zyx_from_rot, quat_to_rot

_IDENTITY = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))


def _xyzw(q_wxyz) -> tuple:
    w, x, y, z = (float(v) for v in q_wxyz)
    return (x, y, z, w) if w >= 0 else (-x, -y, -z, -w)


def _quat_mul(a, b) -> tuple:
    """Hamilton product of (x, y, z, w) quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def _fmt(values) -> str:
    return ' '.join(repr(float(v)) for v in values)


class FrameTree:
    """The robot's frames from a compiled model: `links` (name, parent link, joint name, kind, origin
    (p, q_xyzw), axis, qpos address) in parent-first order; `transforms(qpos)` for /flap/tf."""

    def __init__(self, model: mujoco.MjModel, robot):
        self.model = model
        root = model.body(robot.root).id
        self.root_name = robot.root
        self.root_qadr = int(model.jnt_qposadr[model.body_jntadr[root]])
        self.base = contract.FRAME_BODY
        self.links = []          # (child, parent, joint, kind, (p, q), axis, qadr)
        if self.root_name != self.base:
            self.links.append((self.root_name, self.base, f'{self.base}_to_{self.root_name}', 'fixed', _IDENTITY,
                               None, -1))
        self.links.append((contract.FRAME_IMU, self.base, f'{self.base}_to_{contract.FRAME_IMU}', 'fixed', _IDENTITY,
                           None, -1))
        for b in range(1, model.nbody):
            if b == root:
                continue
            name = model.body(b).name
            parent = model.body(int(model.body_parentid[b])).name
            if parent == 'world':
                raise ConfigError(f'robot {robot.name!r}: body {name!r} hangs from the world, not from the root '
                                  f'{self.root_name!r}: a URDF has one tree. Fix: give it a parent body')
            origin = (tuple(float(v) for v in model.body_pos[b]), _xyzw(model.body_quat[b]))
            n = int(model.body_jntnum[b])
            if n == 0:
                self.links.append((name, parent, f'{parent}_to_{name}', 'fixed', origin, None, -1))
                continue
            j = int(model.body_jntadr[b])
            jname = model.joint(j).name
            kind = {mujoco.mjtJoint.mjJNT_HINGE: 'continuous', mujoco.mjtJoint.mjJNT_SLIDE: 'prismatic'}.get(
                int(model.jnt_type[j]))
            if n > 1 or kind is None or np.any(model.jnt_pos[j] != 0.0):
                raise ConfigError(f'robot {robot.name!r}: body {name!r}: joint {jname!r} cannot be a URDF joint '
                                  '(one hinge or slide per body, at the body origin). Fix: split the body or '
                                  'move the body frame to the joint')
            axis = tuple(float(v) for v in model.jnt_axis[j])
            self.links.append((name, parent, jname, kind, origin, axis, int(model.jnt_qposadr[j])))

    def transforms(self, qpos) -> list:
        """[(parent, child, p, q_xyzw)]: world->base_link from the root's free joint, then every link."""
        qa = self.root_qadr
        out = [(contract.FRAME_WORLD, self.base, tuple(float(v) for v in qpos[qa:qa + 3]),
                _xyzw(qpos[qa + 3:qa + 7]))]
        for child, parent, _j, kind, (p, q), axis, qadr in self.links:
            if kind == 'continuous':
                half = 0.5 * float(qpos[qadr])
                s = math.sin(half)
                q = _quat_mul(q, (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(half)))
            elif kind == 'prismatic':
                d = float(qpos[qadr])
                R = quat_to_rot(q)
                p = tuple(np.asarray(p) + R @ (d * np.asarray(axis)))
            out.append((parent, child, p, q))
        return out


def _origin(parent: ET.Element, p, q_xyzw) -> None:
    ET.SubElement(parent, 'origin', xyz=_fmt(p), rpy=_fmt(euler_zyx_from_rot(quat_to_rot(q_xyzw))))


def robot_urdf(robot=None, model: mujoco.MjModel | None = None) -> str:
    """URDF text of a robot (a RobotDescription, a name or path, or None for config/robot.yaml);
    model: its compiled model when one is at hand (the simulator's), else it is built."""
    from .robot import RobotDescription, build_model, build_spec, load_robot
    if not isinstance(robot, RobotDescription):
        robot = load_robot(robot)
    spec = build_spec(robot, ground=False)
    model = build_model(robot, ground=False) if model is None else model
    tree = FrameTree(model, robot)
    meshes = {m.name: m for m in spec.meshes}
    root = ET.Element('robot', name=robot.name)
    ET.SubElement(root, 'link', name=tree.base)
    for b in range(1, model.nbody):
        link = ET.SubElement(root, 'link', name=model.body(b).name)
        inertial = ET.SubElement(link, 'inertial')
        _origin(inertial, model.body_ipos[b], _xyzw(model.body_iquat[b]))
        ET.SubElement(inertial, 'mass', value=repr(float(model.body_mass[b])))
        ixx, iyy, izz = (float(v) for v in model.body_inertia[b])
        ET.SubElement(inertial, 'inertia', ixx=repr(ixx), iyy=repr(iyy), izz=repr(izz), ixy='0.0', ixz='0.0', iyz='0.0')
        for g in range(model.ngeom):
            if int(model.geom_bodyid[g]) != b or int(model.geom_type[g]) != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            sg = spec.geom(model.geom(g).name)
            mesh = meshes[sg.meshname]
            visual = ET.SubElement(link, 'visual')
            _origin(visual, sg.pos, _xyzw(sg.quat))
            geometry = ET.SubElement(visual, 'geometry')
            ET.SubElement(geometry, 'mesh', filename=Path(mesh.file).resolve().as_uri(), scale=_fmt(mesh.scale))
            material = ET.SubElement(visual, 'material', name=f'{model.body(b).name}_colour')
            ET.SubElement(material, "color", rgba=_fmt(round(float(v), 6) for v in model.geom_rgba[g]))
    ET.SubElement(root, 'link', name=contract.FRAME_IMU)
    for child, parent, jname, kind, (p, q), axis, qadr in tree.links:
        joint = ET.SubElement(root, 'joint', name=jname, type=kind)
        ET.SubElement(joint, 'parent', link=parent)
        ET.SubElement(joint, 'child', link=child)
        _origin(joint, p, q)
        if axis is not None:
            ET.SubElement(joint, 'axis', xyz=_fmt(axis))
        if kind == 'prismatic':
            lo, hi = (float(v) for v in model.jnt_range[model.joint(jname).id])
            ET.SubElement(joint, 'limit', lower=repr(lo), upper=repr(hi), effort='0.0', velocity='0.0')
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding='unicode') + '\n'


def main(argv: list[str] | None = None) -> int:
    """`flap urdf [--robot R] [--out FILE]`: the robot's URDF to stdout or FILE."""
    ap = argparse.ArgumentParser(prog='flap urdf', description="Write a robot's URDF (robot_description).")
    ap.add_argument('--robot', default=None, help='name in config/robots/ or a YAML path (default: config/robot.yaml)')
    ap.add_argument('--out', default=None, help='file to write (default: stdout)')
    args = ap.parse_args(argv)
    text = robot_urdf(args.robot)
    if args.out is None:
        sys.stdout.write(text)
    else:
        Path(args.out).write_text(text, encoding='utf-8')
        print(f'flap urdf: wrote {args.out}', file=sys.stderr)
    return 0
