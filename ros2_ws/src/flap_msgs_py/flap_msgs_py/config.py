"""Config files: finding them and checking them against declared fields (type, unit, range).

A schema is a dict mapping keys to `Field`s or nested schemas. Each Field states its type, its SI
unit (as docs/model.md names it), an optional range and choices. A YAML value may be a plain number (in the
declared unit) or a string "<number> <unit>" in a compatible unit ("15 deg", "90 mm"), which is
converted to the declared unit. Anything else fails with a `ConfigError` naming the file, the key,
what was expected and how to fix it.

    ROBOT = {'mass_kg': Field(float, unit='kg', range=(0, 10)), 'wing': {'span': Field(float, unit='m')}}
    cfg = load_config('config/robot.yaml', ROBOT, section='robot')

Config files live in the repository's `config/` folder (or $FLAP_CONFIG_DIR, or share/<pkg>/config of
an installed package); `config_path('robot.yaml')` finds one (or says where it looked),
`config_path('hover', 'scenarios')` a named one in a subfolder.
"""
from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import yaml

from .errors import UserError, did_you_mean

CONFIG_DIR_VAR = 'FLAP_CONFIG_DIR'
_MISSING = object()

# unit -> (dimension, factor to the dimension's SI unit)
UNITS: dict[str, tuple[str, float]] = {
    'm': ('length', 1.0), 'mm': ('length', 1e-3), 'cm': ('length', 1e-2),
    'rad': ('angle', 1.0), 'deg': ('angle', math.pi / 180.0),
    'kg': ('mass', 1.0), 'g': ('mass', 1e-3),
    's': ('time', 1.0), 'ms': ('time', 1e-3), 'us': ('time', 1e-6),
    'Hz': ('frequency', 1.0), 'kHz': ('frequency', 1e3),
    'rad/s': ('angular_rate', 1.0), 'deg/s': ('angular_rate', math.pi / 180.0),
    'm/s': ('speed', 1.0), 'm/s^2': ('acceleration', 1.0),
    'N': ('force', 1.0), 'N m': ('torque', 1.0), 'N m/rad': ('stiffness', 1.0),
    'kg m^2': ('inertia', 1.0), 'kg/m^3': ('density', 1.0), 'm^2': ('area', 1.0),
    '1': ('dimensionless', 1.0),
}


class ConfigError(UserError, ValueError):
    """A config value is missing, of the wrong type or unit, or out of range."""


@dataclass(frozen=True)
class Field:
    """One declared config key.

    type: float, int, bool, str, list or dict (float accepts ints). unit: SI unit the code uses
    (see UNITS); None for unitless. range: (low, high) inclusive, either may be None. choices: allowed
    values. length: required list length (None = any). item: a Field or schema for list items.
    default: used when the key is missing (then it is optional).
    """

    type: Any = float
    unit: str | None = None
    range: tuple | None = None
    choices: tuple | None = None
    length: int | None = None
    item: Any = None
    default: Any = _MISSING
    doc: str = ''

    @property
    def required(self) -> bool:
        return self.default is _MISSING


def _fail(source: str, key: str, message: str, fix: str) -> ConfigError:
    return ConfigError(f'{source}: key {key!r}: {message}. Fix: {fix}')


def _convert_unit(value: str, field: Field, source: str, key: str) -> float:
    parts = value.strip().split(None, 1)
    try:
        number = float(parts[0])
    except (ValueError, IndexError):
        raise _fail(source, key, f'expected a number in {field.unit or "no unit"}, got {value!r}',
                    f'write a plain number (in {field.unit}) or "<number> <unit>"') from None
    unit = parts[1].strip() if len(parts) > 1 else (field.unit or '1')
    if field.unit is None:
        raise _fail(source, key, f'expected a plain number without unit, got {value!r}', 'drop the unit')
    if unit not in UNITS:
        raise _fail(source, key, f'unknown unit {unit!r} in {value!r}',
                    f'use {field.unit} or one of {sorted(u for u, d in UNITS.items() if d[0] == UNITS[field.unit][0])}')
    dim, factor = UNITS[unit]
    want_dim, want_factor = UNITS[field.unit]
    if dim != want_dim:
        raise _fail(source, key, f'wrong unit {unit!r} ({dim}); expected {field.unit} ({want_dim})',
                    f'give the value in {field.unit}')
    return number * factor / want_factor


