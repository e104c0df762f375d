"""Hardware in the loop without hardware: `flap launch config/graphs/hil.yaml` closes the loop
controllers -> bridge_node -> RC frames on a pty -> rc_receiver_node -> sim_node -> mocap topic ->
bridge_node -> controllers, the robot hovers (tau3 + u_t1), and its MCAP shows it. Slow: the whole
graph (10 processes) runs."""
from __future__ import annotations

import bisect
import json
import os
import re
import signal
import subprocess
import sys

import numpy as np
import pytest

from flap_msgs_py.bag import open_bag
from flap_msgs_py.conversions import joint_state_to_dict, stamp_to_ns
from flap_bridge.channel_map import ChannelMap

pytestmark = [pytest.mark.slow, pytest.mark.ros]

MATCH_WINDOW_NS = 80_000_000     # a frame carries one of the commands stamped this long before it


def _warm_jit_caches():
    """Compile (and cache on disk) the simulator's and controllers' numba kernels once in this process,
    so the graph's node processes load them instead of compiling while the real-time-paced run is
    already going: in a fresh clone the first compile took most of the 3 s window (6-15 armed frames)."""
    from flap_tools.bench.control import BenchRun, run_one
    run_one(BenchRun('hover', 'position', 'tau1', 'u_t2', duration_s=0.05))


def _run_hil(tmp_path, repo_root, attempt: int, extra: tuple = (), duration_s: float = 3.0):
    """One `flap launch config/graphs/hil.yaml` run (3 s by default); returns (log, bag folder, bag, the sim's
    commands (stamp ns, values) from the RC link while armed)."""
    out = tmp_path / f'hil{attempt}'
    link = tmp_path / f'tty{attempt}' / 'ttyRC'
    cmd = [sys.executable, '-m', 'flap_tools.cli', 'launch', str(repo_root / 'config' / 'graphs' / 'hil.yaml'),
           f'duration_s:={duration_s}', f'link:={link}', *extra, '--record', str(out)]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        log, _ = proc.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        log, _ = proc.communicate(timeout=30)
        pytest.fail(f'HIL graph did not end in 240 s:\n{log[-4000:]}')
    assert proc.returncode == 0, log[-4000:]
    bag = open_bag(out)
    # armed = after the bridge's first status saying so (stamped in sim time; the receiver's pre-arm
    # answers in paced mode carry the scenario's start commands, not decoded frames)
    armed_ns = next((stamp_to_ns(m.header.stamp) for _, _, m in bag.messages(['/flap/bridge/status'])
                     if any(kv.key == 'state' and kv.value == 'armed' for st in m.status for kv in st.values)), None)
    rx = [(t_ns, stamp_to_ns(m.header.stamp), joint_state_to_dict(m))
          for _, t_ns, m in bag.messages(['/flap/hil/actuators/command'])]
    armed = [] if armed_ns is None else [(st, v) for t, st, v in rx if st >= armed_ns and v.get('flap_frequency', 0.0) > 0.0]
    return log, out, bag, armed


