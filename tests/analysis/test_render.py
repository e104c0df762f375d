"""`flap render`: MuJoCo offscreen (OSMesa) frames of a logged flight are not blank; force arrows drawn."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image


def render(bag, out, *extra):
    env = dict(os.environ, MUJOCO_GL=os.environ.get('MUJOCO_GL', 'osmesa'))
    return subprocess.run([sys.executable, '-m', 'flap_tools', 'render', str(bag), '--out', str(out), *extra],
                          capture_output=True, text=True, timeout=240, env=env)


@pytest.mark.slow
def test_render_of_a_real_flight_gives_non_blank_frames(imported_tau3, tmp_path):
    r = render(imported_tau3, tmp_path / 'r', '--start', '8', '--duration', '0.4', '--fps', '5')
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / 'r' / 'render.json').read_text())
    assert res['frames'] == 3 and len(res['snapshots']) == 3
    img = np.asarray(Image.open(res['snapshots'][0]).convert('RGB')).astype(float)
    assert img.shape == (360, 480, 3)
    assert img.std() > 10.0                            # not a flat image
    h, w = img.shape[:2]
    centre = img[h // 4: 3 * h // 4, w // 3: 2 * w // 3]
    # the robot (light grey wings) is in the middle: brighter pixels there than anywhere in the top band (sky)
    assert centre.max() > img[: h // 8].max() + 40
    gif = Image.open(res['gif'])
    assert gif.n_frames == 3


def test_render_draws_force_arrows_from_the_elements(synthetic_bag, tmp_path):
    r = render(synthetic_bag, tmp_path / 'f', '--forces', '--start', '4.05', '--duration', '0.1', '--fps', '10')
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / 'f' / 'render.json').read_text())
    assert res['frames'] == 2
    assert res['force_arrows'] > 0
