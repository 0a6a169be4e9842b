"""The paper's two experiments (Sec. IV.B) x the four prepositioning methods, as parameter sets.

``ssp/params/<name>.ssv`` is generated from :func:`scenario_parameters` (``python -m cosim generate``).
Start positions are made consistent across components from the user model's
:func:`user_model.user.initial_state`: the end-effector starts at the hand goal, the
PPU ``r_opt`` ahead of it (clipped into the box), and every controller is told so.

S1  A 20 m straight target path walked on a circle of radius 1.5 m around the
    floor centre (Motion Compression, counter-clockwise), hand held ahead.
S2  The hand follows two virtual walls that meet at an outside corner while
    the user walks around it (identity mapping: the walls live in the user frame).
"""
from __future__ import annotations

from typing import Dict

from controller.prepositioner_signals import Method
from interface.geometry import R_OPT_PAPER
from environment.signals import Mapping
from user_model.scenarios import NOISY_TRACKING, S1, S2_OUTSIDE
from user_model.user import initial_state

from .walks import WALKS, walk_stop_time

#: scenario method name -> Prepositioner.method, one per member of :class:`controller.prepositioner_signals.Method`
METHODS: Dict[str, int] = {m.key: int(m) for m in Method}
METHOD_TITLES: Dict[str, str] = {m.key: m.title for m in Method}

#: S2 walls (user frame = target frame): the block's bottom face y = 1.15 and right face x = 2.65,
#: i.e. 0.35 m to the left of the user's path, 5 cm inside the hand goal, so the hand presses on them.
#: Each segment's normal (left of x1 -> x2) points out of the block, towards the user.
S2_WALLS = "2.65,3.7,2.65,1.15;2.65,1.15,0.3,1.15"

BASE = {
    "S1": dict(user=S1, target=dict(mapping=int(Mapping.MOTION_COMPRESSION), R=S1["R"], c_x=S1["c_x"],
                                    c_y=S1["c_y"], direction=S1["direction"], phi0=S1["phi0"]),
               stop_time=32.0, description="S1: 20 m straight target path on a 1.5 m circle"),
    "S2": dict(user=S2_OUTSIDE, target=dict(mapping=int(Mapping.IDENTITY), walls=S2_WALLS),
               stop_time=16.0, description="S2: the hand follows two virtual walls around an outside corner"),
}

SCENARIOS: Dict[str, dict] = {
    f"{base.lower()}_{method}": dict(base=base, method=method, stop_time=BASE[base]["stop_time"],
                                     step_size=1e-3,
                                     description=f"{BASE[base]['description']}; {METHOD_TITLES[method]}")
    for base in BASE for method in METHODS
}

#: The method a battery walk's own parameter set selects; the battery runs every method of METHODS.
WALK_METHOD = "rope"

SCENARIOS.update({
    f"walk_{name}": dict(walk=name, method=WALK_METHOD, stop_time=walk_stop_time(name), step_size=1e-3,
                         description=f"battery walk {name}: {w['description']}")
    for name, w in WALKS.items()
})


def _walk_parameters(name: str) -> Dict[str, object]:
    """The parameter set of battery walk ``name`` (:data:`cosim.model.walks.WALKS`), start values derived."""
    w = WALKS[name]
    user = dict(w["user"])
    user["seed"] = w["seeds"][0]
    params: Dict[str, object] = {f"UserModel.{k}": v for k, v in user.items()}
    params["Plant.seed"] = 2
    params["Prepositioner.method"] = METHODS[WALK_METHOD]
    params["Target.mapping"] = w["mapping"]
    if w["walls"]:
        params["Target.walls"] = w["walls"]
    params.update(derived_parameters(params))
    return params


def scenario_parameters(name: str) -> Dict[str, object]:
    """Every parameter a scenario sets, by SSP hierarchical name ``Component.parameter``."""
    sc = SCENARIOS[name]
    if "walk" in sc:
        return _walk_parameters(sc["walk"])
    base = BASE[sc["base"]]
    user = dict(base["user"])
    if METHODS[sc["method"]] == Method.FUSED:
        user.update(NOISY_TRACKING)
    user["seed"] = 1
    params: Dict[str, object] = {f"UserModel.{k}": v for k, v in user.items()}
    params.update({"Plant.seed": 2, "Prepositioner.method": METHODS[sc["method"]]})
    params.update({f"Target.{k}": v for k, v in base["target"].items()})
    params.update(start_pose(user))
    return params


#: Target parameters that describe the Motion Compression circle; with ``Target.mapping == 1`` they
#: must equal the user path's (the user walks the circle the target path is mapped onto).
_MC_CIRCLE = ("R", "c_x", "c_y", "direction", "phi0")


