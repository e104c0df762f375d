"""`flap analyze` reads a ROS 2 bag it did not write: an MCAP bag made by rosbags' rosbag2 writer (the
same layout as `ros2 bag record -s mcap`: metadata.yaml + <name>_0.mcap, ros2msg schemas, CDR)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_tools.analysis.metrics import analyze_bag


def test_analyze_reads_a_rosbags_written_mcap_bag(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
    Pose, PoseStamped = T['geometry_msgs/msg/Pose'], T['geometry_msgs/msg/PoseStamped']
    Point, Quat = T['geometry_msgs/msg/Point'], T['geometry_msgs/msg/Quaternion']
    Traj, Pt = T['trajectory_msgs/msg/MultiDOFJointTrajectory'], T['trajectory_msgs/msg/MultiDOFJointTrajectoryPoint']
    Tf, V3, Tw = T['geometry_msgs/msg/Transform'], T['geometry_msgs/msg/Vector3'], T['geometry_msgs/msg/Twist']
    Dur = T['builtin_interfaces/msg/Duration']
    angle = 0.3                                 # rad about z, constant: Psi = 1 - cos(0.3)
    folder = tmp_path / 'foreign'
    with Writer(folder, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        cp = w.add_connection('/flap/pose', 'geometry_msgs/msg/PoseStamped', typestore=store)
        ca = w.add_connection('/flap/setpoint/attitude', 'trajectory_msgs/msg/MultiDOFJointTrajectory', typestore=store)
        for i in range(300):                    # 3 s at 100 Hz
            t_ns = i * 10_000_000
            hdr = Header(stamp=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id='world')
            q = Quat(x=0.0, y=0.0, z=math.sin(angle / 2), w=math.cos(angle / 2))
            pose = PoseStamped(header=hdr, pose=Pose(position=Point(x=0.0, y=0.0, z=1.5), orientation=q))
            w.write(cp, t_ns, store.serialize_cdr(pose, 'geometry_msgs/msg/PoseStamped'))
            sp = Traj(header=hdr, joint_names=['base_link'], points=[Pt(
                transforms=[Tf(translation=V3(x=0.0, y=0.0, z=1.5), rotation=Quat(x=0.0, y=0.0, z=0.0, w=1.0))],
                velocities=[Tw(linear=V3(x=0.0, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0))],
                accelerations=[Tw(linear=V3(x=0.0, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0))],
                time_from_start=Dur(sec=0, nanosec=0))])
            w.write(ca, t_ns, store.serialize_cdr(sp, 'trajectory_msgs/msg/MultiDOFJointTrajectory'))
    assert list(folder.glob('*.mcap'))
    m = analyze_bag(folder, window=[0.5, 2.5])
    assert m['task'] == 'attitude'
    assert m['psi_max'] == pytest.approx(1 - math.cos(angle), rel=1e-9)
    assert m['rates']['/flap/pose']['rate_hz'] == pytest.approx(100.0)
    assert m['pos_err_max'] is None
    assert np.isfinite(m['psi_rms'])
