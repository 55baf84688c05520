"""What a reward learner is: a protocol, a small base class, the registry, and load/save.

A reward learner turns demonstrations (:class:`demoflow.data.types.Transitions`) into a function
``r(s_t, a_t, s_{t+1})`` that PPO maximises instead of the task reward. Two families exist:

* **demo-trained** learners (vPERL and its ablations, GIRIL, VIN) are trained once, by
  :meth:`RewardLearner.fit`, and then frozen;
* **adversarial** learners (GAIL, VAIL; ``adversarial = True``) only record the demonstrations in
  ``fit``; their discriminator is trained *during* policy optimisation, by calling
  :meth:`AdversarialRewardLearner.update` with every rollout's samples.

Usage (what the ``train_reward`` and ``finetune`` stages call)::

    learner = make_learner("vperl", {"size": "small", "epochs": 50_000})
    metrics = learner.fit(transitions, seed=0, progress=lambda epoch, row: ...)
    learner.save(out_dir)                        # model.safetensors + config.json
    learner = load_reward_model(out_dir)         # dispatches on the name in config.json
    r = learner.reward(obs, actions, next_obs)   # (B,) float32, no grad, eval mode

Observations are passed exactly as :class:`Transitions` stores them (uint8 frame stacks
``(B, 4, 84, 84)`` on the 0..255 scale, or raw float state vectors ``(B, d)``); every learner
applies its own scaling (``/255`` for frames, the expert's frozen ``obs_mean``/``obs_std`` for
state vectors, which are saved with the model).
"""

from __future__ import annotations

import abc
import json
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, ClassVar, Iterator, Mapping, Protocol, runtime_checkable

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, ValidationError
from torch import nn

from demoflow.data.types import Transitions
from demoflow.errors import ConfigError, DataError, NotFoundError
from demoflow.registry import Registry

FORMAT_VERSION = 1
MODEL_FILE = "model.safetensors"
CONFIG_FILE = "config.json"
DEMOS_FILE = "demos.safetensors"

#: Normalised state vectors are clipped to this range, as SB3/Kostrikov ``VecNormalize`` does
#: (``clip_obs=10``), so one out-of-distribution reading cannot dominate a reward.
OBS_CLIP = 10.0

#: ``progress(epoch, row)`` is called after every epoch with that epoch's mean losses.
ProgressFn = Callable[[int, dict[str, float]], None]


class LearnerConfig(BaseModel):
    """Base of every learner's hyper-parameter model: unknown keys are errors, values are JSON-able."""

    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class DataSpec:
    """What the learner was fitted on; saved in ``config.json`` so ``load`` can rebuild the nets.

    Attributes:
        obs_shape: one observation's shape, ``(C, H, W)`` for frames or ``(d,)`` for vectors.
        image: True for uint8 frame stacks, False for float state vectors.
        discrete: True for a discrete action space.
        n_actions: number of discrete actions (None if continuous).
        action_dim: latent/action width: ``n_actions`` if discrete, else the action vector length.
        action_low / action_high: bounds of a continuous action space (None if unknown/discrete).
        obs_norm: whether frozen ``obs_mean``/``obs_std`` statistics were given (state only).
    """

    obs_shape: tuple[int, ...]
    image: bool
    discrete: bool
    n_actions: int | None
    action_dim: int
    action_low: tuple[float, ...] | None = None
    action_high: tuple[float, ...] | None = None
    obs_norm: bool = False

    @property
    def modality(self) -> str:
        return "image" if self.image else "state"

    @property
    def action_kind(self) -> str:
        return "discrete" if self.discrete else "continuous"

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "DataSpec":
        data = dict(data)
        for key in ("obs_shape", "action_low", "action_high"):
            if data.get(key) is not None:
                data[key] = tuple(data[key])
        return cls(**data)


# --------------------------------------------------------------------------------------------
# The protocol callers program against
# --------------------------------------------------------------------------------------------


