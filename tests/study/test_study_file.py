"""Study files: parsing, expansion, run ids, and consistent start positions (no simulation)."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from cosim.errors import CosimError
from cosim.study.expand import expand, run_id, run_overrides, run_parameters
from cosim.study.spec import load_study, study_from_dict
from interface import geometry as g

STUDIES = Path(__file__).resolve().parents[2] / "studies"


@pytest.mark.parametrize("name", ["radius_speed_method", "rope_lengths_noisy", "gains_random"])
def test_examples_load_and_expand_to_the_full_product(ssp_dir, name):
    s = load_study(STUDIES / f"{name}.toml", ssp=ssp_dir / Path(load_study_ssp_name(name)).name)
    runs = expand(s)
    n_points = math.prod(len(v) for v in s.grid.values())
    for z in s.zips:
        n_points *= len(next(iter(z.values())))
    if s.random:
        n_points *= s.random["n"]
    assert len(runs) == n_points * len(s.seeds)
    assert len({r["run_id"] for r in runs}) == len(runs)
    for r in runs:
        assert set(r["point"]) == set(s.varied)


def load_study_ssp_name(name: str) -> str:
    import tomllib

    return tomllib.loads((STUDIES / f"{name}.toml").read_text())["study"]["ssp"]


def test_run_id_depends_on_values_and_seed_not_on_order():
    a = run_id({"UserModel.R": 1.2, "Prepositioner.method": 1}, 1)
    assert a == run_id({"Prepositioner.method": 1, "UserModel.R": 1.2}, 1)
    assert a != run_id({"UserModel.R": 1.2, "Prepositioner.method": 1}, 2)
    assert a != run_id({"UserModel.R": 1.2000000000000002, "Prepositioner.method": 1}, 1)


def test_random_points_are_reproducible_and_inside_their_distributions(ssp_dir):
    doc = {"study": {"ssp": str(ssp_dir / "s1_rope.ssp"), "seeds": 1},
           "random": {"n": 30, "seed": 5,
                      "Prepositioner.Kp_L": {"dist": "loguniform", "low": 6000.0, "high": 40000.0},
                      "Prepositioner.L_tail": {"dist": "uniform", "low": 1.0, "high": 8.0},
                      "Prepositioner.method": {"dist": "choice", "values": [1, 2]}}}
    a, b = expand(study_from_dict(doc)), expand(study_from_dict(doc))
    assert [r["run_id"] for r in a] == [r["run_id"] for r in b]
    doc["random"]["seed"] = 6
    c = expand(study_from_dict(doc))
    assert {r["run_id"] for r in a}.isdisjoint({r["run_id"] for r in c})
    kp = [r["point"]["Prepositioner.Kp_L"] for r in a]
    assert all(6000.0 <= v <= 40000.0 for v in kp)
    assert all(1.0 <= r["point"]["Prepositioner.L_tail"] <= 8.0 for r in a)
    assert {r["point"]["Prepositioner.method"] for r in a} == {1, 2}
    # log-uniform: about half the samples below the geometric mean
    below = sum(v < math.sqrt(6000.0 * 40000.0) for v in kp)
    assert 5 <= below <= 25


def test_start_positions_follow_the_varied_path_and_r_opt(ssp_dir):
    """For every point the EE starts at the user model's hand goal, the PPU r_opt ahead along the
    heading (or clipped into the box), every component agrees, and the target circle is the user's."""
    from user_model.user import UserModel

    doc = {"study": {"ssp": str(ssp_dir / "s1_rope.ssp"), "seeds": [3]},
           "grid": {"UserModel.R": [1.0, 1.25, 1.5, 1.7], "Prepositioner.r_opt": [0.7, 0.805, 0.9],
                    "UserModel.phi0": [-math.pi / 2, 0.0]},
           "link": {"Target.R": "UserModel.R"}}
    s = study_from_dict(doc)
    clipped = 0
    for r in expand(s):
        p = run_parameters(s, r["point"], r["seed"])
        user = {k.split(".", 1)[1]: v for k, v in p.items() if k.startswith("UserModel.")}
        m = UserModel(**user)
        assert math.hypot(m.x_head_x - p["UserModel.c_x"], m.x_head_y - p["UserModel.c_y"]) == \
            pytest.approx(p["UserModel.R"], abs=1e-12)
        e0 = (p["Plant.x_E0_x"], p["Plant.x_E0_y"])
        assert e0 == pytest.approx((m.x_hand_goal_x, m.x_hand_goal_y), abs=1e-12)
        for comp in ("Admittance", "Prepositioner", "Target"):
            assert (p[f"{comp}.x_E0_x"], p[f"{comp}.x_E0_y"]) == e0
        l0 = (p["Plant.x_L0_x"], p["Plant.x_L0_y"])
        assert (p["Prepositioner.x_L0_x"], p["Prepositioner.x_L0_y"]) == l0
        assert g.BOX_X_MIN <= l0[0] <= g.BOX_X_MAX and g.BOX_Y_MIN <= l0[1] <= g.BOX_Y_MAX
        ahead = (e0[0] + p["Prepositioner.r_opt"] * math.cos(m.psi), e0[1] + p["Prepositioner.r_opt"] * math.sin(m.psi))
        inside = g.BOX_X_MIN <= ahead[0] <= g.BOX_X_MAX and g.BOX_Y_MIN <= ahead[1] <= g.BOX_Y_MAX
        if inside:
            assert l0 == pytest.approx(ahead, abs=1e-12)
        else:
            clipped += 1
        for k in ("R", "c_x", "c_y", "direction", "phi0"):
            assert p[f"Target.{k}"] == p[f"UserModel.{k}"]
        assert (p["UserModel.seed"], p["Plant.seed"]) == (3, 4)
    assert clipped > 0  # the grid reaches the box limit somewhere: both branches are exercised


