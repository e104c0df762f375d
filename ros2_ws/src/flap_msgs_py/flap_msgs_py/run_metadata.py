"""Run metadata: what flew, written into every bag the project makes and read back by `flap analyze`.

A run's metadata is a mapping with these keys (any may be missing; the writers fill what they know):

    runner        who made the bag: 'flap run' (embedded), 'flap launch' (ROS graph), 'flap study', 'flap import'
    source        'simulation', 'flight log' or a study's (only a 'simulation' is held to the simulator's rates)
    scenario      the scenario mapping as flown (flap_sim.scenario schema), or its name
    robot, task, attitude_controller, trajectory_controller, pacing, seed
    gain_sets     {control node: gain set name}; parameter_overrides {node: {param: value}}
    graph, graph_args   the ROS graph and its arguments (flap launch)
    study, cases  a study's name and case labels (flap study); flight_log, controller (flap import)
    versions      {distribution: version} of the flap packages and the libraries a run depends on
    git_commit    commit of the source checkout ('<sha>' or '<sha>-dirty'), '' outside a checkout
    created_utc   when the bag was started (ISO 8601)

In the bag it is one MCAP metadata record named RECORD_NAME ('flap_run') and the same keys in
metadata.yaml's custom_data (rosbag2's string map): `encode` turns every value into a string (text
as is, numbers with str(), mappings and lists as YAML), `decode` reverses it. ROS-free.
"""
from __future__ import annotations

import subprocess
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping

import yaml

RECORD_NAME = 'flap_run'
# Keys whose values are mappings or lists (YAML text in the bag).
STRUCTURED_KEYS = ('scenario', 'gain_sets', 'parameter_overrides', 'graph_args', 'versions', 'cases')
PACKAGES = ('flap_msgs_py', 'flap_sim', 'flap_control', 'flap_bridge', 'flap_tools', 'mcap', 'mujoco', 'numpy')
# Order in which `summary_rows` lists the keys a person reads first.
SUMMARY_KEYS = ('runner', 'source', 'scenario_name', 'description', 'robot', 'task', 'attitude_controller',
                'trajectory_controller', 'gain_sets', 'parameter_overrides', 'seed', 'pacing', 'duration_s',
                'graph', 'study', 'flight_log', 'controller', 'git_commit', 'created_utc')
SUMMARY_VALUE_CHARS = 40     # a longer parameter value is cut in the summary (the bag keeps it whole)


def encode(meta: Mapping[str, Any]) -> dict[str, str]:
    """{key: string} of a run metadata mapping (None values are left out)."""
    out = {}
    for k, v in meta.items():
        if v is None:
            continue
        if isinstance(v, (dict, list, tuple)):
            out[str(k)] = yaml.safe_dump(_plain(v), sort_keys=False, default_flow_style=False).rstrip('\n')
        else:
            out[str(k)] = str(v)
    return out


def decode(data: Mapping[str, str]) -> dict[str, Any]:
    """The mapping `encode` wrote: STRUCTURED_KEYS (and a 'scenario' given as YAML) parsed back."""
    out: dict[str, Any] = {}
    for k, v in data.items():
        if k in STRUCTURED_KEYS:
            try:
                out[k] = yaml.safe_load(v)
            except yaml.YAMLError:
                out[k] = v
        else:
            out[k] = v
    return out


def _plain(v):
    """YAML-safe copy: tuples -> lists, numpy scalars -> Python numbers, paths -> strings."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, (str, int, float, bool)) or v is None:
        return v
    if hasattr(v, 'item'):
        return v.item()
    return str(v)


def package_versions(names=PACKAGES) -> dict[str, str]:
    """{distribution: installed version} of the names that are installed."""
    from importlib.metadata import PackageNotFoundError, version
    out = {}
    for n in names:
        try:
            out[n] = version(n)
        except PackageNotFoundError:
            continue
    return out


def git_commit(path: str | Path | None = None) -> str:
    """HEAD commit of the checkout holding `path` (default: this file), '-dirty' appended when tracked
    files are modified; '' when it is not in a git checkout or git is not installed."""
    where = Path(path or __file__).resolve()
    where = where if where.is_dir() else where.parent
    try:
        sha = subprocess.run(['git', 'rev-parse', 'HEAD'], cwd=where, capture_output=True, text=True,
                             timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=no'], cwd=where,
                               capture_output=True, text=True, timeout=5, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ''
    return f'{sha}-dirty' if dirty else sha


def run_metadata(runner: str, **fields: Any) -> dict[str, Any]:
    """A run metadata mapping: runner, the given fields, versions, git commit and creation time.
    A 'scenario' mapping also fills scenario_name, description, robot, task, controllers, seed,
    pacing and duration_s where the fields do not give them."""
    meta: dict[str, Any] = {'runner': runner}
    sc = fields.get('scenario')
    if isinstance(sc, Mapping):
        meta['scenario_name'] = sc.get('name')
        meta['description'] = sc.get('description') or None
        for key in ('robot', 'task', 'attitude_controller', 'trajectory_controller', 'seed', 'pacing'):
            if sc.get(key) not in (None, ''):
                meta[key] = sc[key]
        if sc.get('duration') is not None:
            meta['duration_s'] = sc['duration']
    meta.update({k: v for k, v in fields.items() if v is not None})
    meta.setdefault('source', 'simulation')
    meta['versions'] = package_versions()
    meta['git_commit'] = git_commit()
    meta['created_utc'] = datetime.now(timezone.utc).isoformat(timespec='seconds')
    return meta


def summary_rows(meta: Mapping[str, Any]) -> list[tuple[str, str]]:
    """(key, text) rows of a decoded run metadata mapping for a report: SUMMARY_KEYS first, then
    the versions; the scenario mapping itself is left to `scenario_text`."""
    rows = []
    for k in SUMMARY_KEYS:
        v = meta.get(k)
        if v in (None, '', {}, []):
            continue
        if isinstance(v, Mapping):
            v = '; '.join(f'{a}: ' + (', '.join(f'{x}={_short(y)}' for x, y in b.items()) if isinstance(b, Mapping)
                                      else str(b)) for a, b in v.items())
        rows.append((k, str(v)))
    vers = meta.get('versions')
    if isinstance(vers, Mapping) and vers:
        rows.append(('versions', ', '.join(f'{a} {b}' for a, b in vers.items())))
    return rows


def _short(v, width: int = SUMMARY_VALUE_CHARS) -> str:
    text = str(v)
    return text if len(text) <= width else text[:width - 3] + '...'


def scenario_text(meta: Mapping[str, Any]) -> str:
    """The scenario as flown, as YAML text ('' when the metadata has none)."""
    sc = meta.get('scenario')
    if sc in (None, ''):
        return ''
    if isinstance(sc, (dict, list)):
        return yaml.safe_dump({'scenario': sc}, sort_keys=False, default_flow_style=None).rstrip('\n')
    return str(sc)
