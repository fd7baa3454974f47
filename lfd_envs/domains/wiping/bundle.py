"""The wiping task for the experiments: ``lfd/PandaWiping-v0``'s bundle (thesis chapter 3)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from lfd_envs.bundle import LearnerSpec, RLSettings, TaskBundle, fixed_test_contexts
from lfd_envs.domains.wiping.task import CONTACT_HEIGHT, WipingTask
from lfd_envs.oracle import FixedDurationOracle, Oracle
from lfd_envs.task import Task


def wiping_starts() -> NDArray[np.float64]:
    """Five start positions of the tcp (m) for the robot experiment (thesis 3.5.4).

    Two over the demonstrated area, three outside it (beyond the board's edges or high
    above it).
    """
    return np.array(
        [
            [0.50, 0.00, CONTACT_HEIGHT + 0.06],
            [0.45, 0.10, CONTACT_HEIGHT + 0.10],
            [0.64, -0.21, CONTACT_HEIGHT + 0.20],
            [0.36, 0.21, CONTACT_HEIGHT + 0.25],
            [0.62, 0.20, CONTACT_HEIGHT + 0.08],
        ]
    )


def _episode_teacher(oracle: Oracle, task: Task) -> FixedDurationOracle:
    """Wiping demonstrations one episode long (the episodic action's movements)."""
    return FixedDurationOracle(oracle, task.episode_duration)


#: The domain's tasks (registered by ``import lfd_envs``).
TASKS = (
    TaskBundle(
        name="wiping",
        env_id="lfd/PandaWiping-v0",
        entry_point="lfd_envs.domains.wiping:make_wiping",
        # 20 s at 20 Hz; execute() and oracles may lengthen an episode through reset options.
        max_episode_steps=400,
        make_task=WipingTask,
        test_contexts=fixed_test_contexts(wiping_starts),
        cost_unit="fraction of the ink left",
        description="wipe ink off a whiteboard (chapter 3)",
        rl=RLSettings(
            # The FMP learns from one long demonstration (the oracle's 2 minutes).
            learners={"FMP": LearnerSpec("fmp", quick={"demonstration_s": 30.0})},
            n_basis=40,
            basis="evenly_spread",
            demonstration_stream=(0, 9),
            clip_movements=False,
            episodic_teacher=_episode_teacher,
            # scripts/tune_rl.py on 3 development starts (docs/results/rl-tuning): per-start
            # CMA-ES after 150 rollouts erases everything (0 ink left) at sigma0 0.1 (0.27 at
            # 0.3; spread 4: 0.05, 0.37); the episodic PPO after 500 rollouts 0.35 at a
            # standard deviation of 0.3 (0.37 at 0.1).
            spread=2.0,
            cma_sigma0=0.1,
            episodic_log_std=-1.204,
        ),
    ),
)
