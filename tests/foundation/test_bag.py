"""flap_msgs_py.bag: the bag folder layout, MCAP records and the readers' view of them.

Every file written here is also decoded by mcap-ros2-support and by rosbags (independent decoders).
"""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from flap_msgs_py.bag import BagError, BagWriter, message_definition, open_bag, recover_bag, type_hash

SEP = '=' * 80


def _pose(i):
    from geometry_msgs.msg import PoseStamped
    m = PoseStamped()
    m.header.frame_id = 'world'
    m.header.stamp.sec = i
    m.pose.position.x = 0.5 * i
    m.pose.orientation.w = 1.0
    return m


def _write_sample(folder: Path, n=50):
    from std_msgs.msg import String
    with BagWriter(folder, custom_data={'scenario': 'unit'}) as w:
        for i in range(n):
            w.write('/flap/pose', _pose(i), 1_000_000_000 + 10_000_000 * i)
            w.write('/chatter', String(data=f'hello {i}'), 1_000_000_000 + 10_000_000 * i + 5)
    return w


def test_definition_is_full_concatenation_like_rosbag2():
    text = message_definition('geometry_msgs/msg/PoseStamped')
    blocks = text.split(SEP + '\n')
    # main definition first, then one block per nested type, each once
    assert blocks[0].splitlines()[-2:] == ['std_msgs/Header header', 'Pose pose'] or 'Pose pose' in blocks[0]
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert names == sorted(set(names), key=names.index)
    assert set(names) == {'MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time', 'MSG: geometry_msgs/Pose',
                          'MSG: geometry_msgs/Point', 'MSG: geometry_msgs/Quaternion'}
    # the texts are the installed .msg files verbatim
    import sys
    share = Path(sys.prefix) / 'share'
    quat = (share / 'geometry_msgs' / 'msg' / 'Quaternion.msg').read_text()
    assert quat.rstrip('\n') + '\n' in text
    # every separator line is exactly 80 '='
    assert all(len(line) == 80 for line in text.splitlines() if line.startswith('===='))
    # the short form is accepted
    assert message_definition('geometry_msgs/PoseStamped') == text


def test_unknown_type_is_a_clear_error():
    with pytest.raises(BagError, match='not found|not installed'):
        message_definition('nosuch_msgs/msg/Thing')


