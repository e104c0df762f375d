"""Aerodynamic studies: `flap study NAME [--out DIR] [--strip-velocity ...] [--jobs N]`.

Embedded (no DDS), cases in parallel over the cores, a tqdm progress bar. Each study writes
DIR/NAME.csv (header row, SI units in the column names), DIR/NAME.png and DIR/NAME/NAME.mcap (ros2
bag layout). Studies: passive_rotation, wing_forces, induced_delay, averaged_wrench, rudder_wrench, free_flow,
trim. Parameters: config/studies.yaml (schema in flap_sim.studies.params).
"""
from __future__ import annotations

from .cli import STUDIES, main, run_study

__all__ = ['STUDIES', 'main', 'run_study']