@runtime_checkable
class RewardLearner(Protocol):
    """The interface every registered reward learner implements (see :class:`BaseRewardLearner`)."""

    name: ClassVar[str]
    adversarial: ClassVar[bool]
    has_reward_map: ClassVar[bool]
    config: LearnerConfig

    def fit(
        self, transitions: Transitions, *, seed: int = 0, progress: ProgressFn | None = None, device: str | None = None
    ) -> dict[str, Any]: ...

    def reward(self, obs: Any, actions: Any, next_obs: Any) -> torch.Tensor: ...

    def reward_map(self, obs: Any, next_obs: Any, actions: Any = None) -> torch.Tensor: ...

    def save(self, directory: Path) -> None: ...

    @classmethod
    def load(cls, directory: Path, device: str = "cpu") -> "RewardLearner": ...


@runtime_checkable
class AdversarialRewardLearner(RewardLearner, Protocol):
    """A learner whose discriminator is trained during policy optimisation (GAIL, VAIL)."""

    def update(self, agent_obs: Any, agent_actions: Any, agent_next_obs: Any = None) -> dict[str, float]: ...


REWARD_LEARNERS: Registry[type["BaseRewardLearner"]] = Registry("reward learner")


def register_learner(cls: type["BaseRewardLearner"]) -> type["BaseRewardLearner"]:
    """Class decorator: add ``cls`` to :data:`REWARD_LEARNERS` under ``cls.name``."""
    return REWARD_LEARNERS.add(cls.name, cls)


def make_learner(name: str, config: Mapping[str, Any] | LearnerConfig | None = None) -> "BaseRewardLearner":
    """Instantiate the registered learner ``name`` with ``config`` (a mapping or its Config)."""
    return REWARD_LEARNERS.get(name, "reward learner registry")(config)


def load_reward_model(directory: str | Path, device: str = "cpu") -> "BaseRewardLearner":
    """Load a saved learner of any registered kind: dispatches on ``learner`` in config.json."""
    meta = read_meta(Path(directory))
    return REWARD_LEARNERS.get(meta["learner"], str(Path(directory) / CONFIG_FILE)).load(directory, device=device)


def read_meta(directory: Path) -> dict[str, Any]:
    """The parsed ``config.json`` of a saved learner, with a clear error when it is missing."""
    path = Path(directory) / CONFIG_FILE
    if not path.is_file():
        raise NotFoundError("no saved reward model here", str(path), "point at a directory written by learner.save()")
    meta = json.loads(path.read_text())
    if meta.get("format") != FORMAT_VERSION:
        raise DataError(f"reward model format {meta.get('format')!r} is not {FORMAT_VERSION}", str(path), "retrain it")
    return meta


@contextmanager
def seeded(seed: int, device: torch.device) -> Iterator[None]:
    """Seed torch's global RNG for the block and restore the caller's RNG state afterwards."""
    devices = [device] if device.type == "cuda" else []
    with torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        yield


# --------------------------------------------------------------------------------------------
# Observation scaling (frozen, saved with the model)
# --------------------------------------------------------------------------------------------


class ObsScaler(nn.Module):
    """Maps stored observations to network inputs.

    Frames: uint8 (or float on the same 0..255 scale) -> float32 in [0, 1]. State vectors:
    ``clip((x - obs_mean) / obs_std, ±OBS_CLIP)`` with the expert's frozen statistics (identity
    when none were given). The statistics are buffers, so they travel in ``model.safetensors``.
    """

    def __init__(self, spec: DataSpec) -> None:
        super().__init__()
        self.image = spec.image
        shape = spec.obs_shape if not spec.image else (1,)
        self.register_buffer("mean", torch.zeros(shape))
        self.register_buffer("std", torch.ones(shape))

    def set_stats(self, mean: np.ndarray | None, std: np.ndarray | None) -> None:
        if mean is not None:
            self.mean.copy_(torch.as_tensor(np.asarray(mean, dtype=np.float32)).reshape(self.mean.shape))
        if std is not None:
            self.std.copy_(torch.as_tensor(np.asarray(std, dtype=np.float32)).reshape(self.std.shape).clamp_min(1e-8))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.image:
            return x.float() / 255.0
        return ((x.float() - self.mean) / self.std).clamp(-OBS_CLIP, OBS_CLIP)


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _where(learner: str) -> str:
    return f"reward learner {learner!r}"


