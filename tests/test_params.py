import math
import re

import pytest

from pipeline import load_params
from pipeline.errors import ParameterError


def test_defaults_are_table1_and_derived_areas():
    p = load_params()
    assert p.m_p == 7.93
    assert p.A1 == pytest.approx(math.pi / 4 * (0.050**2 - 0.046**2))
    assert p.A1 == pytest.approx(3.016e-4, rel=1e-3)
    assert p.A2 == pytest.approx(5.113e-4, rel=1e-3)
    # model-notes: K_p about 30 kg/s, F_f about 1.23e-5 P1 + 1.15e-5 P2
    assert p.K_p == pytest.approx(30.25, rel=1e-3)
    c1, c2, _ = p.seal_coefficients
    assert c1 == pytest.approx(1.228e-5, rel=1e-3)
    assert c2 == pytest.approx(1.148e-5, rel=1e-3)


def test_partial_user_file_and_override(tmp_path):
    f = tmp_path / "drill.toml"
    f.write_text("[piston]\nm_p = 8.5\n")
    p = load_params(f, overrides={"f": 0.07})
    assert p.m_p == 8.5 and p.f == 0.07 and p.d_p1 == 0.046


def test_unknown_and_invalid_parameters(tmp_path):
    f = tmp_path / "drill.toml"
    f.write_text("[piston]\nm_q = 8.5\n")
    with pytest.raises(ParameterError, match="unknown parameter 'm_q'"):
        load_params(f)
    f.write_text("[piston]\nm_p = -1.0\n")
    with pytest.raises(ParameterError, match="m_p"):
        load_params(f)
    with pytest.raises(ParameterError, match="Unknown parameter 'nope'"):
        load_params(overrides={"nope": 1})
    f.write_text("[piston]\nm_pp = 8.5\n")
    with pytest.raises(ParameterError, match=r"unknown parameter 'm_pp' in \[piston\] \(line 2\)\. Did you mean m_p\? \(Every name"):
        load_params(f)


@pytest.mark.parametrize("text, fix", [('"8.0"', "write it without the quotes: m_p = 8"),
                                       ('"heavy"', "give a number in SI units, e.g. m_p = 7.93")])
def test_a_number_written_as_text_in_the_file_is_refused(tmp_path, text, fix):
    # m_p = "8.0" was taken as 8.0 without a word (session 18's review); --set values are text and stay so
    f = tmp_path / "drill.toml"
    f.write_text(f"[piston]\nm_p = {text}\n")
    with pytest.raises(ParameterError, match=rf"drill\.toml': m_p = '\w+(\.0)?' is text in quotes, and m_p is a number; "
                                             rf"{re.escape(fix)}\."):
        load_params(f)
    assert load_params(overrides={"m_p": "8.0"}).m_p == 8.0


def test_a_boolean_for_a_number_in_the_file_is_refused(tmp_path):
    # m_p = true was read as 1.0 kg, and the analysis gave 73.6 m/s (session 18's review)
    f = tmp_path / "drill.toml"
    f.write_text("[piston]\nm_p = true\n")
    with pytest.raises(ParameterError, match=r"drill\.toml': m_p = true is a boolean, and m_p is a number; give a "
                                             r"number in SI units, e.g\. m_p = 7\.93\."):
        load_params(f)


def test_params_pickle_round_trip():
    import pickle

    p = load_params(overrides={"m_p": 8.0})
    q = pickle.loads(pickle.dumps(p))
    assert q.as_dict() == p.as_dict() and q.sources == p.sources and q.A2 == p.A2


def test_text_overrides_are_converted_or_named():
    p = load_params(overrides={"m_p": "8.25", "seed": "3"})
    assert p.m_p == 8.25 and isinstance(p.m_p, float)
    assert p.seed == 3 and isinstance(p.seed, int)
    with pytest.raises(ParameterError, match=r"Invalid value for parameter m_p: 'abc' is not a number"):
        load_params(overrides={"m_p": "abc"})


def test_every_numeric_parameter_has_its_unit_in_the_parameter_file():
    from pipeline.params import parameter_units

    units = parameter_units()
    numeric = {k for k, v in load_params().as_dict().items() if isinstance(v, (int, float))}
    assert numeric - set(units) == set()
    assert units["d_1"] == "m" and units["P_out"] == "Pa" and units["K_rock"] == "N/m" and units["C_q"] == "-"
    assert units["Q_in"] == "m^3/s" and units["V_20"] == "m^3"


@pytest.mark.parametrize("text, fragment", [("delta=nan", "not a finite number"), ("delta=inf", "not a finite number"),
                                            ("seed=1.5", "not a whole number")])
def test_non_finite_and_fractional_values_are_refused(text, fragment):
    name, value = text.split("=")
    with pytest.raises(ParameterError, match=fragment):
        load_params(overrides={name: value})


