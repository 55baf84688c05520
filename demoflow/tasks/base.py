"""The task registry: what an environment is, what its demonstrations hold, how it is scored.

Every task has two environments built from one gymnasium id:

* the **record** env (``task.make()``): its observations are exactly what a dataset stores
  (a float32 state vector, or an 84×84×3 uint8 RGB frame for Atari);
* the **learner** env (``task.make(learning=True)``): the record env plus the learner's wrappers
  (Atari: grey frames stacked four deep; state tasks: nothing more).

Both put the record-level observation in ``info["record_obs"]`` on reset and on every step, so a
collector can drive the learner env with an expert and still store what the record env saw.
:meth:`Task.learning_obs` rebuilds the learner's inputs from stored record observations with the
same preprocessing, which is how datasets become :class:`demoflow.data.types.Transitions`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from demoflow.errors import DataError
from demoflow.registry import Registry

Modality = Literal["state", "image"]
RECORD_OBS_KEY = "record_obs"


@dataclass(frozen=True)
class EvalProtocol:
    """How a policy is scored on the TRUE reward.

    Attributes:
        episodes: evaluation episodes (seed 002 uses 200, seed 001 100).
        horizon: maximum steps per episode (None: the env's own time limit).
        success_threshold: an episode whose return reaches this counts as a success (None: the
            task has no return-based success rule).
        threshold: mean evaluation return that counts as "solved" for sample-efficiency curves
            (timesteps until the mean return first reaches it; SPEC "Evaluation protocol").
            None: same as ``success_threshold``.
        seed: first evaluation seed; episode k uses ``seed + k``.
        deterministic: act with the policy's mode (True) or sample from it (False). Atari
            samples, as RL Zoo does: a deterministic policy can stall forever (never pressing FIRE).
    """

    episodes: int = 200
    horizon: int | None = None
    success_threshold: float | None = None
    threshold: float | None = None
    seed: int = 10_000
    deterministic: bool = True

    @property
    def solved_threshold(self) -> float | None:
        """The sample-efficiency threshold (``threshold``, else ``success_threshold``)."""
        return self.threshold if self.threshold is not None else self.success_threshold

    def seeds(self, episodes: int | None = None) -> list[int]:
        """The evaluation seeds: ``seed, seed + 1, ...`` (``episodes`` of them, default all)."""
        return [self.seed + k for k in range(self.episodes if episodes is None else episodes)]


@dataclass(frozen=True)
class ReferenceScores:
    """Scores known from the studies, for side-by-side tables (None where a study gives none).

    Attributes:
        random: return of a uniformly random policy.
        demo: return of the demonstrations the study learnt from.
        expert: return of the study's expert (the demonstrator's full-episode score).
        source: where the numbers come from (seed file and table).
    """

    random: float | None = None
    demo: float | None = None
    expert: float | None = None
    source: str = ""


class RecordObservationInfo(gym.Wrapper):
    """Copies the observation into ``info["record_obs"]`` on reset and on every step.

    It sits right on top of the record env, below any learner wrapper, so whatever the learner
    sees, the info always carries what a dataset stores.
    """

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        return obs, {**info, RECORD_OBS_KEY: np.array(obs, copy=True)}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, RECORD_OBS_KEY: np.array(obs, copy=True)}


class Float32Observation(gym.ObservationWrapper):
    """Casts a Box observation (MuJoCo's float64) to float32, bounds included."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        space = env.observation_space
        self.observation_space = gym.spaces.Box(
            space.low.astype(np.float32), space.high.astype(np.float32), space.shape, dtype=np.float32
        )

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.asarray(observation, dtype=np.float32)


@dataclass(frozen=True, eq=False)
class Task:
    """One registered task (state-vector tasks use this class as is; Atari subclasses it).

    Attributes:
        name: registry name (the gymnasium id without namespace, e.g. ``CartPole-v1``, ``Breakout-v5``).
        env_id: gymnasium id passed to ``gym.make`` (``ALE/Breakout-v5``).
        family: "classic", "mujoco", "atari" or "custom".
        modality: "state" (a vector ``observation.state``) or "image" (``observation.image``).
        make_kwargs: extra ``gym.make`` arguments.
        eval: the evaluation protocol.
        reference: reference scores from the studies.
        card: Markdown paragraph describing the task for dataset cards.
        has_lives: whether ``info["lives"]`` exists (Atari): enables one-life truncation.
        success_key: info key that marks success, when the task defines one (custom tasks).
        fps: control rate in steps per second (LeRobot ``fps``; env ``metadata["render_fps"]``,
            i.e. 1/dt for MuJoCo, 60/4 for Atari after frame skip).
        obs_names: one name per state dimension (LeRobot feature ``names``); empty for images.
        action_names: one name per action dimension (continuous), or ``("action",)`` (discrete).
    """

    name: str
    env_id: str
    family: str
    modality: Modality = "state"
    make_kwargs: dict[str, Any] = field(default_factory=dict)
    eval: EvalProtocol = EvalProtocol()
    reference: ReferenceScores = ReferenceScores()
    card: str = ""
    has_lives: bool = False
    success_key: str | None = None
    fps: int = 50
    obs_names: tuple[str, ...] = ()
    action_names: tuple[str, ...] = ()

    # ------------------------------------------------------------------ environments
    def make(
        self,
        learning: bool = False,
        render_mode: str | None = None,
        record_info: bool = True,
        **overrides: Any,
    ) -> gym.Env:
        """Create the record env (default) or the learner env (``learning=True``).

        Args:
            learning: add the learner's wrappers (Atari: grey + 4-frame stack).
            render_mode: passed to ``gym.make`` ("rgb_array" for videos and Rerun).
            record_info: put ``info["record_obs"]`` on every reset/step. Training turns it off to
                save a copy per step; collection needs it.
            **overrides: extra ``gym.make`` arguments on top of ``make_kwargs``.

        Returns:
            The wrapped gymnasium env.
        """
        kwargs = {**self.make_kwargs, **overrides}
        if render_mode is not None:
            kwargs["render_mode"] = render_mode
        env = self._wrap_record(self._gym_make(**kwargs))
        if record_info:
            env = RecordObservationInfo(env)
        return self._wrap_learning(env) if learning else env

    def _gym_make(self, **kwargs: Any) -> gym.Env:
        """The raw gymnasium env (families needing a registration step override this)."""
        return gym.make(self.env_id, **kwargs)

    def _wrap_record(self, env: gym.Env) -> gym.Env:
        """Record-level wrappers: state vectors are stored (and learnt from) as float32."""
        space = env.observation_space
        if isinstance(space, gym.spaces.Box) and space.dtype != np.float32:
            # MuJoCo returns float64; the dataset stores float32, so the env does too and a
            # policy sees bit-for-bit what a dataset replays.
            env = Float32Observation(env)
        return env

    def _wrap_learning(self, env: gym.Env) -> gym.Env:
        """Learner wrappers on top of the record env (none for state tasks)."""
        return env

    # ------------------------------------------------------------------ spaces
    @cached_property
    def _spaces(self) -> tuple[gym.Space, gym.Space, gym.Space]:
        """(record observation space, learner observation space, action space), from one env."""
        env = self.make(learning=True, record_info=False)
        try:
            return self._record_space_of(env), env.observation_space, env.action_space
        finally:
            env.close()

    def _record_space_of(self, learner_env: gym.Env) -> gym.Space:
        """Record observation space, given the learner env (state tasks: they are the same env)."""
        return learner_env.observation_space

    @property
    def observation_space(self) -> gym.Space:
        """Observation space of the LEARNER env (Atari: Box(0, 255, (4, 84, 84), uint8))."""
        return self._spaces[1]

    @property
    def record_observation_space(self) -> gym.Space:
        """Observation space of the record env (what a dataset stores)."""
        return self._spaces[0]

    @property
    def action_space(self) -> gym.Space:
        return self._spaces[2]

    @property
    def discrete(self) -> bool:
        return isinstance(self.action_space, gym.spaces.Discrete)

    @property
    def n_actions(self) -> int | None:
        """Number of discrete actions, or None for a continuous action space."""
        return int(self.action_space.n) if self.discrete else None

    @property
    def action_dim(self) -> int:
        """1 for a discrete action (stored as shape (1,)), else the Box's dimension."""
        return 1 if self.discrete else int(np.prod(self.action_space.shape))

    # ------------------------------------------------------------------ data plane
    def features(self) -> dict[str, dict[str, Any]]:
        """LeRobot feature spec of the observation and the action (collect adds the rest).

        Returns:
            ``{"observation.state" | "observation.image": {...}, "action": {...}}`` with
            ``dtype``, ``shape`` and ``names`` per feature. Discrete actions are int64 (1,);
            continuous ones float32 (action_dim,).
        """
        shape = tuple(int(d) for d in self.record_observation_space.shape)
        if self.modality == "image":
            obs = {"observation.image": {"dtype": "image", "shape": shape, "names": ["height", "width", "channels"]}}
        else:
            names = list(self.obs_names) if len(self.obs_names) == shape[0] else [f"s{i}" for i in range(shape[0])]
            obs = {"observation.state": {"dtype": "float32", "shape": shape, "names": names}}
        if self.discrete:
            action = {"dtype": "int64", "shape": (1,), "names": ["action"]}
        else:
            dim = self.action_dim
            names = list(self.action_names) if len(self.action_names) == dim else [f"a{i}" for i in range(dim)]
            action = {"dtype": "float32", "shape": (dim,), "names": names}
        return {**obs, "action": action}

    @property
    def obs_key(self) -> str:
        """The dataset key of the observation feature."""
        return "observation.image" if self.modality == "image" else "observation.state"

    def learning_obs(self, record_obs: np.ndarray, episode_starts: np.ndarray | None = None) -> np.ndarray:
        """Rebuild the learner's inputs from stored record observations.

        Args:
            record_obs: (T, *record_shape) observations as a dataset stores them, in time order,
                possibly several episodes back to back.
            episode_starts: (T,) bool, True at the first frame of each episode (frame 0 always
                starts one). State tasks ignore it.

        Returns:
            (T, *learning_shape): for state tasks the same vectors as float32.
        """
        record_obs = self._check_record_obs(record_obs)
        return np.asarray(record_obs, dtype=np.float32)

    def _check_record_obs(self, record_obs: np.ndarray) -> np.ndarray:
        record_obs = np.asarray(record_obs)
        want = tuple(self.record_observation_space.shape)
        if record_obs.shape[1:] != want:
            raise DataError(
                f"observations of shape {record_obs.shape[1:]} do not fit task {self.name} (record shape {want})",
                self.name,
                "pass (T, *record_shape) observations as the dataset stores them",
            )
        return record_obs

    def summary(self) -> dict[str, Any]:
        """A JSON-able description (for cards, ``demoflow tasks`` and manifests)."""
        return {
            "name": self.name,
            "env_id": self.env_id,
            "family": self.family,
            "modality": self.modality,
            "fps": self.fps,
            "has_lives": self.has_lives,
            "discrete": self.discrete,
            "features": self.features(),
            "learning_shape": list(self.observation_space.shape),
            "eval": {
                "episodes": self.eval.episodes,
                "horizon": self.eval.horizon,
                "success_threshold": self.eval.success_threshold,
                "threshold": self.eval.solved_threshold,
                "seed": self.eval.seed,
                "deterministic": self.eval.deterministic,
            },
            "reference": {
                "random": self.reference.random,
                "demo": self.reference.demo,
                "expert": self.reference.expert,
                "source": self.reference.source,
            },
        }


def episode_starts_from_index(episode_index: np.ndarray) -> np.ndarray:
    """(T,) bool starts from a (T,) episode index column (True where the index changes)."""
    episode_index = np.asarray(episode_index)
    starts = np.ones(len(episode_index), dtype=bool)
    starts[1:] = episode_index[1:] != episode_index[:-1]
    return starts


TASKS: Registry[Task] = Registry("task")


def get_task(name: str) -> Task:
    """Look a task up by name; an unknown name lists the known ones.

    ``ALE/Breakout-v5`` (the gymnasium id) is accepted for ``Breakout-v5``.
    """
    from demoflow import tasks as _families  # noqa: F401  (importing registers every family)

    if name not in TASKS and name.startswith("ALE/"):
        name = name.removeprefix("ALE/")
    return TASKS.get(name, "task registry")
