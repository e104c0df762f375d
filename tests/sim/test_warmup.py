"""`flap warmup` (run by make when it sets up .venv) leaves the numba cache the first flight loads."""
from __future__ import annotations

import subprocess
import sys


def test_warmup_compiles_and_caches_the_kernels(repo_root):
    proc = subprocess.run([sys.executable, '-m', 'flap_tools', 'warmup', '--duration', '0.01'],
                          cwd=repo_root, capture_output=True, text=True, timeout=280)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert 'compiling the numba kernels' in proc.stdout and 'ready' in proc.stdout
    src = repo_root / 'ros2_ws' / 'src'
    for module in ('flap_sim/flap_sim/__pycache__/kinematics.', 'flap_sim/flap_sim/aero/__pycache__/kernel.'):
        folder, prefix = (src / module).parent, (src / module).name
        assert any(p.name.startswith(prefix) and p.suffix == '.nbi' for p in folder.iterdir()), \
            f'no numba cache index for {module} after flap warmup'
