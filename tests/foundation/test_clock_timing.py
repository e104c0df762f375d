"""flap_tools.rosgraph.clock_timing: a lockstep run's real-time factor comes from the sim times the /clock
messages carry and their publication times, not from log times (a sim-time recorder stamps a whole
batch with one sim time)."""
from __future__ import annotations

import pytest

from flap_msgs_py.bag import BagWriter
from flap_msgs_py.cdr import encoders as E
from flap_tools.rosgraph import clock_timing


def test_clock_timing_reads_the_clock_messages_not_the_log_times(tmp_path):
    folder = tmp_path / 'bag'
    w = BagWriter(folder)
    # 3 s of /clock at 100 Hz published over 1.5 s of wall time, logged in batches of 70 (one log time each, 0.5 s apart)
    for k in range(301):
        t_ns = k * 10_000_000
        c = E.clock(t_ns)
        w.write_serialized('/clock', c.type_name, c.data, t_ns=(k // 70) * 500_000_000,
                           publish_time_ns=1_000_000_000_000 + k * 5_000_000)
    w.close()
    sim_s, wall_s = clock_timing(folder)
    assert sim_s == pytest.approx(3.0) and wall_s == pytest.approx(1.5)
