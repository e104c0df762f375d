"""Sim-to-real: prediction of logged real flights by the simulator (`flap predict`) and identification
of the robot's parameters from them (`flap identify flight`). ROS-free (docs/sim_to_real.md).
And the frequency response of the attitude loop in the simulator (`flap identify attitude`, attitude.py; docs/control_tuning.md)."""
