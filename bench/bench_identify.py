"""Monte-Carlo calibration of the DERIVID-like Cramer-Rao bounds, and fit timing.

Table-2 model (300 KIAS heavy, Eq. 7, 14 responses q/alpha/ax/az/udot/wdot/theta for de and
df). Each seed perturbs the exact responses with the statistics the coherence implies through the
random-error formula of docs/method.md §2.7: eps_r = sqrt(1 - g2)/(|g| sqrt(2 n_d)),
|H| -> |H| (1 + eps_r n1), phase -> phase + eps_r n2 (rad), n1, n2 ~ N(0, 1) independent per
point. The data sit on the 20-point fit grid (no interpolation between correlated points), the
coherence varies 0.70-0.98 along frequency. For each free parameter it prints the Monte-Carlo
scatter (std over seeds) divided by the mean reported bound, for the H-based (CIFER, reported as
``cr_percent``), the residual-scaled (``cr_scaled_percent``) and the colored-residual
(``cr_colored_percent``) conventions. A ratio of 1 means the bound equals the actual scatter.

Part 2 (``--campaign``): the same comparison through the real synthetic flight test at TP3
(300 KIAS / 20,000 ft heavy, the paper's point 3). Each seed flies TP3's ten sweep records
(dlon, dlat, dped, df_inj, dh_inj, two each: both axes) and its LSS record, exactly as the quick
campaign of that seed flies them (``flightsim.campaign.build_cases`` / ``simulate_batch`` on
TP3's cases only, with their per-record random streams: for seed 0 the pipeline's structure
determination gives the quick campaign's TP3 point models exactly, checked against the quick
pipeline's results.json), written as a small HDF5 campaign folder in a temporary directory
(``write_outputs``; removed after the seed). The pipeline's own stages then run on it
(``flightid.pipeline.stages.start_run`` / ``run_until(..., "identify")`` for TP3): trim from the
first LSS window, consistency checks and sensor corrections, LSS gradients and the Eq. 11
constraints of Xu, Zu, Mu, JIO frequency responses, fit bands and start values
(``pipeline.identification.fit_axis``). Only its call to ``determine_structure`` is replaced,
in this process: seed 0 runs the pipeline's structure determination and its final statuses
(free / fixed / eliminated / constrained) are kept; then every seed, seed 0 included, is fitted
once with those statuses (``fit_point_model``, 3 starts from the pipeline's start values), so
the parameter set is identical across seeds (the responses are the pipeline's per seed: its
fit-band rule may keep a response in one seed and not in another; printed). Xu, Zu, Mu stay
constrained, each seed by the Eq. 11 equations of its own LSS record, so the LSS noise is part
of their scatter. Truth: the exact linearization at TP3 (the campaign's truth dict,
``truth.json``); the vane delays' truth is the Pade time constant (45 ms). Printed per free
parameter: truth, mean estimate, bias (% of |truth| and in Monte-Carlo standard deviations;
with n seeds the mean's own standard error is sd/sqrt(n), 0.22 sd at n = 20), the Monte-Carlo
standard deviation, the mean reported bounds of the three conventions and their ratios; the
constrained Xu, Zu, Mu below them; the fit time per axis. Seeds run in 2 worker processes (one
BLAS thread each); 20 seeds took 143-160 s on the idle 2-core machine (250-350 s when it was
shared with other jobs), 9-10 s of each seed's 13-14 s (median, idle) being the simulation.
Measured (truth Cn_da +0.00045, 2026-12-18): scatter/CR_H 0.23-1.01 (median 0.41),
scatter/CR_scaled 0.56-2.30 (1.07; Mw, Mq, Nv, Np, Nr, Ndh beyond 2), scatter/CR_colored
0.57-1.91 (1.05; all 23 within a factor 2); the constrained Xu, Zu, Mu 4.3, 1.9, 3.6 against
CR_colored (their bound leaves out the LSS gradients' uncertainty). At TP1 (``--point TP1``,
25 free parameters): CR_H 0.27-1.39, CR_scaled 0.67-2.86 (Mw, Mq, Xdf, Lv beyond 2),
CR_colored 0.72-2.16 (Mq 2.16 the one beyond 2, where 20 seeds leave the sd itself uncertain
by 16 %); constrained 1.9, 1.7, 2.7. At TP4: CR_colored 0.60-3.23 (Mw 3.23, Mq 2.19 beyond 2).

Run: /work/main/.venv/bin/python bench/bench_identify.py [n_seeds]
     /work/main/.venv/bin/python bench/bench_identify.py --campaign [n_seeds] [--workers N]
         [--point TP1|TP2|TP3|TP4|TP5|TP3L]
     (campaign part: 20 seeds, 2 workers and TP3 by default; any point of the campaign)
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from flightid.identify.derivid import ResponseData, fit_point_model
from flightid.identify.structures import (
    TABLE2_LONGITUDINAL,
    TABLE2_TRIM,
    longitudinal_structure,
    parameter_set,
)

CONFIG = {
    "fixed": {k: TABLE2_LONGITUDINAL[k] for k in ("Xu", "Zu", "Mu", "Xdt", "Zdt", "Mdt")},
    "eliminated": ["Xq", "Zq", "Mw", "Xde", "Xdf"],
}
BAND = (0.3, 12.0)


def responses(model, pairs, seed: int, n_d: float) -> list[ResponseData]:
    rng = np.random.default_rng(seed)
    w = np.geomspace(*BAND, 20)
    T = model.frequency_response(w)
    out = []
    for k, (o, i) in enumerate(pairs):
        g2 = 0.84 + 0.14 * np.sin(2.0 * np.log(w) + k)
        eps = np.sqrt(1 - g2) / (np.sqrt(g2) * np.sqrt(2 * n_d))
        h = T[:, model.output_index(o), model.input_index(i)]
        h = h * (1 + eps * rng.standard_normal(w.size)) * np.exp(1j * eps * rng.standard_normal(w.size))
        out.append(ResponseData(o, i, w, h, g2, BAND))
    return out


def main(n_seeds: int = 30) -> None:
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df", "dT"))
    truth = {**TABLE2_LONGITUDINAL, "tau_alpha": 0.0}
    ps = parameter_set(s, truth, CONFIG)
    model = s.build(ps.expand())
    pairs = [(o, i) for o in s.outputs for i in ("de", "df")]
    for n_d in (5.0, 20.0):
        est, cr, crs, crc, times, jave = [], [], [], [], [], []
        for seed in range(n_seeds):
            data = responses(model, pairs, seed, n_d)
            t0 = time.perf_counter()
            r = fit_point_model(s, data, ps, n_starts=3)
            times.append(time.perf_counter() - t0)
            free = [r.estimate(k) for k in r.free]
            est.append([p.value for p in free])
            cr.append([p.cr for p in free])
            crs.append([p.cr * p.cr_scaled_percent / p.cr_percent for p in free])
            crc.append([p.cr * p.cr_colored_percent / p.cr_percent for p in free])
            jave.append(r.j_ave)
        est, cr, crs, crc = map(np.array, (est, cr, crs, crc))
        print(f"\nn_d = {n_d:g}, {n_seeds} seeds, J_ave mean {np.mean(jave):.3f}")
        print(f"{'param':6s} {'truth':>10s} {'mean':>10s} {'bias/sd':>8s} {'scatter':>10s} "
              f"{'CR_H':>10s} {'CR_sc':>10s} {'CR_col':>10s} {'sd/CR_H':>8s} {'sd/CR_sc':>8s} "
              f"{'sd/CR_col':>9s}")
        for j, k in enumerate(r.free):
            sd = est[:, j].std(ddof=1)
            bias = (est[:, j].mean() - truth[k]) / sd
            print(f"{k:6s} {truth[k]:10.5g} {est[:, j].mean():10.5g} {bias:8.2f} {sd:10.3g} "
                  f"{cr[:, j].mean():10.3g} {crs[:, j].mean():10.3g} {crc[:, j].mean():10.3g} "
                  f"{sd / cr[:, j].mean():8.3f} {sd / crs[:, j].mean():8.3f} "
                  f"{sd / crc[:, j].mean():9.3f}")
        print(f"one axis fit (14 responses, {len(r.free)} free, 3 starts, with bounds): "
              f"median {np.median(times):.3f} s, max {np.max(times):.3f} s (target < 2 s)")


# --------------------------------------------------------------------------- part 2: campaign
TP = os.environ.get("FLIGHTID_MC_POINT", "TP3")
"""The test point of part 2 (``--point``; an environment variable so the spawned workers see it)."""
FLOWN = ("sweep", "lss")
"""What is flown per seed: the point's ten sweeps (both axes) and its LSS record (trim, Eq. 11)."""


