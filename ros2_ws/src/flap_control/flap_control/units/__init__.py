"""The control nodes' logic as plain objects ("units"): typed records in, records out, no rclpy.

Each ROS node (flap_control/nodes/*) wraps exactly one unit, and the embedded ControlStack
(flap_control/stack.py) wires the same units together in one process, so the ROS graph, the embedded
runner and replay compute the same thing. A unit declares its inputs ({topic: handler(record)}) and
outputs; a handler returns the [(topic, record)] it publishes in answer. Records are those of
flap_control.records; the nodes and the stack convert them to and from messages at the edge
(flap_control.messages). One module per unit: filter, eso, reference, trajectory, attitude.

Data-driven ticks: a unit that computes once per control tick does so when the message that closes
the tick has arrived: the reference on the first sensor message (IMU or pose) stamped at or after
each period boundary (ReferenceUnit.tick, stamped with that time t); the trajectory unit once it
holds the tick's position setpoint AND odometry/disturbance at least as new as the pose the setpoint
names (data_ns, carried in the setpoint); the attitude unit once it holds the tick's attitude
setpoint AND rates stamped at or after t AND that pose. Mocap arrives late (latency), so the pose a
tick acts on is older than t; naming it makes the result independent of the order in which DDS
delivers the messages (lockstep, sim time and the robot alike). Commands are stamped t.

Guards: a NaN input is dropped (the last good value stays) and a tick whose inputs are older than
input_timeout_s (or missing) publishes safe outputs instead (trajectory: the last good attitude
setpoint and frequency, else upright at hover frequency; attitude: zero torque, neutral biases and
rudder). Every change of health is published once on /flap/control/status (and logged by the node).
Nothing here subscribes to a sim-only topic (contract.SIM_ONLY_TOPICS).
"""
from __future__ import annotations

from .attitude import AttitudeUnit, BuiltinLaw
from .base import ERROR, OK, WARN, Health, PeriodGate, TickUnit, Unit
from .eso import EsoUnit
from .filter import FilterUnit
from .reference import ReferenceTrigger, ReferenceUnit
from .trajectory import TrajectoryUnit

__all__ = ['AttitudeUnit', 'BuiltinLaw', 'ERROR', 'EsoUnit', 'FilterUnit', 'Health', 'OK', 'PeriodGate',
           'ReferenceTrigger', 'ReferenceUnit', 'TickUnit', 'TrajectoryUnit', 'Unit', 'WARN']
