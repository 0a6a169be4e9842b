"""Parameter recommendations per class of user motion from a finished study."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

from ..errors import CosimError
from ..ssp.write import write_ssv
from .expand import run_overrides
from .journal import JOURNAL, read_journal
from .params import format_override, parameter_table
from .plots import _sort_key
from .spec import Study, load_study
from .tables import build_table


def _bands(edges: Sequence[float], label: str) -> List[Tuple[float, float, str]]:
    edges = [float(e) for e in edges]
    if len(edges) < 2 or any(b <= a for a, b in zip(edges, edges[1:])):
        raise CosimError(f"recommend: {label} bands need at least two increasing edges")
    return [(a, b, f"{a:g}-{b:g}") for a, b in zip(edges, edges[1:])]


def _band_of(value: Optional[float], bands) -> Optional[Tuple[float, float, str]]:
    if value is None or not math.isfinite(value):
        return None
    for a, b, lab in bands:
        if a <= value < b or (b == bands[-1][1] and value == b):
            return a, b, lab
    return None


@dataclass
class Recommendation:
    """What :func:`recommend` chose for one motion class."""

    curvature_band: str
    speed_band: str
    n_runs: int
    n_candidates: int
    n_feasible: int
    values: Optional[Dict[str, object]]
    objective: Optional[float]
    constraint: Optional[float]
    ssv: Optional[Path] = None
    motion_points: List[Dict[str, object]] = field(default_factory=list)


def _motion_value(study: Study, row: dict, name: str) -> Optional[float]:
    if name in row and row[name] is not None:
        return float(row[name])
    if name in study.fixed:
        return float(study.fixed[name])
    if study.scenario is not None:
        from ..model.scenarios import scenario_parameters

        v = scenario_parameters(study.scenario).get(name)
        if v is not None:
            return float(v)
    comp, _, pname = name.partition(".")
    from ..model import system

    for s in system.component_class(comp).SIGNALS:
        if s.name == pname:
            return float(s.start)
    return None


def recommend(study_file, out_dir, rows: Optional[List[dict]] = None, ssp=None) -> List[Recommendation]:
    """Per class of user motion, the tuned parameter values with the best worst-case margin.

    The ``[recommend]`` section of the study says: ``tune`` (the parameters to choose, e.g.
    rope lengths, ``r_opt``, gains), ``curvature_bands`` (edges of ``1 / curvature_from``, 1/m;
    ``curvature_from`` defaults to ``UserModel.R``), ``speed_bands`` (edges of ``speed_from``,
    m/s; default ``UserModel.v_walk``), ``objective`` (default ``after_startup.margin_m``,
    maximised), ``constraint`` (default ``after_startup.min_user_clearance_m``, must exceed
    ``constraint_min``, default 0), ``limits`` (optional table metric -> largest value every run
    of a candidate must keep, e.g. the battery's pass criteria as seconds of the run), and
    ``aggregate`` (``"min"``: worst case over seeds and motions of a band, default, or
    ``"mean"``).  A candidate qualifies in a band only if every one of its runs there
    succeeded, kept the constraint above ``constraint_min`` and every limit; ties go to the
    first candidate in sorted order.

    Parameters
    ----------
    study_file : path-like or Study
    out_dir : path-like
        The study's results folder; writes ``recommend/recommendation.{csv,md}`` and one
        ``recommend/<class>.ssv`` per class with a qualifying candidate.
    rows : list of dict, optional
        The results table (default: rebuilt from ``out_dir``'s journal).

    Returns
    -------
    list of Recommendation
    """
    study = study_file if isinstance(study_file, Study) else load_study(study_file, ssp=ssp)
    out_dir = Path(out_dir)
    cfg = study.recommend
    tune = list(cfg.get("tune", []))
    if not tune:
        raise CosimError(f"{study.name}: [recommend] tune (the parameters to choose) is missing")
    objective = cfg.get("objective", "after_startup.margin_m")
    constraint = cfg.get("constraint", "after_startup.min_user_clearance_m")
    how = cfg.get("aggregate", "min")
    c_min = float(cfg.get("constraint_min", 0.0))
    limits = {str(k): float(v) for k, v in dict(cfg.get("limits", {})).items()}
    if how not in ("min", "mean"):
        raise CosimError(f"{study.name}: [recommend] aggregate must be 'min' or 'mean'")
    k_from = cfg.get("curvature_from", "UserModel.R")
    v_from = cfg.get("speed_from", "UserModel.v_walk")
    k_bands = _bands(cfg.get("curvature_bands", [0.0, 10.0]), "curvature")
    v_bands = _bands(cfg.get("speed_bands", [0.0, 10.0]), "speed")
    if rows is None:
        records = read_journal(out_dir / JOURNAL) if (out_dir / JOURNAL).is_file() else []
        rows, _ = build_table(study, records)
        if not rows:
            raise CosimError(_no_rows_reason(study, records, out_dir))
    if rows and (objective not in rows[0] or constraint not in rows[0]):
        raise CosimError(f"{study.name}: the objective {objective} and constraint {constraint} must be kept "
                         "metrics of the study ([study] metrics)")
    if rows and any(k not in rows[0] for k in limits):
        raise CosimError(f"{study.name}: [recommend] limits names {', '.join(k for k in limits if k not in rows[0])}, "
                         "which are not kept metrics of the study ([study] metrics)")
    missing = [n for n in tune if n not in study.varied]
    if missing:
        raise CosimError(f"{study.name}: [recommend] tune names {', '.join(missing)}, which the study does not vary")
    motion_names = [n for n in study.varied if n not in tune]
    groups: Dict[Tuple[str, str], Dict[tuple, List[dict]]] = {}
    order: List[Tuple[str, str]] = []
    for r in rows:
        R = _motion_value(study, r, k_from)
        kb = _band_of(1.0 / R if R else math.inf, k_bands)
        vb = _band_of(_motion_value(study, r, v_from), v_bands)
        if kb is None or vb is None:
            continue
        key = (kb[2], vb[2])
        if key not in groups:
            groups[key] = {}
            order.append(key)
        groups[key].setdefault(tuple(r[n] for n in tune), []).append(r)
    order.sort(key=lambda k: ([b[2] for b in k_bands].index(k[0]), [b[2] for b in v_bands].index(k[1])))
    rec_dir = out_dir / "recommend"
    rec_dir.mkdir(parents=True, exist_ok=True)
    for stale in rec_dir.glob("*.ssv"):      # a class without a candidate now must not keep an old set
        stale.unlink()
    results = []
    for key in order:
        cands = groups[key]
        best = None
        n_feasible = 0
        n_runs = sum(len(v) for v in cands.values())
        for values in sorted(cands, key=lambda t: [_sort_key(v) for v in t]):
            rs = cands[values]
            if any(r["error"] for r in rs):
                continue
            obj = [r[objective] for r in rs]
            con = [r[constraint] for r in rs]
            if any(v is None or not math.isfinite(v) for v in obj + con) or not min(con) > c_min:
                continue
            if any(r[k] is None or not r[k] <= lim for r in rs for k, lim in limits.items()):
                continue
            n_feasible += 1
            score = min(obj) if how == "min" else sum(obj) / len(obj)
            if best is None or score > best[1]:
                best = (values, score, min(con))
        motions = []
        for rs in cands.values():
            for r in rs:
                mp = {n: r[n] for n in motion_names}
                if mp not in motions:
                    motions.append(mp)
        rec = Recommendation(key[0], key[1], n_runs, len(cands), n_feasible,
                             dict(zip(tune, best[0])) if best else None, best[1] if best else None,
                             best[2] if best else None, motion_points=motions)
        if best:
            rec.ssv = write_ssv(rec_dir / f"{_class_name(key)}.ssv", _class_name(key), rec.values)
        results.append(rec)
    _write_recommendation_tables(results, tune, objective, constraint, how, rec_dir, k_from, v_from, c_min, limits)
    return results


def _no_rows_reason(study: Study, records: List[dict], out_dir: Path) -> str:
    """Why a study folder has no runs to recommend from (instead of an empty table)."""
    where = out_dir / JOURNAL
    if not records:
        return f"{study.name}: no runs in {where}: run 'python -m cosim study run' with this --out first"
    hashes = {r.get("config_hash") for r in records}
    return (f"{study.name}: none of the {len(records)} runs in {where} was made with this configuration "
            f"(config hash {study.config_hash()}, journal has {', '.join(sorted(str(h) for h in hashes))}): "
            f"the SSP archive {study.ssp} or the study's fixed settings changed since 'study run'; "
            "rerun 'study run' (same --out) or pass the archive it used with --ssp")


def _class_name(key: Tuple[str, str]) -> str:
    return f"curvature_{key[0]}_speed_{key[1]}".replace(".", "p")



def _write_recommendation_tables(results, tune, objective, constraint, how, folder: Path, k_from, v_from,
                                 c_min: float = 0.0, limits: Optional[Dict[str, float]] = None):
    import csv as csvmod

    cols = ["curvature_band_1_per_m", "speed_band_m_s", "n_runs", "n_candidates", "n_feasible", *tune,
            f"{objective} ({how})", f"{constraint} (min)", "ssv"]
    rows = []
    for r in results:
        vals = r.values or {}
        rows.append([r.curvature_band, r.speed_band, r.n_runs, r.n_candidates, r.n_feasible,
                     *[vals.get(n, "") for n in tune], "" if r.objective is None else r.objective,
                     "" if r.constraint is None else r.constraint, r.ssv.name if r.ssv else "none feasible"])
    with open(folder / "recommendation.csv", "w", newline="") as f:
        w = csvmod.writer(f)
        w.writerow(cols)
        w.writerows([[repr(c) if isinstance(c, float) else c for c in row] for row in rows])
    def fmt(c):
        return f"{c:.4g}" if isinstance(c, float) else str(c)

    lim = "".join(f", {k} <= {v:g}" for k, v in (limits or {}).items())
    md = [f"Recommendation: curvature = 1/{k_from}, speed = {v_from}; maximise {objective} ({how} over the "
          f"runs of a class) subject to {constraint} > {c_min:g}{lim} in every run and no failed run.", "",
          "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(fmt(c) for c in row) + " |" for row in rows]
    (folder / "recommendation.md").write_text("\n".join(md) + "\n")


def ssv_overrides(ssv, study: Optional[Study] = None, point: Optional[Mapping[str, object]] = None,
                  seed: int = 1) -> List[str]:
    """A parameter set (``Component.param`` names) as ``--param`` overrides.

    Parameters
    ----------
    ssv : path-like
        The ``.ssv`` (validated on reading).
    study : Study, optional
        With a study (and a motion ``point``), the overrides are the full consistent run
        parameters of :func:`run_parameters` with the set applied (start positions recomputed,
        e.g. for a recommended ``r_opt``); without, just the set's values.
    point : mapping, optional
        Motion parameters (e.g. ``{"UserModel.R": 1.2}``).
    seed : int
    """
    from ..ssp.read import read_ssv_file

    _, values = read_ssv_file(Path(ssv))
    if study is None:
        types = parameter_table()
        return [format_override(n, v, types[n][1]) for n, v in values.items()]
    merged = dict(point or {})
    merged.update(values)
    return run_overrides(study, merged, seed)


