"""Actuator-disk induced velocity and the wake-delay history (docs/model.md section 3)."""
import math

import numpy as np
import pytest

from flap_sim.aero import InducedFlow, WakeDelay, load_aero_params

DT = 1e-3


def test_induced_velocity_magnitude_and_direction():
    p = load_aero_params()
    ind = InducedFlow.from_params(p)
    L = np.array([0.01, -0.02, 0.26])
    u = ind.velocity(L)
    assert np.linalg.norm(u) == pytest.approx(math.sqrt(np.linalg.norm(L) / (2 * 1.29 * 0.0353)), rel=1e-12)
    np.testing.assert_allclose(u / np.linalg.norm(u), -L / np.linalg.norm(L), rtol=1e-12)
    np.testing.assert_array_equal(ind.velocity(np.zeros(3)), np.zeros(3))
    batch = ind.velocity(np.stack([L, 4 * L, np.zeros(3)]))
    assert batch.shape == (3, 3)
    assert np.linalg.norm(batch[1]) == pytest.approx(2 * np.linalg.norm(u))   # sqrt law
    with pytest.raises(ValueError):
        InducedFlow(1.29, 0.0)


def ramp(t):
    """An induced velocity of about 2 m/s downwards whose direction drifts linearly in time."""
    return np.array([0.3 * t, 0.0, -2.0])


def test_delay_is_distance_over_cycle_mean_speed_and_returns_the_past():
    wake = WakeDelay(DT, 0.15, 1.0)
    f = 10.0
    n = 400
    for k in range(n):
        wake.push(ramp(k * DT), f)
    t_now = (n - 1) * DT
    period_n = int(round(1 / (f * DT)))
    speeds = [np.linalg.norm(ramp((n - 1 - j) * DT)) for j in range(period_n)]
    expected_delay = 0.15 / np.mean(speeds)
    u, delay = wake.delayed()
    assert delay == pytest.approx(expected_delay, rel=1e-12)
    assert 0.07 < delay < 0.08
    np.testing.assert_allclose(u, ramp(t_now - expected_delay), rtol=1e-9)   # linear signal: interpolation exact


def test_no_induced_flow_before_the_wake_arrives_or_beyond_the_history():
    wake = WakeDelay(DT, 0.15, 1.0)
    for k in range(50):                       # 50 ms recorded, delay 75 ms: not there yet
        wake.push(ramp(k * DT), 10.0)
    u, delay = wake.delayed()
    assert delay == pytest.approx(0.075, rel=0.01)
    np.testing.assert_array_equal(u, 0.0)
    slow = WakeDelay(DT, 0.15, 1.0)           # 0.1 m/s: delay 1.5 s > 1000 ms capacity
    for k in range(3000):
        slow.push(np.array([0.0, 0.0, -0.1]), 10.0)
    u, delay = slow.delayed()
    assert delay == pytest.approx(1.5)
    np.testing.assert_array_equal(u, 0.0)
    still = WakeDelay(DT, 0.15, 1.0)
    still.push(np.zeros(3), 10.0)
    assert still.delayed()[1] == math.inf and np.all(still.delayed()[0] == 0)


def flapping_wake(f, t):
    """|u_i| pulsing at twice the stroke frequency, growing with f (lift ~ f^2, u ~ sqrt(lift))."""
    return np.array([0.0, 0.0, -0.2 * f * abs(math.sin(2 * math.pi * f * t))])


def test_delay_follows_the_current_flapping_frequency():
    wake = WakeDelay(DT, 0.15, 1.0)
    t = 0.0
    delays = {}
    for f in (10.0, 15.0, 20.0):
        for _ in range(400):
            wake.push(flapping_wake(f, t), f)
            t += DT
        delays[f] = wake.delay_s()
        # cycle mean of 0.2 f |sin| over a period = 0.2 f 2/pi (sampled: within 1 %)
        assert delays[f] == pytest.approx(0.15 / (0.2 * f * 2 / math.pi), rel=0.01)
    assert delays[10.0] > delays[15.0] > delays[20.0]
    # falls with a diminishing rate
    assert delays[10.0] - delays[15.0] > delays[15.0] - delays[20.0]
    # the averaging window is the current period: the same history read at another frequency differs
    pulse = WakeDelay(DT, 0.15, 1.0)
    for k in range(300):
        pulse.push(flapping_wake(10.0, k * DT) + np.array([0, 0, -0.5]), 10.0)
    d_10 = pulse.delay_s()
    pulse.push(flapping_wake(10.0, 300 * DT) + np.array([0, 0, -0.5]), 7.0)
    assert pulse.delay_s() != pytest.approx(d_10, rel=1e-3)


def test_batched_wake_equals_single():
    fs = (9.0, 14.0)
    batch = WakeDelay(DT, 0.15, 1.0, batch=2)
    singles = [WakeDelay(DT, 0.15, 1.0) for _ in fs]
    for k in range(600):
        us = [flapping_wake(f, k * DT) + np.array([0.1 * f, 0, -1.0]) for f in fs]
        batch.push(np.stack(us), np.array(fs))
        for w, u, f in zip(singles, us, fs):
            w.push(u, f)
    ub, db = batch.delayed()
    for i, w in enumerate(singles):
        u, d = w.delayed()
        assert db[i] == pytest.approx(d, rel=1e-12)
        np.testing.assert_allclose(ub[i], u, rtol=1e-12)
    assert db[0] != pytest.approx(db[1])


def test_bad_arguments():
    with pytest.raises(ValueError, match='dt_s'):
        WakeDelay(0.0, 0.15)
    with pytest.raises(ValueError, match='capacity'):
        WakeDelay(DT, 0.15, 0.0)


@pytest.mark.parametrize('batch', [None, 2])
def test_cycle_mean_after_the_history_wrapped(batch):
    """Running sums give the plain mean of the last period's |u_i| also after many laps of the ring."""
    wake = WakeDelay(DT, 0.15, 0.2, batch=batch)       # 201 samples: wraps many times below
    rng = np.random.default_rng(1)
    speeds = []
    for k in range(2500):
        u = rng.normal(size=(3,) if batch is None else (batch, 3))
        speeds.append(np.linalg.norm(u, axis=-1))
        wake.push(u, 13.0 if batch is None else np.array([13.0, 4.0]))
    s = np.array(speeds)
    if batch is None:
        assert wake.mean_speed() == pytest.approx(s[-77:].mean(), rel=1e-9)        # round(1/(13 dt)) = 77
    else:
        np.testing.assert_allclose(wake.mean_speed(), [s[-77:, 0].mean(), s[-200:, 1].mean()], rtol=1e-9)
        # 4 Hz wants 250 samples; the 0.2 s history holds 200 of them
