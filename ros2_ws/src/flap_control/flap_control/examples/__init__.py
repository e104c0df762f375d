"""Example user controllers for the plug-in point flap_control.plugin (docs/plugin_controllers.md)."""
