"""`flap study trim` writes the robot config only when told to (--write-config); the real command, on
a copy of config/ ($FLAP_CONFIG_DIR) with a short study (three frequencies around f_hover)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import yaml

from flap_msgs_py.config import config_dir


def _trim(cfg, out, *flags):
    env = dict(os.environ, FLAP_CONFIG_DIR=str(cfg))
    return subprocess.run([sys.executable, '-m', 'flap_tools', 'study', 'trim', '--config', str(cfg / 'studies.yaml'),
                           '--out', str(out), '--no-bag', '--quiet', '--jobs', '2', *flags],
                          capture_output=True, text=True, timeout=280, env=env)


def test_trim_leaves_the_robot_config_alone_without_write_config(tmp_path):
    cfg = tmp_path / 'config'
    shutil.copytree(config_dir(), cfg)
    studies = yaml.safe_load((cfg / 'studies.yaml').read_text())
    f_hover = float(str(yaml.safe_load((cfg / 'robot.yaml').read_text())['robot']['flight']['f_hover']).split()[0])
    s = studies['studies']
    s.update(settle_cycles=4, settle_min_s=0.3, average_cycles=4, record_cycles=0)
    s['trim'].update(freq_min_hz=float(round(f_hover)) - 1.0, freq_max_hz=float(round(f_hover)) + 1.0, freq_step_hz=1.0)
    (cfg / 'studies.yaml').write_text(yaml.safe_dump(studies, sort_keys=False))
    before = (cfg / 'robot.yaml').read_bytes()

    r = _trim(cfg, tmp_path / 'plain')
    assert r.returncode == 0, r.stderr
    assert (tmp_path / 'plain' / 'trim.yaml').is_file()
    assert (cfg / 'robot.yaml').read_bytes() == before
    r = _trim(cfg, tmp_path / 'alias', '--no-write-config')      # the old spelling: accepted, the same
    assert r.returncode == 0, r.stderr
    assert (cfg / 'robot.yaml').read_bytes() == before

    r = _trim(cfg, tmp_path / 'written', '--write-config')
    assert r.returncode == 0, r.stderr
    after = (cfg / 'robot.yaml').read_bytes()
    assert after != before
    snippet = yaml.safe_load((tmp_path / 'written' / 'trim.yaml').read_text())['trim']
    written = str(yaml.safe_load(after)['robot']['flight']['f_hover']).split()[0]
    assert float(written) == float(str(snippet['f_hover']).split()[0])
