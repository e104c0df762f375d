"""Dotted paths into a nested scenario ('wind.constant[0]') and the safe arithmetic of `derived:`
expressions, for sweep specs (flap_tools.sweep.spec) and robot-model changes."""
from __future__ import annotations

import ast
import copy
import math
import re
from typing import Any, Mapping

from flap_msgs_py.config import ConfigError


def split_path(path: str, source: str = '<spec>', where: str = 'sweep.parameters') -> list:
    """'a.b[2].c' -> ['a', 'b', 2, 'c'] (mapping keys as str, list positions as int)."""
    out: list = []
    for part in path.split('.'):
        m = re.fullmatch(r'([^\[\]]*)((?:\[\d+\])*)', part)
        if not m or (not m.group(1) and not m.group(2)):
            raise ConfigError(f'{source}: key {where + "." + path!r}: bad dotted path. Fix: write it as '
                              f'section.key, with [i] for list items (e.g. wind.constant[0])')
        if m.group(1):
            out.append(m.group(1))
        out += [int(i) for i in re.findall(r'\[(\d+)\]', m.group(2))]
    return out


def set_path(tree: dict, path: str, value: Any, source: str = '<spec>', where: str = 'sweep.parameters') -> None:
    """Set tree[a][b][c] = value for path 'a.b.c' (in place); 'a.b[1]' sets item 1 of list a.b.

    Intermediate mappings are created when missing (a scenario may leave a section to its defaults);
    walking into a value that is not a mapping (or, for [i], not a list long enough) is an error
    naming the path.
    """
    keys = split_path(path, source, where)
    node: Any = tree
    for depth, k in enumerate(keys):
        last = depth == len(keys) - 1
        done = path if last else _render(keys[:depth + 1])
        if isinstance(k, int):
            if not isinstance(node, list) or k >= len(node):
                raise ConfigError(f'{source}: key {where + "." + path!r}: {_render(keys[:depth])!r} is '
                                  f'{"a list of " + str(len(node)) if isinstance(node, list) else "not a list"} '
                                  f'in the scenario, so [{k}] does not exist. Fix: give the whole list, '
                                  f'or an index that exists')
        elif not isinstance(node, dict):
            raise ConfigError(f'{source}: key {where + "." + path!r}: {_render(keys[:depth])!r} is a '
                              f'{type(node).__name__} ({node!r}) in the scenario, not a section. Fix: address '
                              f'a key inside a mapping, or vary {_render(keys[:depth])!r} itself')
        if last:
            node[k] = copy.deepcopy(value)
            return
        nxt = node[k] if isinstance(k, int) else node.get(k)
        if nxt is None:
            nxt = node[k] = {}
        node = nxt
        del done


def _render(keys: list) -> str:
    out = ''
    for k in keys:
        out += f'[{k}]' if isinstance(k, int) else (('.' if out else '') + k)
    return out


# Safe arithmetic for `derived:` expressions: numbers, parameter names, + - * / ** %, unary -,
# lists and the functions below. Nothing else (no attributes, no imports, no subscripts).
_FUNCS = {'sin': math.sin, 'cos': math.cos, 'tan': math.tan, 'sqrt': math.sqrt, 'exp': math.exp,
          'log': math.log, 'abs': abs, 'min': min, 'max': max, 'radians': math.radians,
          'degrees': math.degrees, 'atan2': math.atan2}
_CONSTS = {'pi': math.pi}
_BINOPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
           ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a ** b, ast.Mod: lambda a, b: a % b}
# Bounds of that arithmetic, so a spec cannot make the loader compute without end (`9 ** 9 ** 9`)
# or fill memory (`[0.0] * 10 ** 8`): every exponent, every intermediate number and every list.
MAX_EXPONENT = 64            # |b| of a ** b
MAX_MAGNITUDE = 1e300        # |value| of any number computed
MAX_ITEMS = 10_000           # items of any list computed


def eval_expression(expr: str, names: Mapping[str, Any], source: str = '<spec>', where: str = '') -> Any:
    """Value of a derived expression, e.g. '[s * cos(d), s * sin(d), 0.0]' with names {'s':.., 'd':..}."""
    def fail(msg, fix):
        return ConfigError(f'{source}: key {where!r}: {msg} in {expr!r}. Fix: {fix}')

    def bounded(v):
        if isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) > MAX_MAGNITUDE:
            raise fail(f'a number beyond {MAX_MAGNITUDE:g} in magnitude', 'keep the arithmetic within that')
        if isinstance(v, list) and len(v) > MAX_ITEMS:
            raise fail(f'a list of {len(v)} items is beyond the limit of {MAX_ITEMS}', 'build a shorter list')
        return v

    try:
        tree = ast.parse(expr, mode='eval')
    except (SyntaxError, RecursionError, MemoryError):
        raise fail('not a valid expression', 'write arithmetic such as "[s * cos(d), s * sin(d), 0.0]"') from None

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return node.value
        if isinstance(node, ast.Name):
            if node.id in names:
                return names[node.id]
            if node.id in _CONSTS:
                return _CONSTS[node.id]
            raise fail(f'unknown name {node.id!r}', f'use a parameter name ({sorted(names)}) or pi')
        if isinstance(node, (ast.List, ast.Tuple)):
            return [ev(e) for e in node.elts]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else +v
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            a, b = ev(node.left), ev(node.right)
            if isinstance(node.op, ast.Pow) and isinstance(b, (int, float)) and abs(b) > MAX_EXPONENT:
                raise fail(f'exponent {b:g} is beyond the limit of {MAX_EXPONENT}', 'use a smaller exponent')
            if isinstance(node.op, ast.Mult) and (isinstance(a, list) or isinstance(b, list)):
                n = len(a) * b if isinstance(a, list) else len(b) * a
                if not isinstance(n, int):
                    raise fail('a list times a number that is not a whole number', 'repeat a list a whole number of times')
                if n > MAX_ITEMS:
                    raise fail(f'a list of {n:g} items is beyond the limit of {MAX_ITEMS}', 'build a shorter list')
            return bounded(_BINOPS[type(node.op)](a, b))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS \
                and not node.keywords:
            return bounded(_FUNCS[node.func.id](*[ev(a) for a in node.args]))
        raise fail(f'{type(node).__name__} is not allowed',
                   f'use numbers, parameter names, + - * / ** %, lists and {sorted(_FUNCS)}')

    try:
        out = ev(tree)
        return [float(v) for v in out] if isinstance(out, list) else float(out)
    except ConfigError:
        raise
    except (ArithmeticError, ValueError, TypeError, RecursionError) as exc:
        raise fail(f'cannot evaluate ({type(exc).__name__}: {exc})', 'check the expression and the parameter ranges') from None


def get_path(tree: Mapping, path: str, default: Any = None) -> Any:
    """tree[a][b][c] for 'a.b.c' ('a[1]' for list items), or default when a step is missing."""
    node: Any = tree
    for k in split_path(path):
        if isinstance(k, int):
            if not isinstance(node, list) or k >= len(node):
                return default
        elif not isinstance(node, Mapping) or k not in node:
            return default
        node = node[k]
    return node


def apply_overrides(scenario: Mapping, overrides: Mapping | None, source: str, where: str) -> dict:
    """A deep copy of scenario with each dotted path of overrides set."""
    out = copy.deepcopy(dict(scenario))
    for path, value in (overrides or {}).items():
        set_path(out, str(path), value, source, where)
    return out
