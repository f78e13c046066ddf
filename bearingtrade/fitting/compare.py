"""Compare the model with measurements: errors, noise floor, lack of fit, residual structure, outliers.

Words follow evidence: the report says the model *agrees within noise* only when a noise
floor exists, the lack-of-fit test passes, no residual structure is significant and no row is
an outlier, and the test is strong enough to have caught a model leaving 1.5 times the noise
(otherwise: ``not_detected``, "no misfit detected, but the test is weak"). Without a floor it
says the noise level is unknown and what would settle it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..effects import CONDITIONS, EffectSetting
from ..model.checks import lost_preload_warning, preload_lost
from ..spec import INPUTS
from ..formats import fmt_p
from .noise import LACK_OF_FIT_ALPHA
from .problem import Problem
from . import rows as rows_mod
from .structure import residual_structure
from .screen import screen_columns, screen_note

PERIODIC_COLUMNS = ("rotation_deg", "angle_deg")
#: What would give a data set a noise floor (said whenever it has none).
SETTLE_NOISE = ("repeat some settings (replicates), add a torque_sigma_Nm column (breakaway_sigma_deg for "
                "angles), or declare the rig's uncertainty with [measurement] in the joint TOML or --sigma")


#: The structure tests look at most this many rows: a larger data set is tested on a random subsample
#: (seeded, the same for every test of one problem), since tests of independent rows gain no useful
#: power beyond it and cost seconds per call on 10^6 rows.
STRUCTURE_ROWS = 2**14
STRUCTURE_SEED = 20240613


def structure_rows(problem: Problem) -> np.ndarray | None:
    """The rows the structure tests use: None for all, else a sorted random subsample of STRUCTURE_ROWS."""
    if problem.n <= STRUCTURE_ROWS:
        return None
    got = problem.__dict__.get("_structure_rows")
    if got is None or got[0] != problem.n:
        pick = np.random.default_rng(STRUCTURE_SEED).choice(problem.n, STRUCTURE_ROWS, replace=False)
        got = (problem.n, np.sort(pick))
        problem.__dict__["_structure_rows"] = got
    return got[1]


#: When replicate readings coincide at least rows.TIED_SHARE of the time (a gauge whose step is coarse for the
#: noise), the structure tests run on the settings' mean residuals: ties within a setting are the gauge's
#: rounding, and rank tests would read the rounding of each setting as structure.


def _collapsed(problem: Problem, z: np.ndarray):
    """The mean standardized residual of each setting (times sqrt(n_g): unit variance), and its columns."""
    g = np.asarray(problem.groups, dtype=np.int64)
    m = int(g.max()) + 1
    counts = np.bincount(g, minlength=m)
    zc = np.bincount(g, weights=z, minlength=m) / counts * np.sqrt(counts)
    first = np.full(m, g.size)
    np.minimum.at(first, g, np.arange(g.size))
    cols = {}
    for c, v in problem.columns.items():
        v = np.broadcast_to(v, (problem.n,))
        cols[c] = (np.bincount(g, weights=v, minlength=m) / counts if c in problem.index_columns else v[first])
    order = np.argsort(first)  # settings in the order they first appear (drift reads that order)
    return zc[order], {c: v[order] for c, v in cols.items()}


def structure(problem: Problem, pred: np.ndarray, k: int = 0):
    """Residual-structure tests of a model's residual (standardized by the noise floor)."""
    z = problem.standardized(pred, k)
    collapse = False
    if getattr(problem, "resolution", None) and problem.floor.pure is not None:
        share = rows_mod.equal_reading_share(problem.groups, problem.y)
        collapse = share is not None and share >= rows_mod.TIED_SHARE
    sel = None if collapse else structure_rows(problem)
    if collapse:
        zs, columns = _collapsed(problem, z)
    else:
        columns = problem.columns if sel is None else {c: np.broadcast_to(v, (problem.n,))[sel]
                                                        for c, v in problem.columns.items()}
        zs = z if sel is None else z[sel]
    cap = problem.max_other_columns  # a wide file: see fitting.screen
    columns, dropped = screen_columns(columns, zs, problem.inputs, cap)
    index = [c for c in getattr(problem, "index_columns", []) if c in columns]
    conditions = {c: v for c, v in columns.items() if c not in index}
    labels = getattr(problem, "labels", {})
    # on collapsed settings the label tests are left out (a label is not constant within a setting's mean)
    labels = {} if collapse else labels if sel is None else {k: v[sel] for k, v in labels.items()}
    report = residual_structure(conditions, zs, periodic=PERIODIC_COLUMNS,
                                sigma_known=problem.known_scale or problem.floor.pure is not None, labels=labels)
    if index:
        _drift(report, {c: columns[c] for c in index}, zs)
    if dropped:
        report.skipped.append({"test": "screen", "columns": dropped,
                               "reason": screen_note(dropped, len(columns) - len(set(columns) & (
                                   set(problem.inputs) | set(CONDITIONS))), cap)})
    if collapse:
        report.method += (f"; on the {zs.size} settings' mean residuals: replicate readings coincide "
                          f"(gauge step {problem.resolution['step_Nm']:.3g} N*m), and the rounding of each "
                          f"setting is not structure")
    if sel is not None:
        report.method += (f"; on a random subsample of {STRUCTURE_ROWS} of the {problem.n} rows (seed "
                          f"{STRUCTURE_SEED}): independent rows beyond that add no useful power")
    return report


