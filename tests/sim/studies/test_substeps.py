"""flap study substeps: its linearised hinge damping agrees with the kernel's rotational force."""
from __future__ import annotations

import numpy as np
import pytest

from flap_sim.aero.coefficients import rotational_coefficient
from flap_sim.studies.substeps import _simulator, linearised_hinge


def test_rotational_pitch_damping_matches_the_kernel_term():
    """The rotational force rho c^2 C_r |u_w| (pitch rate) dr acts at cop_rotational c behind the
    hinge, so its pitch damping is sum(cop_r c rho c^2 C_r |u_w| dr) over the wing's strips: the
    study's numerical derivative must give it (and a positive damping)."""
    sim = _simulator(None, 14.0, 2, True, 1.0)
    sim.run(40)                                        # mid-stroke, the wing moving
    lin = linearised_hinge(sim, 'pitch_LU', 'wing_LU', 1e-3, 1.0)
    s = sim.surface_names.index('wing_LU')
    sl = sim.aero_system.slices[s]
    res = sim.aero_system.evaluate(sim.kinematics, per_strip=True)
    u = np.linalg.norm(np.asarray(res.u_w)[0, sl], axis=1)
    g = sim.strip_geometry[s]
    p = sim.aero_params
    c = g.chord_m
    expected = float(np.sum(p.cop_rotational * c * p.rho_kg_m3 * c ** 2 * rotational_coefficient(p.x0_hat) * u
                            * g.width_m))
    assert expected > 0.0
    assert lin['D']['rotational'] == pytest.approx(expected, rel=1e-4)
    assert lin['I'] == pytest.approx(1.59e-6, rel=0.02)      # the wing about its leading edge
