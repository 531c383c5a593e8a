"""Option parsing and objective of scripts/search_contrast.py (no simulations; constructed metrics)."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture(scope="module")
def sc():
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location("search_contrast_under_test", SCRIPTS / "search_contrast.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(SCRIPTS))
    return mod


def runs(front=(0.8, 0.5, 0.5), rear=(2.0, 0.2, 0.1), front_diam=(1.0, 1.0)):
    """Five run_metrics-like dicts for CASES (0.08 / 0.10 / 0.12 mm, 17 mm, 19 mm), on every target."""
    base = {"v": 10.77, "E": 460.0, "f": 42.55, "vimp": 2.475, "trev": 2.1, "p2pk": 30.0, "p2fl": 5.0,
            "p1max": 30.0, "stroke": 55.0}
    per = [dict(base, f=41.49, vimp=1.499, trev=2.8, p2pk=40.0), dict(base), dict(base, f=43.48, vimp=3.915, trev=1.8)]
    out = [dict(r, front=fr, rear_ret=0.0) for r, fr in zip(per, front)]
    out[1]["rear_ret"] = rear[1]
    out.append(dict(base, front=front_diam[0], rear_ret=rear[0]))
    out.append(dict(base, front=front_diam[1], rear_ret=rear[2]))
    return out


def test_bounds_accepted_and_refused(sc):
    outer = {"L_1": (0.05, 0.30), "x_4": (0.001, 0.040)}
    assert sc.parse_bounds('{"L_1": [0.05, 0.08]}', outer) == {"L_1": (0.05, 0.08)}
    for text, word in (('{"L_1": [0.04, 0.08]}', "L_1"), ('{"L_1": [0.08, 0.31]}', "L_1"),
                       ('{"L_1": [0.08, 0.06]}', "LO < HI"), ('{"d_1": [0.017, 0.019]}', "not a free parameter"),
                       ('{"L_1": 0.06}', "[LO, HI]"), ('{"L_1": [0.05, "x"]}', "[LO, HI]"),
                       ('[0.05, 0.08]', "JSON object"), ('{"L_1": [0.05, 0.08]', "not valid JSON")):
        with pytest.raises(SystemExit) as exc:
            sc.parse_bounds(text, outer)
        assert word in str(exc.value) and "\n" not in str(exc.value)


def test_front_weight_one_is_the_old_objective(sc):
    C = sc.C
    r = runs(front=(2.4, 3.2, 3.0), rear=(1.2, 0.9, 0.7), front_diam=(8.0, 10.0))
    penalties = [3.0 * 0.3 / 0.5, 3.0 * 0.4 / 0.5, 3.0 * 0.2 / 0.5]
    old = float(np.sum(np.square(C.residuals(r[:3]))) + np.sum(np.square(penalties)))
    assert sc.objective_value(r, 1.0) == old
    assert sc.objective_value(r) == old


def test_front_weight_scales_front_terms_and_adds_diameter_penalties(sc):
    C = sc.C
    on_target = runs()
    assert sc.objective_value(on_target, 3.0) == pytest.approx(0.0, abs=1e-9)
    # front 1.5 ms at 17 mm, 2.0 ms at 19 mm: penalties 3 * 0.5/0.5 and 3 * 1.0/0.5
    diam = runs(front_diam=(1.5, 2.0))
    assert sc.objective_value(diam, 1.0) == pytest.approx(0.0, abs=1e-9)
    assert sc.objective_value(diam, 3.0) == pytest.approx(3.0 ** 2 + 6.0 ** 2)
    # front 1.2 ms at 0.08 mm: calibrate's residual 0.5 * (1.2 - 0.8) / (0.8 * 0.5) = 0.5, times W
    front = runs(front=(1.2, 0.5, 0.5))
    assert sc.objective_value(front, 1.0) == pytest.approx(0.5 ** 2)
    assert sc.objective_value(front, 3.0) == pytest.approx(1.5 ** 2)
    # a non-front term keeps its weight
    other = runs()
    other[1]["v"] = 10.77 * 1.01
    assert sc.objective_value(other, 3.0) == pytest.approx(sc.objective_value(other, 1.0)) == pytest.approx(9.0)
    keys = set(sc.front_overrides(2.0))
    assert keys == {(k, i, kind) for kind, terms in (("target", C.TARGETS), ("limit", C.LIMITS))
                    for k, i, *_ in terms if k == "front"}


def test_failed_diameter_run_is_penalised(sc):
    r = runs()
    r[4] = None
    assert sc.objective_value(r, 3.0) >= 100.0 ** 2


def test_main_refuses_before_any_run(sc, tmp_path):
    existing = tmp_path / "log.jsonl"
    existing.write_text("kept\n")
    for argv, word in ((["--bounds", '{"air_fraction": [0.001, 0.002]}'], "not a free parameter"),
                       (["--free-air", "0.001,0.01", "--bounds", '{"air_fraction": [0.0005, 0.002]}'], "air_fraction"),
                       (["--front-weight", "-1"], "--front-weight"),
                       (["--log", str(existing)], "--force")):
        with pytest.raises(SystemExit) as exc:
            sc.main(argv)
        assert word in str(exc.value)
    assert existing.read_text() == "kept\n"


def test_weight_scales_the_named_quantity_only(sc):
    # braking peak 36 MPa at 0.10 mm: calibrate's target residual 0.5 * 6 / (30 * 0.15) and its limit
    # residual 0.5 * 2 / (34 * 0.15), each times W
    r = runs()
    r[1]["p2pk"] = 36.0
    t, lim = 0.5 * 6.0 / 4.5, 0.5 * 2.0 / (34.0 * 0.15)
    assert sc.objective_value(r) == pytest.approx(t ** 2 + lim ** 2)
    assert sc.objective_value(r, 1.0, {"p2pk": 5.0}) == pytest.approx(25.0 * (t ** 2 + lim ** 2))
    assert sc.objective_value(r, 1.0, {"vimp": 5.0}) == pytest.approx(t ** 2 + lim ** 2)
    # with --front-weight too, a front weight multiplies it
    f = runs(front=(1.2, 0.5, 0.5))
    assert sc.objective_value(f, 3.0, {"front": 2.0}) == pytest.approx((6 * 0.5) ** 2)
    assert sc.parse_weights(["p2pk=5", "vimp=2"]) == {"p2pk": 5.0, "vimp": 2.0}
    for bad in (["p3=5"], ["p2pk"], ["p2pk=-1"], ["p2pk=x"], ["p2pk=2", "p2pk=3"]):
        with pytest.raises(SystemExit) as exc:
            sc.parse_weights(bad)
        assert "--weight" in str(exc.value)
