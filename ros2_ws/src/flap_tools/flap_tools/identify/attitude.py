"""`flap identify attitude`: the free-flight frequency response of the attitude loop, from the simulator.

    flap identify attitude [--robot R] [--out DIR] [--duration S] [--f-min HZ] [--f-max HZ] [--gain-set NAME]
                           [--controller tau3]

The robot hovers (task 'hover', the configured attitude and trajectory controllers holding it; embedded
runner, no ROS). After settle_s a sum of sines is added to each actuator channel AFTER the allocation
(the loop broken at the plant input):

    pitch channel:  both wing biases + d_p(t)                (common bias, answers body Y)
    diff channel:   left - d_d(t), right + d_d(t)            (half-differential bias)
    rudder channel: rudder + d_r(t)

each scored on the body axis the robot's allocation has that actuator answer (channel_axes).

With u = u_c + d (u_c the controller's command in the channel's coordinate: (L + R)/2, (R - L)/2,
rudder) the DFT at each injected frequency gives, per channel,

    loop gain        L(jw) = -U_c / U          (controller x plant, every loop of the stack included)
    plant            P(jw) = W_axis / U        (rad/s of the true body rate per rad of command)
    sensitivity      S(jw) = U / D

Crossover: the lowest frequency where |L| falls through 1 (log-log interpolation between the measured
frequencies); phase margin: 180 deg + arg L there (phase unwrapped from the lowest frequency). The
frequencies are dealt round-robin to the three channels and lie on the DFT grid of the measured span
(a Hann window against the flapping lines), so one flight measures all three channels. Numbers with
units: config/identify.yaml (identify.attitude; schema in identify/settings.py).
"""
from __future__ import annotations

import argparse
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flap_msgs_py import contract as C

CHANNELS = ('pitch', 'diff', 'rudder')
AXIS_NAMES = ('x', 'y', 'z')


@dataclass
class IdentifySettings:
    """config/identify.yaml identify.attitude (units and meaning there); from_config reads them."""
    duration_s: float
    settle_s: float
    f_min_hz: float
    f_max_hz: float
    n_frequencies: int
    amplitude_rad: float
    seed: int

    @classmethod
    def from_config(cls, path=None, **overrides) -> 'IdentifySettings':
        from .settings import identify_config
        data = dict(identify_config(path)['attitude'])
        data.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**data)


def injection_plan(s: IdentifySettings, control_period_s: float) -> dict:
    """{channel: (freqs_hz, phases_rad)}: a log grid rounded to the DFT grid of the measured span
    (df = 1 / span), below the Nyquist frequency of the control tick, dealt round-robin to the channels,
    Schroeder phases per channel (low crest factor)."""
    span = s.duration_s - s.settle_s
    if span <= 0.0:
        raise ValueError(f'identify: duration_s {s.duration_s} must exceed settle_s {s.settle_s}')
    df = 1.0 / span
    f_top = min(s.f_max_hz, 0.45 / control_period_s)
    grid = np.geomspace(max(s.f_min_hz, df), f_top, s.n_frequencies)
    bins = np.unique(np.maximum(1, np.round(grid / df).astype(int)))
    plan = {}
    for j, ch in enumerate(CHANNELS):
        b = bins[j::len(CHANNELS)]
        n = len(b)
        k = np.arange(1, n + 1)
        plan[ch] = (b * df, -math.pi * k * (k - 1) / max(n, 1))
    return plan


class Injector:
    """Wraps a ControlStack for the runner: adds the channel signals to every actuator command after
    the allocation and records, per command, t, the controller's channel commands u_c, the injected d
    and the simulator's true body rates."""

    def __init__(self, stack, sim, plan: dict, amplitude_rad: float, start_s: float):
        self.stack, self.sim, self.plan = stack, sim, plan
        self.amp, self.start_s = float(amplitude_rad), float(start_s)
        self.rows: list = []

    def describe(self):
        return self.stack.describe()

    def signal(self, t_s: float) -> np.ndarray:
        if t_s < self.start_s:
            return np.zeros(3)
        tau = t_s - self.start_s
        return np.array([self.amp * float(np.sum(np.sin(2.0 * math.pi * f * tau + ph)))
                         for f, ph in (self.plan[ch] for ch in CHANNELS)])

    def on_imu(self, t_ns, msg):
        return self._inject(self.stack.on_imu(t_ns, msg))

    def on_pose(self, t_ns, msg):
        return self._inject(self.stack.on_pose(t_ns, msg))

    def on_tick(self, t_ns):
        return self._inject(self.stack.on_tick(t_ns))

    def _inject(self, out):
        for topic, msg in out:
            if topic != C.ACTUATOR_COMMAND.name:
                continue
            names = list(msg.name)
            if C.JOINT_WING_BIAS_LEFT not in names:
                continue        # the trajectory node's frequency command
            pos = dict(zip(names, msg.position))
            left, right = pos[C.JOINT_WING_BIAS_LEFT], pos[C.JOINT_WING_BIAS_RIGHT]
            rud = pos.get(C.JOINT_RUDDER, 0.0)
            t_s = self.sim.time_s
            d = self.signal(t_s)
            pos[C.JOINT_WING_BIAS_LEFT] = left + d[0] - d[1]
            pos[C.JOINT_WING_BIAS_RIGHT] = right + d[0] + d[1]
            if C.JOINT_RUDDER in pos:
                pos[C.JOINT_RUDDER] = rud + d[2]
            msg.position = [float(pos[n]) for n in names]
            w = self.sim.true_state().omega_body_rad_s
            self.rows.append((t_s, 0.5 * (left + right), 0.5 * (right - left), rud, *d, *w))
        return out


