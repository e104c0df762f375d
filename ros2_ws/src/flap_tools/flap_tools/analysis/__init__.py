"""Analysis of MCAP logs: metrics (numpy only), plots, reports, replay through the controllers.

`metrics` imports neither matplotlib nor rclpy at module level, so sweeps and studies can reuse
`upsilon` and `analyze_bag` cheaply. Plots and reports import matplotlib only when they run.
"""
