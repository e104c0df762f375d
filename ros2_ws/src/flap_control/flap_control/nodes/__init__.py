"""Thin rclpy wrappers: each node wraps one flap_control.units object (see _base.run_unit_node)."""
