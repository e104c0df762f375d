"""The real qtm-rt client (through QualisysClient) against a fake QTM RT server on 127.0.0.1."""
from __future__ import annotations

import math
import threading
import time

import numpy as np

from flap_msgs_py.conversions import rot_from_euler_zyx
from flap_bridge.qualisys import QualisysClient, body_names_from_xml

from fake_qtm import FakeQtm

NAN_FRAMES = range(30, 40)      # frames where the body is untracked


def _frames(k):
    R = rot_from_euler_zyx(0.0, 0.0, 0.5 * k * 0.01)    # yaw rate 0.5 rad/s at 100 Hz
    other = ([100.0, 200.0, 300.0], np.eye(3))
    if k in NAN_FRAMES:
        return [other, ([math.nan] * 3, np.full((3, 3), math.nan))]
    return [other, ([10.0 * k, -500.0, 1500.0], R)]


class Sink:
    def __init__(self):
        self.frames = []
        self.lock = threading.Lock()

    def __call__(self, t_ns, p, R, now_s):
        with self.lock:
            self.frames.append((t_ns, p, R, now_s))

    def wait(self, n, timeout_s=10.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self.lock:
                if len(self.frames) >= n:
                    return list(self.frames)
            time.sleep(0.01)
        raise AssertionError(f'only {len(self.frames)} frames arrived')


def test_body_names_from_xml():
    xml = b'<QTM_Parameters_Ver_1.25><The_6D><Body><Name>a</Name></Body><Body><Name>b</Name></Body></The_6D></QTM_Parameters_Ver_1.25>\x00'
    assert body_names_from_xml(xml) == ['a', 'b']


def test_qtm_rt_client_streams_6d_with_nan_frames():
    sink = Sink()
    with FakeQtm(['wand', 'flapper'], _frames, rate_hz=100.0, max_time_s=20.0) as srv:
        client = QualisysClient('127.0.0.1', srv.port, 'flapper', on_frame=sink, reconnect_period_s=0.2).start()
        try:
            frames = sink.wait(60)
        finally:
            client.stop()
    assert client.body_index == 1
    assert any(c.lower().startswith('version 1.25') for c in srv.commands)
    assert any(c.lower() == 'getparameters 6d' for c in srv.commands)
    assert any(c.lower().startswith('streamframes allframes 6d') for c in srv.commands)
    by_stamp = {t_ns: (p, R) for t_ns, p, R, _ in frames}
    # frame k carries timestamp k * 10 ms: position mm -> m, rotation column-major -> R
    p, R = by_stamp[5 * 10_000_000]
    assert np.allclose(p, [0.05, -0.5, 1.5], atol=1e-6)
    assert np.allclose(R, rot_from_euler_zyx(0.0, 0.0, 0.025), atol=1e-6)
    nan = [by_stamp[k * 10_000_000] for k in NAN_FRAMES if k * 10_000_000 in by_stamp]
    assert nan and all(np.all(np.isnan(p)) and np.all(np.isnan(R)) for p, R in nan)


def test_missing_body_is_reported_and_reconnect_after_drop():
    sink = Sink()
    with FakeQtm(['wand'], _frames, max_time_s=20.0) as srv:
        client = QualisysClient('127.0.0.1', srv.port, 'flapper', on_frame=sink, reconnect_period_s=0.1).start()
        try:
            deadline = time.monotonic() + 5
            while 'no 6DOF body' not in client.last_error:
                assert time.monotonic() < deadline
                time.sleep(0.02)
            assert "QTM has ['wand']" in client.last_error and not sink.frames
        finally:
            client.stop()
    with FakeQtm(['flapper', 'x'], lambda k: [_frames(k)[1], _frames(k)[0]], max_time_s=20.0) as srv:
        client = QualisysClient('127.0.0.1', srv.port, 'flapper', on_frame=sink, reconnect_period_s=0.1).start()
        try:
            sink.wait(10)
            srv.drop_clients()
            deadline = time.monotonic() + 5
            while 'connection lost' not in client.last_error:
                assert time.monotonic() < deadline, client.last_error
                time.sleep(0.02)
            n = len(sink.frames)
            sink.wait(n + 10)                   # frames again after the reconnect
            assert client.connected
        finally:
            client.stop()
