"""The simulator's compiled wake (kinematics.wake_step / induced_velocity) equals the
reference classes WakeDelay / InducedFlow sample by sample."""
import math

import numpy as np

from flap_sim.aero import InducedFlow, WakeDelay
from flap_sim.kinematics import induced_velocity, wake_step


def test_compiled_wake_matches_wakedelay_and_inducedflow():
    dt, dist, cap, rho, s_d = 1e-3, 0.15, 1.0, 1.29, 0.0353
    ref = WakeDelay(dt, dist, cap)
    ind = InducedFlow(rho, s_d)
    n_cap = int(round(cap / dt)) + 1
    hist, speed, state, out, u = np.zeros((n_cap, 3)), np.zeros(n_cap), np.array([-1, 0], dtype=np.int64), np.zeros(3), np.zeros(3)
    rng = np.random.default_rng(4)
    seen_delayed = 0
    for k in range(2500):
        f = 10.0 + 8.0 * math.sin(k * 1e-3) if k > 20 else 0.0
        lift = np.array([0.01, -0.02, 0.3]) * (1.0 + math.sin(2 * math.pi * f * k * dt)) + 0.01 * rng.normal(size=3)
        if k % 500 == 7:
            lift[:] = 0.0
        induced_velocity(lift, rho, s_d, u)
        assert np.allclose(u, ind.velocity(lift), rtol=1e-12, atol=1e-15)
        ref.push(u, f)
        want_u, want_delay = ref.delayed()
        delay = wake_step(hist, speed, state, u, f, dt, dist, cap, out)
        assert (math.isinf(delay) and math.isinf(want_delay)) or math.isclose(delay, want_delay, rel_tol=1e-12)
        assert np.allclose(out, want_u, rtol=1e-9, atol=1e-12)     # mean summed in another order
        seen_delayed += bool(np.any(out != 0.0))
    assert seen_delayed > 1000           # the delayed branch was exercised, not only the empty one