def _fly(seed: int, out_dir: Path) -> tuple[Path, dict, float]:
    """The point's sweeps and LSS record of the quick campaign for ``seed`` (the same cases, with
    the same per-record random streams, as ``generate_campaign(seed=seed, quick=True)``; the full
    campaign's for a point the quick one does not fly), written as a small HDF5 campaign folder;
    returns (manifest, truth, simulation s)."""
    from flightid.flightsim.campaign import build_cases, plan_campaign, simulate_batch, write_outputs

    quick = any(p.condition.id == TP for p in plan_campaign(quick=True))
    cases, plan, truth = build_cases(seed, quick=quick)
    pick = [i for i, p in enumerate(plan) if p.condition.id == TP and p.maneuver in FLOWN]
    cases, plan = [cases[i] for i in pick], [plan[i] for i in pick]
    t0 = time.perf_counter()
    sims = simulate_batch(cases)
    t_sim = time.perf_counter() - t0
    manifest, _, _ = write_outputs(out_dir, sims, plan, cases, truth, seed, "hdf5")
    return manifest, truth, t_sim


def _with_statuses(ps, status: dict, fixed_values: dict, fix_instead: dict):
    """``ps`` (this seed's start values and LSS constraints) with seed 0's final statuses."""
    if set(ps.names) != set(status):
        raise RuntimeError(f"parameters differ from seed 0: {sorted(set(ps.names) ^ set(status))}")
    for name in ps.names:
        want, have = status[name], ps.status[name]
        if want == have:
            continue
        if "constrained" in (want, have):
            raise RuntimeError(f"{name}: constrained in one seed only ({have} vs {want})")
        value = fix_instead.get(name, fixed_values.get(name)) if want == "fixed" else None
        ps = ps.with_status(name, want, value)
    return ps


