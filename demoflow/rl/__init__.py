"""Policy optimisation on learned rewards: SB3 PPO/TRPO composed, never subclassed.

Modules, in the order the data flows:

* :mod:`.hyperparams` + ``hyperparams.yaml`` - PPO/TRPO/BC settings per task family (seed 000
  F.1 continuous, §4.1 Atari, seed 002 warehouse, seed 001 Table 3.3 TRPO) and the JSON policy
  spec a policy artefact records;
* :mod:`.envs` - the training VecEnv and ``termination="hidden"`` (:class:`AbsorbingTermination`:
  fixed horizon, absorbing state after the true termination);
* :mod:`.reward_wrapper` - :class:`LearnedRewardVecEnv`: the reward model's reward computed in
  one batch over all envs, the true reward kept in ``info``; reward standardisation on top;
* :mod:`.bc` - behavioural cloning of SB3's ActorCriticPolicy (so BC warm-starts PPO);
* :mod:`.sequences` - ``ppo``, ``bc+ppo``, ``gail``, ``bc+gail``, ``bc+gail+ppo``, ... as phases;
* :mod:`.callbacks` - curves, checkpoints, discriminator updates, progress, the LR schedule;
* :mod:`.train` - :func:`run_finetune`, the engine of the finetune stage;
* :mod:`.policy_io` - policy artefacts as safetensors + JSON (no pickles needed to load);
* :mod:`.evaluation` - fixed-seed evaluation on the true reward and its statistics;
* :mod:`.lineage` - finding a task, dataset or expert up an artefact's parents.

Heavy imports (torch, SB3) happen when these modules are imported, not when this package is:
stage modules import them inside their ``run`` functions.
"""
