"""Real-robot bridge (mocap in, RC/PWM serial out, failsafes) and the MCAP recorder node."""