def test_hil_graph_closes_the_loop_through_the_serial_link(tmp_path, repo_root):
    _warm_jit_caches()
    log, out, bag, armed = _run_hil(tmp_path, repo_root, 0)
    print(f'HIL: {len(armed)} armed commands reached the simulator over the RC link')
    assert 'first armed frame' in log, log[-4000:]

    # 0. the serial link itself: the receiver never lost the signal (70 ms), the bridge sent every frame
    #    in time (its status: gaps measured after each write). Seen before the executor and priority
    #    fixes: 2-5 signal losses per run (TX gaps 0.1-0.7 s), motor stop, robot lost.
    #    While armed, with the real-time priority in effect, not one late frame. (Before arming, while the
    #    other nine processes import and load their JIT caches, 1-2 gaps of 0.13-0.34 s were still seen
    #    in 4 of 13 runs on the 2-core machine; they are printed.)
    status = [{kv.key: kv.value for st in m.status for kv in st.values} for _, _, m in bag.messages(['/flap/bridge/status'])]
    first_armed = next((s for s in status if s['state'] == 'armed'), status[-1])
    last = status[-1]
    print('bridge status at the end:', {k: last[k] for k in ('tx_rate_hz', 'tx_max_gap_s', 'tx_late_ticks', 'tx_realtime')},
          f'late ticks before arming: {first_armed["tx_late_ticks"]}')
    assert 'RC signal lost' not in log, [ln for ln in log.splitlines() if 'RC signal lost' in ln or 'TX gap' in ln]
    if last['tx_realtime'].startswith('SCHED_FIFO'):
        assert last['tx_late_ticks'] == first_armed['tx_late_ticks'], [ln for ln in log.splitlines() if 'TX gap' in ln]
    # The controllers may still lose the robot after arming (docs/hil_and_flight.md): then the
    # bridge latches failsafe (geofence, or stale commands when the controllers stall) and this fails here.
    assert len(armed) >= 10, (f'only {len(armed)} armed frames reached the simulator; bridge failsafes: '
                              f'{[ln for ln in log.splitlines() if "bridge failsafe" in ln]}')
    # No failsafe while the simulator flew: once sim_node ends, its last pose goes stale on the wall
    # clock too and the bridge rightly fails safe (pose_timeout_s later) before the graph stops it.
    last_pose_ns = max(t for _, t, _ in bag.messages(['/mocap/flapper/pose']))
    in_flight = [(t, m) for _, t, m in bag.messages(['/flap/bridge/status']) if t <= last_pose_ns]
    failsafe_in_flight = [{kv.key: kv.value for st in m.status for kv in st.values}.get('reason')
                          for t, m in in_flight
                          if {kv.key: kv.value for st in m.status for kv in st.values}['state'] == 'failsafe']
    assert not failsafe_in_flight, (failsafe_in_flight[:3], [ln for ln in log.splitlines() if 'bridge failsafe' in ln])
    # the receiver really decoded frames off the pty: 50 Hz of wall time for the whole run, no byte dropped
    m = re.search(r'RC receiver: (\d+) frames, (\d+) bytes dropped', log)
    assert m is not None, log[-4000:]
    assert int(m.group(1)) >= 100 and int(m.group(2)) == 0, m.group(0)

    topics = bag.topics()
    for t in ('/mocap/flapper/pose', '/flap/pose', '/flap/imu', '/flap/actuators/command',
              '/flap/hil/actuators/command', '/flap/bridge/status'):
        assert t in topics, f'{t} missing from the HIL bag: {sorted(topics)}'

    # 1. the bridge republishes the simulator's mocap-like pose: same stamps, same positions
    mocap = {stamp_to_ns(m.header.stamp): m.pose.position for _, _, m in bag.messages(['/mocap/flapper/pose'])}
    bridged = [(stamp_to_ns(m.header.stamp), m.pose.position) for _, _, m in bag.messages(['/flap/pose'])]
    common = [(s, p) for s, p in bridged if s in mocap]
    assert len(common) > 0.5 * len(bridged) > 10
    assert all(abs(p.z - mocap[s].z) < 1e-9 and abs(p.x - mocap[s].x) < 1e-9 for s, p in common)

    # 2. what the sim received over the serial link is what the controllers commanded (channel map,
    #    limits and 11-bit quantisation), compared by stamp: the receiver stamps each frame with the
    #    sim time it reaches the simulator, so it carries one of the commands stamped up to
    #    MATCH_WINDOW_NS before it (commands come at 100 Hz, frames at 50 Hz of wall time, plus the
    #    link's latency). Log times are no clock for this: the recorder stamps a whole batch with one
    #    sim time (/clock comes at 100 Hz).
    cmap = ChannelMap.from_config()
    merged, cmd_t, cmd_v = {}, [], []
    for _, _t, m in sorted(bag.messages(['/flap/actuators/command']), key=lambda e: stamp_to_ns(e[2].header.stamp)):
        merged.update(joint_state_to_dict(m))
        cmd_t.append(stamp_to_ns(m.header.stamp))
        cmd_v.append(cmap.from_us(cmap.to_us(dict(merged))))   # what the channel map can carry
    err = []
    for st, v in armed:
        i = bisect.bisect_right(cmd_t, st) - 1
        j0 = bisect.bisect_left(cmd_t, st - MATCH_WINDOW_NS)
        if i >= 0:
            err.append(min(max(abs(v[k] - cmd_v[j][k]) for k in ('rudder', 'wing_bias_left', 'wing_bias_right'))
                           for j in range(min(j0, i), i + 1)))
    err = np.array(err)
    # exact up to quantisation for one of the commands in flight; the median must be tiny
    assert np.median(err) < 0.01, f'median servo mismatch {np.median(err):.4f} rad'
    # and the servos moved: what reached the sim is the controllers' varying output, not a held value
    left = np.array([v['wing_bias_left'] for _, v in armed])
    assert len(np.unique(np.round(left, 4))) > 10 and np.std(left) > 1e-3, (len(np.unique(left)), np.std(left))

    # 3. the bridge reported its state and rates
    states = {kv.value for _, _, m in bag.messages(['/flap/bridge/status']) for st in m.status for kv in st.values
              if kv.key == 'state'}
    assert 'armed' in states

    # 4. it hovers: `flap analyze` of the bag (ground truth vs the position setpoint, automatic
    #    steady-state window). Measured with tau3 + u_t1, paced (README flap_bridge, HIL): 5 s runs
    #    |e_p| RMS 0.038 m, max 0.082 m, Psi RMS 0.023 (window [1, 5] s); the bounds keep ~3x margin.
    #    Before the pacing, the gain-set and the arming fixes the robot was lost within 1-2 s.
    js = tmp_path / 'metrics.json'
    res = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'analyze', str(out), '--no-plots', '--json', str(js),
                          '--out', str(tmp_path / 'analysis')], capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    metrics = json.loads(js.read_text())
    print('HIL hover:', {k: metrics[k] for k in ('window_s', 'pos_err_rms', 'pos_err_max', 'psi_rms', 'psi_max')})
    assert metrics['pos_err_rms'] < 0.12, metrics
    assert metrics['pos_err_max'] < 0.25, metrics
    assert metrics['psi_rms'] < 0.08, metrics