def _drift(report, index: dict, z: np.ndarray) -> None:
    """Add a drift test per index column (a trial or run number): lag-1 serial correlation in its order.

    An index orders the rows in time; it is not a test condition, so it gets no Kruskal-Wallis or
    interaction test and defines no sweeps. The Holm adjustment is redone over every test run.
    """
    from .structure import holm_adjust, serial_correlation
    for name, x in index.items():
        keep = np.isfinite(z)
        got = serial_correlation(np.asarray(x, dtype=float)[keep], z[keep])
        if isinstance(got, str):
            report.skipped.append({"test": "drift", "columns": [name], "reason": got})
            continue
        got = {"test": "drift", "columns": [name], **got}
        report.findings.append(got)
    ran = [f["columns"][0] for f in report.findings if f["test"] == "drift"]
    if ran:
        report.method += f"; plus a drift test in {', '.join(ran)} order (an index column), inside the Holm family"
    if not report.findings:
        return
    adj = holm_adjust([f["p_value"] for f in report.findings])
    for f, pa in zip(report.findings, adj):
        f["p_adjusted"] = float(pa)
        f["significant"] = bool(pa <= report.family_alpha)
        if f["test"] == "drift":
            rho = f.get("statistic")
            f["sentence"] = (f"the residual drifts with {f['columns'][0]} (the row order): lag-1 correlation "
                             f"{rho:.2g} in {f['columns'][0]} order, p = {fmt_p(f['p_value'])}" if f["significant"] else
                             f"no drift with {f['columns'][0]} (lag-1 correlation {rho:.2g}, p = {fmt_p(f['p_value'])})")
    report.findings.sort(key=lambda f: (f["p_adjusted"], f["p_value"]))


def structure_clause(struct, what: str = "residual") -> str:
    """What the structure tests found not, in words that name the columns tested and those skipped.

    ``"no residual structure is significant (7 tests on axial_preload_N, speed_deg_s; not tested:
    temperature_C: constant)"``; with no test run: ``"no structure test was possible (...)"``, never
    "no structure".
    """
    tested: list[str] = []
    for f in struct.findings:
        for c in f["columns"]:
            if c not in tested:
                tested.append(c)
    skipped = []
    for sk in struct.skipped:
        cols = [c for c in sk.get("columns", []) if c not in tested] or (["the residual"] if sk.get("test") == "all"
                                                                          and not sk.get("columns") else [])
        for c in cols:
            item = f"{c}: {sk['reason']}"
            if item not in skipped and not any(x.startswith(f"{c}:") for x in skipped):
                skipped.append(item)
    not_tested = f"not tested: {'; '.join(skipped[:4])}" + (f" and {len(skipped) - 4} more" if len(skipped) > 4
                                                                else "") if skipped else ""
    if not struct.findings:
        return "no structure test was possible" + (f" ({not_tested})" if not_tested else "")
    head = (f"no {what} structure is significant ({len(struct.findings)} tests on {', '.join(tested)}, "
            f"family-wise alpha {struct.family_alpha:g}")
    return head + (f"; {not_tested})" if not_tested else ")")


