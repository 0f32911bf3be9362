"""Campaign generator pieces (issue 3): determinism for a seed, the FCS's discrete law
(transport delay, ARI off by default, actuator limits), the vane filter delay of Eq. 4 in the
simulated records, the second accelerometer, and the ``simulate-campaign`` command's errors.

Truth is analytic (the law's equations, the Pade filter) or the simulation's own truth signals.
"""

from __future__ import annotations

import dataclasses
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from flightid.cli import main
from flightid.errors import FlightIdError
from flightid.flightsim import maneuvers as mv
from flightid.flightsim.campaign import CampaignSummary, build_cases
from flightid.flightsim.control_laws import FcsConfig, FcsGains, actuator_rates, fcs_step, initial_state
from flightid.flightsim.sensors import SensorSpec
from flightid.flightsim.simulate import SimCase, simulate_batch

TINY = ("tp3_sweep_dlat_1", "tp3l_lss", "tp1_shss", "v330l_doublet_pitch", "v330l_doublet_yaw",
        "trim_300kias")


def _truncate(case: SimCase, n: int) -> SimCase:
    m = case.maneuver
    p = m.pilot
    pilot = dataclasses.replace(
        p, vtas_ftps=None if p.vtas_ftps is None else p.vtas_ftps[:n],
        theta_deg=None if p.theta_deg is None else p.theta_deg[:n])
    short = dataclasses.replace(m, time_s=m.time_s[:n],
                                inputs={k: v[:n] for k, v in m.inputs.items()}, pilot=pilot)
    return dataclasses.replace(case, maneuver=short)


@cache
def design(seed: int) -> tuple[list[SimCase], dict]:
    cases, _, truth = build_cases(seed, quick=True)
    return cases, truth


def tiny(seed: int, seconds: float = 3.0) -> tuple[list[SimCase], dict]:
    """A few records of the quick campaign (sweep, LSS, SHSS, doublets at another loading, trim
    shot), cut to ``seconds``: same design and seeds as the campaign."""
    cases, truth = design(seed)
    n = int(seconds * 64) + 1
    return [_truncate(c, n) for c in cases if c.name in TINY], truth


def test_generation_is_deterministic_for_a_seed() -> None:
    cases, truth = tiny(0)
    assert sorted(c.name for c in cases) == sorted(TINY)
    a, b = simulate_batch(cases), simulate_batch(cases)
    again, _, truth2 = build_cases(0, quick=True)
    assert truth2 == truth  # design (trims, gains, inputs) is deterministic too
    for ra, rb in zip(a, b):
        assert ra.channels.keys() == rb.channels.keys()
        for k in ra.channels:
            assert np.array_equal(ra.channels[k], rb.channels[k]), (ra.name, k)
    other = simulate_batch(tiny(1)[0])
    differs = [k for k in a[0].channels if not np.array_equal(a[0].channels[k],
                                                               other[0].channels[k])]
    print(f"seed 1 changes {len(differs)} of {len(a[0].channels)} channels of {a[0].name}")
    assert {"q", "p", "beta", "az", "dr"} <= set(differs)  # turbulence and noise streams
    assert again[0].maneuver.inputs.keys() == cases[0].maneuver.inputs.keys()


def test_one_rk4_step_per_frame_is_accurate() -> None:
    """The default integration (one RK4 step per 64 Hz frame) against four steps per frame, calm
    air and noise-free sensors (sweep, LSS, SHSS, doublets, 5 s each): differences far below the
    sensor noise (0.1 deg, 0.15 deg/s, 0.007 g, 0.05 deg)."""
    cases = [dataclasses.replace(c, turbulence=None) for c in tiny(0, 5.0)[0]]
    quiet = SensorSpec().quiet()
    one, four = simulate_batch(cases, sensors=quiet), simulate_batch(cases, sensors=quiet,
                                                                      substeps=4)
    worst = {ch: max(float(np.max(np.abs(a.channels[ch] - b.channels[ch])))
                     for a, b in zip(one, four)) for ch in ("alpha", "beta", "q", "p", "az", "de")}
    print("largest difference, 1 vs 4 RK4 steps per frame:",
          {k: f"{v:.1e}" for k, v in worst.items()})
    noise = SensorSpec().noise
    for ch, value in worst.items():  # at least 20 times below each channel's noise
        assert value < noise[ch] / 20.0, (ch, value, noise[ch])


def test_hdf5_campaign_passes_validation(tmp_path: Path) -> None:
    """The HDF5 writer path (one file, one group per record) gives a valid campaign too (the CSV
    path is checked on the full quick campaign in tests/integration/test_campaign.py), written
    into a folder that does not exist yet."""
    from flightid.flightsim.campaign import plan_campaign, write_outputs
    from flightid.io.campaign import load_campaign, validate_campaign

    cases, truth = tiny(0, 21.0)  # long enough for a sweep record (20 s minimum)
    plan = {p.name: p for p in plan_campaign(quick=True)}
    results = simulate_batch(cases)
    manifest, truth_path, files = write_outputs(tmp_path / "new" / "campaign", results,
                                                [plan[c.name] for c in cases], cases, truth, 0,
                                                "hdf5")
    assert files == ["records.h5"] and truth_path.exists()
    assert validate_campaign(manifest) == []
    c = load_campaign(manifest)
    rec = c.load_record(next(e for e in c.records if e.maneuver == "trim"))
    assert "excited_input" not in rec.metadata or rec.metadata["excited_input"] != "none"
    assert rec.sample_rate_hz == pytest.approx(64.0)


