"""Monte-Carlo calibration of the DERIVID-like Cramer-Rao bounds, and fit timing.

Table-2 model (300 KIAS heavy, Eq. 7, 14 responses q/alpha/ax/az/udot/wdot/theta for de and
df). Each seed perturbs the exact responses with the statistics the coherence implies through the
random-error formula of methods.md 2.7: eps_r = sqrt(1 - g2)/(|g| sqrt(2 n_d)),
|H| -> |H| (1 + eps_r n1), phase -> phase + eps_r n2 (rad), n1, n2 ~ N(0, 1) independent per
point. The data sit on the 20-point fit grid (no interpolation between correlated points), the
coherence varies 0.70-0.98 along frequency. For each free parameter it prints the Monte-Carlo
scatter (std over seeds) divided by the mean reported bound, for the H-based (CIFER, reported as
``cr_percent``) and the residual-scaled (``cr_scaled_percent``) conventions. A ratio of 1 means
the bound equals the actual scatter.

Run: /work/main/.venv/bin/python bench/bench_identify.py [n_seeds]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from flightid.identify.derivid import ResponseData, fit_point_model
from flightid.identify.structures import (
    TABLE2_LONGITUDINAL, TABLE2_TRIM, longitudinal_structure, parameter_set)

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
        est, cr, crs, times, jave = [], [], [], [], []
        for seed in range(n_seeds):
            data = responses(model, pairs, seed, n_d)
            t0 = time.perf_counter()
            r = fit_point_model(s, data, ps, n_starts=3)
            times.append(time.perf_counter() - t0)
            free = [r.estimate(k) for k in r.free]
            est.append([p.value for p in free])
            cr.append([p.cr for p in free])
            crs.append([p.cr * p.cr_scaled_percent / p.cr_percent for p in free])
            jave.append(r.j_ave)
        est, cr, crs = map(np.array, (est, cr, crs))
        print(f"\nn_d = {n_d:g}, {n_seeds} seeds, J_ave mean {np.mean(jave):.3f}")
        print(f"{'param':6s} {'truth':>10s} {'mean':>10s} {'bias/sd':>8s} {'scatter':>10s} "
              f"{'CR_H':>10s} {'CR_sc':>10s} {'sd/CR_H':>8s} {'sd/CR_sc':>8s}")
        for j, k in enumerate(r.free):
            sd = est[:, j].std(ddof=1)
            bias = (est[:, j].mean() - truth[k]) / sd
            print(f"{k:6s} {truth[k]:10.5g} {est[:, j].mean():10.5g} {bias:8.2f} {sd:10.3g} "
                  f"{cr[:, j].mean():10.3g} {crs[:, j].mean():10.3g} "
                  f"{sd / cr[:, j].mean():8.3f} {sd / crs[:, j].mean():8.3f}")
        print(f"one axis fit (14 responses, {len(r.free)} free, 3 starts, with bounds): "
              f"median {np.median(times):.3f} s, max {np.max(times):.3f} s (target < 2 s)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 30)
