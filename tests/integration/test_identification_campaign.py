"""Issue 5 must-shows on the synthetic campaign: identified point models against the truth
airframe's exact linearization (truth.json), from the pipeline's results.json.

Per test point and axis: the primary derivatives that are free in the final structure within
10 % of truth and within 3 Cramer-Rao bounds (the H-based ``cr`` the results report), J_ave <= 50,
guideline flags consistent with the table, VERIFY JRMS <= 2 on the doublets; Xu, Zu, Mu from LSS
(constrained by Eq. 11) within 20 %. The parameter table against truth is printed (``pytest -s``).

The quick campaign (TP1, TP3, TP3L) runs through the cached ``quick_results`` fixture. All five
points run on the full campaign in the test marked ``slow``.
"""

from __future__ import annotations

import math

import pytest

PRIMARY = {
    "longitudinal": ("Zw", "Mq", "Zde", "Mde", "Zdf", "Mdf"),
    "lateral": ("Yv", "Lv", "Nv", "Lp", "Nr", "Lda", "Nda", "Ldr", "Ndr"),
}
SPEED = ("Xu", "Zu", "Mu")
MAX_ERR_PERCENT = 10.0
MAX_N_CR = 3.0
MAX_J_AVE = 50.0
MAX_JRMS = 2.0
MAX_LSS_ERR_PERCENT = 20.0
CR_MAX, I_MAX, J_AVE_MAX, J_MAX = 20.0, 10.0, 100.0, 200.0


def table(pm: dict, truth_axis: dict) -> tuple[str, list[str]]:
    """The parameter table against truth and the must-show violations of one point model."""
    lines = [f"\n{pm['id']}: J_ave {pm['j_ave']:.2f}, JRMS "
             + ", ".join(f"{k} {v:.2f}" for k, v in pm["verification"]["jrms"].items()),
             f"{'param':10s} {'status':12s} {'estimate':>12s} {'truth':>12s} {'err %':>8s} "
             f"{'CR %':>7s} {'I %':>7s} {'|err|/CR':>8s}"]
    bad = []
    for name, p in pm["parameters"].items():
        if name.startswith("tau_") and p["status"] != "free":
            continue
        t = truth_axis.get(name)
        err = 100.0 * (p["value"] - t) / abs(t) if t else math.nan
        ncr = abs(p["value"] - t) / p["cr"] if (t is not None and p.get("cr")) else math.nan

        def f(v: float | None, w: int = 7) -> str:
            return f"{v:{w}.2f}" if v is not None and math.isfinite(v) else " " * (w - 1) + "-"
        mark = "*" if name in PRIMARY[pm["axis"]] or name in SPEED else " "
        lines.append(f"{mark}{name:9s} {p['status']:12s} {p['value']:12.5g} "
                     f"{'-' if t is None else f'{t:.5g}':>12s} {f(err, 8)} {f(p['cr_percent'])} "
                     f"{f(p['insensitivity_percent'])} {f(ncr, 8)}")
        if name in PRIMARY[pm["axis"]] and p["status"] == "free":
            if not abs(err) <= MAX_ERR_PERCENT:
                bad.append(f"{name} error {err:.1f} %")
            if not ncr <= MAX_N_CR:
                bad.append(f"{name} {ncr:.1f} CR bounds off")
    if not pm["j_ave"] <= MAX_J_AVE:
        bad.append(f"J_ave {pm['j_ave']:.1f}")
    for rec, j in pm["verification"]["jrms"].items():
        if not j <= MAX_JRMS:
            bad.append(f"JRMS {rec} {j:.2f}")
    if not pm["verification"]["jrms"]:
        bad.append("no verification doublet")
    return "\n".join(lines), bad