def _hover_metrics(tmp_path, out, name: str) -> dict:
    js = tmp_path / f'{name}.json'
    res = subprocess.run([sys.executable, '-m', 'flap_tools.cli', 'analyze', str(out), '--no-plots', '--json', str(js),
                          '--out', str(tmp_path / f'{name}_analysis')], capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return json.loads(js.read_text())


def test_hil_in_realtime_pacing_holds_the_hover_without_rc_signal_loss(tmp_path, repo_root):
    """Unpaced: the simulated world runs on the wall clock (pacing:=realtime) and the receiver publishes
    each frame as it comes (pace_period_s:=0.0), as the real robot's world would. The link never loses
    the signal, the bridge never fails safe while the simulator flies, and the robot holds the hover
    within the paced bounds. Measured on the 2-core machine (load average ~2.4, 5 s run): |e_p| RMS
    0.064 m, max 0.146 m, Psi RMS 0.020 (paced: 0.033 m). One retry when the simulator reported that
    it lagged the wall clock (the machine did not give the graph real time), with the reason printed."""
    _warm_jit_caches()
    for attempt in range(2):
        log, out, bag, armed = _run_hil(tmp_path, repo_root, attempt, ('pacing:=realtime', 'pace_period_s:=0.0'), 5.0)
        lagged = [ln for ln in log.splitlines() if 'behind the wall clock' in ln]
        lost = [ln for ln in log.splitlines() if 'RC signal lost' in ln or 'bridge failsafe' in ln]
        metrics = _hover_metrics(tmp_path, out, f'rt{attempt}')
        ok = not lost and metrics['pos_err_rms'] < 0.12 and metrics['pos_err_max'] < 0.25
        if ok or not lagged or attempt == 1:
            break
        print(f'realtime HIL attempt {attempt}: the simulator lagged ({lagged[0]}); once more')
    print('realtime HIL hover:', {k: metrics[k] for k in ('window_s', 'pos_err_rms', 'pos_err_max', 'psi_rms')},
          f'{len(armed)} armed commands, lag warnings: {len(lagged)}')
    assert 'first armed frame' in log, log[-4000:]
    assert 'RC signal lost' not in log, [ln for ln in log.splitlines() if 'RC signal lost' in ln]
    # (the bridge fails safe only after sim_node ended: its last pose goes stale on the wall clock)
    last_pose_ns = max(t for _, t, _ in bag.messages(['/mocap/flapper/pose']))
    states = [{kv.key: kv.value for st in m.status for kv in st.values}
              for _, t, m in bag.messages(['/flap/bridge/status']) if t <= last_pose_ns]
    assert not [s.get('reason') for s in states if s['state'] == 'failsafe'], lost
    assert len(armed) >= 10, len(armed)
    assert metrics['pos_err_rms'] < 0.12, metrics
    assert metrics['pos_err_max'] < 0.25, metrics
    assert metrics['psi_rms'] < 0.08, metrics
