"""Flat-Earth 6-DOF equations (physics/rigidbody.py): conservation laws and kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.aircraft import HEAVY
from flightid.conventions import G_FTPS2
from flightid.physics.rigidbody import acceleration_at_point, body_to_ned, rigid_body_derivative, rk4_step

MASS = HEAVY.mass_slug
J = HEAVY.inertia_slugft2


def _free(x: np.ndarray) -> np.ndarray:
    zeros = np.zeros(x.shape[:-1] + (3,))
    return rigid_body_derivative(x, zeros, zeros, MASS, J)


def test_free_fall_w_grows_at_g() -> None:
    x = np.zeros(12)
    x[11] = 20000.0
    for _ in range(100):
        x = rk4_step(_free, x, 0.01)
    print(f"after 1 s of free fall: w = {x[2]:.9f} ft/s, h = {x[11]:.6f} ft")
    assert x[2] == pytest.approx(G_FTPS2, rel=1e-12)
    assert x[11] == pytest.approx(20000.0 - 0.5 * G_FTPS2, rel=1e-12)


def test_torque_free_spin_conserves_momentum_and_energy() -> None:
    x = np.zeros(12)
    x[3:6] = [1.5, 0.4, -0.8]  # rad/s, tumbling about all axes
    h0 = np.linalg.norm(J @ x[3:6])
    e0 = 0.5 * x[3:6] @ J @ x[3:6]
    for _ in range(500):
        x = rk4_step(_free, x, 0.002)
    h1 = np.linalg.norm(J @ x[3:6])
    e1 = 0.5 * x[3:6] @ J @ x[3:6]
    print(f"|H| {h0:.6f} -> {h1:.6f} (rel {abs(h1 / h0 - 1):.2e}); "
          f"T {e0:.6f} -> {e1:.6f} (rel {abs(e1 / e0 - 1):.2e})")
    assert abs(h1 / h0 - 1.0) < 1e-8
    assert abs(e1 / e0 - 1.0) < 1e-8
    assert not np.allclose(x[3:6], [1.5, 0.4, -0.8])  # it did precess


def test_kinematics_and_gravity_in_body_axes() -> None:
    phi, theta, psi = 0.3, -0.2, 1.1
    c = body_to_ned(phi, theta, psi)
    np.testing.assert_allclose(c @ c.T, np.eye(3), atol=1e-15)
    x = np.zeros(12)
    x[0:3] = [600.0, 20.0, -30.0]
    x[6:9] = [phi, theta, psi]
    xdot = _free(x)
    ned = c @ x[0:3]
    np.testing.assert_allclose(xdot[9:12], [ned[0], ned[1], -ned[2]], rtol=1e-14)
    # with zero rates the acceleration is gravity, rotated into body axes
    np.testing.assert_allclose(c @ xdot[0:3], [0.0, 0.0, G_FTPS2], atol=1e-12)


def test_batch_and_complex_step() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(size=(4, 3, 12))
    f = rng.normal(size=(4, 3, 3)) * 1e4
    m = rng.normal(size=(4, 3, 3)) * 1e5
    batch = rigid_body_derivative(x, f, m, MASS, J)
    assert batch.shape == (4, 3, 12)
    np.testing.assert_allclose(batch[2, 1], rigid_body_derivative(x[2, 1], f[2, 1], m[2, 1],
                                                                  MASS, J), rtol=1e-14)
    e = np.zeros(12)
    e[7] = 1.0
    cs = rigid_body_derivative(x[0, 0] + 1e-20j * e, f[0, 0], m[0, 0], MASS, J).imag / 1e-20
    fd = (rigid_body_derivative(x[0, 0] + 1e-6 * e, f[0, 0], m[0, 0], MASS, J)
          - rigid_body_derivative(x[0, 0] - 1e-6 * e, f[0, 0], m[0, 0], MASS, J)) / 2e-6
    np.testing.assert_allclose(cs, fd, rtol=1e-6, atol=1e-8)


def test_acceleration_at_point() -> None:
    r = np.array([10.0, 0.0, -2.0])
    a = acceleration_at_point(np.zeros(3), np.array([0.0, 0.0, 2.0]), np.zeros(3), r)
    np.testing.assert_allclose(a, [-40.0, 0.0, 0.0])  # centripetal -r^2 x
    a = acceleration_at_point(np.zeros((2, 3)), np.zeros((2, 3)),
                              np.array([[0.0, 1.0, 0.0]] * 2), r)
    np.testing.assert_allclose(a, [[-2.0, 0.0, -10.0]] * 2)  # qdot x r: pitch-up lifts the nose
