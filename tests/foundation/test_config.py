"""The config loader rejects bad input with a message naming the file, the key and the fix."""
import pytest

from flap_msgs_py.config import CONFIG_DIR_VAR, ConfigError, Field, config_path, load_config

SCHEMA = {
    'mass_kg': Field(float, unit='kg', range=(0.0, 1.0)),
    'strips': Field(int, range=(1, 400)),
    'wing': {'span': Field(float, unit='m', range=(0.001, 1.0)),
             'stroke_amplitude': Field(float, unit='rad', range=(0, 3.2))},
    'coefficients': Field(str, choices=('lee2016', 'dickinson1999'), default='lee2016'),
}


def write(tmp_path, text):
    p = tmp_path / 'robot.yaml'
    p.write_text(text)
    return p


def test_valid_with_unit_conversion_and_default(tmp_path):
    p = write(tmp_path, 'mass_kg: 22 g\nstrips: 40\nwing: {span: 135.3 mm, stroke_amplitude: 45 deg}\n')
    cfg = load_config(p, SCHEMA)
    assert cfg['mass_kg'] == pytest.approx(0.022)
    assert cfg['wing']['span'] == pytest.approx(0.1353)
    assert cfg['wing']['stroke_amplitude'] == pytest.approx(0.7853981634)
    assert cfg['coefficients'] == 'lee2016'


def test_wrong_type(tmp_path):
    p = write(tmp_path, 'mass_kg: heavy\nstrips: 40\nwing: {span: 0.1, stroke_amplitude: 0.7}\n')
    with pytest.raises(ConfigError) as err:
        load_config(p, SCHEMA)
    msg = str(err.value)
    assert str(p) in msg and "'mass_kg'" in msg and 'expected a number in kg' in msg and 'Fix:' in msg


def test_integer_field_rejects_float(tmp_path):
    p = write(tmp_path, 'mass_kg: 0.02\nstrips: 40.5\nwing: {span: 0.1, stroke_amplitude: 0.7}\n')
    with pytest.raises(ConfigError, match=r"'strips': expected an integer"):
        load_config(p, SCHEMA)


def test_missing_key(tmp_path):
    p = write(tmp_path, 'mass_kg: 0.02\nstrips: 40\nwing: {stroke_amplitude: 0.7}\n')
    with pytest.raises(ConfigError) as err:
        load_config(p, SCHEMA)
    assert "'wing.span': missing required key (float m" in str(err.value)
    assert str(p) in str(err.value)


def test_out_of_range(tmp_path):
    p = write(tmp_path, 'mass_kg: 0.02\nstrips: 40\nwing: {span: 100, stroke_amplitude: 0.7}\n')
    with pytest.raises(ConfigError, match=r"'wing.span': value 100.0 in m is out of range \[0.001, 1.0\]"):
        load_config(p, SCHEMA)


def test_wrong_unit(tmp_path):
    p = write(tmp_path, 'mass_kg: 0.02\nstrips: 40\nwing: {span: 3 kg, stroke_amplitude: 0.7}\n')
    with pytest.raises(ConfigError, match=r"'wing.span': wrong unit 'kg' \(mass\); expected m"):
        load_config(p, SCHEMA)


def test_unknown_key_is_a_typo(tmp_path):
    p = write(tmp_path, 'mass_kg: 0.02\nstrips: 40\nwing: {span: 0.1, stroke_amplitude: 0.7, spam: 1}\n')
    with pytest.raises(ConfigError, match=r"'wing.spam': unknown key"):
        load_config(p, SCHEMA)


def test_bad_choice(tmp_path):
    p = write(tmp_path, 'mass_kg: 0.02\nstrips: 40\nwing: {span: 0.1, stroke_amplitude: 0.7}\ncoefficients: x\n')
    with pytest.raises(ConfigError, match=r"expected one of \['lee2016', 'dickinson1999'\]"):
        load_config(p, SCHEMA)


def test_config_path_finds_by_path_name_and_folder(tmp_path, monkeypatch):
    cfg = tmp_path / 'config'
    (cfg / 'scenarios').mkdir(parents=True)
    (cfg / 'sim.yaml').write_text('sim: {}\n')
    (cfg / 'scenarios' / 'hover.yaml').write_text('scenario: {}\n')
    monkeypatch.setenv(CONFIG_DIR_VAR, str(cfg))
    monkeypatch.chdir(tmp_path)
    assert config_path('sim.yaml') == cfg / 'sim.yaml'
    assert config_path('hover', 'scenarios') == cfg / 'scenarios' / 'hover.yaml'
    assert config_path('hover.yaml', 'scenarios') == cfg / 'scenarios' / 'hover.yaml'
    assert config_path(cfg / 'sim.yaml') == cfg / 'sim.yaml'


def test_config_path_of_a_missing_file_names_it_and_the_fix(tmp_path, monkeypatch):
    cfg = tmp_path / 'config'
    (cfg / 'scenarios').mkdir(parents=True)
    (cfg / 'scenarios' / 'hover.yaml').write_text('scenario: {}\n')
    monkeypatch.setenv(CONFIG_DIR_VAR, str(cfg))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=r"nosuch.yaml: config file not found \(looked at .*config/nosuch.yaml\)\. Fix"):
        config_path('nosuch.yaml')
    with pytest.raises(ConfigError, match=r"scenarios/hoverr.yaml\).*Fix.*one of \['hover'\]"):
        config_path('hoverr', 'scenarios')