# --- discrete FCS --------------------------------------------------------------------------------
GAINS = FcsGains(K_alpha=0.5, K_q=0.3, K_theta=0.07, K_lon=0.7, K_p=0.05, K_phi=0.3, K_lat=60.0,
                 K_beta=1.2, K_r=0.9, K_ped=3.7, K_ari=0.4)
TRIM = {k: np.zeros(1) for k in ("de0", "df0", "alpha_f0", "beta_f0", "theta0")}


def _frame(config: FcsConfig, state, k: int):  # type: ignore[no-untyped-def]
    refs = {n: np.zeros(1) for n in ("dlon", "dlat", "dped", "de_inj", "df_inj", "dh_inj")}
    refs["dlat"] = np.array([0.1 * (k + 1)])
    return fcs_step(GAINS, config, state, alpha_f_deg=np.array([0.2 * k]),
                    beta_f_deg=np.array([0.1 * k]), p_degps=np.array([1.0 * k]),
                    q_degps=np.zeros(1), r_degps=np.zeros(1), theta_deg=np.zeros(1),
                    phi_deg=np.zeros(1), refs=refs, trim=TRIM)


def test_transport_delay_and_ari_off_by_default() -> None:
    assert FcsConfig().ari_enabled is False and FcsConfig().transport_delay_frames == 1
    no_delay = FcsConfig(transport_delay_frames=0)
    s0 = initial_state(1, np.zeros((1, 5)), no_delay)
    immediate = [_frame(no_delay, s0, k) for k in range(4)]
    s1 = initial_state(1, np.zeros((1, 5)), FcsConfig())
    delayed = [_frame(FcsConfig(), s1, k) for k in range(4)]
    np.testing.assert_array_equal(delayed[0], np.zeros((1, 5)))   # trim command first
    for k in range(1, 4):  # what reaches the actuators is the previous frame's command
        np.testing.assert_array_equal(delayed[k], immediate[k - 1])
    # the law of control_laws.py: da = K_p (p + K_phi phi - K_lat dlat), dh = share da,
    # dr = -K_beta beta (+ K_ari da only when the interconnect is on)
    c = immediate[2][0]
    da = GAINS.K_p * (2.0 - GAINS.K_lat * 0.3)
    assert c[2] == pytest.approx(da) and c[3] == pytest.approx(FcsConfig().dh_share * da)
    assert c[0] == pytest.approx(GAINS.K_alpha * 0.4) and c[1] == 0.0
    assert c[4] == pytest.approx(-GAINS.K_beta * 0.2)
    ari = FcsConfig(transport_delay_frames=0, ari_enabled=True)
    s2 = initial_state(1, np.zeros((1, 5)), ari)
    with_ari = [_frame(ari, s2, k) for k in range(3)][2][0]
    assert with_ari[4] == pytest.approx(c[4] + GAINS.K_ari * da)


def test_actuators_have_rate_and_position_limits() -> None:
    cfg = FcsConfig()
    lim, rl, bw = (np.array(v) for v in (cfg.position_limit_deg, cfg.rate_limit_degps,
                                         cfg.actuator_bandwidth_radps))
    pos = np.zeros((1, 5))
    small = actuator_rates(pos, np.full((1, 5), 0.5), cfg)
    np.testing.assert_allclose(small[0], bw * 0.5)                 # first order, linear range
    big = actuator_rates(pos, np.full((1, 5), 100.0), cfg)
    np.testing.assert_allclose(big[0], rl)                         # rate limited
    near = actuator_rates(lim[None, :] - 0.01, np.full((1, 5), 100.0), cfg)
    np.testing.assert_allclose(near[0], bw * 0.01, rtol=1e-12)    # command clipped at the limit


# --- sensors in the simulated records ----------------------------------------------------------
def _pade(x: np.ndarray, tau_s: float, dt_s: float) -> np.ndarray:
    """First-order Pade delay (-s + 2/tau)/(s + 2/tau) (Eq. 4), bilinear discretization."""
    b, a = scipy.signal.bilinear([-1.0, 2.0 / tau_s], [1.0, 2.0 / tau_s], fs=1.0 / dt_s)
    zi = scipy.signal.lfilter_zi(b, a) * x[0]
    return scipy.signal.lfilter(b, a, x, zi=zi)[0]