def consistent_parameters(name: str, overrides=None) -> Dict[str, object]:
    """Scenario ``name`` with ``overrides`` applied and every dependent parameter recomputed.

    Parameters
    ----------
    name : str
        A scenario of :data:`SCENARIOS` (the base the overrides modify).
    overrides : mapping, optional
        ``"Component.parameter"`` -> value, e.g. ``{"UserModel.R": 1.2, "Prepositioner.r_opt": 0.75}``.

    Returns
    -------
    dict
        Every parameter the scenario sets plus the overrides, by ``Component.parameter``, with the
        dependent ones derived as :func:`scenario_parameters` derives them: the end-effector start
        (plant, admittance, prepositioner, target) at the hand goal of
        :func:`user_model.user.initial_state`, the PPU start ``Prepositioner.r_opt`` ahead of it
        (clipped into the box), the plant's and the prepositioner's initial head at the true head, and, for
        a Motion Compression target (``Target.mapping == 1``), the target circle
        (``R, c_x, c_y, direction, phi0``) equal to the user's path circle.

    Raises
    ------
    ValueError
        If an override sets a dependent parameter to something else than its derived value.
    interface.ParameterError
        If the user-model parameters are refused (e.g. a path that leaves the floor).
    """
    ov = dict(overrides or {})
    params = scenario_parameters(name)
    params.update(ov)
    derived = derived_parameters(params)
    for k, v in derived.items():
        if k in ov and ov[k] != v:
            raise ValueError(f"{k} = {ov[k]!r} contradicts the value {v!r} derived from the other parameters")
    params.update(derived)
    return params


def start_pose(user, r_opt: float = R_OPT_PAPER) -> Dict[str, object]:
    """Where the loop starts, by ``Component.parameter``: the end-effector start ``x_E0`` of plant, admittance,
    prepositioner and target at the hand goal of :func:`user_model.user.initial_state` for the ``UserModel``
    parameters ``user``, the PPU start ``x_L0`` (plant, prepositioner) ``r_opt`` ahead of it (clipped into the
    box), and the plant's and the prepositioner's head ``x_head0`` at the true head."""
    init = initial_state(user, r_opt=r_opt)
    out: Dict[str, object] = {}
    for comp in ("Plant", "Admittance", "Prepositioner", "Target"):
        out[f"{comp}.x_E0_x"], out[f"{comp}.x_E0_y"] = init["x_E_x"], init["x_E_y"]
    for comp in ("Plant", "Prepositioner"):
        out[f"{comp}.x_L0_x"], out[f"{comp}.x_L0_y"] = init["x_L_x"], init["x_L_y"]
    for comp in ("Plant", "Prepositioner"):
        out[f"{comp}.x_head0_x"], out[f"{comp}.x_head0_y"] = init["x_head_x"], init["x_head_y"]
    return out


def derived_parameters(params) -> Dict[str, object]:
    """The start values that follow from the user's walk, by ``Component.parameter``.

    Parameters
    ----------
    params : mapping
        ``Component.parameter`` -> value; the ``UserModel.*`` ones (missing ones take their
        defaults), ``Prepositioner.r_opt`` and ``Target.mapping`` are read.

    Returns
    -------
    dict
        The end-effector start ``x_E0`` of plant, admittance, prepositioner and target at the hand
        goal of :func:`user_model.user.initial_state`, the PPU start ``x_L0`` (plant,
        prepositioner) ``r_opt`` ahead of it (clipped into the box), the plant's and the prepositioner's
        initial head ``x_head0`` at the true head, the plant's body radius ``r_body`` (the user's), and, for a
        Motion Compression target
        (``Target.mapping == 1``), the target circle ``R, c_x, c_y, direction, phi0`` equal to the
        user's path circle.

    Raises
    ------
    interface.ParameterError
        If the user-model parameters are refused (e.g. a path that leaves the floor).
    """
    from user_model.user import UserModel

    user = {k.split(".", 1)[1]: v for k, v in params.items() if k.startswith("UserModel.")}
    r_opt = float(params.get("Prepositioner.r_opt", R_OPT_PAPER))
    derived = start_pose(user, r_opt)
    m = UserModel(**user)
    derived["Plant.r_body"] = m.r_body          # one body: the plant's clearance sensor sees the user's disc
    if params.get("Target.mapping") == Mapping.MOTION_COMPRESSION:
        for k in _MC_CIRCLE:
            derived[f"Target.{k}"] = getattr(m, k)
    return derived