def spec_from_transitions(t: Transitions, learner: type["BaseRewardLearner"]) -> DataSpec:
    """Check that ``t`` fits ``learner`` and describe it; every misfit is a :class:`DataError`."""
    where = _where(learner.name)
    if t is None or len(t) == 0:
        raise DataError("the transitions are empty", where, "check the dataset (and the truncation) holds samples")
    obs, nxt = np.asarray(t.obs), np.asarray(t.next_obs)
    if obs.shape != nxt.shape:
        raise DataError(f"obs {obs.shape} and next_obs {nxt.shape} differ in shape", where, "rebuild the transitions")
    if obs.ndim == 4:
        image = True
        if not (obs.dtype == np.uint8 or np.issubdtype(obs.dtype, np.floating)):
            raise DataError(f"frame stacks have dtype {obs.dtype}", where, "store frames as uint8 on the 0..255 scale")
    elif obs.ndim == 2:
        image = False
        if not np.issubdtype(obs.dtype, np.floating):
            raise DataError(f"state vectors have dtype {obs.dtype}", where, "store state observations as float32")
        if not (np.isfinite(obs).all() and np.isfinite(nxt).all()):
            raise DataError("state observations contain NaN or inf", where, "clean the dataset first")
    else:
        raise DataError(
            f"observations of shape {obs.shape[1:]} are neither frame stacks (C,H,W) nor vectors (d,)", where,
            "use a task whose observations are 4-frame stacks or flat state vectors",
        )
    modality = "image" if image else "state"
    if modality not in learner.modalities:
        supported = sorted(n for n in REWARD_LEARNERS.names() if modality in REWARD_LEARNERS.get(n).modalities)
        raise DataError(
            f"learner {learner.name!r} needs {' or '.join(sorted(learner.modalities))} observations, got {modality} "
            f"observations of shape {obs.shape[1:]}", where, f"use one of: {', '.join(supported)}",
        )
    actions = t.actions
    if actions is None:
        raise DataError("the transitions carry no actions", where, "collect the dataset with its actions")
    actions = np.asarray(actions)
    if t.n_actions is not None:
        if actions.ndim != 1 or not np.issubdtype(actions.dtype, np.integer):
            raise DataError(
                f"discrete actions must be (N,) integers, got {actions.shape} {actions.dtype}", where,
                "store discrete actions as int64 indices",
            )
        if int(t.n_actions) < 1 or actions.min() < 0 or actions.max() >= int(t.n_actions):
            raise DataError(
                f"discrete actions span [{actions.min()}, {actions.max()}], outside [0, {t.n_actions})", where,
                "check n_actions matches the action space",
            )
        action_dim, low, high = int(t.n_actions), None, None
    else:
        if actions.ndim != 2 or actions.shape[1] < 1 or not np.issubdtype(actions.dtype, np.floating):
            raise DataError(
                f"continuous actions must be (N, action_dim>=1) floats, got {actions.shape} {actions.dtype}", where,
                "store continuous actions as float32 vectors (or set n_actions for a discrete space)",
            )
        if not np.isfinite(actions).all():
            raise DataError("actions contain NaN or inf", where, "clean the dataset first")
        action_dim = int(actions.shape[1])
        low = tuple(float(v) for v in np.asarray(t.action_low).reshape(-1)) if t.action_low is not None else None
        high = tuple(float(v) for v in np.asarray(t.action_high).reshape(-1)) if t.action_high is not None else None
    kind = "discrete" if t.n_actions is not None else "continuous"
    if kind not in learner.action_kinds:
        raise DataError(f"learner {learner.name!r} needs {' or '.join(sorted(learner.action_kinds))} actions, got {kind}",
                        where, "use a task with a matching action space")
    obs_norm = False
    if not image and (t.obs_mean is not None or t.obs_std is not None):
        for key in ("obs_mean", "obs_std"):
            value = getattr(t, key)
            if value is not None and np.asarray(value).size != obs.shape[1]:
                raise DataError(f"{key} has {np.asarray(value).size} entries, observations have {obs.shape[1]}",
                                where, "store the expert's normalisation for this observation space")
        obs_norm = True
    return DataSpec(tuple(int(v) for v in obs.shape[1:]), image, kind == "discrete", t.n_actions if kind == "discrete"
                    else None, action_dim, low, high, obs_norm)


# --------------------------------------------------------------------------------------------
# The base class every learner derives from
# --------------------------------------------------------------------------------------------