def test_parameter_file_values_are_checked_like_set(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text("[valve]\ndelta = nan\n")
    with pytest.raises(ParameterError, match="p.toml.*delta.*not a finite number"):
        load_params(p)
    p.write_text("[piston]\nm_p = 8\n")                   # an integer where a float is expected is fine
    assert load_params(p).m_p == 8.0


def test_schema_errors_say_what_to_do():
    # the library's error names its own argument, and carries the CLI's words for drillproc to print (session 21)
    with pytest.raises(ParameterError, match=r"^overrides: Parameters \(overrides: delta=-1\).*delta.*Fix the value in "
                                             r"the parameter file or overrides \(") as caught:
        load_params(overrides={"delta": "-1"})
    assert "--set" not in str(caught.value)
    assert caught.value.cli_message.startswith("--set: Parameters (--set: delta=-1)")
    assert "Fix the value in the parameter file or --set (" in caught.value.cli_message


def test_a_boolean_parameter_refuses_text_that_is_no_boolean():
    """No shipped parameter is boolean yet; a file may add one. 'ture' was silently False."""
    from pipeline.params import DrillParams

    params = DrillParams({"flag": False, "m_p": 7.93}, {"flag": "x", "m_p": "x"}, ["test"])
    assert [params.coerce("flag", w) for w in ("on", " TRUE ", "1", "yes")] == [True] * 4
    assert [params.coerce("flag", w) for w in ("off", "False", "0", "no")] == [False] * 4
    with pytest.raises(ParameterError, match=r"Invalid value for parameter flag: 'ture' is not a boolean\.$"):
        params.coerce("flag", "ture")


def test_the_method_in_a_parameter_file_is_read_in_any_case(tmp_path):
    # method = "lsoda" in a file was refused by the schema's list, while --method lsoda and --set method=lsoda
    # ran LSODA (session 21): the file is read like them, and holds the listed spelling (the schema's)
    from pipeline._resources import load_schema
    from pipeline.sim.simulate import METHOD_NAMES

    f = tmp_path / "drill.toml"
    for written, listed in (("lsoda", "LSODA"), ("RODAS3", "rodas3"), (" bdf ", "BDF"), ("radau", "Radau")):
        f.write_text(f'[simulation]\nmethod = "{written}"\n')
        assert load_params(f).method == listed
        assert load_params().replace(method=written).method == listed
    f.write_text('[simulation]\nmethod = "rk45"\n')                   # a name not listed is still refused
    with pytest.raises(ParameterError, match=r"simulation/method': 'rk45' is not one of \['rodas4', 'rodas3', 'LSODA'"):
        load_params(f)
    # the file's spelling comes from the schema, the simulator's from its integrators: the same names
    listed = load_schema("drill")["properties"]["simulation"]["properties"]["method"]["enum"]
    assert sorted(listed) == sorted(METHOD_NAMES.values())


@pytest.mark.parametrize("text, message", [
    # a misspelt table was refused by its first parameter, without a line ("'m_p' belongs in [piston], not
    # [pistn]"), and an empty one was accepted without a word (session 21)
    ("# my drill\n\n[pistn]\nm_p = 8.0\n", r"unknown table \[pistn\] \(line 3\)\. Did you mean \[piston\]\? \(Every "
                                           r"table is in the shipped parameter file"),
    ("[piston]\nm_p = 8.0\n\n[simulatoin]\n", r"unknown table \[simulatoin\] \(line 4\)\. Did you mean \[simulation\]\?"),
    ('[ "Piston" ]\nm_p = 8.0\n', r"unknown table \[Piston\] \(line 1\)\. Did you mean \[piston\]\?"),
    ("# dotted\npistn.m_p = 8.0\n", r"unknown table \[pistn\] \(line 2\)\. Did you mean \[piston\]\?"),
    ("[extras]\nnote = 1\n", r"unknown table \[extras\] \(line 1\)\. Known tables: \[piston\], \[oil\], "),
])
def test_an_unknown_table_is_named_with_its_line_and_closest_table(tmp_path, text, message):
    f = tmp_path / "drill.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=r"^Parameter file '.*drill\.toml': " + message):
        load_params(f)


@pytest.mark.parametrize("text, message", [
    # a name outside every table, or in two, was refused without a line (session 21's verification)
    ("# drill\nm_p = 8.0\n", r"'m_p' \(line 2\) is outside every table; put it under \[piston\]\.$"),
    ('title = "rig 3"\n[piston]\nm_p = 8.0\n',
     r"'title' \(line 1\) is outside every table; parameters are NAME = value lines under a \[table\]"),
    ("[piston]\nm_p = 8.0\n[oil]\nK_e = 1.7e9\nm_p = 8.0\n",
     r"'m_p' \(line 5\) appears in both \[piston\] and \[oil\]; it belongs in \[piston\] only\.$"),
])
def test_a_name_outside_a_table_or_in_two_is_named_with_its_line(tmp_path, text, message):
    f = tmp_path / "drill.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=r"^Parameter file '.*drill\.toml': " + message):
        load_params(f)


def test_a_parameter_in_another_known_table_is_named_with_its_line(tmp_path):
    f = tmp_path / "drill.toml"
    f.write_text("[valve]\ndelta = 1e-4\nm_p = 8.0\n")
    with pytest.raises(ParameterError, match=r"drill\.toml': 'm_p' \(line 3\) belongs in \[piston\], not \[valve\]\.$"):
        load_params(f)