def row_table(problem: Problem, pred: np.ndarray, k: int = 0, outlier_index=()) -> dict[str, np.ndarray]:
    """Per-row numbers for CSV and plots: error = predicted - measured."""
    err = pred - problem.y
    flag = np.zeros(problem.n, dtype=bool)
    flag[np.asarray(outlier_index, dtype=int)] = True
    pct = problem.percent(err)
    labels = {k: v for k, v in problem.row_labels().items() if k not in problem.columns}
    return {"line": np.asarray(problem.lines), **labels, **problem.row_extras(), "measured_Nm": problem.y,
            "predicted_Nm": pred, "error_Nm": err,
            # z = error / sigma_Nm, row by row, with the sigma shown (the noise floor, or without one the robust
            # scale of the residual that the outlier test uses)
            "error_pct": pct, "sigma_Nm": problem.standard_sigma(pred, k),
            "z": -problem.standardized(pred, k), "outlier": flag,
            **{c: v for c, v in problem.columns.items()}}


def agreement(problem: Problem, fitness, struct, outliers, unit_hint, rms_pct, rmse_Nm, mismatch=None
              ) -> dict[str, Any]:
    """The one-sentence statement of how model and data agree, built only on what the evidence supports.

    A unit slip (``unit_hint``: one factor fits every row) withholds the rest; a large factor that is no
    unit slip (``mismatch``) leads the statement and the rest follows.
    """
    sig = struct.significant
    if unit_hint:
        return {"kind": "scale_mismatch", "message": unit_hint["message"] + "."}
    if mismatch:
        rest = agreement(problem, fitness, struct, outliers, None, rms_pct, rmse_Nm)
        return {"kind": rest["kind"], "model_mismatch": True,
                "message": mismatch["message"][0].upper() + mismatch["message"][1:] + ". " + rest["message"]}
    misfit = (f"an unexplained rms of {rms_pct:.3g} % ({rmse_Nm:.3g} N*m)" if rms_pct is not None
              else f"an unexplained rms of {rmse_Nm:.3g} N*m")
    if not problem.floor.exists:
        return {"kind": "noise_unknown",
                "message": f"The noise level of these data is unknown, so whether the model agrees within it cannot "
                           f"be said: the model leaves {misfit}"
                           + (f", and {sig[0]['sentence']}" if sig else "") + f". To settle it, {SETTLE_NOISE}."}
    parts = []
    if fitness.passes is False:
        parts.append(f"the misfit is {fitness.ratio_to_noise:.2g} times the noise ({fitness.text})")
    if sig:
        parts.append(sig[0]["sentence"] + (f" (and {len(sig) - 1} more finding(s))" if len(sig) > 1 else ""))
    if outliers["rows"]:
        parts.append(f"{len(outliers['rows'])} row(s) are outliers ({outliers['rule']})")
    if not parts and fitness.passes is None:
        return {"kind": "untested", "message": f"The noise floor ({problem.floor.text}) allows no goodness-of-fit "
                                               f"test here: {fitness.text}. The model leaves {misfit}."}
    clause = structure_clause(struct)
    # with replicates the pure-error lack-of-fit test compares every setting's mean with the model: it is the
    # omnibus test of structure across settings, so a strong pass may stand alone where the pattern tests
    # could not run (few settings, or replicates collapsed to their means); the clause says so
    omnibus = problem.floor.pure is not None and fitness.passes is True and not fitness.weak
    if not parts and not struct.findings and omnibus:
        clause = (f"{clause}; the lack-of-fit test across the settings, against their replicates, is the "
                  f"structure test here")
    if not parts and not struct.findings and not omnibus:
        return {"kind": "not_detected",
                "message": f"No misfit is detected ({problem.floor.source}: {fitness.text}, at alpha = "
                           f"{LACK_OF_FIT_ALPHA:g}), but {clause}, so it cannot be said that the model agrees "
                           f"within the noise: it leaves {misfit}."}
    if not parts and fitness.weak:
        return {"kind": "not_detected",
                "message": f"No misfit is detected ({problem.floor.source}: {fitness.text}, at alpha = "
                           f"{LACK_OF_FIT_ALPHA:g}; {clause}), but {fitness.weakness}. "
                           f"So it cannot be said that the model agrees within the noise: it leaves {misfit}."}
    if not parts:
        return {"kind": "within_noise",
                "message": f"The model agrees with these data within their noise ({problem.floor.source}: "
                           f"{fitness.text}, at alpha = {LACK_OF_FIT_ALPHA:g}); {clause}."}
    return {"kind": "disagrees", "message": "The model does not agree with these data within their noise: "
                                            + "; ".join(parts) + "."}


#: Steps towards an open bound where the model cannot be evaluated at the band's end (1e-1 .. 1e-8 of the way).
_APPROACH = 10.0 ** -np.arange(1, 9)


