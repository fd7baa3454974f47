"""Joint-space PD control: the law against MuJoCo's own dynamics and actuators.

The evidence is independent of the controller's code: the dense inertia of
``mj_fullM``, the bias forces of ``mj_forward`` at chosen states and the force that
MuJoCo's servo actuators apply for a ``ctrl`` (``force = kp ctrl - kp q - kd qd``).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from lfd_envs.control.joint import JointFeedforward
from lfd_envs.physics import Physics, full_mass_matrix
from lfd_envs.robot import HOME_QPOS, build_panda_model

#: Distinct gains per joint, so that a gain applied to the wrong joint shows.
KP = np.array([300.0, 500.0, 400.0, 350.0, 120.0, 90.0, 40.0])
KD = np.array([30.0, 45.0, 25.0, 35.0, 12.0, 8.0, 4.0])


@pytest.fixture(scope="module")
def servo_physics() -> Physics:
    """The Panda with joint servos of gains ``KP``, ``KD``."""
    physics = Physics(build_panda_model(joint_gains=(KP, KD)))
    physics.set_arm_qpos(HOME_QPOS)
    return physics


def reference_feedforward(
    model: mujoco.MjModel,
    base: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
) -> np.ndarray:
    """``M(q) qdd + c(q, qd)`` on the arm by MuJoCo's forward dynamics (not RNE by hand).

    ``c`` is ``qfrc_bias`` at velocity ``qd`` minus ``qfrc_bias`` at rest (gravity), ``M``
    the dense inertia of ``mj_fullM``; the other degrees of freedom stay at ``base``, at rest.
    """
    physics = Physics(model)
    arm = physics.robot.arm_dof
    physics.data.qpos[:] = base
    physics.set_arm_qpos(q)
    gravity = physics.data.qfrc_bias[arm].copy()
    mass = full_mass_matrix(model, physics.data)[np.ix_(arm, arm)]
    physics.set_arm_qpos(q, qd)
    return mass @ qdd + physics.data.qfrc_bias[arm] - gravity


@pytest.fixture(scope="module")
def feedforward_samples(servo_physics: Physics) -> tuple[np.ndarray, ...]:
    """Reference samples (q, qd, qdd), shape (4, 7) each, with brisk velocities."""
    rng = np.random.default_rng(5)
    q = HOME_QPOS + rng.uniform(-0.5, 0.5, (4, 7))
    qd = rng.normal(0.0, 1.0, (4, 7))
    qdd = rng.normal(0.0, 3.0, (4, 7))
    return q, qd, qdd


def test_feedforward_is_inertia_and_coriolis_without_gravity(
    servo_physics: Physics, feedforward_samples: tuple[np.ndarray, ...]
) -> None:
    """``M(q) qdd + c(q, qd)`` at every sample, called in sequence and as a batch.

    Against MuJoCo's forward dynamics at each state (the fingers at the base
    configuration): a feed-forward with gravity left in, the velocity or acceleration
    dropped, or state carried over from the previous sample, fails. The batch is the
    same computation sample by sample.
    """
    model = servo_physics.model
    base = servo_physics.data.qpos.copy()
    base[servo_physics.robot.finger_qpos] = 0.035  # the base's fingers count
    feedforward = JointFeedforward(model)
    feedforward.set_base(base)
    q, qd, qdd = feedforward_samples
    expected = np.array(
        [reference_feedforward(model, base, *sample) for sample in zip(q, qd, qdd, strict=True)]
    )
    called = np.array([feedforward(*sample) for sample in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(called, expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(feedforward.batch(q, qd, qdd), called, rtol=1e-12, atol=1e-12)
    # At rest the feed-forward is exactly zero: gravity is the servos' business.
    np.testing.assert_allclose(feedforward(q[0], np.zeros(7), np.zeros(7)), 0.0, atol=1e-12)
    assert np.max(np.abs(expected)) > 1.0  # the samples exercise the terms
