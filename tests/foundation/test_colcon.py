"""`colcon build` of ros2_ws (colcon from PyPI) puts everything where `ros2 run` / `ros2 launch` look."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from flap_msgs_py.launcher import find_executable

from .test_launcher import PACKAGES, SRC, console_scripts

pytestmark = pytest.mark.slow


@pytest.fixture(scope='module')
def install(tmp_path_factory):
    base = tmp_path_factory.mktemp('colcon')
    colcon = Path(sys.prefix) / 'bin' / 'colcon'
    if not colcon.is_file():
        pytest.skip(f'colcon not installed at {colcon}: run make venv (colcon-common-extensions is pinned)')
    result = subprocess.run(
        [str(colcon), '--log-base', str(base / 'log'), 'build', '--base-paths', str(SRC),
         '--build-base', str(base / 'build'), '--install-base', str(base / 'install')],
        cwd=base, capture_output=True, text=True, timeout=280)
    assert result.returncode == 0, result.stdout + result.stderr
    assert f'Summary: {len(PACKAGES)} packages finished' in result.stdout, result.stdout
    return base / 'install'


def test_every_console_script_is_where_ros2_run_looks(install):
    for pkg in PACKAGES:
        exes = console_scripts(pkg)
        assert exes, f'{pkg} declares no console_scripts'
        for exe in exes:
            path = install / pkg / 'lib' / pkg / exe
            assert path.is_file() and os.access(path, os.X_OK), f'{path} missing'


def test_launch_config_and_markers_installed_under_share(install):
    for pkg in PACKAGES:
        share = install / pkg / 'share' / pkg
        assert (share / 'package.xml').is_file()
        assert (install / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg).is_file()
        src_launch = sorted(p.name for p in (SRC / pkg / 'launch').glob('*.launch.py'))
        assert sorted(p.name for p in (share / 'launch').glob('*.launch.py')) == src_launch
        src_cfg = sorted(p.name for p in (SRC / pkg / 'config').glob('*.yaml'))
        assert src_cfg and sorted(p.name for p in (share / 'config').glob('*.yaml')) == src_cfg
        assert (share / 'config' / 'graphs' / 'record_test.yaml').is_file()
    assert (install / 'flap_msgs_py' / 'share' / 'flap_msgs_py' / 'launch' / 'record_test.launch.py').is_file()


def test_installed_talker_runs_from_the_install_prefix(install, monkeypatch):
    """The ROS-install path: executables resolve through AMENT_PREFIX_PATH and run from install/."""
    prefixes = [str(install / p) for p in PACKAGES]
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join(prefixes))
    exe = find_executable('flap_msgs_py', 'talker')
    assert exe == install / 'flap_msgs_py' / 'lib' / 'flap_msgs_py' / 'talker'
    site = [str(p) for p in install.glob('*/lib/python3*/site-packages')]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(site), AMENT_PREFIX_PATH=os.pathsep.join(prefixes))
    probe = subprocess.run([sys.executable, '-c', 'import flap_msgs_py.talker_node as t; print(t.__file__)'],
                           env=env, capture_output=True, text=True, timeout=60)
    assert probe.returncode == 0 and probe.stdout.startswith(str(install)), probe.stdout + probe.stderr
    result = subprocess.run([str(exe), '--ros-args', '-p', 'count:=3', '-p', 'rate_hz:=100.0'],
                            env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'published 3 messages on /chatter' in result.stderr + result.stdout