def _band_items(problem: Problem) -> tuple[list[dict[str, Any]], list[str]]:
    """Each uncertain quantity with its band ends per row [its unit], its text, and notes on the band."""
    from ..studies.distributions import CorrelatedNormal, input_range, parse_distribution
    items, notes = [], []
    for key, item in problem.joint.uncertainty.items():
        if isinstance(item, CorrelatedNormal):
            notes.append(f"{item.label}: each parameter is taken alone at the 0.135 % and 99.865 % points of its "
                         f"marginal (fitted value +/- 3 standard errors, truncated to its bounds); the worst-case "
                         f"corner ignores their correlation")
            for name in item.names:
                d = item.marginal(name)
                lo, hi = d.band()
                nom = float(item.mean[item.names.index(name)])
                items.append({"key": name, "text": "fit", "dist": d, "low": np.full(problem.n, lo),
                              "high": np.full(problem.n, hi), "nominal": np.full(problem.n, nom)})
            continue
        if key not in INPUTS and "." not in key:
            notes.append(f"{key}: an operating range in [conditions], not part of this band (the data's own "
                         f"conditions are used)")
            continue
        src = item.source
        text = (src.strip() if isinstance(src, str) else f"{src:g}" if isinstance(src, (int, float))
                else item.describe(truncated=False))
        if key in INPUTS:
            nominal = np.asarray(problem.inputs[key], dtype=float)
            lo, hi = np.empty(problem.n), np.empty(problem.n)
            fast = _affine_band(key, item, src, nominal, input_range(key), parse_distribution, notes)
            if fast is not None:
                lo, hi = fast
            for u in (np.unique(nominal) if fast is None else ()):
                d = item if (u == item.nominal or src is None) else \
                    parse_distribution(key, src, float(u), input_range(key))
                sel = nominal == u
                lo[sel], hi[sel] = d.band()
                if d.truncation["text"] and d.truncation["text"] not in notes:
                    notes.append(d.truncation["text"])
        else:
            nominal = np.full(problem.n, float(item.nominal))
            lo, hi = (np.full(problem.n, v) for v in item.band())
            if item.truncation["text"]:
                notes.append(item.truncation["text"])
        items.append({"key": key, "text": text, "dist": item, "low": lo, "high": hi, "nominal": nominal})
    return items, notes


#: Distinct nominal values of an input above which its band is rebased in one vectorised step (when exact).
_AFFINE_MIN_VALUES = 64
#: Truncation notes kept when the band of many distinct nominals is truncated (the rest are counted).
_AFFINE_NOTES = 3


