"""`flap predict ROBOT FLIGHT`: the simulator, open loop from logged states with the logged commands,
against what the real robot did, beside two baselines computed the same way.

Windows: from every logged state window_spacing apart (config/identify.yaml predict) inside the
airborne segments (flightdata.load_flight), as long as the longest horizon fits in the segment.
Each window restores one snapshot of the simulator taken after `warmup` of flapping at the robot's
f_hover (so the wings are on their periodic orbit; the phase is the snapshot's: the logs carry no
stroke phase), sets the crank frequency and servo outputs to the window's first commands, and moves
the root to the logged pose, velocity and body rate (Simulator.set_root_state) plus the body's
rocking at the snapshot's phase (its rate and body-frame velocity over the last warm-up wingbeat
minus their mean): the logged state is a wingbeat mean, the simulator's a point on the orbit. Commands: the PWM
rows in force (each delayed by its channel's delay) through the channel map's inverse
(flap_bridge ChannelMap.from_us of the bridge config).

Predictions at each horizon h, against the logged state at t0 + h:
- model: the simulator with the logged commands;
- constant rate: omega(t0 + h) = omega(t0), R = R(t0) exp(h omega(t0)), p = p(t0) + h v(t0);
- zero command effect: the simulator with the commands frozen at the window's start.
The simulated body rate is averaged over the whole number of wingbeats (at the window's commanded
frequency) closest to the span the mocap rates were smoothed over (data.rate_smoothing_samples
distinct samples), so the wingbeat's rocking, which 50 Hz mocap cannot resolve, is left out of both.
Errors: rate |omega_pred - omega| (rad/s), attitude angle of R_pred^T R (rad), position |p_pred - p| (m);
each RMS over windows.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from .flightdata import FlightData, issues_line, load_flight

METHODS = ('model', 'constant', 'zero_command')


class WindowSimulator:
    """A Simulator of `robot` that starts each window from one periodic flapping snapshot, taken after
    warmup_s of flapping at warmup_hz (default the robot's f_hover) with zero servo commands."""

    def __init__(self, robot, strip_velocity: str = '', warmup_s: float = 0.5, aero_params=None,
                 warmup_hz: float | None = None):
        from flap_sim.robot import RobotDescription, load_robot
        from flap_sim.simulator import Simulator
        rd = robot if isinstance(robot, RobotDescription) else load_robot(robot)
        f_w = rd.f_hover_hz if warmup_hz is None else float(warmup_hz)
        sc = {'name': 'predict', 'robot': str(rd.source), 'duration': 1.0e5, 'ground': {'enabled': False},
              'sensor_noise': False, 'strip_velocity': strip_velocity,
              'commands': {c.command: f_w for c in rd.cranks}}
        self.sim = sim = Simulator(robot=rd, scenario=sc, aero_params=aero_params)
        cycle = int(round(1.0 / (f_w * sim.dt_s))) if f_w > 0 else 1
        sim.run(max(int(round(warmup_s / sim.dt_s)) - cycle, 0))
        w, v = [], []
        for _ in range(cycle):          # the last wingbeat: the body's rocking about its cycle mean
            sim.step()
            ts = sim.true_state()
            w.append(ts.omega_body_rad_s)
            v.append(ts.R.T @ ts.velocity_m_s)
        if sim.done:
            raise RuntimeError(f'robot {rd.name}: the warm-up hover ended: {sim.end_detail}')
        self.snap = sim.snapshot()
        # the rocking at the snapshot's phase (body rate, body-frame velocity) minus the wingbeat's mean:
        # added to a logged (cycle-mean) state so the body starts on its periodic orbit too
        self.omega_osc = w[-1] - np.mean(w, axis=0)
        self.v_osc_body = v[-1] - np.mean(v, axis=0)
        self.robot = rd

    def run(self, state0, commands, horizons_steps, average_steps: int = 0) -> list:
        """From state0 = (p, R, v, omega) with commands(k) -> {name: value} at step k: the state
        (p, R, omega_body) at each step count k of horizons_steps, omega averaged over the steps
        k - average_steps .. k + average_steps - 1 (whole wingbeats: the smoothing the mocap rates had,
        without the rocking; average_steps 0: the state at k). NaN after the run ended. The world
        velocity averaged the same way is left in self.v_mean."""
        sim, dr = self.sim, self.sim.drives
        sim.restore(self.snap)
        c0 = commands(0)
        for i, c in enumerate(self.robot.cranks):
            lo, hi = c.frequency_range_hz
            dr.cranks.freq.value[i] = dr.cranks.command[i] = min(max(c0[c.command], lo), hi)
        for i, s in enumerate(self.robot.servos):
            dr.servos.out.value[i] = dr.servos.command[i] = min(max(c0[s.command], s.range[0]), s.range[1])
        p, R, v, w = state0
        sim.set_root_state(p, R, v + R @ self.v_osc_body, w + self.omega_osc)
        sim.set_commands(c0)
        last = max(horizons_steps) + average_steps
        omega = np.full((last + 1, 3), np.nan)
        vel = np.full((last + 1, 3), np.nan)
        omega[0] = w + self.omega_osc
        vel[0] = v + R @ self.v_osc_body
        poses = {}
        qv = sim.data.qvel[sim.root.vadr + 3:sim.root.vadr + 6]
        qlin = sim.data.qvel[sim.root.vadr:sim.root.vadr + 3]
        want = set(horizons_steps)
        for k in range(1, last + 1):
            sim.set_commands(commands(k - 1))
            sim.step()
            if sim.done:
                break
            omega[k] = qv
            vel[k] = qlin
            if k in want:
                ts = sim.true_state()
                poses[k] = (ts.position_m, ts.R)
        nan3 = np.full(3, np.nan)
        out, self.v_mean = [], []
        for h in horizons_steps:
            p_h, R_h = poses.get(h, (nan3, np.full((3, 3), np.nan)))
            lo, hi = max(h - average_steps, 0), h + average_steps + (0 if average_steps else 1)
            seg = omega[lo:hi]
            out.append((p_h, R_h, seg.mean(axis=0) if np.all(np.isfinite(seg)) else nan3))
            vs = vel[lo:hi]
            self.v_mean.append(vs.mean(axis=0) if np.all(np.isfinite(vs)) else nan3)
        return out


def wingbeat_half_steps(f_cmd_hz: float, crank, span_s: float, dt_s: float) -> int:
    """Half the steps of the whole number of wingbeats (at least one) closest to span_s, at the
    commanded frequency limited to the crank's range (0 without a crank or a positive frequency)."""
    if crank is None:
        return 0
    f = min(max(f_cmd_hz, crank.frequency_range_hz[0]), crank.frequency_range_hz[1])
    if f <= 0.0:
        return 0
    n = max(1, int(round(span_s * f)))
    return max(1, int(round(n / f / dt_s / 2.0)))


def window_starts(fd: FlightData, spacing_s: float, longest_s: float) -> np.ndarray:
    """Logged sample times, at least spacing_s apart, whose window of longest_s lies in one segment."""
    starts = []
    for a, b in fd.segments:
        nxt = a
        for t in fd.t[(fd.t >= a) & (fd.t <= b - longest_s)]:
            if t >= nxt - 1e-9:
                starts.append(float(t))
                nxt = t + spacing_s
    return np.array(starts)


def command_function(fd: FlightData, cmap, t0: float, dt_s: float, delays: dict, frozen: bool = False):
    """commands(k) -> {joint: value} at t0 + k dt: the PWM in force delays[joint] earlier, inverse-mapped."""
    specs = cmap.specs
    cache = {}

    def commands(k: int) -> dict:
        kk = 0 if frozen else k
        if kk not in cache:
            t = t0 + kk * dt_s
            cache[kk] = {j: s.us_to_value(float(fd.pwm_at(t - delays.get(j, 0.0))[s.channel])) for j, s in specs.items()}
        return cache[kk]
    return commands


def _errors(pred, meas) -> tuple:
    """(rate error norm, attitude angle, position error norm) of one prediction."""
    (pp, Rp, wp), (pm, Rm, wm) = pred, meas
    if not np.all(np.isfinite(Rp)):
        return (math.nan,) * 3
    ang = float(np.linalg.norm(Rotation.from_matrix(Rp.T @ Rm).as_rotvec()))
    return float(np.linalg.norm(wp - wm)), ang, float(np.linalg.norm(pp - pm))


def predict_flight(robot, fd: FlightData, cmap=None, horizons=(0.1, 0.25, 0.5), spacing_s: float = 0.1,
                   delays: dict | None = None, strip_velocity: str = '', warmup_s: float = 0.5,
                   max_windows: int | None = None, wsim: WindowSimulator | None = None, log=None,
                   average_s: float | None = None) -> dict:
    """Windows, predictions and errors (module docstring). average_s: the span the simulated body rate
    is averaged over (default: the mocap rates' smoothing span, data.rate_smoothing_samples times the
    median sample interval). Returns {'horizons', 'starts', 'errors':
    {method: (W, H, 3) [rate, att, pos]}, 'traces': per-window predicted/measured rates at each horizon}."""
    from flap_tools.flight_import import channel_map
    cmap = cmap or channel_map()
    delays = delays or {}
    wsim = wsim or WindowSimulator(robot, strip_velocity, warmup_s)
    missing = [c for c in wsim.robot.command_names if c not in cmap.specs]
    if missing:
        from flap_msgs_py.errors import UserError
        raise UserError(f'robot {wsim.robot.name!r} ({wsim.robot.source}) listens to {missing}, which no channel of '
                        f'the bridge map drives (its joints: {sorted(cmap.specs)}). Fix: give a robot flown through '
                        f'that map (the flight logs are the X-wing\'s) or --bridge with a map for its commands')
    dt = wsim.sim.dt_s
    if average_s is None:
        average_s = fd.issues['rate_smoothing_samples'] * fd.issues['median_sample_interval_s']
    crank = wsim.robot.cranks[0] if wsim.robot.cranks else None
    hs = [int(round(h / dt)) for h in horizons]
    starts = window_starts(fd, spacing_s, max(horizons))
    if max_windows is not None:
        starts = starts[:max_windows]
    W, H = len(starts), len(hs)
    err = {m: np.full((W, H, 3), np.nan) for m in METHODS}
    rates = {m: np.full((W, H, 3), np.nan) for m in METHODS + ('measured',)}
    for w, t0 in enumerate(starts):
        s0 = fd.state_at(t0)
        meas = [fd.state_at(t0 + k * dt) for k in hs]
        meas3 = [(m[0], m[1], m[3]) for m in meas]
        cmds = command_function(fd, cmap, t0, dt, delays)
        avg = wingbeat_half_steps(cmds(0)[crank.command] if crank else 0.0, crank, average_s, dt)
        model = wsim.run(s0, cmds, hs, avg)
        zero = wsim.run(s0, command_function(fd, cmap, t0, dt, delays, frozen=True), hs, avg)
        const = [(s0[0] + k * dt * s0[2], s0[1] @ Rotation.from_rotvec(k * dt * s0[3]).as_matrix(), s0[3]) for k in hs]
        for name, pred in (('model', model), ('constant', const), ('zero_command', zero)):
            for j in range(H):
                err[name][w, j] = _errors(pred[j], meas3[j])
                rates[name][w, j] = pred[j][2]
        for j in range(H):
            rates['measured'][w, j] = meas3[j][2]
        if log is not None and (w + 1) % 50 == 0:
            log(f'  {w + 1}/{W} windows')
    return {'horizons': list(horizons), 'starts': starts, 'errors': err, 'rates': rates}


def _rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x ** 2))) if x.size else math.nan