def _identify_point(manifest: Path, out_dir: Path, final: dict | None) -> tuple[dict, dict]:
    """The pipeline (``run_until(..., "identify")``: validate, load, checks, LSS, frequency
    responses, point models) on the point. Its structure-determination call is replaced for this
    run only: with ``final`` None the pipeline's own ``determine_structure`` runs and its final
    statuses are kept, and then (every seed alike) one fit with those statuses from the
    pipeline's start values (``fit_point_model``, 3 starts)."""
    import flightid.pipeline.identification as ident
    from flightid.identify.derivid import fit_point_model
    from flightid.pipeline.stages import run_until, start_run

    info: dict = {}
    original = ident.determine_structure

    def fixed_structure(structure, data, ps, **kw):
        axis = structure.axis
        a = info.setdefault(axis, {})
        if final is None:
            t0 = time.perf_counter()
            det = original(structure, data, ps, **kw)
            a["t_determine"] = time.perf_counter() - t0
            a["structure"] = {"status": dict(det.parameter_set.status),
                              "values": dict(det.parameter_set.values)}
            a["log"] = [f"{s.parameter} {s.action} ({s.reason}; J_ave {s.j_ave_before:.3f} -> "
                        f"{s.j_ave_after:.3f})" for s in det.log]
            a["determined"] = det.values
            spec = a["structure"]
        else:
            spec = final[axis]
        ps = _with_statuses(ps, spec["status"], spec["values"], dict(kw.get("fix_instead") or {}))
        t0 = time.perf_counter()
        r = fit_point_model(structure, data, ps, n_starts=kw.get("n_starts", 3))
        a["t_fit"] = time.perf_counter() - t0
        a["responses"] = [f"{d.output}/{d.input}" for d in data]
        return r

    ident.determine_structure = fixed_structure
    try:
        run, results = start_run(manifest, out_dir, None, None)
        run_until(run, results, "identify", {"test_points": [TP]})
    finally:
        ident.determine_structure = original
    return results, {**info, "stages_s": dict(run.timings_s)}


