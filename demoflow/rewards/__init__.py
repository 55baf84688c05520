"""Reward learners: one module per learner, a protocol and a registry (see :mod:`.base`).

Importing this package registers every learner in :data:`REWARD_LEARNERS`:
``vperl``, ``vperl-abt``, ``vperl-transition``, ``perl``, ``supervised-perl`` (seed 000 §3,
Table 3), ``giril``, ``vin``, and the adversarial ``gail`` and ``vail``.
"""

from demoflow.rewards.base import (
    REWARD_LEARNERS,
    AdversarialRewardLearner,
    BaseRewardLearner,
    DataSpec,
    LearnerConfig,
    RewardLearner,
    load_reward_model,
    make_learner,
    register_learner,
)

# Registration happens at import; the order fixes nothing but reads like the paper's tables.
from demoflow.rewards import vperl, vin, giril, gail, vail  # noqa: E402,F401  isort: skip

__all__ = [
    "REWARD_LEARNERS",
    "AdversarialRewardLearner",
    "BaseRewardLearner",
    "DataSpec",
    "LearnerConfig",
    "RewardLearner",
    "load_reward_model",
    "make_learner",
    "register_learner",
]
