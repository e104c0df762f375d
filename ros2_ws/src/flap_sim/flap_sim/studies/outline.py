"""Parametric wing outline -> strip table (CSV `x_m,chord_m`, the format `flap geometry` writes and
flap_sim.aero.load_strip_table reads), for robots designed without a mesh (the hummingbird robot).

Outline (surface frame: leading edge straight along +x from the hinge, chord towards -y):
    chord(x) = chord_max * (1 - (x / length)^tip_exponent)^(1/2),  0 <= x <= length
a flat-fronted wing whose chord stays near chord_max over most of the span and rounds off at the
tip (tip_exponent 4: mean chord ~0.87 chord_max). Strip i of N sits at the centre of the i-th of N
equal span intervals (docs/model.md section 2: strips tile the span exactly).

    python -m flap_sim.studies.outline config/robots/hummingbird/wing_outline.yaml config/robots/hummingbird/wing.csv
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from flap_msgs_py.config import Field, config_path, load_config

OUTLINE_SCHEMA = {
    'length': Field(float, unit='m', range=(1e-3, 1.0), doc='wing length along the leading edge'),
    'chord_max': Field(float, unit='m', range=(1e-4, 1.0), doc='largest chord'),
    'tip_exponent': Field(float, unit='1', range=(1.0, 20.0), doc='how square the tip is'),
    'strips': Field(int, unit='1', range=(2, 400), doc='number of strips'),
}


def outline_chords(length_m: float, chord_max_m: float, tip_exponent: float, strips: int):
    """(x_m, chord_m) at the N strip centres, metres."""
    w = length_m / strips
    x = (np.arange(strips) + 0.5) * w
    c = chord_max_m * np.sqrt(np.clip(1.0 - (x / length_m) ** tip_exponent, 0.0, None))
    return x, c


def load_outline(path) -> dict:
    return load_config(config_path(str(path)), OUTLINE_SCHEMA, section='outline')


def write_table(outline: dict, out_path) -> Path:
    x, c = outline_chords(outline['length'], outline['chord_max'], outline['tip_exponent'], outline['strips'])
    out = Path(out_path)
    np.savetxt(out, np.column_stack([x, c]), delimiter=',', header='x_m,chord_m', comments='', fmt='%.9g')
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print('usage: python -m flap_sim.studies.outline OUTLINE.yaml TABLE.csv', file=sys.stderr)
        return 2
    out = write_table(load_outline(argv[0]), argv[1])
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
