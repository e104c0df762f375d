"""The study machinery: one case = one fixed-body simulation; many cases run in parallel.

A `CaseSpec` says what to simulate (robot, strip-velocity convention, flapping frequency, wing
biases, rudder, free flow in world, how long to settle and to average). `simulate_case` runs it in
the simulator's fixed-body mode and returns a `CaseResult`: the time series of the averaging window
(whole cycles) of the stroke, the passive pitch deviations, the total aerodynamic wrench on the body
(body frame, about the robot's centre of mass), each surface's wrench, the induced velocity and the wake delay.
`run_cases` spreads cases over worker processes with a tqdm progress bar.
"""
from __future__ import annotations

import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context

import numpy as np


@dataclass(frozen=True)
class CaseSpec:
    """One fixed-body simulation.

    freq_hz: flapping frequency (Hz). bias_left_rad / bias_right_rad: wing equilibrium pitch (rad,
    positive = dorsal). rudder_rad: rudder angle (rad; None = leave at its default). wind_world_mps:
    free flow in world frame (m/s; the body is held upright at the identity attitude, so world and
    body axes coincide). settle_s: discarded; average_s: whole cycles averaged; record_s: last part
    kept for the MCAP. strip_velocity: 'strip_point' | 'wing_com_plus_offset'. wake_history_s: the
    wake-delay history of the case (s; the longer of this and config/aero.yaml's); wake_settle_cycles:
    settling goes on, in whole cycles, until the wake has reached the tails this many cycles before
    the averaging window (0: no such wait; never longer than wake_history_s).
    """

    study: str
    index: int
    label: str
    robot: str
    strip_velocity: str
    freq_hz: float
    settle_s: float
    average_s: float
    record_s: float = 0.0
    bias_left_rad: float = 0.0
    bias_right_rad: float = 0.0
    rudder_rad: float | None = None
    wind_world_mps: tuple = (0.0, 0.0, 0.0)
    params: dict = field(default_factory=dict)  # extra case values echoed into the CSV row
    components: bool = False                    # also record the force split by blade-element term
    wake_history_s: float = 0.0
    wake_settle_cycles: int = 0


@dataclass
class CaseResult:
    """Time series of one case over its averaging window (whole cycles).

    t_s (n,): time since the case's start (s). stroke_rad: {drive: (n,)}. pitch_dev_rad: {wing: (n,)}
    pitch minus its bias (rad). force_N, torque_Nm (n, 3): total aerodynamic wrench on the robot in
    the body frame (FLU) about the robot's centre of mass. surface_force_N: {surface: (n, 3)} body frame.
    induced_mps (n, 3): induced velocity at the wings' disk, world frame; delay_s (n,): wake delay
    to the tails (nan where the robot has none). record: {name: (m,) or (m, k)} last record_s at
    the step rate for the MCAP (keys t_s, joints {name: (m,)}, force_N, torque_Nm, induced_mps).
    pitch_drive: {hinge joint: crank} that drives each pitching wing; tails: receiving surfaces.
    at_stop: {hinge joint: (n,) bool} the hinge at or past a stopper (outside its joint range, where
    MuJoCo's limit acts); stop_rad: {hinge joint: stopper half-range about the bias, rad}.
    surface_components_N: {surface: {translational|rotational|added_mass: (n, 3)}} body frame (with
    components). settle_s: the settling actually run (spec.settle_s or longer, see wake_settle_cycles).
    """

    spec: CaseSpec
    dt_s: float
    t_s: np.ndarray
    stroke_rad: dict
    pitch_dev_rad: dict
    force_N: np.ndarray
    torque_Nm: np.ndarray
    surface_force_N: dict
    induced_mps: np.ndarray
    delay_s: np.ndarray
    record: dict
    wall_s: float = 0.0
    pitch_drive: dict = field(default_factory=dict)  # {hinge joint: crank name driving it}
    tails: tuple = ()                                # names of the induced-flow receivers
    pitch_sign: dict = field(default_factory=dict)  # {hinge joint: +-1}, see harness.pitch_signs
    components_N: dict = field(default_factory=dict)  # {translational|rotational|added_mass: (n, 3)} body
    at_stop: dict = field(default_factory=dict)
    stop_rad: dict = field(default_factory=dict)
    surface_components_N: dict = field(default_factory=dict)
    settle_s: float = 0.0
    surface_hinge: dict = field(default_factory=dict)   # {surface: its body's passive hinge joint}


def default_jobs() -> int:
    """Worker processes: one per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class CaseFailure:
    """A case whose simulation ended early (non-finite or runaway state): spec and the reason."""

    spec: CaseSpec
    reason: str


def _run_one(spec: CaseSpec):
    from .harness import CaseError, simulate_case
    try:
        return simulate_case(spec)
    except CaseError as exc:
        return CaseFailure(spec, str(exc))


def run_cases(specs: list[CaseSpec], jobs: int | None = None, progress: bool = True,
              desc: str = 'study') -> list:
    """Run every case (in worker processes when jobs > 1); returns, in spec order, a CaseResult or,
    for a case whose simulation ended early, a CaseFailure (the others still run)."""
    from tqdm import tqdm

    jobs = default_jobs() if jobs is None else max(1, int(jobs))
    results: list[CaseResult | None] = [None] * len(specs)
    bar = tqdm(total=len(specs), desc=desc, unit='case', disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    try:
        if jobs == 1 or len(specs) == 1:
            for i, spec in enumerate(specs):
                results[i] = _run_one(spec)
                bar.update(1)
        else:
            # spawn: fresh interpreters, no MuJoCo state inherited across a fork
            with ProcessPoolExecutor(max_workers=min(jobs, len(specs)), mp_context=get_context('spawn')) as pool:
                futures = {pool.submit(_run_one, spec): i for i, spec in enumerate(specs)}
                for fut in as_completed(futures):
                    results[futures[fut]] = fut.result()
                    bar.update(1)
    finally:
        bar.close()
    return results  # type: ignore[return-value]