@dataclass
class ChannelResult:
    channel: str
    axis: int                       # body axis the channel answers (0 X, 1 Y, 2 Z)
    f_hz: np.ndarray
    L: np.ndarray                   # loop gain -U_c/U (complex)
    P: np.ndarray                   # plant W_axis/U (rad/s per rad, complex)
    S: np.ndarray                   # sensitivity U/D (complex)
    crossover_hz: float = math.nan
    phase_margin_deg: float = math.nan
    plant_dc_rad_s_per_rad: float = math.nan    # |P| at the lowest frequency
    plant_tau_s: float = math.nan               # first-order fit P = K / (tau s + 1) (rad/s per rad)


@dataclass
class AttitudeIdentification:
    channels: list
    settings: IdentifySettings
    controller: str
    trajectory_controller: str
    end_reason: str
    finished: bool
    rows: np.ndarray = field(repr=False, default=None)


def channel_axes(alloc) -> dict:
    """{injection channel: body axis it answers} from the robot's allocation (flap_control.allocation):
    the channel feeding both wing biases with one sign (pitch), with opposite signs (diff), the rudder
    (rudder). A channel the allocation does not feed keeps the X-wing's axis (Y, Z, X)."""
    axes = {'pitch': 1, 'diff': 2, 'rudder': 0}
    weights = {}
    for o in alloc.outputs:
        for i, w in o.mix:
            weights.setdefault(i, {})[o.name] = w
    for i, ws in weights.items():
        left, right = ws.get(C.JOINT_WING_BIAS_LEFT, 0.0), ws.get(C.JOINT_WING_BIAS_RIGHT, 0.0)
        if left and right:
            axes['pitch' if left * right > 0.0 else 'diff'] = alloc.channels[i].axis
        elif ws.get(C.JOINT_RUDDER, 0.0):
            axes['rudder'] = alloc.channels[i].axis
    return axes


def _dft(x: np.ndarray, t: np.ndarray, f_hz: np.ndarray, w: np.ndarray) -> np.ndarray:
    return np.array([np.sum(w * x * np.exp(-2j * math.pi * f * t)) for f in f_hz])


def crossover(f_hz: np.ndarray, L: np.ndarray) -> tuple[float, float]:
    """(crossover Hz, phase margin deg): the first fall of |L| through 1, log-log interpolated; the phase
    (unwrapped from the lowest frequency) interpolated at the same point. (nan, nan) without one."""
    mag = np.log(np.abs(L))
    ph = np.unwrap(np.angle(L))
    for i in range(len(f_hz) - 1):
        if mag[i] >= 0.0 > mag[i + 1]:
            a = mag[i] / (mag[i] - mag[i + 1])
            lf = math.log(f_hz[i]) + a * (math.log(f_hz[i + 1]) - math.log(f_hz[i]))
            phase = ph[i] + a * (ph[i + 1] - ph[i])
            pm = math.degrees(phase) % 360.0 - 180.0      # 180 + arg L, wrapped to (-180, 180]
            return math.exp(lf), (pm + 180.0) % 360.0 - 180.0
    return math.nan, math.nan


def _first_order(f_hz: np.ndarray, P: np.ndarray) -> tuple[float, float]:
    """(K, tau) of K / (tau s + 1) fitted to P over the frequencies below 5 Hz (least squares on 1/P)."""
    keep = f_hz <= max(5.0, f_hz[min(2, len(f_hz) - 1)])
    s = 2j * math.pi * f_hz[keep]
    inv = 1.0 / P[keep]                 # = (tau s + 1) / K = a s + b
    A = np.column_stack([s, np.ones_like(s)])
    (a, b), *_ = np.linalg.lstsq(A, inv, rcond=None)
    b = b.real
    return (1.0 / b if b != 0 else math.nan), (float(a.real / b) if b != 0 else math.nan)


