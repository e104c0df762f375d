"""Sim-to-real: prediction of logged real flights by the simulator (`flap predict`) and identification
of the robot's parameters from them (`flap identify flight`). ROS-free (docs/sim_to_real.md)."""
