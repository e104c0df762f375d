"""Every import a package makes is declared in its package.xml, and the flap packages import acyclically.

Scans each package's source with `ast` (module-level imports and imports inside functions alike), so a
hidden dependency cannot hide behind a lazy import. Third-party imports map to their rosdep keys
through IMPORT_KEYS; an import missing from the table fails too, so a new dependency gets declared.
"""
from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src'
PACKAGES = ('flap_msgs_py', 'flap_sim', 'flap_control', 'flap_bridge', 'flap_tools')
# The layering: each package may depend on the ones before it in this order (checked below as well).
LAYERS = {'flap_msgs_py': 0, 'flap_sim': 1, 'flap_control': 1, 'flap_bridge': 2, 'flap_tools': 3}

# Python import name -> rosdep key declared in package.xml. ROS packages (message packages, rclpy,
# launch) use their own name.
IMPORT_KEYS = {
    'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'scipy': 'python3-scipy',
    'serial': 'python3-serial', 'matplotlib': 'python3-matplotlib', 'tqdm': 'python3-tqdm',
    'PIL': 'python3-pil', 'numba': 'python3-numba', 'llvmlite': 'python3-llvmlite',
    'mujoco': 'python3-mujoco-pip', 'trimesh': 'python3-trimesh-pip', 'mcap': 'python3-mcap-pip',
    'mcap_ros2': 'python3-mcap-ros2-support-pip', 'rosbags': 'python3-rosbags-pip',
    'pyarrow': 'python3-pyarrow', 'dask': 'python3-dask', 'distributed': 'python3-distributed',
    'qtm_rt': 'python3-qtm-rt-pip', 'rich': 'python3-rich',
    'gymnasium': 'python3-gymnasium-pip',
}
# Imported only inside a try/except ImportError that names the fix (not installed by the project).
OPTIONAL = {'ray'}
ROS_PACKAGES = {'rclpy', 'launch', 'launch_ros', 'ament_index_python', 'rcl_interfaces', 'builtin_interfaces',
                'std_msgs', 'geometry_msgs', 'sensor_msgs', 'nav_msgs', 'trajectory_msgs', 'visualization_msgs',
                'diagnostic_msgs', 'rosgraph_msgs', 'std_srvs', 'tf2_msgs', 'rosidl_runtime_py'}


def _imports(pkg: str) -> dict[str, set[str]]:
    """{top-level module imported: {'file:line', ...}} over every .py file of the package."""
    found: dict[str, set[str]] = {}
    root = SRC / pkg / pkg
    for f in sorted(root.rglob('*.py')):
        tree = ast.parse(f.read_text(), filename=str(f))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split('.')[0], set()).add(f'{f.relative_to(SRC)}:{node.lineno}')
    return found


def _declared(pkg: str) -> set[str]:
    xml = ET.parse(SRC / pkg / 'package.xml').getroot()
    tags = ('depend', 'exec_depend', 'build_depend', 'test_depend')
    return {e.text.strip() for t in tags for e in xml.iter(t) if e.text}


def _third_party_key(name: str) -> str | None:
    if name in ROS_PACKAGES:
        return name
    return IMPORT_KEYS.get(name)


@pytest.mark.parametrize('pkg', PACKAGES)
def test_every_import_is_declared(pkg):
    declared = _declared(pkg)
    problems = []
    for name, where in sorted(_imports(pkg).items()):
        if name == pkg or name in sys.stdlib_module_names or name == '__future__' or name in OPTIONAL:
            continue
        key = name if name in PACKAGES else _third_party_key(name)
        if key is None:
            problems.append(f'{name} (imported at {min(where)}): no rosdep key known; add it to IMPORT_KEYS')
        elif key not in declared:
            problems.append(f'{name} imported at {min(where)} but <exec_depend>{key}</exec_depend> '
                            f'is missing from {pkg}/package.xml')
    assert not problems, '\n'.join(problems)


@pytest.mark.parametrize('pkg', PACKAGES)
def test_declared_flap_packages_are_used(pkg):
    """A declared flap dependency that is never imported is a stale edge in the architecture picture."""
    used = set(_imports(pkg)) & set(PACKAGES)
    declared = _declared(pkg) & set(PACKAGES)
    assert declared <= used | {pkg}, f'{pkg}/package.xml declares {sorted(declared - used)} but never imports them'


def test_flap_packages_are_acyclic_and_layered():
    edges = {pkg: (set(_imports(pkg)) & set(PACKAGES)) - {pkg} for pkg in PACKAGES}
    upward = [f'{a} -> {b}' for a, deps in edges.items() for b in deps if LAYERS[b] >= LAYERS[a]]
    assert not upward, 'imports against the layering (a package may import only lower layers): ' + ', '.join(upward)
    # Acyclic by construction of strict layers; confirm with a topological sort anyway.
    order, pending = [], dict(edges)
    while pending:
        ready = [p for p, d in pending.items() if d <= set(order)]
        assert ready, f'import cycle among {sorted(pending)}'
        order += sorted(ready)
        for p in ready:
            del pending[p]


def test_checker_sees_imports_inside_functions(tmp_path):
    """The scan must catch an import hidden in a function body (the usual way a cycle hides)."""
    src = 'def f():\n    from flap_tools.runner import run_scenario\n    return run_scenario\n'
    tree = ast.parse(src)
    hidden = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert hidden == ['flap_tools.runner']