def identify_attitude(settings: IdentifySettings | None = None, robot: str = 'default',
                      attitude_controller: str | None = None, trajectory_controller: str | None = None,
                      overrides: dict | None = None) -> AttitudeIdentification:
    """Fly the hover with the injection and return the per-channel frequency responses."""
    from flap_control.stack import ControlStack
    from flap_sim.simulator import Simulator

    from flap_tools.bench.control import QUIET_PUBLISH
    from flap_tools.runner import run_scenario
    s = settings or IdentifySettings.from_config()
    sc = {'name': 'identify_attitude', 'description': 'flap identify attitude', 'robot': robot,
          'duration': s.duration_s, 'seed': s.seed, 'pacing': 'free',
          'ground': {'enabled': False}, 'sensor_noise': True,
          'start': {'position': [0.0, 0.0, 1.5], 'rpy': [0.0, 0.0, 0.0]}, 'task': 'hover',
          'attitude_controller': attitude_controller or 'tau3', 'trajectory_controller': trajectory_controller or 'u_t1',
          'publish': dict(QUIET_PUBLISH)}
    sim = Simulator(scenario=sc)
    stack = ControlStack.from_config(task='hover', attitude_controller=attitude_controller,
                                     trajectory_controller=trajectory_controller, robot=sim.robot.source,
                                     overrides=overrides)
    period = stack.attitude.period_ns * 1e-9
    plan = injection_plan(s, period)
    inj = Injector(stack, sim, plan, s.amplitude_rad, s.settle_s)
    res = run_scenario(sim.scenario, simulator=sim, controller=inj, out_dir=None, log=lambda m: None)
    rows = np.array(inj.rows, dtype=float)
    axes = channel_axes(stack.attitude.allocation)
    t = rows[:, 0]
    inside = t >= s.settle_s
    tt = t[inside] - s.settle_s
    win = np.hanning(len(tt))
    out = []
    for j, ch in enumerate(CHANNELS):
        f, _ = plan[ch]
        uc, d = rows[inside, 1 + j], rows[inside, 4 + j]
        w = rows[inside, 7 + axes[ch]]
        Uc, D = _dft(uc, tt, f, win), _dft(d, tt, f, win)
        U = Uc + D
        W = _dft(w, tt, f, win)
        L, P, S = -Uc / U, W / U, U / D
        fc, pm = crossover(f, L)
        _, tau = _first_order(f, P)
        out.append(ChannelResult(ch, axes[ch], f, L, P, S, fc, pm, float(abs(P[0])), tau))
    ctl = stack.params['attitude_node']['controller']
    trj = stack.params['trajectory_node']['controller']
    return AttitudeIdentification(out, s, ctl, trj, str(res.end_reason), bool(res.success), rows)