def test_overrides_are_exact_text(ssp_dir):
    s = study_from_dict({"study": {"ssp": str(ssp_dir / "s1_rope.ssp")}, "fixed": {"Prepositioner.Kp_L": 1e4}})
    ov = run_overrides(s, {"UserModel.R": 0.1 + 0.2 + 1.0}, 1)
    assert f"UserModel.R={0.1 + 0.2 + 1.0!r}" in ov
    assert "Prepositioner.Kp_L=10000.0" in ov and "Prepositioner.method=1" in ov


def test_a_contradicting_dependent_parameter_is_refused(ssp_dir):
    s = study_from_dict({"study": {"ssp": str(ssp_dir / "s1_rope.ssp")}, "fixed": {"Target.R": 1.5}})
    with pytest.raises(ValueError, match="Target.R"):
        run_parameters(s, {"UserModel.R": 1.2}, 1)
    run_parameters(s, {"UserModel.R": 1.5}, 1)  # agrees: fine


@pytest.mark.parametrize("doc,match", [
    ({"grid": {"Plant.nonsense": [1.0]}}, "not a Component.parameter"),
    ({"grid": {"Plant.x_E_x": [1.0]}}, "not a parameter"),
    ({"grid": {"UserModel.R": []}}, "non-empty list"),
    ({"grid": {"Prepositioner.method": [1.5]}}, "not a valid Integer"),
    ({"zip": [{"UserModel.R": [1.0, 1.2], "UserModel.v_walk": [0.5]}]}, "equal lengths"),
    ({"grid": {"UserModel.R": [1.0]}, "fixed": {"UserModel.R": 1.2}}, "more than one place"),
    ({"random": {"n": 3, "seed": 1, "UserModel.R": {"dist": "gamma", "k": 1}}}, "dist"),
    ({"bogus": {}}, "unknown section"),
])
def test_bad_study_files_are_refused(ssp_dir, doc, match):
    doc = {"study": {"ssp": str(ssp_dir / "s1_rope.ssp")}, **doc}
    with pytest.raises(CosimError, match=match):
        study_from_dict(doc)