class BaseRewardLearner(abc.ABC):
    """Shared plumbing: config validation, data checks, scaling, batched scoring, save/load.

    Subclasses set the class attributes, define ``Config`` and implement :meth:`_build`,
    :meth:`_fit` and :meth:`_reward` (and :meth:`_reward_map` when ``has_reward_map``). All
    saved state lives in ``self.net`` (an ``nn.ModuleDict``, parameters and buffers) plus the
    JSON-able ``self.extra`` dict.

    Class attributes:
        name: registry name.
        Config: the pydantic hyper-parameter model (defaults = the seeds' values).
        modalities: observation kinds accepted, from {"image", "state"}.
        action_kinds: action kinds accepted, from {"discrete", "continuous"}.
        adversarial: True if the finetune stage must call ``update`` with every rollout.
        has_reward_map / has_value_map: whether ``reward_map`` / ``value_map`` exist.
        uses_actions: whether ``reward`` reads the actions (others accept ``actions=None``).
    """

    name: ClassVar[str]
    Config: ClassVar[type[LearnerConfig]]
    modalities: ClassVar[frozenset[str]] = frozenset({"image", "state"})
    action_kinds: ClassVar[frozenset[str]] = frozenset({"discrete", "continuous"})
    adversarial: ClassVar[bool] = False
    has_reward_map: ClassVar[bool] = False
    has_value_map: ClassVar[bool] = False
    uses_actions: ClassVar[bool] = False
    #: rows scored per forward pass in :meth:`reward`: bounds memory (Large: ~0.3 GB per 64 rows)
    score_chunk: ClassVar[int] = 64

    def __init__(self, config: Mapping[str, Any] | LearnerConfig | None = None) -> None:
        if isinstance(config, self.Config):
            self.config = config
        else:
            try:
                self.config = self.Config.model_validate(dict(config or {}))
            except ValidationError as exc:
                first = exc.errors()[0]
                loc = ".".join(str(p) for p in first["loc"])
                raise ConfigError(f"invalid {self.name} config: {loc}: {first['msg']}", _where(self.name),
                                  f"valid fields: {', '.join(self.Config.model_fields)}") from None
        self.spec: DataSpec | None = None
        self.net: nn.ModuleDict | None = None
        self.extra: dict[str, Any] = {}
        self.device = torch.device("cpu")

    # ---- subclass hooks ---------------------------------------------------------------------

    @abc.abstractmethod
    def _build(self, spec: DataSpec) -> nn.ModuleDict:
        """Create every module (the ``"scaler"`` entry is added by the base class)."""

    @abc.abstractmethod
    def _fit(self, t: Transitions, seed: int, progress: ProgressFn | None) -> dict[str, Any]:
        """Train ``self.net`` (already built, on ``self.device``, inside a seeded RNG block)."""

    @abc.abstractmethod
    def _reward(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        """(B,) rewards from *scaled* inputs (frames in [0,1], normalised vectors)."""

    def _reward_map(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        raise ConfigError(f"learner {self.name!r} has no reward map", _where(self.name),
                          f"use one of: {', '.join(n for n in REWARD_LEARNERS.names() if REWARD_LEARNERS.get(n).has_reward_map)}")

    def _value_map(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        raise ConfigError(f"learner {self.name!r} has no value map", _where(self.name),
                          f"use one of: {', '.join(n for n in REWARD_LEARNERS.names() if REWARD_LEARNERS.get(n).has_value_map)}")

    def _check_spec(self, spec: DataSpec) -> None:
        """Learner-specific data checks beyond modality and action kind (raise DataError)."""

    def _save_extra_tensors(self) -> dict[str, torch.Tensor]:
        """Tensors saved beside the model in ``demos.safetensors`` (adversarial learners)."""
        return {}

    def _load_extra_tensors(self, tensors: dict[str, torch.Tensor]) -> None:
        pass

    # ---- public API ---------------------------------------------------------------------------

    @property
    def fitted(self) -> bool:
        return self.net is not None

    def fit(
        self, transitions: Transitions, *, seed: int = 0, progress: ProgressFn | None = None, device: str | None = None
    ) -> dict[str, Any]:
        """Train on ``transitions`` (or, for adversarial learners, record them).

        Args:
            transitions: aligned (s_t, a_t, s_{t+1}) demonstration samples.
            seed: seeds initialisation, the subsample offset, shuffling and sampling noise.
            progress: ``progress(epoch, row)`` after every epoch (1-based; row = mean losses).
            device: torch device to train on ("cpu", "cuda"); the model stays there.

        Returns:
            JSON-able training metrics (learner-specific; demo-trained learners include
            ``history``, one row of mean losses per epoch).

        Raises:
            DataError: the transitions do not fit this learner (modality, actions, emptiness).
        """
        spec = spec_from_transitions(transitions, type(self))
        self._check_spec(spec)
        self.device = torch.device(device) if device is not None else torch.device("cpu")
        self.spec, self.extra, self.net = spec, {"seed": int(seed)}, None
        try:
            with seeded(seed, self.device):
                try:
                    modules = self._build(spec)
                except ValueError as exc:  # e.g. frames too small for a stem: the data does not fit
                    raise DataError(str(exc), _where(self.name), "use 84×84 frame stacks or another learner") from None
                self._install(modules)
                self.net["scaler"].set_stats(transitions.obs_mean, transitions.obs_std)
                metrics = self._fit(transitions, seed, progress)
        except BaseException:
            self.spec, self.net = None, None  # never leave a half-trained model that looks fitted
            raise
        self.net.eval()
        return metrics

    def _install(self, modules: nn.ModuleDict) -> None:
        modules["scaler"] = ObsScaler(self.spec)
        self.net = modules.to(self.device)

    def to(self, device: str | torch.device) -> "BaseRewardLearner":
        self.device = torch.device(device)
        if self.net is not None:
            self.net.to(self.device)
        return self

    def scale(self, obs: torch.Tensor) -> torch.Tensor:
        """Stored observations -> network inputs (see :class:`ObsScaler`)."""
        return self.net["scaler"](obs)

    def _require_fitted(self) -> None:
        if self.net is None:
            raise ConfigError(f"learner {self.name!r} is not fitted", _where(self.name), "call fit() or load() first")

    def _as_obs(self, x: Any, what: str) -> torch.Tensor:
        x = torch.as_tensor(np.asarray(x) if not isinstance(x, torch.Tensor) else x)
        if tuple(x.shape[1:]) != self.spec.obs_shape or x.ndim != len(self.spec.obs_shape) + 1:
            raise DataError(f"{what} has shape {tuple(x.shape)}, the model expects (B, {', '.join(map(str, self.spec.obs_shape))})",
                            _where(self.name), "score observations from the environment the model was trained on")
        return x.to(self.device)

    def _as_actions(self, a: Any, batch: int) -> torch.Tensor | None:
        if a is None:
            if self.uses_actions:
                raise DataError(f"learner {self.name!r} scores (s, a) pairs but got no actions", _where(self.name),
                                "pass the actions taken")
            return None
        a = torch.as_tensor(np.asarray(a) if not isinstance(a, torch.Tensor) else a).to(self.device)
        if self.spec.discrete:
            a = a.reshape(-1)
            if a.is_floating_point() and not torch.equal(a, a.round()):
                raise DataError("discrete actions must be integers", _where(self.name), "pass action indices")
            a = a.long()
            if a.numel() and (a.min() < 0 or a.max() >= self.spec.n_actions):
                raise DataError(f"actions outside [0, {self.spec.n_actions})", _where(self.name), "check the action space")
        else:
            a = a.float().reshape(batch, -1)
            if a.shape[1] != self.spec.action_dim:
                raise DataError(f"actions have width {a.shape[1]}, the model expects {self.spec.action_dim}",
                                _where(self.name), "pass actions of the trained action space")
        if a.shape[0] != batch:
            raise DataError(f"{a.shape[0]} actions for {batch} observations", _where(self.name), "align the batch")
        return a

    def _obs_pair(self, obs: Any, next_obs: Any) -> tuple[torch.Tensor, torch.Tensor]:
        self._require_fitted()
        o, n = self._as_obs(obs, "obs"), self._as_obs(next_obs, "next_obs")
        if o.shape[0] != n.shape[0]:
            raise DataError(f"{o.shape[0]} obs but {n.shape[0]} next_obs", _where(self.name), "align the batch")
        return o, n

    def _inputs(self, obs: Any, actions: Any, next_obs: Any) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor]:
        o, n = self._obs_pair(obs, next_obs)
        return o, self._as_actions(actions, o.shape[0]), n

    @torch.no_grad()
    def reward(self, obs: Any, actions: Any, next_obs: Any) -> torch.Tensor:
        """Score transitions.

        Args:
            obs: (B, *obs_shape) observations s_t as stored (uint8 frames or raw float vectors).
            actions: (B,) int action indices or (B, action_dim) floats; may be None for learners
                with ``uses_actions = False``.
            next_obs: (B, *obs_shape) observations s_{t+1} (the terminal one at episode end).

        Returns:
            (B,) float32 rewards on ``self.device``, computed in eval mode without gradients.
        """
        o, a, n = self._inputs(obs, actions, next_obs)
        self.net.eval()
        out = [self._reward(self.scale(o[i:i + self.score_chunk]), None if a is None else a[i:i + self.score_chunk],
                            self.scale(n[i:i + self.score_chunk])).float() for i in range(0, o.shape[0], self.score_chunk)]
        return torch.cat(out) if out else torch.zeros(0, device=self.device)

    @torch.no_grad()
    def reward_map(self, obs: Any, next_obs: Any, actions: Any = None) -> torch.Tensor:
        """The learner's reward map for visualisation: (B, H, W) for frames, (B, d) for vectors.

        Learners with ``uses_actions`` (GIRIL's and the transition ablation's error maps) need
        ``actions``; the others ignore them.
        """
        if not self.has_reward_map:
            return self._reward_map(obs, actions, next_obs)  # raises the "no reward map" error
        o, a, n = self._inputs(obs, actions if self.uses_actions else None, next_obs)
        self.net.eval()
        return self._reward_map(self.scale(o), a, self.scale(n)).float()

    @torch.no_grad()
    def value_map(self, obs: Any, next_obs: Any) -> torch.Tensor:
        """The final value map V* of the learner's VI block: (B, H, W) or (B, d)."""
        if not self.has_value_map:
            return self._value_map(obs, next_obs)  # raises the "no value map" error
        o, n = self._obs_pair(obs, next_obs)
        self.net.eval()
        return self._value_map(self.scale(o), self.scale(n)).float()

    # ---- persistence --------------------------------------------------------------------------

    def save(self, directory: str | Path) -> None:
        """Write ``model.safetensors`` and ``config.json`` (plus ``demos.safetensors`` if any)."""
        from safetensors.torch import save_file

        self._require_fitted()
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        state = {k: v.detach().cpu().contiguous() for k, v in self.net.state_dict().items()}
        save_file(state, str(directory / MODEL_FILE), metadata={"learner": self.name})
        extra_tensors = self._save_extra_tensors()
        if extra_tensors:
            save_file({k: v.detach().cpu().contiguous() for k, v in extra_tensors.items()}, str(directory / DEMOS_FILE))
        meta = {"format": FORMAT_VERSION, "learner": self.name, "config": self.config.model_dump(mode="json"),
                "spec": self.spec.to_json(), "extra": self.extra}
        (directory / CONFIG_FILE).write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")

    @classmethod
    def load(cls, directory: str | Path, device: str = "cpu") -> "BaseRewardLearner":
        """Rebuild a learner saved by :meth:`save` (weights, frozen scaling, config)."""
        from safetensors.torch import load_file

        directory = Path(directory)
        meta = read_meta(directory)
        if meta["learner"] != cls.name:
            raise DataError(f"{directory} holds a {meta['learner']!r} model, not {cls.name!r}", str(directory),
                            "use load_reward_model() to dispatch on the saved name")
        learner = cls(meta["config"])
        learner.spec = DataSpec.from_json(meta["spec"])
        learner.extra = dict(meta.get("extra", {}))
        learner.device = torch.device(device)
        learner._install(learner._build(learner.spec))
        learner.net.load_state_dict(load_file(str(directory / MODEL_FILE), device="cpu"), strict=True)
        learner.net.to(learner.device)
        if (directory / DEMOS_FILE).is_file():
            learner._load_extra_tensors(load_file(str(directory / DEMOS_FILE), device="cpu"))
        learner.net.eval()
        return learner