def test_bag_folder_metadata_yaml(tmp_path):
    folder = tmp_path / 'run1'
    w = _write_sample(folder, n=50)
    assert sorted(p.name for p in folder.iterdir()) == ['metadata.yaml', 'run1.mcap']
    info = yaml.safe_load((folder / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['run1.mcap']
    assert info['message_count'] == 100 == w.message_count
    assert info['starting_time']['nanoseconds_since_epoch'] == 1_000_000_000
    assert info['duration']['nanoseconds'] == 10_000_000 * 49 + 5
    assert info['ros_distro'] == 'jazzy'
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    assert info['custom_data'] == {'scenario': 'unit'}
    assert info['files'][0]['path'] == 'run1.mcap' and info['files'][0]['message_count'] == 100
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == {'/flap/pose', '/chatter'}
    pose = topics['/flap/pose']
    assert pose['message_count'] == 50
    assert pose['topic_metadata']['type'] == 'geometry_msgs/msg/PoseStamped'
    assert pose['topic_metadata']['serialization_format'] == 'cdr'
    assert pose['topic_metadata']['type_description_hash'].startswith('RIHS01_')
    qos = pose['topic_metadata']['offered_qos_profiles'][0]
    assert qos['reliability'] == 'best_effort'          # the contract's sensor class
    assert topics['/chatter']['topic_metadata']['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert qos['deadline'] == {'sec': 9223372036, 'nsec': 854775807}


def test_mcap_records_profile_schemas_channels_statistics(tmp_path):
    from mcap.reader import make_reader
    _write_sample(tmp_path / 'b', n=30)
    with open(tmp_path / 'b' / 'b.mcap', 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        stats = summary.statistics
        assert stats.message_count == 60 and stats.channel_count == 2 and stats.schema_count == 2
        assert stats.message_start_time == 1_000_000_000
        assert stats.message_end_time == 1_000_000_000 + 10_000_000 * 29 + 5
        assert sorted(stats.channel_message_counts.values()) == [30, 30]
        assert summary.chunk_indexes and all(c.compression == 'zstd' for c in summary.chunk_indexes)
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {'geometry_msgs/msg/PoseStamped', 'std_msgs/msg/String'}
        assert all(s.encoding == 'ros2msg' for s in schemas.values())
        assert schemas['geometry_msgs/msg/PoseStamped'].data.decode() == message_definition('geometry_msgs/msg/PoseStamped')
        for ch in summary.channels.values():
            assert ch.message_encoding == 'cdr'
            qos = yaml.safe_load(ch.metadata['offered_qos_profiles'])
            assert isinstance(qos, list) and qos[0]['history'] == 'keep_last'
            assert ch.metadata['topic_type_hash'] == type_hash(summary.schemas[ch.schema_id].name)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta['rosbag2']['ROS_DISTRO'] == 'jazzy'
        serialized = yaml.safe_load(meta['rosbag2']['serialized_metadata'])
        assert serialized['message_count'] == 60 and serialized['version'] == 9


def test_independent_decoders_agree(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    _write_sample(tmp_path / 'b', n=40)
    ours = list(open_bag(tmp_path / 'b').messages())
    with open(tmp_path / 'b' / 'b.mcap', 'rb') as f:
        theirs = [(ch.topic, m.log_time, d) for _, ch, m, d in
                  make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=False)]
    assert len(ours) == len(theirs) == 80
    with AnyReader([tmp_path / 'b'], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as ar:
        assert {c.topic: c.msgcount for c in ar.connections} == {'/flap/pose': 40, '/chatter': 40}
        rb = [(c.topic, t, ar.deserialize(raw, c.msgtype)) for c, t, raw in ar.messages()]
    assert len(rb) == 80
    for (t1, n1, m1), (t2, n2, m2), (t3, n3, m3) in zip(ours, theirs, rb):
        assert t1 == t2 == t3 and n1 == n2 == n3
        if t1 == '/chatter':
            assert m1.data == m2.data == m3.data
        else:
            assert m1.pose.position.x == m2.pose.position.x == m3.pose.position.x
            assert m1.header.frame_id == m2.header.frame_id == m3.header.frame_id == 'world'
    assert [m.data for t, _, m in ours if t == '/chatter'] == [f'hello {i}' for i in range(40)]


def test_reader_topics_and_filter(tmp_path):
    _write_sample(tmp_path / 'b', n=10)
    r = open_bag(tmp_path / 'b' / 'b.mcap')
    assert r.complete and r.topics() == {'/flap/pose': 'geometry_msgs/msg/PoseStamped', '/chatter': 'std_msgs/msg/String'}
    assert r.topic_info()['/chatter'].message_count == 10
    xs = [m.pose.position.x for _, _, m in r.messages('/flap/pose')]
    assert xs == [0.5 * i for i in range(10)]
    assert not r.truncated


def test_write_serialized_and_qos_profiles(tmp_path):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    from flap_msgs_py.contract import qos_profile
    with BagWriter(tmp_path / 'b') as w:
        for i in range(5):
            w.write_serialized('/raw', 'std_msgs/String', serialize_message(String(data=str(i))), i,
                               offered_qos=[qos_profile('sensor'), qos_profile('reliable')])
    r = open_bag(tmp_path / 'b')
    assert [m.data for _, _, m in r.messages()] == ['0', '1', '2', '3', '4']
    qos = r.topic_info()['/raw'].offered_qos_profiles
    assert [q['reliability'] for q in qos] == ['best_effort', 'reliable']


def test_time_bounded_chunks(tmp_path):
    import time
    from mcap.reader import make_reader
    from std_msgs.msg import String
    with BagWriter(tmp_path / 'b', chunk_period_s=0.05) as w:
        for i in range(6):
            w.write('/c', String(data=str(i)), i)
            time.sleep(0.06)
    with open(w.path, 'rb') as f:
        chunks = make_reader(f).get_summary().statistics.chunk_count
    assert chunks >= 3   # one big chunk would be 1


def test_errors_never_lose_data(tmp_path):
    from std_msgs.msg import Bool, String
    _write_sample(tmp_path / 'b', n=3)
    before = (tmp_path / 'b' / 'b.mcap').read_bytes()
    with pytest.raises(BagError, match='already exists'):
        BagWriter(tmp_path / 'b')
    assert (tmp_path / 'b' / 'b.mcap').read_bytes() == before
    with BagWriter(tmp_path / 'c') as w:
        w.write('/x', String(data='a'), 1)
        with pytest.raises(BagError, match='already holds std_msgs/msg/String'):
            w.write('/x', Bool(data=True), 2)
        with pytest.raises(BagError, match='absolute'):
            w.write('relative', String(data='a'), 1)
        with pytest.raises(BagError, match='negative time'):
            w.write('/x', String(data='a'), -1)
    assert open_bag(tmp_path / 'c').count() == {'/x': 1}


def test_garbage_empty_and_missing_files(tmp_path):
    (tmp_path / 'g.mcap').write_bytes(b'not an mcap file at all' * 5)
    with pytest.raises(BagError, match='not an MCAP file'):
        open_bag(tmp_path / 'g.mcap')
    (tmp_path / 'e.mcap').write_bytes(b'')
    with pytest.raises(BagError, match='empty'):
        open_bag(tmp_path / 'e.mcap')
    with pytest.raises(BagError, match='no such'):
        open_bag(tmp_path / 'missing')
    (tmp_path / 'empty_dir').mkdir()
    with pytest.raises(BagError, match='expected one .mcap'):
        open_bag(tmp_path / 'empty_dir')


def test_corrupt_middle_of_complete_file_is_an_error(tmp_path):
    from std_msgs.msg import String
    with BagWriter(tmp_path / 'b', chunk_size_bytes=2048) as w:
        for i in range(2000):
            w.write('/c', String(data=f'message number {i}'), i)
    from mcap.reader import make_reader
    with open(w.path, 'rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    chunk = chunks[len(chunks) // 2]
    data = bytearray(w.path.read_bytes())
    mid = chunk.chunk_start_offset + chunk.chunk_length - chunk.compressed_size // 2   # inside the compressed data
    data[mid:mid + 16] = bytes(16)
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    with pytest.raises(BagError, match='corrupt'):
        list(open_bag(bad).messages())


def test_truncated_file_reads_up_to_last_complete_chunk(tmp_path):
    from std_msgs.msg import String
    w = BagWriter(tmp_path / 'b', chunk_size_bytes=4096)
    for i in range(3000):
        w.write('/c', String(data=f'hello {i:05d}'), i)
    w.flush()                      # as a killed writer leaves it: chunks, no summary, no metadata.yaml
    data = w.path.read_bytes()
    previous = -1
    for frac in (0.1, 0.35, 0.6, 0.85, 0.999):
        cut = tmp_path / f'cut{frac}.mcap'
        cut.write_bytes(data[:int(len(data) * frac)])
        r = open_bag(cut)
        assert not r.complete
        got = [m.data for _, _, m in r.messages()]
        assert r.truncated
        assert got == [f'hello {i:05d}' for i in range(len(got))]      # a prefix, nothing garbled
        assert len(got) >= previous
        assert len(got) >= frac * 3000 - 400                          # at most ~one chunk lost
        previous = len(got)
    w.close()


def test_recover_bag_makes_a_killed_bag_complete_for_rosbags(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    from std_msgs.msg import String
    folder = tmp_path / 'killed'
    w = BagWriter(folder, chunk_size_bytes=1024)
    for i in range(500):
        w.write('/c', String(data=str(i)), 1000 + i)
    w.flush()
    data = w.path.read_bytes()
    w.close()
    (folder / 'metadata.yaml').unlink()
    w.path.write_bytes(data[:len(data) // 2])
    readable = sum(1 for _ in open_bag(folder).messages())
    assert 0 < readable < 500
    done = recover_bag(folder)
    assert done.folder == folder and done.messages == readable and done.truncated and not done.skipped
    assert (folder / 'killed.mcap.incomplete').read_bytes() == data[:len(data) // 2]   # original kept
    info = yaml.safe_load((folder / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == readable
    assert info['custom_data']['recovered_messages'] == str(readable)
    with AnyReader([folder], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as ar:
        assert ar.message_count == readable
        got = [ar.deserialize(raw, c.msgtype).data for c, _, raw in ar.messages()]
    assert got == [str(i) for i in range(readable)]


def test_recovered_bag_keeps_its_run_metadata(tmp_path):
    """What flew (the flap_run metadata record) survives recovery: in the MCAP, read back with the mcap
    library's reader, and in metadata.yaml's custom_data."""
    from mcap.reader import make_reader
    from std_msgs.msg import String
    from flap_msgs_py.run_metadata import RECORD_NAME, run_metadata
    folder = tmp_path / 'killed'
    w = BagWriter(folder, chunk_size_bytes=1024, run_metadata=run_metadata('test', task='hover', seed=7))
    for i in range(500):
        w.write('/c', String(data=str(i)), 1000 + i)
    w.flush()
    data = w.path.read_bytes()
    w.close()
    (folder / 'metadata.yaml').unlink()
    w.path.write_bytes(data[:len(data) // 2])
    recover_bag(folder)
    with open(folder / 'killed.mcap', 'rb') as f:
        records = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert RECORD_NAME in records and records[RECORD_NAME]['task'] == 'hover', records
    info = yaml.safe_load((folder / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['custom_data']['task'] == 'hover' and info['custom_data']['recovered_from'] == 'killed.mcap.incomplete'


def _killed_bag_and_chunks(folder, n=2000):
    """A bag as a killed writer leaves it (chunks, no summary) and its chunks' (offset, length, messages),
    the messages of each chunk counted through the complete file's summary."""
    from mcap.reader import make_reader
    from std_msgs.msg import String
    w = BagWriter(folder, chunk_size_bytes=2048, chunk_period_s=None)
    for i in range(n):
        w.write('/c', String(data=f'message number {i}'), 1000 + i)
    w.flush()
    data = bytearray(w.path.read_bytes())
    w.close()
    with open(w.path, 'rb') as f:
        r = make_reader(f)
        chunks = [(c.chunk_start_offset, c.chunk_length,
                   sum(1 for _ in r.iter_messages(starting_at=c.message_start_time, ending_at=c.message_end_time)))
                  for c in r.get_summary().chunk_indexes]
    (folder / 'metadata.yaml').unlink()
    return w.path, data, chunks


@pytest.mark.parametrize('where', ['compressed data', 'length field'])
def test_recover_skips_a_damaged_chunk_and_keeps_the_later_ones(tmp_path, where):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    folder = tmp_path / 'killed'
    path, data, chunks = _killed_bag_and_chunks(folder)
    assert len(chunks) >= 6
    start, length, _ = chunks[2]
    cut = chunks[-1][0] + chunks[-1][1] // 2          # killed inside the last chunk
    damaged = bytearray(data[:cut])
    at = start + length // 2 if where == 'compressed data' else start + 1 + 5    # a high byte of the uint64 length
    damaged[at] ^= 0xFF
    path.write_bytes(bytes(damaged))
    per_chunk = [n for _, _, n in chunks]
    assert sum(per_chunk) == 2000
    expected = sum(per_chunk[:-1]) - per_chunk[2]     # all but the damaged chunk and the cut-off last one
    reader = open_bag(folder)
    got = [int(m.data.split()[-1]) for _, _, m in reader.messages()]
    assert len(reader.skipped) == 1 and reader.truncated
    done = recover_bag(folder)
    assert done.messages == len(got) == expected, (done.messages, expected)
    lost = set(range(2000)) - set(got)
    assert min(lost) == sum(per_chunk[:2]) and len(lost) == 2000 - expected    # chunk 2 and the tail only
    [skip] = done.skipped
    assert skip.start == start and skip.end > start + length
    assert skip.messages == (per_chunk[2] if where == 'compressed data' else None)
    lines = done.report()
    assert lines[0] == f'recovered {expected} messages into {folder} (the incomplete tail was dropped)'
    assert lines[1].startswith(f'skipped bytes {start}..') and len(lines) == 2
    info = yaml.safe_load((folder / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == expected and info['custom_data']['recovered_skipped'] == lines[1]
    with AnyReader([folder], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as ar:
        assert ar.message_count == expected


def test_flap_bag_recover_says_what_it_skipped(tmp_path, capsys):
    from flap_tools.cli import main
    path, data, chunks = _killed_bag_and_chunks(tmp_path / 'k')
    start, length, _ = chunks[1]
    data[start + length // 2] ^= 0x01
    path.write_bytes(bytes(data[:chunks[-1][0] + 3]))
    assert main(['bag', 'recover', str(tmp_path / 'k')]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith('flap bag recover: recovered ') and out[1].startswith(f'flap bag recover: skipped bytes {start}..')
    assert 'State:        complete' in out


def test_bench_bag_runs_and_prints_every_row(capsys):
    from flap_tools.cli import main
    assert main(['bench', 'bag', '--messages', '200']) == 0
    out = capsys.readouterr().out
    for t in ('sensor_msgs/msg/Imu', 'geometry_msgs/msg/PoseStamped', 'sensor_msgs/msg/JointState'):
        assert t in out
    assert out.count('BagWriter.write') == 3 and out.count('baseline: raw mcap') == 3
    assert out.count('baseline: mcap_ros2') == 3


def test_every_contract_type_decodes_from_its_own_schema(tmp_path):
    """mcap_ros2 and rosbags decode each contract type using only the schema text in the file."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    from flap_msgs_py.bag import message_class
    from flap_msgs_py.contract import ALL_TOPICS
    with BagWriter(tmp_path / 'all') as w:
        for i, topic in enumerate(ALL_TOPICS):
            msg = message_class(topic.type)()
            if hasattr(msg, 'header'):
                msg.header.frame_id = f'frame_{i}'
                msg.header.stamp.sec = i
            w.write(topic.name, msg, i)
    with open(w.path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = {ch.topic: (schema, msg) for schema, ch, _, msg in reader.iter_decoded_messages()}
    assert set(decoded) == {t.name for t in ALL_TOPICS}
    for i, topic in enumerate(ALL_TOPICS):
        schema, msg = decoded[topic.name]
        store = get_typestore(Stores.EMPTY)             # nothing known but what the file says
        store.register(get_types_from_msg(schema.data.decode(), schema.name))
        raw = next(d for t, _, _, d in open_bag(w.path).raw_messages(topic.name))
        theirs = store.deserialize_cdr(raw, schema.name)
        if hasattr(msg, 'header'):
            assert msg.header.frame_id == theirs.header.frame_id == f'frame_{i}'
            assert msg.header.stamp.sec == theirs.header.stamp.sec == i


def test_flap_bag_info_and_recover(tmp_path, capsys):
    from std_msgs.msg import String
    from flap_tools.cli import main
    w = BagWriter(tmp_path / 'k', chunk_size_bytes=1024)
    for i in range(300):
        w.write('/c', String(data=str(i)), i)
    w.flush()
    data = w.path.read_bytes()
    w.close()
    (tmp_path / 'k' / 'metadata.yaml').unlink()
    w.path.write_bytes(data[:len(data) // 2])
    assert main(['bag', 'info', str(tmp_path / 'k')]) == 0
    out = capsys.readouterr().out
    assert 'INCOMPLETE' in out and '/c  std_msgs/msg/String' in out
    assert main(['bag', 'recover', str(tmp_path / 'k')]) == 0
    out = capsys.readouterr().out
    assert 'State:        complete' in out and 'Metadata:     metadata.yaml' in out
    assert main(['bag', 'info', str(tmp_path / 'nothing')]) == 2
    assert 'no such bag folder' in capsys.readouterr().err


def test_same_messages_give_byte_identical_bags(tmp_path):
    """Deterministic runs (embedded runner) can compare bag files byte for byte (size-only chunks)."""
    from sensor_msgs.msg import JointState
    for name in ('a', 'b'):
        with BagWriter(tmp_path / name, name='run', chunk_size_bytes=4096, chunk_period_s=None) as w:
            for i in range(200):
                w.write('/flap/pose', _pose(i), 1000 * i)
                w.write('/flap/actuators/command', JointState(name=['rudder'], position=[0.01 * i]), 1000 * i + 1)
    a, b = tmp_path / 'a', tmp_path / 'b'
    assert (a / 'run.mcap').read_bytes() == (b / 'run.mcap').read_bytes()
    assert (a / 'metadata.yaml').read_text() == (b / 'metadata.yaml').read_text()
    from mcap.reader import make_reader
    with open(a / 'run.mcap', 'rb') as f:
        assert make_reader(f).get_summary().statistics.chunk_count > 3      # several chunks, same cuts


def test_background_writer_gives_the_same_bag_as_bagwriter(tmp_path):
    """BackgroundBagWriter (the embedded runner's: MCAP writing in a child process, fed in batches)
    writes the same file as BagWriter from the same messages (size-only chunks), metadata.yaml
    included; QoS given as profiles reaches the bag; an existing bag is refused at construction."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    from flap_msgs_py.bag import BackgroundBagWriter
    from flap_msgs_py.contract import qos_profile
    for name, cls, kw in (('a', BagWriter, {}), ('b', BackgroundBagWriter, {'batch': 7})):
        with cls(tmp_path / name, name='run', chunk_size_bytes=4096, chunk_period_s=None, **kw) as w:
            for i in range(300):
                w.write('/flap/pose', _pose(i), 1000 * i)
                w.write_serialized('/raw', 'std_msgs/String', serialize_message(String(data=str(i))), 1000 * i + 1,
                                   offered_qos=[qos_profile('sensor')])
            counts = w.topic_counts()
        assert counts == {'/flap/pose': 300, '/raw': 300}
    a, b = tmp_path / 'a', tmp_path / 'b'
    assert (a / 'run.mcap').read_bytes() == (b / 'run.mcap').read_bytes()
    assert (a / 'metadata.yaml').read_text() == (b / 'metadata.yaml').read_text()
    r = open_bag(b)
    assert r.complete and [m.data for _, _, m in r.messages('/raw')][-1] == '299'
    assert r.topic_info()['/raw'].offered_qos_profiles[0]['reliability'] == 'best_effort'
    with pytest.raises(BagError, match='already exists'):
        BackgroundBagWriter(b, name='run')