def _affine_band(key, item, src, nominal, valid, parse, notes):
    """The band ends of ``src`` rebased on every row's nominal at once, or None to take them one by one.

    A +/- band form (``"10%"``, an absolute half-width) has ends ``u -/+ h(u)`` with ``h`` constant or
    proportional to the nominal ``u``, truncated to the valid range. With 10^6 distinct nominals (a
    preload per row), parsing the form once per value cost ~100 s; here it is parsed at three values,
    ``h`` is confirmed affine in ``u`` there (to 1e-12), and the ends follow for every row. Truncation
    notes are taken from the first rows truncated, and the rest counted.
    """
    u = np.unique(nominal)
    if u.size < _AFFINE_MIN_VALUES or src is None:
        return None
    probes = [float(u[0]), float(u[u.size // 2]), float(u[-1])]
    ds = [parse(key, src, p, valid) for p in probes]
    if any(d.half_width is None or d.nominal is None for d in ds):
        return None
    h = np.array([d.half_width for d in ds])
    slope = (h[2] - h[0]) / (probes[2] - probes[0])
    if abs(h[0] + slope * (probes[1] - probes[0]) - h[1]) > 1e-12 * max(abs(h).max(), 1e-300):
        return None
    half = h[0] + slope * (nominal - probes[0])
    lo, hi = valid.clip(nominal - half), valid.clip(nominal + half)
    cut = np.unique(nominal[(lo != nominal - half) | (hi != nominal + half)])
    for v in cut[:_AFFINE_NOTES]:
        text = parse(key, src, float(v), valid).truncation["text"]
        if text and text not in notes:
            notes.append(text)
    if cut.size > _AFFINE_NOTES:
        notes.append(f"{key}: the band is truncated the same way at {cut.size - _AFFINE_NOTES} more nominal values")
    return lo, hi


#: Rows per block when the band evaluates the model on a long table: the model's intermediate arrays
#: (~20 per evaluation) then exist for one block at a time, not for 10^6 rows (~690 -> ~400 MiB).
BAND_BLOCK_ROWS = 1 << 17


def _rows_of(v, n: int, rows: slice):
    """``v`` for the rows ``rows`` when it holds one value per row, else ``v`` itself (a scalar, one value)."""
    return v[rows] if np.ndim(v) and np.shape(v)[0] == n else v


def _blocked(problem: Problem) -> bool:
    """Whether the model is evaluated again in row blocks (a long table of a plain :class:`Problem`)."""
    return problem.n > BAND_BLOCK_ROWS and type(problem) is Problem


def _predictor(problem: Problem, settings):
    """Torque ratio to ``base`` with one quantity (an input or ``effect.param``) set to ``value`` per row.

    A long table of a plain :class:`Problem` is evaluated in blocks of :data:`BAND_BLOCK_ROWS` rows
    (:meth:`Problem.predict_rows`, the same numbers): the band calls the model six or more times on
    every row.
    """
    base = np.asarray(problem.predict(settings).torque_Nm, dtype=float)
    n = problem.n
    blocked = _blocked(problem)
    if blocked:  # the blocks keep no contact state: the one kept for all rows (~100 MiB at 10^6) is not needed
        problem.forget_contacts()

    def with_values(values: dict[str, np.ndarray]) -> np.ndarray:
        inputs = dict(problem.inputs)
        sets = list(settings)
        for key, v in values.items():
            if key in INPUTS:
                inputs[key] = v
                continue
            name, _, pname = key.partition(".")
            sets = [EffectSetting(s.effect, {**s.params, pname: v}) if s.name == name else s for s in sets]
        with np.errstate(all="ignore"):
            if not blocked:
                return np.asarray(problem.predict(sets, inputs).torque_Nm, dtype=float) / base
            out = np.empty(n)
            for start in range(0, n, BAND_BLOCK_ROWS):
                rows = slice(start, start + BAND_BLOCK_ROWS)
                part = [EffectSetting(s.effect, {k: _rows_of(p, n, rows) for k, p in s.params.items()}) for s in sets]
                out[rows] = problem.predict_rows(part, {k: _rows_of(v, n, rows) for k, v in inputs.items()}, rows)
            out /= base
            return out
    return base, with_values


def _end_ratio(ratio_of, key: str, end: np.ndarray, nominal: np.ndarray) -> tuple[np.ndarray, float | None]:
    """The torque ratio at a band end; +inf where it grows without bound towards it; NaN where unknown.

    Where the model cannot be evaluated at the end itself (an open bound of the valid range, e.g.
    a contact angle of 0 deg), it is evaluated on the way there, at ``end + (nominal - end) 10^-k``
    for k = 1..8. If the ratio rises by more than half at every step for as long as the model can
    follow it (the model may stop first: at a contact angle near 0 deg the contact patch would
    exceed the ball, which it refuses), the end is unbounded; if it settles (change < 1e-6) that
    is its limit; anything else is unknown.

    Returns
    -------
    (ratio per row, the largest ratio seen on the way to an unbounded end, or None)
    """
    r = ratio_of({key: end})
    bad = np.flatnonzero(~np.isfinite(r))
    if not bad.size:
        return r, None
    steps = np.array([ratio_of({key: end + (nominal - end) * f}) for f in _APPROACH])
    out = r.copy()
    reached = None
    for j in bad:
        seq = steps[:, j]
        n_ok = int(np.argmin(np.isfinite(seq))) if not np.all(np.isfinite(seq)) else seq.size
        path = np.concatenate([[1.0], seq[:n_ok]])  # from the nominal (ratio 1) towards the end
        if n_ok >= 2 and np.all(path[1:] > 1.5 * path[:-1]):
            out[j] = np.inf
            reached = max(reached or 0.0, float(path[-1]))
        elif n_ok == seq.size and abs(seq[-1] / seq[-2] - 1.0) < 1e-6:
            out[j] = seq[-1]
        else:
            out[j] = np.nan
    return out, reached


def _mean_or_none(x: np.ndarray) -> float | None:
    """Row mean of a band ratio; None when any row is unbounded or unknown (the notes say which)."""
    return float(np.mean(x)) if np.all(np.isfinite(x)) else None


def uncertainty_band(problem: Problem) -> dict[str, Any] | None:
    """Torque band implied by ``[uncertainty]``: each parameter alone, worst-case corners and root-sum-square.

    Each parameter goes to the ends of its band (:meth:`~bearingtrade.studies.distributions.Distribution.band`:
    nominal +/- the half-width for today's forms, the ends of a uniform or triangular table, the
    0.135 % and 99.865 % points of a normal or lognormal), truncated to its valid range and rebased
    on each row's nominal. The worst case sets
    every parameter at the end that moves the torque the same way (the response is monotone in
    each). Ratios are to the nominal prediction, per row. An end where the torque grows without
    limit (e.g. a contact angle band reaching 0 deg) is unbounded: its ratio is None and the notes
    and verdict say so; an end the model cannot evaluate is None too, and no verdict is built on it.
    """
    if not problem.joint.uncertainty:
        return None
    settings = list(problem.joint.effects)
    base, ratio_of = _predictor(problem, settings)
    items, notes = _band_items(problem)
    per, ends_lo, ends_hi = {}, [], []
    # root-sum-square of the one-at-a-time deviations, summed as they come (not kept per parameter)
    sq_lo, sq_hi = np.zeros(problem.n), np.zeros(problem.n)
    steady = problem.steady_rows
    corner_lo, corner_hi = {}, {}
    # the corners' ends: an unbounded end makes the corner unbounded, an unknown one unknown
    lo_inf, hi_inf = np.zeros(problem.n, bool), np.zeros(problem.n, bool)
    lo_nan, hi_nan = np.zeros(problem.n, bool), np.zeros(problem.n, bool)
    unbounded: list[str] = []
    unknown: list[str] = []
    for it in items:
        key = it["key"]
        r_dn, seen_dn = _end_ratio(ratio_of, key, it["low"], it["nominal"])
        r_up, seen_up = _end_ratio(ratio_of, key, it["high"], it["nominal"])
        lo, hi = np.minimum(r_dn, r_up), np.maximum(r_dn, r_up)
        if np.any(np.isinf(hi)):
            unbounded.append((key, max(seen_dn or 0.0, seen_up or 0.0)))
        if np.any(np.isnan(lo) | np.isnan(hi)):
            unknown.append(key)
        d = it["dist"]
        at_nominal = d.band()
        per[key] = {"uncertainty": it["text"], "low_ratio": _mean_or_none(lo), "high_ratio": _mean_or_none(hi),
                    "distribution": d.describe(), "band": [float(at_nominal[0]), float(at_nominal[1])],
                    "unit": INPUTS[key].unit if key in INPUTS else _param_unit(problem, key)}
        sq_lo += np.square(1 - lo)
        sq_hi += np.square(hi - 1)
        if steady is not None:  # a trace: the means are taken again over the steady bins below
            ends_lo.append(lo)
            ends_hi.append(hi)
        del lo, hi
        rising = r_up >= r_dn
        corner_hi[key] = np.where(rising, it["high"], it["low"])
        corner_lo[key] = np.where(rising, it["low"], it["high"])
        end_hi, end_lo = np.where(rising, r_up, r_dn), np.where(rising, r_dn, r_up)
        del r_dn, r_up, rising
        hi_inf |= np.isinf(end_hi)
        lo_inf |= np.isinf(end_lo)
        hi_nan |= np.isnan(end_hi)
        lo_nan |= np.isnan(end_lo)
        del end_hi, end_lo
        it["low"] = it["high"] = it["nominal"] = None  # the corners hold what is still needed
    wc_lo = ratio_of(corner_lo)
    del corner_lo
    wc_hi = ratio_of(corner_hi)
    del corner_hi
    wc_hi = np.where(hi_nan, np.nan, np.where(hi_inf, np.inf, np.where(np.isfinite(wc_hi), wc_hi, np.nan)))
    wc_lo = np.where(lo_nan, np.nan, np.where(lo_inf, np.inf, np.where(np.isfinite(wc_lo), wc_lo, np.nan)))
    rss_lo = 1 - np.sqrt(sq_lo)
    rss_hi = 1 + np.sqrt(sq_hi)
    del sq_lo, sq_hi
    ratio = problem.y / base
    if steady is not None:  # a trace: only the steady bins (the signed torque crosses zero there)
        sel = steady
        ratio, wc_lo, wc_hi, rss_lo, rss_hi = ratio[sel], wc_lo[sel], wc_hi[sel], rss_lo[sel], rss_hi[sel]
        for (key, v), lo_k, hi_k in zip(per.items(), ends_lo, ends_hi):
            v.update(low_ratio=_mean_or_none(lo_k[sel]), high_ratio=_mean_or_none(hi_k[sel]))
    inside_wc = (ratio >= wc_lo) & (ratio <= wc_hi)
    inside_rss = (ratio >= rss_lo) & (ratio <= rss_hi)
    inside_single = {k: bool(np.all((ratio >= _ratio_or(v["low_ratio"], -np.inf)) &
                                    (ratio <= _ratio_or(v["high_ratio"], np.inf)))) if k not in unknown else False
                     for k, v in per.items()}
    # rows that lie inside only because an end is unbounded: above the prediction with the high end unbounded
    leaning = np.isinf(wc_hi) & (ratio > 1.0)
    for key, seen in unbounded:
        notes.append(f"{key}: towards the end of its band the torque grows without bound as far as the model can "
                     f"follow it (to {seen:.3g} times the prediction), so the band is unbounded above")
    for key in unknown:
        notes.append(f"{key}: the model cannot be evaluated at an end of its band, so the band has no value there")
    wc_known = bool(np.all(np.isfinite(wc_lo)) and np.all(~np.isnan(wc_hi)))
    return {"parameters": per, "low_ratio": _mean_or_none(wc_lo), "high_ratio": _mean_or_none(wc_hi),
            "rss_low_ratio": _mean_or_none(rss_lo), "rss_high_ratio": _mean_or_none(rss_hi),
            "rows_inside_worst_case": int(inside_wc.sum()), "rows_inside_rss": int(inside_rss.sum()),
            "inside_single": inside_single, "n": int(ratio.size),
            "unbounded_above": bool(np.any(np.isinf(wc_hi))), "evaluable": wc_known and not unknown,
            "rows_inside_only_because_unbounded": int((inside_wc & leaning).sum()), "notes": notes}


def _ratio_or(v: float | None, default: float) -> float:
    return default if v is None else v


def _param_unit(problem: Problem, key: str) -> str:
    name, _, pname = key.partition(".")
    eff = problem.joint.registry.get(name)
    return eff.params[pname].unit if eff is not None and pname in eff.params else ""


def _end_text(v: float | None, unbounded: bool) -> str:
    return "unbounded" if unbounded else ("no value" if v is None else f"{v:.3f}")


def _band_verdict(problem: Problem, pred: np.ndarray, band: dict[str, Any]) -> str:
    ratio = problem.y / pred
    ratio_mean = float(np.mean(ratio if problem.steady_rows is None else ratio[problem.steady_rows]))
    up = band["unbounded_above"]
    wc = f"[{_end_text(band['low_ratio'], False)}, {_end_text(band['high_ratio'], up)}{')' if up else ']'}"
    rss = (f"[{_end_text(band['rss_low_ratio'], False)}, {_end_text(band['rss_high_ratio'], up)}"
           f"{')' if up else ']'}")
    head = (f"measured/predicted = {ratio_mean:.3f}; the worst-case band of the stated uncertainties is {wc} "
            f"(root-sum-square {rss}). ")
    if not band["evaluable"]:
        return head + ("The model cannot be evaluated at an end of the band, so no verdict on coverage is given; "
                       "keep each tolerance inside its input's valid range.")
    inside = band["rows_inside_worst_case"] == band["n"]
    singles = [k for k, ok in band["inside_single"].items() if ok]
    what = problem.unit_of_rows()
    counts = (f"{band['rows_inside_worst_case']} of {band['n']} {what} lie inside the worst-case band, "
              f"{band['rows_inside_rss']} inside the RSS band. ")
    if band["rows_inside_only_because_unbounded"]:
        return head + counts + (f"{band['rows_inside_only_because_unbounded']} of them lie above the prediction, "
                                f"where the band is unbounded: it covers any higher torque, so whether the error is "
                                f"covered cannot be said. Narrow the tolerance that reaches the edge of its valid "
                                f"range.")
    return (head + counts
            + ("The error is covered by the parameter uncertainty." if inside else
               "The error is NOT covered by the parameter uncertainty: something is missing from the model.")
            + (f" A single parameter covers it: {', '.join(singles)}." if singles else
               " No single parameter alone covers it." if inside else ""))


def worst_rows(magnitude: np.ndarray, k: int) -> np.ndarray:
    """Indices of the k largest values, largest first, ties in row order (a stable sort's first k, in O(n))."""
    n = magnitude.size
    k = min(k, n)
    if k == 0:
        return np.zeros(0, dtype=int)
    if n <= 4 * k or np.isnan(magnitude).any():
        return np.argsort(-magnitude, kind="stable")[:k]
    kth = np.partition(magnitude, n - k)[n - k]
    cand = np.flatnonzero(magnitude >= kth)  # every row tied with the k-th largest is a candidate
    return cand[np.argsort(-magnitude[cand], kind="stable")][:k]


def fitted_to_these_data(problem: Problem) -> tuple[int, str | None]:
    """How many of the joint's values were fitted to these very data (its ``[fit]`` record), and a note.

    A ``fit --write`` joint compared with the data it was fitted to has spent degrees of freedom:
    the lack-of-fit test and the BIC count them, as the fit itself did, so the two reports agree.
    The record counts only when it names this data file, has as many rows, and every fitted value is
    still the joint's (an edited value was not fitted here).
    """
    rec = getattr(problem.joint, "fit_record", None)
    if not rec or not rec.get("parameters"):
        return 0, None
    try:
        same_file = Path(rec.get("data_resolved") or rec["data"]).resolve() == Path(problem.data.path).resolve()
    except (OSError, TypeError, ValueError):
        same_file = False
    if not same_file or int(rec.get("rows", -1)) != problem.n:
        return 0, None
    joint = problem.joint
    params = {s.name: s.params for s in joint.effects}
    for key, value in zip(rec["parameters"], rec["values"]):
        name, _, pname = key.partition(".")
        now = params.get(name, {}).get(pname) if pname else joint.inputs.get(key)
        if now is None or not math.isclose(float(now), float(value), rel_tol=1e-9, abs_tol=0.0):
            return 0, None
    k = len(rec["parameters"])
    return k, (f"{k} parameter(s) of this joint were fitted to these data (its [fit] record: "
               f"{', '.join(rec['parameters'])}); the lack-of-fit test and the BIC count them")


def compare(problem: Problem) -> dict[str, Any]:
    """The model as configured against the data: metrics, noise floor, lack of fit, structure, outliers."""
    ev = problem.predict(problem.joint.effects)
    pred = np.asarray(ev.torque_Nm, dtype=float)
    # a trace's prediction (bins) carries no per-row inputs
    lost = int(np.count_nonzero(np.broadcast_to(preload_lost(getattr(ev, "inputs", None) or {}), pred.shape)))
    del ev  # ~20 arrays of the rows' size; the prediction itself is kept by the problem
    if _blocked(problem):  # nothing below solves the contact for all rows again (the band works in blocks)
        problem.forget_contacts()
    m = problem.metrics(pred)
    rss = problem.rss(pred)
    k_fitted, fitted_note = fitted_to_these_data(problem)
    fitness = problem.fitness(rss, k_fitted)
    struct = structure(problem, pred)
    outl = problem.outliers(pred)
    hint = problem.unit_hint(pred)
    mismatch = problem.mismatch(pred)
    err = pred - problem.y
    resid = problem.weighted(pred)
    order = worst_rows(np.abs(resid), 5)
    pct = problem.percent(err)
    worst = [{"line": problem.lines[i], "measured_Nm": float(problem.y[i]), "predicted_Nm": float(pred[i]),
              "error_Nm": float(err[i]), "error_pct": float(pct[i]) if np.isfinite(pct[i]) else None}
             for i in order]
    band = uncertainty_band(problem)
    trends = [f for f in struct.findings if f["test"] == "kruskal"]
    lost_note = [lost_preload_warning(lost, problem.n, "rows", effects=problem.joint.effects)] if lost else []
    return {
        **problem.summary(), "metrics": m, "fitness": fitness.to_dict(), "structure": struct.to_dict(),
        "outliers": {k: v for k, v in outl.items() if k != "index"}, "unit_hint": hint, "model_mismatch": mismatch,
        "scale_check": problem.scale_check(pred),
        "agreement": agreement(problem, fitness, struct, outl, hint, m["rms_pct"], m["rmse_Nm"], mismatch),
        "worst_rows": worst, "band_Nm": band,
        "uncertainty_verdict": _band_verdict(problem, pred, band) if band else None, "trends": trends,
        "rows": row_table(problem, pred, 0, outl["index"]), "sigma_label": problem.sigma_label,
        "notes": problem.data.notes + problem.notes + lost_note,
        "effects": [s.name for s in problem.joint.effects], "bic": problem.bic(rss, k_fitted),
        "fitted_parameters": k_fitted, "fitted_note": fitted_note,
    }


def misfit_ratio(problem: Problem, rss: float, k: int) -> float | None:
    """rms misfit over the noise rms (None without a floor)."""
    f = problem.fitness(rss, k)
    return f.ratio_to_noise if f.ratio_to_noise is not None and math.isfinite(f.ratio_to_noise) else None