def _seed(args: tuple[int, dict | None]) -> dict:
    """One Monte-Carlo sample: fly the point, run the pipeline, keep the point-model numbers."""
    seed, final = args
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"mc_{TP.lower()}_{seed}_") as d:
        manifest, truth, t_sim = _fly(seed, Path(d))
        results, info = _identify_point(manifest, Path(d), final)
    out: dict = {"seed": seed, "t_sim": t_sim, "t_total": time.perf_counter() - t0,
                 "stages_s": info.pop("stages_s"), "failures": results["failures"], "axes": {}}
    for pm in results["point_models"]:
        rows = {}
        for k, p in pm["parameters"].items():
            if p["status"] in ("free", "constrained") and p["cr"] is not None:
                rows[k] = (p["status"], p["value"], p["cr"],
                           p["cr"] * p["cr_scaled_percent"] / p["cr_percent"],
                           p["cr"] * (p.get("cr_colored_percent") or math.nan) / p["cr_percent"])
        out["axes"][pm["axis"]] = {"params": rows, "j_ave": pm["j_ave"], **info[pm["axis"]]}
    if final is None:
        cond = truth["conditions"][TP]
        out["truth"] = {**cond["longitudinal"], **cond["lateral"],
                        "tau_alpha": truth["sensors"]["tau_alpha_s"],
                        "tau_beta": truth["sensors"]["tau_beta_s"]}
    return out


def _table(axis: str, samples: list[dict], truth: dict, ratios: dict, constrained: dict
           ) -> None:
    seeds = [s["seed"] for s in samples if axis in s["axes"]]
    ax = [s["axes"][axis] for s in samples if axis in s["axes"]]
    names = list(ax[0]["params"])
    j = np.array([a["j_ave"] for a in ax])
    n_free = sum(1 for v in ax[0]["params"].values() if v[0] == "free")
    print(f"\n{TP} {axis}: {len(ax)} seeds, J_ave mean {j.mean():.2f} "
          f"({j.min():.2f}-{j.max():.2f}), seed {seeds[0]} fits {len(ax[0]['responses'])} "
          f"responses: {' '.join(ax[0]['responses'])}")
    ref = set(ax[0]["responses"])
    for seed, a in zip(seeds, ax):  # the fit-band rule keeps a response or not per seed
        if set(a["responses"]) != ref:
            print(f"  seed {seed}: without {' '.join(sorted(ref - set(a['responses']))) or '-'}, "
                  f"with {' '.join(sorted(set(a['responses']) - ref)) or '-'}")
    print(f"{'param':9s} {'truth':>10s} {'mean':>10s} {'bias%':>7s} {'bias/sd':>7s} "
          f"{'MC sd':>9s} {'CR_H':>9s} {'CR_sc':>9s} {'CR_col':>9s} {'sd/CR_H':>7s} "
          f"{'sd/CR_sc':>8s} {'sd/CR_col':>9s}")
    for status in ("free", "constrained"):
        if status == "constrained" and any(v[0] == status for v in ax[0]["params"].values()):
            print("constrained by Eq. 11 from each seed's own LSS record (bounds from the "
                  "constraint, without the LSS gradients' uncertainty):")
        for k in names:
            if ax[0]["params"][k][0] != status:
                continue
            v = np.array([a["params"][k][1:] for a in ax])
            sd, t = v[:, 0].std(ddof=1), truth.get(k, float("nan"))
            mean = v[:, 0].mean()
            r_h, r_s, r_c = sd / v[:, 1].mean(), sd / v[:, 2].mean(), sd / v[:, 3].mean()
            (ratios if status == "free" else constrained)[(axis, k)] = (r_h, r_s, r_c)
            print(f"{k:9s} {t:10.4g} {mean:10.4g} {100 * (mean - t) / abs(t):7.1f} "
                  f"{(mean - t) / sd:7.2f} {sd:9.3g} {v[:, 1].mean():9.3g} {v[:, 2].mean():9.3g} "
                  f"{v[:, 3].mean():9.3g} {r_h:7.3f} {r_s:8.3f} {r_c:9.3f}")
    tf = np.array([a["t_fit"] for a in ax])
    print(f"fit time ({axis}, fit_point_model: {len(ax[0]['responses'])} responses, {n_free} "
          f"free, 3 starts, with bounds): median {np.median(tf):.2f} s, max {tf.max():.2f} s; "
          f"seed-0 structure determination {ax[0].get('t_determine', float('nan')):.2f} s")


