"""Topic rates, missing messages and events of a bag, on each message's sample time.

The time of a message is its sample time read from the CDR bytes (`sample_time_offset`): the header
stamp, /clock's clock field, a MarkerArray's first marker stamp, rcl_interfaces/Log's stamp; the log
time only where a type has none of these. Log times of a ROS-graph bag are the recorder's receipt
times on the /clock it has seen, which bunch up and spread out with DDS delivery; the stamps are
what the simulator and the controllers used.

Periodic topics are measured against their expected rate (config/analysis.yaml rates.expected:
the sim and control configs of the run, with the scenario's publish overrides and the run's
parameter overrides from its run metadata); a gap longer than missing_factor expected periods
counts round(gap / period) - 1 missing messages. Messages that share a stamp count once, as many
per stamp as the topic has publishers (the offered QoS profiles the bag lists for it); only more
than that are reported as duplicates. Event topics (rates.events: status, diagnostics, logs) are
counted (on their log times) with the diagnostic levels they carry, not given a rate.
"""
from __future__ import annotations

import fnmatch
import struct
from functools import lru_cache

import numpy as np

from flap_msgs_py.conversions import NS_PER_S

DIAGNOSTIC_LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}
_TIME_TYPES = ('std_msgs/Header', 'builtin_interfaces/Time')
_ENCAPSULATION_BYTES = 4      # CDR encapsulation header before the payload
_SEQUENCE_LENGTH_BYTES = 4


@lru_cache(maxsize=256)
def sample_time_offset(type_name: str) -> int | None:
    """Byte offset of a message type's sample time (int32 sec, uint32 nanosec) in its CDR bytes, or None.

    A type whose first field is a std_msgs/Header or a builtin_interfaces/Time has it at the payload's
    start; one whose first field is a sequence of such types (MarkerArray) has it after the length."""
    from flap_msgs_py.bag import BagError, message_class
    try:
        fields = list(message_class(type_name).get_fields_and_field_types().values())
    except (BagError, AttributeError):
        return None
    if not fields:
        return None
    first = fields[0]
    if first in _TIME_TYPES:
        return _ENCAPSULATION_BYTES
    if first.startswith('sequence<') and first.endswith('>'):
        inner = first[len('sequence<'):-1]
        if inner.count('/') == 1:
            pkg, name = inner.split('/')
            inner = f'{pkg}/msg/{name}'
        if inner != type_name and sample_time_offset(inner) == _ENCAPSULATION_BYTES:
            return _ENCAPSULATION_BYTES + _SEQUENCE_LENGTH_BYTES
    return None


def sample_time_ns(data: bytes, offset: int | None, log_ns: int) -> int:
    """The sample time (ns) at `offset` in CDR bytes; log_ns when there is none (an empty sequence)."""
    if offset is None or len(data) < offset + 8:
        return log_ns
    endian = '<' if data[1] & 1 else '>'
    if offset > _ENCAPSULATION_BYTES:      # a sequence: its length first
        (n,) = struct.unpack_from(endian + 'I', data, _ENCAPSULATION_BYTES)
        if n == 0:
            return log_ns
    sec, nsec = struct.unpack_from(endian + 'iI', data, offset)
    return sec * NS_PER_S + nsec


# ---------------------------------------------------------------- expected rates
def _sim_settings(meta: dict) -> dict:
    from flap_sim.scenario import load_sim_settings, scenario_from_dict
    sc = meta.get('scenario')
    scenario = None
    if isinstance(sc, dict):
        try:
            scenario = scenario_from_dict(sc)
        except Exception:   # noqa: BLE001 - a scenario this version cannot read: defaults
            scenario = None
    return load_sim_settings(scenario=scenario)


def _control_params(node: str, meta: dict) -> dict:
    from flap_control.params import SCHEMAS, load_node_params
    over = ((meta.get('parameter_overrides') or {}).get(node) or {})
    over = {k: v for k, v in over.items() if k in SCHEMAS.get(node, {})}
    try:
        return load_node_params(node, overrides=over or None)
    except Exception:   # noqa: BLE001 - overrides this version rejects: the file's values
        return load_node_params(node)


def _resolve_one(ref: str, meta: dict, cache: dict) -> float | None:
    """Rate in Hz of one reference (sim.a.b in Hz, control.node.key a period in s); None when 0/absent."""
    head, _, rest = ref.strip().partition('.')
    if head == 'sim':
        if 'sim' not in cache:
            cache['sim'] = _sim_settings(meta)
        v = cache['sim']
        for k in rest.split('.'):
            v = v[k]
        return float(v) if float(v) > 0 else None
    if head == 'control':
        node, _, key = rest.partition('.')
        if node not in cache:
            cache[node] = _control_params(node, meta)
        period = float(cache[node][key])
        return 1.0 / period if period > 0 else None
    raise ValueError(f'config/analysis.yaml rates.expected: {ref!r}: expected sim.<key> or control.<node>.<key>')


