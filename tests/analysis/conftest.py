"""Fixtures of the analysis tests: a synthetic bag with known errors (written once per session)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import synthetic  # noqa: E402


@pytest.fixture(scope='session')
def synthetic_bag(tmp_path_factory) -> Path:
    """Folder of the synthetic bag (see synthetic.py for its known values)."""
    return synthetic.write_synthetic_bag(tmp_path_factory.mktemp('syn') / 'syn')


@pytest.fixture(scope='session')
def flight_logs(reference_dir) -> list[Path]:
    """The three real flights (tau1, tau2, tau3)."""
    logs = sorted((reference_dir / 'flight_logs').glob('attitude_hold_tau*.mat'))
    assert len(logs) == 3, f'expected three flight logs in {reference_dir / "flight_logs"}'
    return logs


@pytest.fixture(scope='session')
def imported_tau3(flight_logs, tmp_path_factory) -> Path:
    """The tau3 flight imported into a bag folder."""
    from flap_tools.flight_import import import_flight
    out = tmp_path_factory.mktemp('imp') / 'tau3'
    import_flight([p for p in flight_logs if 'tau3' in p.name][0], out)
    return out