def _check_field(value: Any, field: Field, source: str, key: str) -> Any:
    t = field.type
    unit_txt = f' in {field.unit}' if field.unit else ''
    if t in (float, int) and isinstance(value, str):
        value = _convert_unit(value, field, source, key)
        if t is int:
            if not float(value).is_integer():
                raise _fail(source, key, f'expected an integer{unit_txt}, got {value!r}', 'give a whole number')
            value = int(value)
    if t is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _fail(source, key, f'expected a number{unit_txt}, got {type(value).__name__} {value!r}',
                        f'write a number{unit_txt}')
        value = float(value)
        if not math.isfinite(value):
            raise _fail(source, key, f'expected a finite number{unit_txt}, got {value!r}', 'write a finite number')
    elif t is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(source, key, f'expected an integer{unit_txt}, got {type(value).__name__} {value!r}',
                        'write a whole number')
    elif t is bool:
        if not isinstance(value, bool):
            raise _fail(source, key, f'expected true or false, got {value!r}', 'write true or false')
    elif t is str:
        if not isinstance(value, str):
            raise _fail(source, key, f'expected a string, got {type(value).__name__} {value!r}', 'quote the value')
    elif t is list:
        if not isinstance(value, list):
            raise _fail(source, key, f'expected a list, got {type(value).__name__} {value!r}', 'write a YAML list')
        if field.length is not None and len(value) != field.length:
            raise _fail(source, key, f'expected a list of {field.length} items, got {len(value)}',
                        f'give exactly {field.length} values')
        if field.item is not None:
            value = [_check_any(v, field.item, source, f'{key}[{i}]') for i, v in enumerate(value)]
    elif t is dict:
        if not isinstance(value, dict):
            raise _fail(source, key, f'expected a mapping, got {type(value).__name__}', 'write a YAML mapping')
        if field.item is not None:
            value = {k: _check_any(v, field.item, source, f'{key}.{k}') for k, v in value.items()}
    if field.choices is not None and value not in field.choices:
        raise _fail(source, key, f'expected one of {list(field.choices)}, got {value!r}'
                    f'{did_you_mean(value, field.choices)}', f'use one of {list(field.choices)}')
    if field.range is not None and t in (float, int):
        lo, hi = field.range
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise _fail(source, key, f'value {value!r}{unit_txt} is out of range [{lo}, {hi}]',
                        f'give a value between {lo} and {hi}{unit_txt}')
    return value


def _check_any(value: Any, spec: Any, source: str, key: str) -> Any:
    if isinstance(spec, Field):
        return _check_field(value, spec, source, key)
    if isinstance(spec, Mapping):
        return validate(value, spec, source, key)
    raise TypeError(f'bad schema entry at {key!r}: {spec!r}')


def validate(data: Any, schema: Mapping[str, Any], source: str = '<config>', prefix: str = '',
             allow_extra: bool = False) -> dict:
    """Check a mapping against a schema; returns a new dict with converted values and defaults.

    A schema key '*' matches any key not named otherwise (maps of named items). Unknown keys fail
    unless allow_extra (a typo is a silent bug otherwise).
    """
    where = prefix or '<top level>'
    if not isinstance(data, Mapping):
        raise _fail(source, where, f'expected a mapping, got {type(data).__name__}', 'write a YAML mapping')
    out: dict = {}
    wildcard = schema.get('*')
    for key, spec in schema.items():
        if key == '*':
            continue
        full = f'{prefix}.{key}' if prefix else key
        if key not in data:
            if isinstance(spec, Field):
                if spec.required:
                    typo = _misspelt(key, data, schema)
                    raise _fail(source, full, f'missing required key ({_describe(spec)}){typo}',
                                f'add {key}: <{_describe(spec)}>' + (' (or correct the misspelt key)' if typo else ''))
                out[key] = spec.default
                continue
            typo = _misspelt(key, data, schema)
            raise _fail(source, full, f'missing required section{typo}',
                        f'add a {key}: mapping' + (' (or correct the misspelt key)' if typo else ''))
        out[key] = _check_any(data[key], spec, source, full)
    for key, value in data.items():
        if key in out:
            continue
        full = f'{prefix}.{key}' if prefix else str(key)
        if wildcard is not None:
            out[key] = _check_any(value, wildcard, source, full)
        elif allow_extra:
            out[key] = value
        else:
            known = sorted(k for k in schema if k != '*')
            raise _fail(source, full, f'unknown key{did_you_mean(key, known)} (known: {known})',
                        'remove it or correct its spelling')
    return out


def _misspelt(key: str, data: Mapping, schema: Mapping) -> str:
    """'; found unknown key 'x' instead' when data holds a key the schema lacks that is close to key."""
    if '*' in schema:
        return ''
    unknown = [str(k) for k in data if k not in schema]
    close = difflib.get_close_matches(key, unknown, n=1, cutoff=0.6)
    return f'; found the unknown key {close[0]!r} (did you mean {key!r}?)' if close else ''


def _describe(field: Field) -> str:
    name = getattr(field.type, '__name__', str(field.type))
    bits = [name]
    if field.unit:
        bits.append(field.unit)
    if field.range:
        bits.append(f'in [{field.range[0]}, {field.range[1]}]')
    if field.choices:
        bits.append(f'one of {list(field.choices)}')
    return ' '.join(bits)