def write_outputs(ident: AttitudeIdentification, out_dir: Path, plot: bool = True) -> list:
    """DIR/attitude_response.csv (channel, axis, f_hz, |L|, arg L deg, |P|, arg P deg, |S|),
    DIR/attitude_margins.csv and DIR/attitude_bode.png. Returns the written paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / 'attitude_response.csv', out_dir / 'attitude_margins.csv']
    with paths[0].open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['channel', 'axis', 'f_hz', 'L_mag', 'L_phase_deg', 'P_mag_rad_s_per_rad', 'P_phase_deg', 'S_mag'])
        for c in ident.channels:
            for i, f in enumerate(c.f_hz):
                w.writerow([c.channel, AXIS_NAMES[c.axis], f'{f:.6g}', f'{abs(c.L[i]):.6g}',
                            f'{math.degrees(np.angle(c.L[i])):.6g}', f'{abs(c.P[i]):.6g}',
                            f'{math.degrees(np.angle(c.P[i])):.6g}', f'{abs(c.S[i]):.6g}'])
    with paths[1].open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['channel', 'axis', 'crossover_hz', 'phase_margin_deg', 'plant_low_f_gain_rad_s_per_rad',
                    'plant_tau_s'])
        for c in ident.channels:
            w.writerow([c.channel, AXIS_NAMES[c.axis], f'{c.crossover_hz:.6g}', f'{c.phase_margin_deg:.6g}',
                        f'{c.plant_dc_rad_s_per_rad:.6g}', f'{c.plant_tau_s:.6g}'])
    if plot:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for k, c in enumerate(ident.channels):
            col = f'C{k}'
            ax[0].loglog(c.f_hz, np.abs(c.L), col + 'o-', label=f'{c.channel} L')
            ph = np.degrees(np.unwrap(np.angle(c.L)))
            ax[1].semilogx(c.f_hz, ph - 360.0 * math.ceil(ph[0] / 360.0), col + 'o-')   # first point in (-360, 0]
            ax[2].loglog(c.f_hz, np.abs(c.P), col + 's--', label=f'{c.channel} -> w{AXIS_NAMES[c.axis]}')
            if math.isfinite(c.crossover_hz):
                ax[0].axvline(c.crossover_hz, color=col, lw=0.6)
        ax[0].axhline(1.0, color='k', lw=0.6)
        ax[1].axhline(-180.0, color='k', lw=0.6)
        ax[0].set_ylabel('|L| (loop gain)')
        ax[1].set_ylabel('arg L (deg)')
        ax[2].set_ylabel('|P| (rad/s per rad)')
        ax[2].set_xlabel('f (Hz)')
        ax[0].legend(fontsize=8)
        ax[2].legend(fontsize=8)
        fig.suptitle(f'attitude loop, {ident.controller} + {ident.trajectory_controller} hover, broken at the actuators')
        fig.tight_layout()
        paths.append(out_dir / 'attitude_bode.png')
        fig.savefig(paths[-1], dpi=80)
        plt.close(fig)
    return paths


def summary_lines(ident: AttitudeIdentification) -> list:
    lines = [f'attitude loop ({ident.controller} + {ident.trajectory_controller}, hover; flight '
             f'{"finished" if ident.finished else "LOST: " + ident.end_reason})']
    lines.append(f'{"channel":<8}{"axis":<6}{"crossover (Hz)":>15}{"phase margin (deg)":>20}'
                 f'{"plant gain (rad/s/rad)":>24}{"plant tau (s)":>15}')
    for c in ident.channels:
        fc = f'{c.crossover_hz:.3g}'
        if not math.isfinite(c.crossover_hz):       # |L| never falls through 1 in the measured band
            fc = f'< {c.f_hz[0]:.3g}' if np.all(np.abs(c.L) < 1.0) else f'> {c.f_hz[-1]:.3g}'
        lines.append(f'{c.channel:<8}{AXIS_NAMES[c.axis]:<6}{fc:>15}{c.phase_margin_deg:>20.3g}'
                     f'{c.plant_dc_rad_s_per_rad:>24.3g}{c.plant_tau_s:>15.3g}')
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap identify attitude', description=__doc__.split('\n\n')[0])
    ap.add_argument('--robot', default='default', help='robot name or config path')
    ap.add_argument('--out', default='runs/identify_attitude', help='output folder (CSV + Bode PNG)')
    ap.add_argument('--duration', type=float, default=None, help='flight duration (s; config/identify.yaml)')
    ap.add_argument('--amplitude', type=float, default=None, help='each sine amplitude (rad)')
    ap.add_argument('--seed', type=int, default=None)
    ap.add_argument('--f-min', type=float, default=None, help='lowest injected frequency (Hz)')
    ap.add_argument('--f-max', type=float, default=None, help='highest injected frequency (Hz)')
    ap.add_argument('--controller', default=None, help='attitude law (tau1|tau2|tau3; default control.yaml)')
    ap.add_argument('--trajectory-controller', default=None, help='u_t1|u_t2|u_t3 (default control.yaml)')
    ap.add_argument('--gain-set', default=None, help='gain set of config/control.yaml (default its gain_set)')
    ap.add_argument('--no-plot', action='store_true')
    args = ap.parse_args(argv)
    s = IdentifySettings.from_config(duration_s=args.duration, amplitude_rad=args.amplitude, seed=args.seed,
                                     f_min_hz=args.f_min, f_max_hz=args.f_max)
    if not 0.0 < s.f_min_hz < s.f_max_hz:
        from flap_msgs_py.errors import UserError
        raise UserError(f'flap identify attitude: frequencies f_min {s.f_min_hz} Hz, f_max {s.f_max_hz} Hz: need '
                        f'0 < f_min < f_max. Fix: --f-min/--f-max (or config/identify.yaml identify.attitude)')
    if not s.duration_s > s.settle_s + 1.0:
        from flap_msgs_py.errors import UserError
        raise UserError(f'flap identify attitude: --duration {s.duration_s} s leaves no measured span after the '
                        f'{s.settle_s} s settling (config/identify.yaml identify.attitude.settle_s). Fix: give '
                        f'--duration above {s.settle_s + 1.0} s')
    overrides = None
    if args.gain_set:
        from flap_control.params import gain_set_overrides
        overrides = gain_set_overrides(args.gain_set)
    ident = identify_attitude(s, args.robot, args.controller, args.trajectory_controller, overrides)
    paths = write_outputs(ident, Path(args.out), plot=not args.no_plot)
    print('\n'.join(summary_lines(ident)))
    print(f'wrote {", ".join(str(p) for p in paths)}')
    return 0 if ident.finished else 1