def summarize(res: dict, horizon: float) -> dict:
    """The JSON figures: top-level at `horizon`, plus a table per horizon (RMS over windows; per body
    axis: rate_bias_* = mean predicted - measured rate, rate_rmse_axes_*)."""
    hs = res['horizons']
    table = []
    for j, h in enumerate(hs):
        row = {'horizon_s': h}
        for m in METHODS:
            e = res['errors'][m][:, j]
            row[f'rate_rmse_{m}'] = _rms(e[:, 0])
            row[f'att_rmse_{m}'] = _rms(e[:, 1])
            row[f'pos_rmse_{m}'] = _rms(e[:, 2])
            row[f'failed_{m}'] = int(np.sum(~np.isfinite(e[:, 0])))
            d = res['rates'][m][:, j] - res['rates']['measured'][:, j]
            ok = np.all(np.isfinite(d), axis=1)
            row[f'rate_bias_{m}'] = d[ok].mean(axis=0).tolist() if ok.any() else [math.nan] * 3
            row[f'rate_rmse_axes_{m}'] = np.sqrt((d[ok] ** 2).mean(axis=0)).tolist() if ok.any() else [math.nan] * 3
        table.append(row)
    j = int(np.argmin([abs(h - horizon) for h in hs]))
    top = table[j]
    out = {'horizon_s': hs[j], 'n_windows': int(len(res['starts']))}
    for m, key in (('model', 'model'), ('constant', 'constant'), ('zero_command', 'zero_command')):
        for q in ('rate', 'att', 'pos'):
            out[f'{q}_rmse_{key}'] = top[f'{q}_rmse_{m}']
    out['per_horizon'] = table
    return out


