"""`flap calibrate CHANNEL`: fit a channel's us_per_unit and center (neutral_us) from measured steps.

    flap calibrate rudder --deg                      # step the servo, type the measured angles
    flap calibrate flap_frequency --motor            # step the motor, type the measured frequencies (Hz)
    flap calibrate 0 --measured rudder.txt --deg     # fit measured `pulse_us value` rows from a file
    ... [--config bridge.yaml] [--out bridge.calibrated.yaml | --write] [--port /dev/ttyUSB0]

CHANNEL is a joint name of channels.joints or its channel number. Without --measured, the command
opens the serial port itself (bridge_node must not be running: it owns the port) and sends frames
at serial.tx_rate_hz: every channel at its failsafe pulse (motor stop, servos neutral) except
CHANNEL, which goes through `calibrate.servo_steps_us` (or `motor_steps_us`); each step is held
`settle_s`, then the response is asked for on stdin (joint units: rad or Hz; --deg for degrees).
Failsafe frames go out after the last step, on Ctrl-C and on end of input.

Fit (least squares, the measured value being the noisy one): value = a us + b, so
us_per_unit = 1 / |a|, inverted = a < 0, neutral_us = -b / a (the pulse at value 0; for the motor
the 0 Hz intercept of the line, which check_safe requires at or past the failsafe pulse). The RMS
residual is printed in joint units and in us. Refused (one line, exit 2): fewer than
`min_points` distinct pulses, a non-finite value, values that do not change (a frozen reading), a
residual above `max_relative_residual` of the measured span, a slope outside
`servo_us_per_unit_range` / `motor_us_per_unit_range`, a servo angle beyond `servo_abs_max_rad` or
a negative frequency, and a result that the bridge's config check would refuse.

Safety: the motor channel (flap_frequency) runs only with --motor and never past
`calibrate.motor_limit_us` from its stop; nothing runs while a bridge is armed (its status seen
within `bridge_wait_s`), nor while a bridge holds the same port. The values go into a copy of the
config (--out, default bridge.calibrated.yaml), comments kept; the source only with --write.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from flap_msgs_py.config import ConfigError
from flap_msgs_py.errors import UserError

from .channel_map import ChannelMap, ChannelSpec


class CalibrationError(UserError, ValueError):
    """A measurement or a request that must not be used (message: one line, what and the fix)."""


@dataclass(frozen=True)
class Fit:
    us_per_unit: float
    neutral_us: float
    inverted: bool
    residual_rms: float        # joint units (rad or Hz)
    residual_rms_us: float
    points: int


def fit_channel(pulses_us: Sequence[float], values: Sequence[float], spec: ChannelSpec, cal: Mapping) -> Fit:
    """Least-squares line value = a us + b through the measured points, checked (CalibrationError)."""
    us, v = np.asarray(pulses_us, float), np.asarray(values, float)
    unit = 'Hz' if spec.motor else 'rad'
    if us.shape != v.shape or us.ndim != 1:
        raise CalibrationError(f'{len(us)} pulses but {len(v)} measured values. Fix: one value per pulse')
    if not (np.all(np.isfinite(us)) and np.all(np.isfinite(v))):
        raise CalibrationError('a measured value is not finite. Fix: measure that step again')
    if len(np.unique(us)) < cal['min_points']:
        raise CalibrationError(f'{len(np.unique(us))} distinct pulses, the fit needs {cal["min_points"]} '
                               '(calibrate.min_points). Fix: measure more steps')
    if spec.motor and np.any(v < 0.0):
        raise CalibrationError(f'negative flapping frequency {v.min():g} Hz measured. Fix: measure it again')
    if not spec.motor and np.any(np.abs(v) > cal['servo_abs_max_rad']):
        raise CalibrationError(f'servo angle {v[np.argmax(np.abs(v))]:g} rad beyond {cal["servo_abs_max_rad"]} rad '
                               '(calibrate.servo_abs_max_rad): degrees given as radians? Fix: --deg')
    span = float(np.ptp(v))
    if span == 0.0:
        raise CalibrationError(f'every measured value is {v[0]:g} {unit}: the response does not change with '
                               'the pulse (frozen reading, unpowered or unplugged actuator). Fix: check it, measure again')
    a, b = np.polyfit(us, v, 1)
    resid = v - (a * us + b)
    rms = float(np.sqrt(np.mean(resid ** 2)))
    if rms > cal['max_relative_residual'] * span:
        raise CalibrationError(f'the points do not lie on a line: RMS residual {rms:.3g} {unit} is '
                               f'{rms / span:.1%} of the measured span (limit {cal["max_relative_residual"]:.1%}, '
                               'calibrate.max_relative_residual). Fix: check the readings, measure again')
    k = 1.0 / abs(a)
    lo, hi = cal['motor_us_per_unit_range' if spec.motor else 'servo_us_per_unit_range']
    if not lo <= k <= hi:
        raise CalibrationError(f'fitted slope {k:.4g} us/{unit} outside the plausible [{lo:g}, {hi:g}] us/{unit} '
                               f'(calibrate.{"motor" if spec.motor else "servo"}_us_per_unit_range). '
                               'Fix: check the units (--deg) and the readings')
    return Fit(us_per_unit=k, neutral_us=float(-b / a), inverted=bool(a < 0), residual_rms=rms,
               residual_rms_us=rms * k, points=len(us))


# ---------------------------------------------------------------- the config copy
_KEY = re.compile(r'^(?P<ind>\s*)(?P<key>[A-Za-z_]\w*):(?P<sp>[ \t]*)(?P<val>[^#\n]*?)(?P<rest>[ \t]*(#.*)?)$')


def set_joint_values(text: str, joint: str, values: Mapping[str, str]) -> str:
    """bridge.yaml text with bridge.channels.joints.<joint>.<key> set to values (YAML scalars as
    text), every other line (comments included) unchanged; a key missing from the block is added."""
    path = ['bridge', 'channels', 'joints', joint]
    lines = text.splitlines(keepends=True)
    depth, parent, child, start, end = 0, -1, None, None, len(lines)
    for i, line in enumerate(lines):
        m = _KEY.match(line.rstrip('\n'))
        if m is None:
            continue
        ind = len(m['ind'])
        if ind <= parent:                        # left the block being searched or edited
            end = i
            break
        if child is None:
            child = ind
        if depth < len(path):
            if ind == child and m['key'] == path[depth]:
                depth, parent, child = depth + 1, ind, None
                start = i
            continue
        if ind == child and m['key'] in values:
            lines[i] = f'{m["ind"]}{m["key"]}:{m["sp"] or " "}{values[m["key"]]}{m["rest"]}\n'
    if depth < len(path):
        raise ConfigError(f'no bridge.channels.joints.{joint} block found. Fix: check the config file')
    block = ''.join(lines[start:end])
    pad = ' ' * (child if child is not None else parent + 2)
    extra = [f'{pad}{k}: {v}\n' for k, v in values.items() if not re.search(rf'^\s*{k}:', block, re.M)]
    last = max(j for j in range(start, end) if lines[j].strip()) + 1
    lines[last:last] = extra
    return ''.join(lines)


def write_config(source: Path, out: Path, joint: str, fit: Fit) -> None:
    """Write source with the fitted values for joint to out, after checking that the bridge would
    load it (ConfigError otherwise, nothing written)."""
    from .config import load_bridge_config
    text = set_joint_values(source.read_text(), joint, {
        'neutral_us': f'{fit.neutral_us:.1f}', 'us_per_unit': f'{fit.us_per_unit:.4f}',
        'inverted': 'true' if fit.inverted else 'false'})
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f'.{out.name}.tmp')
    tmp.write_text(text)
    try:
        ChannelMap.from_dict(load_bridge_config(tmp)['channels'])
    except ConfigError as exc:
        tmp.unlink()
        raise ConfigError(f'the fitted values would give a config the bridge refuses: {exc}') from None
    os.replace(tmp, out)


# ---------------------------------------------------------------- measuring
def read_measured(path: str, scale: float) -> tuple[list[float], list[float]]:
    """Rows `pulse_us value` (space or comma separated, # comments) of a file; value * scale."""
    pulses, values = [], []
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        line = line.split('#', 1)[0].replace(',', ' ').split()
        if not line:
            continue
        try:
            pulses.append(float(line[0]))
            values.append(float(line[1]) * scale)
        except (IndexError, ValueError):
            raise CalibrationError(f'{path}:{n}: expected `pulse_us value`, got {" ".join(line)!r}') from None
    return pulses, values


def bridge_status(timeout_s: float) -> dict[str, str] | None:
    """The next /flap/bridge/status within timeout_s; {'state': 'unknown'} when a node publishes
    that topic but sent nothing in time (a bridge still starting, or a slow discovery); None when
    no bridge is there."""
    from .operator_node import read_status
    status, publishers = read_status(timeout_s, node_name='flap_calibrate')
    if status is not None:
        return status
    return {'state': 'unknown'} if publishers else None


def bridge_problem(status: Mapping[str, str] | None, port: str) -> str | None:
    """Why a running bridge (its status; None: none seen) forbids calibrating on port."""
    if status is None:
        return None
    if status.get('state') == 'unknown':
        return ('a bridge publishes /flap/bridge/status but sent none in calibrate.bridge_wait_s: it may be '
                'armed. Fix: stop bridge_node before calibrating')
    if status.get('state') == 'armed':
        return 'the bridge is armed. Fix: flap disarm, and stop bridge_node before calibrating'
    if os.path.realpath(status.get('port', '')) == os.path.realpath(port):
        return f'bridge_node holds {port} (state {status.get("state")}). Fix: stop it, then calibrate'
    return None


def check_steps(spec: ChannelSpec, steps: Sequence[float], cal: Mapping) -> None:
    """Motor steps must stay between the stop side and calibrate.motor_limit_us; all within the limits."""
    for us in steps:
        if not spec.min_us <= us <= spec.max_us:
            raise CalibrationError(f'step {us} us outside {spec.joint} [min_us, max_us] = [{spec.min_us}, '
                                   f'{spec.max_us}]. Fix: calibrate.*_steps_us')
        if spec.motor and spec.sign * (us - cal['motor_limit_us']) > 0.0:
            raise CalibrationError(f'motor step {us} us is past calibrate.motor_limit_us {cal["motor_limit_us"]} us '
                                   '(more throttle). Fix: calibrate.motor_steps_us')


def step_channel(cfg: Mapping, spec: ChannelSpec, steps: Sequence[float], ask: Callable[[float], float | None],
                 port: str, log: Callable[[str], None]) -> tuple[list[float], list[float]]:
    """Send failsafe frames with spec's channel at each step in turn; ask(us) -> measured value
    (None: stop). Failsafe frames at the end, whatever happens."""
    from .core import protocol_from_config
    from .serial_tx import SerialTx
    s = cfg['serial']
    cmap = ChannelMap.from_dict(cfg['channels'])
    proto = protocol_from_config(s)
    pulses = list(cmap.failsafe_us())

    def frame(_now_s: float) -> bytes:
        return proto.encode_us(pulses)

    tx = SerialTx(port, proto, s['tx_rate_hz'], frame, s['reconnect_period_s'], s['max_gap_s'], log=log)
    got_us, got_v = [], []
    tx.start()
    try:
        for us in steps:
            pulses[spec.channel] = us
            time.sleep(cfg['calibrate']['settle_s'])
            value = ask(us)
            if value is None:
                break
            got_us.append(us)
            got_v.append(value)
    finally:
        pulses[:] = cmap.failsafe_us()
        time.sleep(3.0 / s['tx_rate_hz'])            # a few failsafe frames before closing
        tx.stop()
    return got_us, got_v


def _prompt(spec: ChannelSpec, scale: float, unit: str) -> Callable[[float], float | None]:
    def ask(us: float) -> float | None:
        while True:
            print(f'{spec.joint} (channel {spec.channel}) at {us:.0f} us: measured {unit}? ', end='', flush=True)
            line = sys.stdin.readline()
            if not line:
                return None
            try:
                return float(line) * scale
            except ValueError:
                print(f'not a number: {line.strip()!r}')
    return ask


def _joint_of(cmap: ChannelMap, channel: str) -> ChannelSpec:
    if channel in cmap.specs:
        return cmap.specs[channel]
    for s in cmap.specs.values():
        if channel.isdigit() and s.channel == int(channel):
            return s
    raise CalibrationError(f'unknown channel {channel!r}. Fix: one of {sorted(cmap.specs)} or their channel numbers')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='flap calibrate', description=__doc__.split('\n')[0])
    ap.add_argument('channel', help='joint name (rudder, flap_frequency, ...) or channel number')
    ap.add_argument('--config', default='bridge.yaml', help='bridge config to start from (default config/bridge.yaml)')
    ap.add_argument('--out', default='bridge.calibrated.yaml', help='where the calibrated copy goes')
    ap.add_argument('--write', action='store_true', help='write the values into --config itself')
    ap.add_argument('--measured', help='file of `pulse_us value` rows: fit these, send nothing')
    ap.add_argument('--deg', action='store_true', help='servo angles measured in degrees')
    ap.add_argument('--motor', action='store_true', help='allow the motor channel (props clear, robot held)')
    ap.add_argument('--port', default='', help="serial port (default: the config's serial.port)")
    try:
        a = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    from flap_msgs_py.config import config_path
    from flap_msgs_py.env import ensure_local_dds

    from .config import load_bridge_config
    try:
        source = config_path(a.config)
        cfg = load_bridge_config(source)
        cal = cfg['calibrate']
        spec = _joint_of(ChannelMap.from_dict(cfg['channels']), a.channel)
        out = source if a.write else Path(a.out)
        if not a.write and out.resolve() == source.resolve():
            raise CalibrationError(f'--out {out} is the source config. Fix: another --out, or --write')
        if spec.motor and not a.motor:
            raise CalibrationError(f'{spec.joint} is the motor: calibrated only with --motor (props clear, robot held)')
        if spec.motor and a.deg:
            raise CalibrationError('--deg is for servo angles; the motor is measured in Hz')
        scale = math.pi / 180.0 if a.deg else 1.0
        port = a.port or cfg['serial']['port']
        ensure_local_dds()
        problem = bridge_problem(bridge_status(cal['bridge_wait_s']), port)
        if problem:
            raise CalibrationError(problem)
        if a.measured:
            pulses, values = read_measured(a.measured, scale)
        else:
            steps = cal['motor_steps_us' if spec.motor else 'servo_steps_us']
            check_steps(spec, steps, cal)
            unit = 'Hz' if spec.motor else ('deg' if a.deg else 'rad')
            pulses, values = step_channel(cfg, spec, steps, _prompt(spec, scale, unit), port,
                                          lambda msg: print(msg, file=sys.stderr))
        fit = fit_channel(pulses, values, spec, cal)
        write_config(source, out, spec.joint, fit)
    except (CalibrationError, ConfigError, OSError) as exc:
        print(f'flap calibrate: {exc}', file=sys.stderr)
        return 2
    unit = 'Hz' if spec.motor else 'rad'
    print(f'{spec.joint}: us_per_unit {fit.us_per_unit:.4f} us/{unit}, neutral_us {fit.neutral_us:.1f} us, '
          f'inverted {str(fit.inverted).lower()}; RMS residual {fit.residual_rms:.3g} {unit} '
          f'({fit.residual_rms_us:.1f} us) over {fit.points} points -> {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
