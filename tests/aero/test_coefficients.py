"""Coefficient models (docs/model.md section 2, Coefficients) and aerodynamic parameters from config."""
import math

import numpy as np
import pytest

from flap_msgs_py.config import ConfigError
from flap_sim.aero import Dickinson1999, Lee2016, load_aero_params, model_from_name, rotational_coefficient

ANGLES_DEG = [0, 15, 30, 45, 60, 90]
DICKINSON_CL = [0.0270, 0.8865, 1.5456, 1.8046, 1.5850, 0.1010]
DICKINSON_CD = [0.3927, 0.4708, 0.9526, 1.7037, 2.5152, 3.4609]


def test_dickinson_values_at_listed_angles():
    c_l, c_d = Dickinson1999().coefficients(np.radians(ANGLES_DEG))
    np.testing.assert_allclose(c_l, DICKINSON_CL, atol=1e-4)
    np.testing.assert_allclose(c_d, DICKINSON_CD, atol=1e-4)


def test_lee_at_re_7000():
    m = Lee2016(re=7000)
    assert m.A_L == pytest.approx(1.878, abs=5e-4)
    assert m.A_D == pytest.approx(1.753, abs=5e-4)
    assert m.C_D0 == pytest.approx(0.0431, abs=5e-5)
    c_l, c_d = m.coefficients(math.radians(45))
    assert c_l == pytest.approx(m.A_L)
    assert c_d == pytest.approx(m.C_D0 + m.A_D)
    assert m.coefficients(0.0) == pytest.approx((0.0, m.C_D0))


def test_lee_depends_on_reynolds_number():
    assert Lee2016(re=1000).A_L < Lee2016(re=7000).A_L < Lee2016(re=1e5).A_L


@pytest.mark.parametrize('model', [Lee2016(), Dickinson1999()])
def test_mirror_past_90_degrees(model):
    a = np.radians([100.0, 120.0, 150.0, 179.0])
    c_l, c_d = model.coefficients(a)
    c_l_m, c_d_m = model.coefficients(math.pi - a)
    np.testing.assert_allclose(c_l, -c_l_m, rtol=1e-12)
    np.testing.assert_allclose(c_d, c_d_m, rtol=1e-12)


def test_rotational_coefficient_and_names():
    assert rotational_coefficient(0.0) == pytest.approx(0.75 * math.pi)
    assert rotational_coefficient(0.25) == pytest.approx(0.5 * math.pi)
    assert isinstance(model_from_name('dickinson1999'), Dickinson1999)
    assert model_from_name('lee2016', re=3000).re == 3000
    with pytest.raises(ValueError, match='lee2016'):
        model_from_name('nope')


def test_bad_config_names_key_and_fix(tmp_path):
    src = (load_aero_params.__globals__['config_path']('aero.yaml')).read_text()
    bad = tmp_path / 'aero.yaml'
    bad.write_text(src.replace('strip_velocity: strip_point', 'strip_velocity: com'))
    with pytest.raises(ConfigError, match=r"strip_velocity.*Fix"):
        load_aero_params(bad)
    bad.write_text(src.replace('rho: 1.29 kg/m^3', 'rho: 1.29 m'))
    with pytest.raises(ConfigError, match=r"aero\.rho.*wrong unit"):
        load_aero_params(bad)
