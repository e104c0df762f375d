"""MuJoCo flapping-wing robot with quasi-steady blade-element aerodynamics, sensors, sim_node and aerodynamic studies."""
