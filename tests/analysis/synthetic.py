"""A synthetic bag with known errors, written with the project's BagWriter.

Layout (times in s from the first message, which is the first pose at t = 0):
- /flap/pose at POSE_RATE_HZ: R = Rz(theta(t)), theta = THETA_TRANSIENT for t < T_STEP, THETA_SS after;
  p = p_d + (E_P_AMP sin(2 pi F_EP t), E_P_TRANSIENT for t < T_STEP else 0, 0);
- /flap/setpoint/attitude (R_d = I) and /flap/setpoint/position (p_d = P_D) at 100 Hz;
- POSE_DROPPED pose messages left out (known drops);
- /flap/actuators/command at 100 Hz: wing_bias_left at +bias_limit for the first SAT_FRACTION of the
  samples (known saturation), flap_frequency = FREQ_HZ;
- /flap/aero/wrench at 1 kHz: force_z = F_MEAN + F_AMP sin(2 pi FREQ_HZ t) (known cycle average and
  upsilon = sqrt(F_AMP / (pi FREQ_HZ)) over whole half-cycles);
- /flap/aero/elements at 1 kHz for one stretch: N_STRIPS strips on two surfaces, each component a
  known function of the phase.
"""
from __future__ import annotations

import math

import numpy as np

DURATION_S = 10.0
POSE_RATE_HZ = 500.0
T_STEP = 2.0
THETA_TRANSIENT = 1.0
THETA_SS = 0.1
E_P_AMP = 0.05
E_P_TRANSIENT = 0.5
F_EP = 1.0
P_D = (0.0, 0.0, 1.5)
POSE_DROPPED = (1000, 1001, 1002, 3000)
SAT_FRACTION = 0.25
FREQ_HZ = 20.0
F_MEAN = 0.265
F_AMP = 0.1
N_STRIPS = 8
ELEMENT_SPAN_S = (4.0, 4.2)


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def element_cloud(t_ns, phase):
    """PointCloud2 with fields x,y,z, surface, strip, span_m and four force vectors (N)."""
    from sensor_msgs.msg import PointCloud2, PointField
    from flap_msgs_py.conversions import ns_to_stamp
    names = ['x', 'y', 'z', 'span_m'] + [f'{c}_{a}' for c in ('lift', 'drag', 'rot', 'added') for a in 'xyz']
    fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate(names)]
    off = 4 * len(names)
    fields.append(PointField(name='surface', offset=off, datatype=PointField.UINT8, count=1))
    fields.append(PointField(name='strip', offset=off + 1, datatype=PointField.UINT16, count=1))
    step = off + 4
    dt = np.dtype({'names': names + ['surface', 'strip'],
                   'formats': ['<f4'] * len(names) + ['u1', '<u2'],
                   'offsets': [4 * i for i in range(len(names))] + [off, off + 1], 'itemsize': step})
    n = 2 * N_STRIPS
    a = np.zeros(n, dtype=dt)
    s = np.sin(2 * np.pi * phase)
    for k in range(n):
        surf, i = divmod(k, N_STRIPS)
        r = 0.01 + 0.015 * i
        a[k]['span_m'] = r
        a[k]['x'] = 0.0
        a[k]['y'] = r if surf == 0 else -r           # along the two wings' spans, at the robot (world)
        a[k]['z'] = P_D[2] + 0.09
        a[k]['surface'] = surf
        a[k]['strip'] = i
        a[k]['lift_z'] = 0.01 * r * (1 + s)
        a[k]['drag_x'] = 0.005 * r * s
        a[k]['rot_y'] = 0.002 * r * s
        a[k]['added_z'] = 0.001 * r * math.cos(2 * np.pi * phase)
    msg = PointCloud2()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = 'world'
    msg.height, msg.width = 1, n
    msg.fields = fields
    msg.is_bigendian = False
    msg.point_step = step
    msg.row_step = step * n
    msg.is_dense = True
    msg.data = a.tobytes()
    return msg


def write_synthetic_bag(folder):
    """Write the synthetic bag into folder; returns the folder."""
    from geometry_msgs.msg import WrenchStamped
    from flap_control.messages import setpoint_msg
    from flap_msgs_py import contract as C
    from flap_msgs_py.bag import BagWriter
    from flap_msgs_py.conversions import make_joint_state, make_pose_stamped, ns_to_stamp
    n_pose = int(DURATION_S * POSE_RATE_HZ) + 1
    zero = np.zeros(3)
    with BagWriter(folder) as bag:
        for i in range(n_pose):
            if i in POSE_DROPPED:
                continue
            t = i / POSE_RATE_HZ
            t_ns = int(round(t * 1e9))
            th = THETA_TRANSIENT if t < T_STEP else THETA_SS
            p = np.array(P_D) + np.array([E_P_AMP * math.sin(2 * math.pi * F_EP * t),
                                          E_P_TRANSIENT if t < T_STEP else 0.0, 0.0])
            bag.write(C.POSE.name, make_pose_stamped(t_ns, C.FRAME_WORLD, p, rz(th)), t_ns)
        n_sp = int(DURATION_S * 100) + 1
        for i in range(n_sp):
            t_ns = i * 10_000_000
            sp = setpoint_msg(t_ns, P_D, np.eye(3), zero, zero, zero, zero)
            bag.write(C.SETPOINT_ATTITUDE.name, sp, t_ns)
            bag.write(C.SETPOINT_POSITION.name, sp, t_ns)
            left = 0.7853981633974483 if i < SAT_FRACTION * n_sp else 0.0
            bag.write(C.ACTUATOR_COMMAND.name, make_joint_state(
                t_ns, {C.JOINT_WING_BIAS_LEFT: left, C.JOINT_WING_BIAS_RIGHT: 0.1, C.JOINT_RUDDER: 0.0,
                       C.JOINT_FLAP_FREQUENCY: FREQ_HZ}), t_ns)
        for i in range(int(DURATION_S * 1000) + 1):
            t = i / 1000.0
            t_ns = i * 1_000_000
            w = WrenchStamped()
            w.header.stamp = ns_to_stamp(t_ns)
            w.header.frame_id = C.FRAME_BODY
            w.wrench.force.z = F_MEAN + F_AMP * math.sin(2 * math.pi * FREQ_HZ * t)
            w.wrench.torque.x = 0.001 * math.cos(2 * math.pi * FREQ_HZ * t)
            bag.write(C.AERO_WRENCH.name, w, t_ns)
            if ELEMENT_SPAN_S[0] <= t <= ELEMENT_SPAN_S[1]:
                bag.write(C.AERO_ELEMENTS.name, element_cloud(t_ns, FREQ_HZ * t), t_ns)
    return folder
