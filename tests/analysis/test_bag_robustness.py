"""Bad bags: a malformed or corrupt MCAP gives a clear error; a truncated one or one cut by kill -9 is
analysed up to its last complete chunk."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from flap_tools.analysis.metrics import analyze_bag
from flap_msgs_py.bag import BagError, open_bag


def analyze_cli(path, *extra):
    return subprocess.run([sys.executable, '-m', 'flap_tools', 'analyze', str(path), '--no-plots', *extra],
                          capture_output=True, text=True, timeout=120)


def test_not_an_mcap_gives_a_clear_error(tmp_path):
    bad = tmp_path / 'junk.mcap'
    bad.write_bytes(b'this is not an mcap file, just text\n' * 10)
    with pytest.raises(BagError, match='not an MCAP file'):
        analyze_bag(bad)
    r = analyze_cli(bad)
    assert r.returncode == 2
    assert 'flap analyze:' in r.stderr and 'junk.mcap' in r.stderr and 'not an MCAP file' in r.stderr
    assert 'Traceback' not in r.stderr
    r = analyze_cli(tmp_path / 'missing')
    assert r.returncode == 2 and 'no such bag folder or .mcap file' in r.stderr


def test_corrupt_complete_mcap_gives_a_clear_error(synthetic_bag, tmp_path):
    src = next(synthetic_bag.glob('*.mcap'))
    dst = tmp_path / 'corrupt.mcap'
    from mcap.reader import make_reader
    with open(src, 'rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert chunks, 'the synthetic bag has chunk indexes'
    ch = chunks[len(chunks) // 2]
    data = bytearray(src.read_bytes())
    mid = ch.chunk_start_offset + ch.chunk_length // 2
    data[mid:mid + 64] = bytes(64)          # zero a block inside a chunk's data; the file keeps its footer
    dst.write_bytes(bytes(data))
    with pytest.raises(BagError, match='corrupt MCAP'):
        analyze_bag(dst)
    r = analyze_cli(dst)
    assert r.returncode == 2 and 'corrupt MCAP' in r.stderr and 'Traceback' not in r.stderr


def test_truncated_mcap_is_analysed_up_to_its_last_complete_chunk(synthetic_bag, tmp_path):
    src = next(synthetic_bag.glob('*.mcap'))
    full = open_bag(src).count()
    dst = tmp_path / 'cut.mcap'
    data = src.read_bytes()
    dst.write_bytes(data[: int(len(data) * 0.6)])
    m = analyze_bag(dst)
    assert m['truncated'] is True
    # the synthetic writer writes the poses first and the 1 kHz wrench last
    n = m['rates']['/flap/aero/wrench']['count']
    assert 0 < n < full['/flap/aero/wrench']
    assert m['rates']['/flap/pose']['count'] == full['/flap/pose']
    r = analyze_cli(dst)
    assert r.returncode == 0, r.stderr
    assert 'last complete chunk' in r.stdout


WRITER = textwrap.dedent('''
    import sys, time
    import numpy as np
    from flap_msgs_py.bag import BagWriter
    from flap_msgs_py.conversions import make_pose_stamped
    bag = BagWriter(sys.argv[1])
    i = 0
    t_start = time.monotonic()
    while True:
        t_ns = i * 10_000_000
        bag.write('/flap/pose', make_pose_stamped(t_ns, 'world', [0.0, 0.0, 1.0 + 1e-3 * i], np.eye(3)), t_ns)
        bag.flush_if_due()
        i += 1
        if i % 50 == 0:
            print(i, flush=True)
        time.sleep(0.002)
''')


def test_bag_cut_by_kill_9_is_analysed(tmp_path):
    folder = tmp_path / 'killed'
    env = dict(os.environ)
    p = subprocess.Popen([sys.executable, '-c', WRITER, str(folder)], stdout=subprocess.PIPE, text=True,
                         env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        written = 0
        while written < 600 and time.monotonic() < deadline:   # > 1 s of wall time: several chunks
            line = p.stdout.readline()
            if not line:
                break
            written = int(line)
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
    assert written >= 600, 'writer did not get going'
    mcap = next(folder.glob('*.mcap'))
    reader = open_bag(mcap)
    assert not reader.complete
    m = analyze_bag(folder if (folder / 'metadata.yaml').exists() else mcap)
    assert m['truncated'] is True
    n = m['rates']['/flap/pose']['count']
    assert 0 < n <= written + 200
    assert m['rates']['/flap/pose']['missing'] == 0
    assert m['rates']['/flap/pose']['rate_hz'] == pytest.approx(100.0)