def campaign_main(n_seeds: int = 20, workers: int = 2) -> None:
    """Monte Carlo through the synthetic flight test at TP3 (part 2 of the module docstring)."""
    import multiprocessing

    os.environ["OPENBLAS_NUM_THREADS"] = "1"  # inherited by the (spawned) workers
    t0 = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        first = pool.apply(_seed, ((0, None),))
        final = {axis: a["structure"] for axis, a in first["axes"].items()}
        samples = [first]
        print(f"seed 0: structure determined, {first['t_total']:.1f} s")
        for axis, a in first["axes"].items():
            st, val = a["structure"]["status"], a["structure"]["values"]
            names = {s: [k for k, v in st.items() if v == s] for s in set(st.values())}
            fixed = ", ".join(f"{k} = {val[k]:.6g}" for k in names.get("fixed", [])) or "none"
            print(f"  {axis}: free {' '.join(names.get('free', []))}")
            print(f"  {axis}: constrained {' '.join(names.get('constrained', [])) or 'none'}; "
                  f"eliminated {' '.join(names.get('eliminated', [])) or 'none'}; fixed {fixed}")
            for line in a["log"]:
                print(f"    {line}")
            # the pipeline's own result vs the refit with its final structure (every seed's fit)
            d = max(abs(a["determined"][k] - v[1]) / v[2] for k, v in a["params"].items()
                    if v[0] == "free")
            print(f"  {axis}: refit with the final structure vs the pipeline's result: largest "
                  f"difference {d:.2g} CR_H")
        for s in pool.imap(_seed, [(k, final) for k in range(1, n_seeds)]):
            samples.append(s)
            print(f"seed {s['seed']}: simulate {s['t_sim']:.1f} s, pipeline "
                  f"{sum(s['stages_s'].values()):.1f} s, J_ave "
                  + ", ".join(f"{ax} {a['j_ave']:.2f}" for ax, a in s["axes"].items())
                  + (f", FAILURES {s['failures']}" if s["failures"] else ""), flush=True)
    wall = time.perf_counter() - t0
    ratios: dict = {}
    constrained: dict = {}
    for axis in ("longitudinal", "lateral"):
        _table(axis, samples, first["truth"], ratios, constrained)
    for j, conv in enumerate(("H-based (cr_percent)", "residual-scaled (cr_scaled_percent)",
                              "colored-residual (cr_colored_percent)")):
        r = np.array([v[j] for v in ratios.values()])
        out = [f"{ax[:3]} {k} {v[j]:.3f}" for (ax, k), v in ratios.items()
               if not 0.5 <= v[j] <= 2.0]
        print(f"sd/CR {conv}: {r.min():.2f}-{r.max():.2f}, median {np.median(r):.2f}; "
              f"{len(r) - len(out)} of {len(r)} free parameters within a factor 2"
              + (f"; outside: {', '.join(out)}" if out else "")
              + "; constrained (bounds without the LSS gradients' uncertainty): "
              + ", ".join(f"{k} {v[j]:.2f}" for (_, k), v in constrained.items()))
    print(f"(with {len(samples)} seeds a standard deviation is itself uncertain by "
          f"{100 / np.sqrt(2 * (len(samples) - 1)):.0f} %, a mean by 1/sqrt(n) = "
          f"{1 / np.sqrt(len(samples)):.2f} sd)")
    t_sim = np.array([s["t_sim"] for s in samples])
    t_seed = np.array([s["t_total"] for s in samples])
    print(f"{len(samples)} seeds in {wall:.0f} s wall ({workers} workers): per seed "
          f"{np.median(t_seed):.1f} s median (simulation {np.median(t_sim):.1f} s)")


if __name__ == "__main__":
    from _report import printed_fragment

    argv = sys.argv[1:]
    if "--campaign" in argv:
        argv.remove("--campaign")
        n_workers = 2
        if "--point" in argv:
            k = argv.index("--point")
            TP = os.environ["FLIGHTID_MC_POINT"] = argv[k + 1]
            del argv[k:k + 2]
        if "--workers" in argv:
            k = argv.index("--workers")
            n_workers = int(argv[k + 1])
            del argv[k:k + 2]
        point = os.environ.get("FLIGHTID_MC_POINT", "TP3")
        with printed_fragment(f"bench_identify_campaign_{point}",
                              f"Cramér-Rao bounds against Monte-Carlo scatter: flight test at {point}",
                              f"Seeds of {point}'s sweeps and LSS record flown through the synthetic "
                              "flight test and the pipeline's stages; scatter / bound per free "
                              "parameter for the three bound conventions."):
            campaign_main(int(argv[0]) if argv else 20, n_workers)
    else:
        with printed_fragment("bench_identify", "Cramér-Rao bounds against Monte-Carlo scatter: "
                              "Table-2 model", "Perturbed exact responses of the Table-2 model "
                              "(random-error statistics of the coherence); scatter / bound per free "
                              "parameter for the three bound conventions, and fit time."):
            main(int(argv[0]) if argv else 30)