def test_vane_filter_delay_and_second_accelerometer() -> None:
    """The logged alpha/beta are the true vane angles through the Eq. 4 filter (tau = 45 ms),
    scaled and biased, plus noise: the best-fitting tau is found by a scan; az2 sits 6 ft
    forward, so az2 - az = -qdot * 6 ft + ... (rigid-body kinematics)."""
    cases, _ = tiny(0, 8.0)
    spec = SensorSpec()
    quiet = simulate_batch(cases, sensors=spec.quiet())
    by_name = {x.name: x for x in quiet}
    dt = 1.0 / 64.0
    taus = np.arange(0.0, 0.101, 0.0025)
    rows = []
    for ch, scale, rec in (("alpha", spec.alpha_scale, "v330l_doublet_pitch"),
                           ("beta", spec.beta_scale, "v330l_doublet_yaw")):
        r = by_name[rec]
        true = r.truth[f"{ch}_vane_true"] * scale + spec.bias[ch]
        err = [np.sqrt(np.mean((r.channels[ch] - (true if t == 0 else _pade(true, t, dt))) ** 2))
               for t in taus]
        best = taus[int(np.argmin(err))]
        rows.append((ch, best, min(err), err[0]))
        assert best == pytest.approx(0.045, abs=0.005), ch
    for ch, best, e, e0 in rows:
        print(f"{ch}: best-fitting Pade tau {best * 1e3:.1f} ms (truth 45 ms), rms residual "
              f"{e:.2e} deg (without the filter {e0:.2e} deg)")
    r = by_name["v330l_doublet_pitch"]
    x_ft = spec.accel2_location_ft[0] - spec.accel_location_ft[0]
    qdot = np.gradient(np.deg2rad(r.truth["q"]), dt)
    diff = (r.channels["az2"] - spec.bias["az2"]) - (r.channels["az"] - spec.bias["az"])
    corr = np.corrcoef(diff[64:-64], -qdot[64:-64] * x_ft)[0, 1]
    print(f"az2 - az against -qdot * {x_ft:.0f} ft: correlation {corr:.3f}")
    assert corr > 0.95
    assert np.ptp(r.time_s[1:] - r.time_s[:-1]) < 1e-12 and r.time_s[1] == pytest.approx(dt)


# --- command line ----------------------------------------------------------------------------------
def test_simulate_campaign_command_errors(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["simulate-campaign", str(tmp_path / "x"), "--seed", "-1"]) == 2
    assert "seed must be >= 0" in capsys.readouterr().err
    for argv in (["simulate-campaign"], ["simulate-campaign", str(tmp_path), "--format", "xls"],
                 ["simulate-campaign", str(tmp_path), "--seed", "one"]):
        with pytest.raises(SystemExit) as err:
            main(argv)
        assert err.value.code == 2
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["simulate-campaign", str(blocker / "sub")]) == 2
    assert "write_failed" in capsys.readouterr().err


def test_simulate_campaign_command_prints_summary(tmp_path: Path, capsys: pytest.CaptureFixture,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """Wiring only (the generation itself is the quick_campaign fixture's): arguments reach
    generate_campaign and the summary with its timings is printed."""
    seen = {}

    def fake(out_dir, *, seed, quick, fmt, points):  # type: ignore[no-untyped-def]
        seen.update(out_dir=out_dir, seed=seed, quick=quick, fmt=fmt, points=points)
        return CampaignSummary(Path(out_dir), Path(out_dir) / "campaign.toml",
                               Path(out_dir) / "truth.json", ("records.h5",), ("a", "b"),
                               ("TP1", "TP3"), 2, {"design": 1.0, "simulate": 2.0, "write": 0.5})

    monkeypatch.setattr("flightid.flightsim.campaign.generate_campaign", fake)
    assert main(["simulate-campaign", str(tmp_path), "--seed", "7", "--quick",
                 "--format", "hdf5"]) == 0
    assert seen == {"out_dir": str(tmp_path), "seed": 7, "quick": True, "fmt": "hdf5", "points": None}
    out = capsys.readouterr().out
    print(out)
    assert "2 records" in out and "simulate 2.0 s" in out and "truth.json" in out
    assert main(["simulate-campaign", str(tmp_path), "--points", "12"]) == 0
    assert seen["points"] == 12 and "12-point grid campaign" in capsys.readouterr().out


def test_maneuver_building_blocks() -> None:
    t = mv.frame_time(10.0)
    assert t.size == 641 and t[-1] == 10.0
    d = mv.doublet(10.0, 2.0, 1.0)
    assert d.max() == pytest.approx(2.0) and d.min() == pytest.approx(-2.0)
    assert abs(d.sum()) < 1e-9 and d[0] == 0.0 and d[-1] == 0.0
    s = mv.automated_sweep(60.0, 1.0, omega_min_radps=0.3, omega_max_radps=16.0)
    assert np.max(np.abs(s)) <= 1.0 + 1e-12 and s[0] == 0.0 and s[-1] == 0.0
    w = np.array([0.3, 3.0, 16.0])
    prof = mv.automated_sweep(60.0, 1.0, amplitude_profile=(w, np.array([1.0, 3.0, 3.0])))
    assert np.max(np.abs(prof)) > 2.5  # the amplitude table opens up the higher frequencies
    with pytest.raises(FlightIdError):
        mv.piloted_sweep(20.0, 1.0, np.random.default_rng(0))
