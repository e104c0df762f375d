"""`flap identify attitude` (flap_tools.identify.attitude): a short free flight with the multisine
injection gives, per actuator channel, a finite crossover and phase margin, CSV and a Bode plot.
Real parts: the simulator (MuJoCo + blade elements), the embedded control stack, the CLI process."""
from __future__ import annotations

import csv
import math
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow


def test_identify_attitude_short_flight_gives_finite_margins_per_axis(tmp_path):
    out = tmp_path / 'id'
    proc = subprocess.run([sys.executable, '-m', 'flap_tools', 'identify', 'attitude', '--duration', '12', '--f-min', '0.1',
                           '--out', str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = list(csv.DictReader((out / 'attitude_margins.csv').open()))
    assert [r['channel'] for r in rows] == ['pitch', 'diff', 'rudder']
    for r in rows:
        fc, pm = float(r['crossover_hz']), float(r['phase_margin_deg'])
        assert math.isfinite(fc) and 0.1 < fc < 20.0, r
        assert math.isfinite(pm) and -180.0 < pm <= 180.0, r
        assert float(r['plant_low_f_gain_rad_s_per_rad']) > 0.0, r
    assert (out / 'attitude_bode.png').stat().st_size > 1000
    assert 'phase margin' in proc.stdout


def test_identify_rejects_a_flight_shorter_than_its_settling(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'flap_tools', 'identify', 'attitude', '--duration', '1.5',
                           '--out', str(tmp_path / 'x')], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert 'Traceback' not in proc.stderr and '--duration' in proc.stderr