def flags_problems(pm: dict) -> list[str]:
    """Guideline flags recomputed from the table (docs/method.md §8.6) against those reported."""
    free = {k: p for k, p in pm["parameters"].items() if p["status"] == "free"}
    want_cr = sorted(k for k, p in free.items() if not (p["cr_percent"] or math.inf) <= CR_MAX)
    want_i = sorted(k for k, p in free.items()
                    if not (p["insensitivity_percent"] or math.inf) <= I_MAX)
    want_j = sorted(k for k, j in pm["costs"].items() if j > J_MAX)
    fl = pm["flags"]
    out = []
    if sorted(fl["high_cr"]) != want_cr:
        out.append(f"high_cr {fl['high_cr']} != {want_cr}")
    if sorted(fl["high_insensitivity"]) != want_i:
        out.append(f"high_insensitivity {fl['high_insensitivity']} != {want_i}")
    if sorted(fl["high_cost_responses"]) != want_j:
        out.append(f"high_cost {fl['high_cost_responses']} != {want_j}")
    if fl["j_ave_ok"] != (pm["j_ave"] <= J_AVE_MAX):
        out.append("j_ave_ok")
    corr = pm["correlation"]
    names, m = corr["names"], corr["matrix"]
    pairs = {(names[a], names[b]) for a in range(len(names)) for b in range(a + 1, len(names))
             if m[a][b] is not None and abs(m[a][b]) > 0.9}
    if {(a, b) for a, b, _ in fl["correlated_pairs"]} != pairs:
        out.append("correlated_pairs")
    all_ok = fl["j_ave_ok"] and not (fl["high_cr"] or fl["high_insensitivity"]
                                     or fl["high_cost_responses"] or fl["correlated_pairs"])
    if fl["all_ok"] != all_ok:
        out.append("all_ok")
    return out


def lss_problems(pm: dict, truth_axis: dict) -> tuple[str, list[str]]:
    lines, bad = [], []
    for name in SPEED:
        p = pm["parameters"][name]
        err = 100.0 * (p["value"] - truth_axis[name]) / abs(truth_axis[name])
        lines.append(f"{pm['test_point']} {name} ({p['status']}): {p['value']:.5g} vs truth "
                     f"{truth_axis[name]:.5g} ({err:+.1f} %)")
        if not abs(err) <= MAX_LSS_ERR_PERCENT:
            bad.append(f"{name} {err:+.1f} %")
    return "\n".join(lines), bad


def _model(results: dict, tp: str, axis: str) -> dict:
    for pm in results["point_models"]:
        if pm["test_point"] == tp and pm["axis"] == axis:
            return pm
    raise AssertionError(f"no point model {tp} {axis}; failures: {results.get('failures')}")


QUICK_POINTS = [("TP1", "longitudinal"), ("TP1", "lateral"), ("TP3", "longitudinal"),
                ("TP3", "lateral"), ("TP3L", "longitudinal"), ("TP3L", "lateral")]


@pytest.mark.parametrize("tp,axis", QUICK_POINTS)
def test_point_model_against_truth(quick_results: dict, quick_truth: dict, tp: str,
                                   axis: str) -> None:
    pm = _model(quick_results, tp, axis)
    text, bad = table(pm, quick_truth["conditions"][tp][axis])
    print(text)
    assert not bad, f"{pm['id']}: " + "; ".join(bad)


@pytest.mark.parametrize("tp,axis", QUICK_POINTS)
def test_costs_flags_and_verification(quick_results: dict, tp: str, axis: str) -> None:
    pm = _model(quick_results, tp, axis)
    assert pm["j_ave"] <= MAX_J_AVE
    assert pm["verification"]["jrms"], "no doublet verified"
    for rec, j in pm["verification"]["jrms"].items():
        assert j <= MAX_JRMS, (rec, j)
    assert not flags_problems(pm), flags_problems(pm)


@pytest.mark.parametrize("tp", ["TP1", "TP3", "TP3L"])
def test_lss_speed_derivatives(quick_results: dict, quick_truth: dict, tp: str) -> None:
    pm = _model(quick_results, tp, "longitudinal")
    text, bad = lss_problems(pm, quick_truth["conditions"][tp]["longitudinal"])
    print("\n" + text)
    assert not bad, bad


# --- all five points: the full campaign (slow) -------------------------------------------------
FULL_POINTS = [(tp, ax) for tp in ("TP1", "TP2", "TP3", "TP4", "TP5", "TP3L")
               for ax in ("longitudinal", "lateral")]


@pytest.mark.slow
@pytest.mark.parametrize("tp,axis", FULL_POINTS)
def test_full_campaign_point_model(full_campaign_results: tuple[dict, dict], tp: str,
                                   axis: str) -> None:
    results, truth = full_campaign_results
    pm = _model(results, tp, axis)
    text, bad = table(pm, truth["conditions"][tp][axis])
    bad += flags_problems(pm)
    if axis == "longitudinal":
        t2, b2 = lss_problems(pm, truth["conditions"][tp]["longitudinal"])
        text += "\n" + t2
        bad += b2
    print(text)
    assert not bad, f"{pm['id']}: " + "; ".join(bad)
