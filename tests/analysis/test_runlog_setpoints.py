"""Setpoints published before the task started (no pose yet) are not scored."""
import numpy as np

from flap_control import messages as M
from flap_tools.analysis.runlog import _before_task_start


def test_setpoint_naming_no_pose_is_before_the_task_start_and_others_are_not():
    z = (0.0, 0.0, 0.0)
    pre = M.setpoint_msg(0, z, np.eye(3), z, z, z, z, data_ns=-1)          # reference: no pose yet
    late = M.setpoint_msg(30_000_000, z, np.eye(3), z, z, z, z, data_ns=-1)
    ok = M.setpoint_msg(30_000_000, (0.0, 0.0, 1.5), np.eye(3), z, z, z, z, data_ns=20_000_000)
    fresh = M.setpoint_msg(0, (0.0, 0.0, 1.5), np.eye(3), z, z, z, z, data_ns=0)
    imported = M.setpoint_msg(5_000_000, (0.0, 0.0, 1.5), np.eye(3), z, z, z, z)   # age 0
    assert _before_task_start(pre) and _before_task_start(late)
    assert not any(_before_task_start(m) for m in (ok, fresh, imported))
