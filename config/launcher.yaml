# `flap launch`: how a graph is stopped (see flap_msgs_py/launcher.py).
launcher:
  sigint_timeout_s: 8.0     # s, wait after SIGINT (ROS's clean shutdown) before SIGTERM
  sigterm_timeout_s: 3.0    # s, wait after SIGTERM before SIGKILL
  poll_period_s: 0.05       # s, how often node processes are checked
  output_dir: runs          # parent of the bag folder when --record is not given (runs/<graph>_<UTC time>)
