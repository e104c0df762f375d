"""Study outputs: DIR/NAME.csv (header row, SI units in the column names) and the study's MCAP
(DIR/NAME/NAME.mcap + metadata.yaml, ros2 bag layout, through flap_msgs_py.bag.BagWriter).

The MCAP lays the cases end to end in time (each case's last `record_cycles` cycles, a gap of
CASE_GAP_NS between cases) on the simulator's own topics (/flap/joint_states, /flap/aero/wrench,
/flap/induced_velocity), and announces each case on STUDY_CASES_TOPIC (diagnostic_msgs/DiagnosticArray,
one status per case whose key/values are the case's CSV row), so Foxglove or `flap analyze` can
step through them.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from flap_msgs_py import contract
from flap_msgs_py.conversions import make_joint_state, np_to_vector3, ns_to_stamp

STUDY_CASES_TOPIC = getattr(contract, 'STUDY_CASES', None)
STUDY_CASES_TOPIC = STUDY_CASES_TOPIC.name if STUDY_CASES_TOPIC is not None else '/flap/study/cases'
CASE_GAP_NS = 100_000_000  # 0.1 s of silence between cases in the bag timeline (layout only)


def write_csv(path: Path, columns: Sequence[str], rows: Iterable[dict]) -> Path:
    """CSV with a header row; floats written with repr precision; missing values empty."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for row in rows:
            w.writerow([_fmt(row.get(c)) for c in columns])
    return path


def _fmt(v) -> str:
    if v is None:
        return ''
    if isinstance(v, (float, np.floating)):
        return '' if not math.isfinite(float(v)) else f'{float(v):.9g}'
    return str(v)


def read_csv(path: Path) -> list[dict]:
    """Rows of a study CSV as dicts of str (for tests and re-plotting)."""
    with Path(path).open(newline='') as fh:
        return list(csv.DictReader(fh))


def _case_status(label: str, row: dict):
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
    st = DiagnosticStatus()
    st.level = DiagnosticStatus.OK
    st.name = label
    st.message = 'study case'
    st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in row.items()]
    return st


def write_study_bag(out_dir: Path, name: str, results: list, rows_by_case: dict) -> Path:
    """Write DIR/NAME/NAME.mcap: each case's recorded window, cases end to end. Returns the folder."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Vector3Stamped, WrenchStamped

    from flap_msgs_py.bag import BagWriter
    from flap_msgs_py.run_metadata import run_metadata

    folder = Path(out_dir) / name
    t_base = 0
    meta = run_metadata('flap study', source='simulation study (cases end to end)', study=name,
                        cases=[res.spec.label for res in results])
    with BagWriter(folder, name=name, overwrite=True, run_metadata=meta) as w:  # a rerun replaces the study's outputs
        for res in results:
            rec = res.record
            t_rel = np.asarray(rec.get('t_s', []), dtype=float)
            arr = DiagnosticArray()
            arr.header.stamp = ns_to_stamp(t_base)
            arr.status = [_case_status(res.spec.label, rows_by_case.get(res.spec.label, {}))]
            w.write(STUDY_CASES_TOPIC, arr, t_base, qos='reliable')
            if t_rel.size == 0:
                t_base += CASE_GAP_NS
                continue
            t0 = t_rel[0]
            joints = rec.get('joints', {})
            for k in range(t_rel.size):
                t_ns = t_base + int(round((t_rel[k] - t0) * 1e9))
                js = make_joint_state(t_ns, {n: v[k] for n, v in joints.items()})
                w.write(contract.JOINT_STATES.name, js, t_ns, qos='sensor')
                ws = WrenchStamped()
                ws.header.stamp = ns_to_stamp(t_ns)
                ws.header.frame_id = contract.FRAME_BODY
                ws.wrench.force = np_to_vector3(rec['force_N'][k])
                ws.wrench.torque = np_to_vector3(rec['torque_Nm'][k])
                w.write(contract.AERO_WRENCH.name, ws, t_ns, qos='sensor')
                if 'induced_mps' in rec:
                    vs = Vector3Stamped()
                    vs.header.stamp = ns_to_stamp(t_ns)
                    vs.header.frame_id = contract.FRAME_WORLD
                    vs.vector = np_to_vector3(rec['induced_mps'][k])
                    w.write(contract.INDUCED_VELOCITY.name, vs, t_ns, qos='sensor')
            t_base += int(round((t_rel[-1] - t0) * 1e9)) + CASE_GAP_NS
    return folder