def plot_prediction(res: dict, path, title: str, horizon: float) -> None:
    """Predicted vs measured body rate at `horizon`, per axis, one point per window."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    j = int(np.argmin([abs(h - horizon) for h in res['horizons']]))
    t = res['starts'] + res['horizons'][j]
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    for a, ax in enumerate(axes):
        ax.plot(t, res['rates']['measured'][:, j, a], 'k.-', lw=0.8, ms=3, label='measured (mocap)')
        ax.plot(t, res['rates']['model'][:, j, a], 'C0.', ms=4, label='model')
        ax.plot(t, res['rates']['zero_command'][:, j, a], 'C1x', ms=3, label='zero command effect')
        ax.plot(t, res['rates']['constant'][:, j, a], 'C2+', ms=3, label='constant rate')
        ax.set_ylabel(f'omega_{"xyz"[a]} (rad/s)')
        ax.grid(alpha=0.3)
    axes[0].legend(loc='upper right', fontsize=8, ncol=4)
    axes[0].set_title(f'{title}: body rate {res["horizons"][j]:g} s ahead, one point per window')
    axes[-1].set_xlabel('time of the predicted state (s from the log start)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def load_channel_map(bridge, robot_path):
    """The channel map of `bridge` (a bridge YAML); None: bridge.yaml beside the robot file if there is
    one (what `flap identify flight` writes), else config/bridge.yaml."""
    from flap_bridge.channel_map import ChannelMap
    if bridge is None and robot_path is not None:
        beside = Path(robot_path).parent / 'bridge.yaml'
        if beside.is_file():
            bridge = beside
    return ChannelMap.from_config(bridge), (str(bridge) if bridge else 'config/bridge.yaml')


def delays_option(text: str | None, joints) -> dict:
    """'0.04' (every channel) or 'rudder=0.04,flap_frequency=0.06' -> {joint: s}."""
    from flap_msgs_py.errors import UserError
    if not text:
        return {}
    try:
        if '=' not in text:
            return {j: float(text) for j in joints}
        out = {}
        for part in text.split(','):
            k, v = part.split('=')
            if k.strip() not in joints:
                raise UserError(f"--delay: {k.strip()!r} is not a channel joint; use one of {sorted(joints)}")
            out[k.strip()] = float(v)
        return out
    except ValueError:
        raise UserError(f"--delay {text!r}: give seconds, e.g. 0.04, or joint=seconds pairs, e.g. rudder=0.04,"
                        f"flap_frequency=0.06") from None


def main(argv: list[str] | None = None) -> int:
    from flap_msgs_py.errors import report_errors
    from .settings import identify_config
    ap = argparse.ArgumentParser(prog='flap predict', description='open-loop prediction of a real flight log by the '
                                 'simulator, against constant-rate and zero-command-effect baselines')
    ap.add_argument('robot', help="robot name or YAML (e.g. 'default' or DIR/robot.yaml of flap identify flight)")
    ap.add_argument('flight', help="flight log (.mat, docs/model.md section 6)")
    ap.add_argument('--horizon', type=float, default=None, help='s: horizon of the top-level figures (default: '
                    'config/identify.yaml predict.horizon)')
    ap.add_argument('--json', default=None, help='write the figures to this JSON file')
    ap.add_argument('--bridge', default=None, help='bridge YAML of the PWM maps (default: bridge.yaml beside the '
                    'robot file, else config/bridge.yaml)')
    ap.add_argument('--delay', default=None, help="command delay s: 0.04 or joint=s,... (default: 'delays' of the "
                                                  "identify report beside the robot file, else 0)")
    ap.add_argument('--strip-velocity', default='', choices=('', 'strip_point', 'wing_com_plus_offset'),
                    help="override config/aero.yaml's strip_velocity")
    ap.add_argument('--window', default=None, help='T0,T1: only this slice of the log (s from its start)')
    ap.add_argument('--plot', default=None, help='PNG of predicted vs measured body rates')
    args = ap.parse_args(argv)
    return report_errors('flap predict', _main, args, identify_config())


def _main(args, cfg) -> int:
    from flap_msgs_py.config import robot_file
    from flap_msgs_py.errors import UserError
    pc = cfg['predict']
    horizon = args.horizon if args.horizon is not None else pc['horizon']
    horizons = sorted(set(pc['horizons']) | {horizon})
    rpath = robot_file(args.robot)
    cmap, bridge_src = load_channel_map(args.bridge, rpath)
    delays = delays_option(args.delay, cmap.joints) if args.delay else stored_delays(rpath)
    fd = load_flight(args.flight, cfg, cmap=cmap)
    if args.window:
        try:
            a, b = (float(x) for x in args.window.split(','))
        except ValueError:
            raise UserError(f'--window {args.window!r}: give T0,T1 in s, e.g. 5,10') from None
        fd = fd.slice(a, b)
    print(issues_line(fd))
    if len(window_starts(fd, pc['window_spacing'], max(horizons))) == 0:
        raise UserError(f'{args.flight}: no airborne stretch of {max(horizons):g} s without a gap '
                        f'(airborne {fd.airborne_s:.2f} s in {len(fd.segments)} segments): nothing to predict. '
                        f'Fix: give a log (or --window) with a longer airborne stretch')
    res = predict_flight(rpath, fd, cmap, horizons, pc['window_spacing'], delays, args.strip_velocity, pc['warmup'],
                         log=print)
    out = summarize(res, horizon)
    out.update(robot=str(rpath), flight=str(args.flight), bridge=bridge_src, delays_s=delays,
               strip_velocity=args.strip_velocity or 'config/aero.yaml', data_issues=fd.issues)
    print(f"{out['n_windows']} windows, horizon {out['horizon_s']:g} s: body-rate RMSE model "
          f"{out['rate_rmse_model']:.3f}, constant rate {out['rate_rmse_constant']:.3f}, zero command effect "
          f"{out['rate_rmse_zero_command']:.3f} rad/s; attitude RMSE model {out['att_rmse_model']:.4f}, constant "
          f"{out['att_rmse_constant']:.4f}, zero command {out['att_rmse_zero_command']:.4f} rad")
    for row in out['per_horizon']:
        print(f"  h {row['horizon_s']:.2f} s: rate {row['rate_rmse_model']:.3f} / {row['rate_rmse_constant']:.3f} / "
              f"{row['rate_rmse_zero_command']:.3f} rad/s, att {row['att_rmse_model']:.4f} / "
              f"{row['att_rmse_constant']:.4f} / {row['att_rmse_zero_command']:.4f} rad, pos "
              f"{row['pos_rmse_model']:.3f} / {row['pos_rmse_constant']:.3f} / {row['pos_rmse_zero_command']:.3f} m "
              f"(model / constant / zero command)")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=2) + '\n')
    if args.plot:
        plot_prediction(res, args.plot, Path(args.flight).stem, horizon)
    return 0


def stored_delays(robot_path) -> dict:
    """The fitted delays of `flap identify flight` (identify.json beside the robot file), else {}."""
    p = Path(robot_path).parent / 'identify.json'
    if p.is_file():
        try:
            return {k: float(v['value']) for k, v in json.loads(p.read_text())['delays_s'].items()}
        except (KeyError, ValueError, TypeError, json.JSONDecodeError):
            return {}
    return {}


if __name__ == '__main__':
    sys.exit(main())