def read_yaml(path: str | os.PathLike) -> Any:
    """Parse a YAML file; a syntax error or missing file is a ConfigError naming the file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f'{p}: config file not found. Fix: check the path (config files live in {config_dir()})')
    try:
        with p.open() as fh:
            return yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        raise ConfigError(f'{p}: not valid YAML: {exc}. Fix: correct the syntax') from None


def load_config(path: str | os.PathLike, schema: Mapping[str, Any], section: str | None = None,
                allow_extra: bool = False) -> dict:
    """Read a YAML file and validate it (or its top-level `section`) against schema."""
    data = read_yaml(path)
    source = str(path)
    if section is not None:
        if not isinstance(data, Mapping) or section not in data:
            raise _fail(source, section, 'missing required section', f'add a top-level {section}: mapping')
        data = data[section]
        return validate(data, schema, source, section, allow_extra=allow_extra)
    return validate(data if data is not None else {}, schema, source, allow_extra=allow_extra)


def ros_parameters(path: str | os.PathLike, node_name: str) -> dict:
    """The `node_name: {ros__parameters: {...}}` block of a parameter file (unvalidated)."""
    data = read_yaml(path) or {}
    block = data.get(node_name) or data.get('/**') or {}
    params = block.get('ros__parameters')
    if params is None:
        raise ConfigError(f'{path}: key {node_name + ".ros__parameters"!r}: missing. '
                          f'Fix: write {node_name}: {{ros__parameters: {{...}}}}')
    return params


def repo_root() -> Path | None:
    """The source checkout this package runs from, if any (folder holding config/ and ros2_ws/)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / 'config').is_dir() and (parent / 'ros2_ws').is_dir():
            return parent
    return None


def config_dir() -> Path:
    """Where config files are: $FLAP_CONFIG_DIR, the checkout's config/, or an installed share/ folder."""
    env = os.environ.get(CONFIG_DIR_VAR)
    if env:
        return Path(env)
    root = repo_root()
    if root is not None:
        return root / 'config'
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('flap_msgs_py')) / 'config'
    except Exception:  # noqa: BLE001 - no ament index: fall back to the prefix layout
        import sys
        return Path(sys.prefix) / 'share' / 'flap_msgs_py' / 'config'


YAML_SUFFIXES = ('.yaml', '.yml')


def config_path(name: str | os.PathLike, folder: str | None = None) -> Path:
    """The config file `name`, which must exist: the project's one config-file lookup.

    An absolute path is taken as it is. A relative one is looked for as given (relative to the working
    folder), then under config_dir(); with `folder` (a subfolder of config/: 'scenarios', 'graphs', ...)
    also there, and a bare name without .yaml/.yml stands for config/<folder>/<name>.yaml alone.
    Raises ConfigError naming every place looked at (and the names `folder` holds) and the fix.
    """
    p = Path(name)
    base = config_dir()
    if p.is_absolute():
        tried = [p]
    elif folder is not None and p.suffix not in YAML_SUFFIXES:
        tried = [base / folder / f'{p}.yaml']
    else:
        tried = [p, base / p] + ([base / folder / p] if folder is not None else [])
    for cand in tried:
        if cand.exists():
            return cand
    known, hint = '', ''
    if folder is not None and (base / folder).is_dir():
        names = sorted(f.stem for f in (base / folder).glob('*.yaml'))
        known = f' or one of {names}'
        hint = did_you_mean(p.stem, names)
    raise ConfigError(f'{name}: config file not found{hint} (looked at {", ".join(str(c) for c in tried)}). '
                      f'Fix: give an existing path, a path relative to {base}{known}')


def robot_file(name_or_path: str | os.PathLike | None = None) -> Path:
    """A robot file: None/''/'default' -> config/robot.yaml; a .yaml path (config_path); else
    config/robots/<name>.yaml, or config/robot.yaml when its robot.name equals name."""
    if name_or_path is None or str(name_or_path) in ('', 'default'):
        return config_path('robot.yaml')
    p = Path(str(name_or_path))
    if p.suffix in YAML_SUFFIXES:
        return config_path(p)
    named = config_dir() / 'robots' / f'{name_or_path}.yaml'
    if named.is_file():
        return named
    default = config_dir() / 'robot.yaml'
    default_name = None
    if default.is_file():
        data = read_yaml(default)
        default_name = (data.get('robot') or {}).get('name') if isinstance(data, dict) else None
        if default_name == str(name_or_path):
            return default
    robots = config_dir() / 'robots'
    known = sorted(f.stem for f in robots.glob('*.yaml')) if robots.is_dir() else []
    hint = did_you_mean(name_or_path, known + ([str(default_name)] if default_name else []))
    raise ConfigError(f'robot {name_or_path!r}: no such robot{hint}. Fix: give a YAML path, the default robot\'s '
                      f'name ({default_name!r}), or one of config/robots/: {known}')


def check_flight_block(source, f_hover_hz: float, band_hz) -> None:
    """ConfigError (file, key, value, fix) unless a robot file's flight block makes sense: the
    frequency_band [low, high] is not inverted and f_hover lies inside it."""
    lo, hi = (float(x) for x in band_hz)
    if lo > hi:
        raise ConfigError(f"{source}: key 'robot.flight.frequency_band': [{lo:g}, {hi:g}] Hz is inverted (low > high). "
                          f"Fix: write [low, high], e.g. [{hi:g}, {lo:g}]")
    if not lo <= f_hover_hz <= hi:
        raise ConfigError(f"{source}: key 'robot.flight.f_hover': {f_hover_hz:g} Hz is outside frequency_band "
                          f"[{lo:g}, {hi:g}] Hz. Fix: give an f_hover inside the band (rerun `flap study trim`) "
                          f"or widen the band")
