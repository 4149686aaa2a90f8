"""pushjax.geometry: one implementation for numpy and jax.numpy, checked against each other
and against MuJoCo."""
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from pushjax import geometry as g

YAWS = np.linspace(-np.pi + 1e-3, np.pi - 1e-3, 13)


@pytest.mark.parametrize("yaw", YAWS)
def test_down_rotation_is_rz_rx_pi_on_both_backends(yaw):
    rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    rx = np.diag([1.0, -1.0, -1.0])
    R_np = g.down_rotation(yaw, np)
    R_jx = np.asarray(jax.jit(lambda y: g.down_rotation(y, jnp))(jnp.float32(yaw)))
    assert np.allclose(R_np, rz @ rx, atol=1e-12) and np.allclose(R_jx, R_np, atol=1e-6)
    assert g.yaw_of(R_np, np) == pytest.approx(yaw, abs=1e-9)  # the x axis keeps the yaw


def test_rotation_angle_matches_mujoco_and_is_backend_independent():
    rng = np.random.default_rng(0)
    for _ in range(20):
        qa, qb = rng.normal(size=4), rng.normal(size=4)
        qa, qb = qa / np.linalg.norm(qa), qb / np.linalg.norm(qb)
        Ra, Rb = g.quat_to_mat(qa), g.quat_to_mat(qb)
        dq = np.zeros(4)
        neg = np.zeros(4)
        mujoco.mju_negQuat(neg, qa)
        mujoco.mju_mulQuat(dq, neg, qb)
        expected = 2 * np.arccos(min(1.0, abs(dq[0])))
        assert g.rotation_angle(Ra, Rb, np) == pytest.approx(expected, abs=1e-7)
        assert float(g.rotation_angle(jnp.asarray(Ra), jnp.asarray(Rb), jnp)) == pytest.approx(expected, abs=1e-3)