def expected_rate(topic: str, meta: dict, expected: dict, cache: dict | None = None) -> tuple[float | None, str]:
    """(Hz, the reference it came from) of a topic in a simulator run; (None, why) where none applies."""
    if meta.get('source', 'simulation') != 'simulation' or not meta:
        return None, 'median stamp gap (no simulator run metadata)'
    ref = expected.get(topic)
    if ref is None:
        ref = next((v for k, v in expected.items() if fnmatch.fnmatchcase(topic, k)), None)
    if ref is None:
        return None, 'median stamp gap (no expected rate in config/analysis.yaml)'
    cache = {} if cache is None else cache
    for alt in ref.split(' or '):
        try:
            hz = _resolve_one(alt, meta, cache)
        except (KeyError, TypeError):
            continue
        if hz is not None:
            return hz, alt.strip()
    return None, f'median stamp gap ({ref} is 0 or not set)'


# ---------------------------------------------------------------- statistics
def periodic_stats(stamps_ns: np.ndarray, expected_hz: float | None, missing_factor: float,
                   publishers: int = 1) -> dict:
    """Rate statistics of one topic's sample times (ns) against expected_hz (None: the median gap).

    Returns {'kind': 'periodic', 'count', 'stamps' (distinct), 'rate_hz' ((stamps - 1) / span),
    'expected_rate_hz', 'rate_error' (rate / expected - 1), 'missing', 'missing_gaps',
    'largest_gap_ms', 'p99_gap_ms', 'duplicates' (messages beyond `publishers` per stamp),
    'first_s', 'last_s'}."""
    s = np.sort(np.asarray(stamps_ns, dtype=np.int64))
    u, per = np.unique(s, return_counts=True)
    out = {'kind': 'periodic', 'count': int(s.size), 'stamps': int(u.size), 'rate_hz': None,
           'expected_rate_hz': expected_hz, 'rate_error': None, 'missing': 0, 'missing_gaps': 0,
           'largest_gap_ms': None, 'p99_gap_ms': None,
           'duplicates': int(np.sum(np.maximum(per - max(1, publishers), 0))),
           'first_s': float(u[0]) / NS_PER_S if u.size else None,
           'last_s': float(u[-1]) / NS_PER_S if u.size else None}
    if u.size < 2:
        return out
    gaps = np.diff(u).astype(float) / NS_PER_S
    span = float(u[-1] - u[0]) / NS_PER_S
    out['rate_hz'] = (u.size - 1) / span
    out['largest_gap_ms'] = float(gaps.max()) * 1e3
    out['p99_gap_ms'] = float(np.percentile(gaps, 99)) * 1e3
    period = 1.0 / expected_hz if expected_hz else float(np.median(gaps))
    if expected_hz:
        out['rate_error'] = out['rate_hz'] / expected_hz - 1.0
    big = gaps[gaps > missing_factor * period]
    out['missing_gaps'] = int(big.size)
    out['missing'] = int(np.sum(np.maximum(np.round(big / period) - 1, 0)))
    return out


def event_stats(stamps_ns: np.ndarray, levels: dict | None = None) -> dict:
    """{'kind': 'event', 'count', 'first_s', 'last_s', 'levels': {level name: statuses}}."""
    s = np.sort(np.asarray(stamps_ns, dtype=np.int64))
    return {'kind': 'event', 'count': int(s.size), 'first_s': float(s[0]) / NS_PER_S if s.size else None,
            'last_s': float(s[-1]) / NS_PER_S if s.size else None, 'levels': dict(levels or {})}


def is_event_topic(topic: str, events) -> bool:
    return any(fnmatch.fnmatchcase(topic, p) for p in events)


def topic_rates(run, cfg: dict) -> dict:
    """{topic: periodic_stats or event_stats} of a RunData (flap_tools.analysis.runlog) with times
    in s from the bag's first log time; cfg: config/analysis.yaml's rates section."""
    meta = run.run_metadata or {}
    cache: dict = {}
    out = {}
    for topic in sorted(run.stamps_ns):
        if is_event_topic(topic, cfg['events']):    # on log times: a log's stamps may be wall time
            out[topic] = event_stats(run.times_ns[topic] - run.t0_ns, run.diagnostic_levels.get(topic))
            continue
        st = run.stamps_ns[topic] - run.t0_ns
        hz, source = expected_rate(topic, meta, cfg['expected'], cache)
        several = any(fnmatch.fnmatchcase(topic, p) for p in cfg.get('several_per_stamp', ()))
        per_stamp = int(np.max(np.unique(st, return_counts=True)[1])) if several and st.size else 1
        r = periodic_stats(st, hz, cfg['missing_factor'], max(per_stamp, run.publishers.get(topic, 1)))
        r['expected_from'] = source
        out[topic] = r
    return out
