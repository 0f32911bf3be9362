"""The compiled stitched-model kernel against independent numpy statements of the same equations:
the force model of docs/method.md §11.4 written with numpy here, and the project's rigid-body
equations (:func:`flightid.physics.rigidbody.rigid_body_derivative`)."""

from __future__ import annotations

import numpy as np

from flightid.aircraft import LIGHT
from flightid.physics.rigidbody import rigid_body_derivative
from flightid.stitch.kernel import NK
from flightid.stitch.model import StitchedModel


def _numpy_forces(model: StitchedModel, run, x, u, wind, quasi_static=False):
    vel = x[:, 0:3] - wind[:, 0:3]
    rates = x[:, 3:6] - wind[:, 3:6]
    vt = np.linalg.norm(vel, axis=1)
    g = model._grid
    vs = vt if quasi_static else x[:, 12]
    vc = np.clip(vs, g[0], g[-1])
    k = np.clip(np.searchsorted(g, vc, side="right") - 1, 0, g.size - 2)
    row = run.table[k] + run.slope[k] * (vc - g[k])[:, None]
    z = np.column_stack([np.ones(len(x)), vel[:, 0] - row[:, NK], vel[:, 1],
                         vel[:, 2] - row[:, NK + 1], rates, u[:, :5] - row[:, NK + 2:]])
    K = row[:, :NK].reshape(-1, 6, 13)
    sigma = np.interp(x[:, 11], model._h_grid, model._sigma)
    F = sigma[:, None] * np.einsum("nij,nj->ni", K[:, :, :12], z) + K[:, :, 12] * u[:, 5:6]
    return F, vt


def test_kernel_matches_numpy_equations(model: StitchedModel) -> None:
    rng = np.random.default_rng(1)
    tr = model.trim(kias=330.0, loading=LIGHT)
    n = 200
    x = tr.x0 + rng.normal(size=(n, 13)) * np.array([30, 10, 10, 0.3, 0.3, 0.3, 0.5, 0.2, 3.0,
                                                       1e3, 1e3, 4e3, 200.0])
    x[:5, 12] = [50.0, 2000.0, 0.0, -10.0, 1e4]  # table ends held
    x[5:8, 11] = [-5000.0, 60000.0, 49999.0]     # density table ends held
    u = tr.controls0 + rng.normal(size=(n, 6)) * np.array([2, 2, 2, 2, 2, 300.0])
    wind = rng.normal(size=(n, 6)) * np.array([5, 5, 5, 0.05, 0.05, 0.05])
    run = model._run(LIGHT)
    for qs in (False, True):
        F_ref, vt_ref = _numpy_forces(model, run, x, u, wind, qs)
        F, vt = model._forces(run, x, u, wind, qs)
        np.testing.assert_allclose(F, F_ref, rtol=1e-12, atol=1e-9 * np.abs(F_ref).max())
        np.testing.assert_allclose(vt, vt_ref, rtol=1e-14)
        xdot = model._derivative(run, x, u, wind, qs)
        ref = rigid_body_derivative(x[:, :12], F_ref[:, :3], F_ref[:, 3:], run.mass, run.inertia)
        scale = np.abs(ref).max(axis=0) + 1e-12
        assert np.max(np.abs(xdot[:, :12] - ref) / scale) < 1e-11
        np.testing.assert_allclose(xdot[:, 12], (vt_ref - x[:, 12]) / model.tau_f_s,
                                   rtol=1e-12, atol=1e-9)


def test_warm_compiles_the_model_s_one_specialization_per_kernel(model: StitchedModel) -> None:
    """kernel.warm() compiles exactly the argument types the model passes, and the RK4 loop
    calls the derivative with a run-time bool: one specialization of each kernel, not two
    (a literal False typed a second one, ~1.5 s more of cold compile, issue 22)."""
    from flightid.stitch import kernel

    kernel.warm()
    tr = model.trim(model.tables.trim_vtas_ftps[1], alt_ft=model.tables.ref_alt_ft, loading=LIGHT)
    model.simulate(np.arange(0.0, 0.05, 0.01), tr)
    run = model._run(LIGHT)
    x = np.atleast_2d(tr.x0)
    model._forces(run, x, np.atleast_2d(tr.controls0), None)
    model._derivative(run, x, np.atleast_2d(tr.controls0), None)
    for f in (kernel.forces_into, kernel.derivative_into, kernel.rk4_into):
        assert len(f.signatures) == 1, (f.__name__, f.signatures)
