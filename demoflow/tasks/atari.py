"""The ten Atari games of seed 000, through ale-py (the ROMs ship in its wheel).

Record env (what a dataset stores): ``ALE/<Game>-v5`` with ``frameskip=1`` and
``repeat_action_probability=0`` (deterministic, as in seed 000's Gym setup), then gymnasium's
``AtariPreprocessing`` (Machado et al. 2018): up to 30 no-ops at reset, frame skip 4 with a max-pool
of the last two frames, 84×84 area resize, **RGB kept** (LeRobot image features need 3 channels),
no terminal on life loss (``info["lives"]`` is kept for one-life truncation).

Learner env: record env → :func:`rgb_to_grey` → ``FrameStackObservation(4, padding_type="zero")``,
so the learner sees (4, 84, 84) uint8, oldest frame first, zeros before the episode's first frame.
:meth:`AtariTask.learning_obs` rebuilds exactly that stack from stored RGB frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from demoflow.errors import DataError
from demoflow.tasks.base import TASKS, EvalProtocol, ReferenceScores, Task

FRAME_SIZE = 84
STACK = 4
FRAME_SKIP = 4
NOOP_MAX = 30
# 108,000 emulator frames (30 minutes at 60 Hz, Machado et al. 2018) = 27,000 agent steps.
MAX_STEPS = 108_000 // FRAME_SKIP

# ITU-R BT.601 luma (Y = .299R + .587G + .114B) in 14-bit fixed point, the coefficients OpenCV uses,
# but in plain integer numpy so the grey frames are identical on every machine and library version.
_GREY_WEIGHTS = np.array([4899, 9617, 1868], dtype=np.uint32)
_GREY_SHIFT, _GREY_ROUND = 14, 1 << 13
_GREY_CHUNK = 1024  # frames per chunk: keeps the uint32 intermediate under ~90 MB


def rgb_to_grey(frames: np.ndarray) -> np.ndarray:
    """Convert RGB frames to grey, the one conversion the learner env and the loader share.

    Args:
        frames: (..., H, W, 3) uint8 RGB.

    Returns:
        (..., H, W) uint8 luma, ``(4899 R + 9617 G + 1868 B + 8192) >> 14``.
    """
    frames = np.asarray(frames)
    if frames.dtype != np.uint8 or frames.ndim < 3 or frames.shape[-1] != 3:
        raise DataError(
            f"rgb_to_grey needs (..., H, W, 3) uint8 frames, got {frames.shape} {frames.dtype}",
            "demoflow.tasks.atari",
            "pass the RGB frames a record env or dataset stores",
        )
    lead = frames.shape[:-3]
    flat = frames.reshape(-1, *frames.shape[-3:])
    out = np.empty(flat.shape[:-1], dtype=np.uint8)
    for start in range(0, len(flat), _GREY_CHUNK):
        block = flat[start : start + _GREY_CHUNK].astype(np.uint32)
        out[start : start + _GREY_CHUNK] = ((block @ _GREY_WEIGHTS + _GREY_ROUND) >> _GREY_SHIFT).astype(np.uint8)
    return out.reshape(*lead, *frames.shape[-3:-1])


class GreyObservation(gym.ObservationWrapper):
    """(84, 84, 3) RGB → (84, 84) grey with :func:`rgb_to_grey`."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        height, width, _ = env.observation_space.shape
        self.observation_space = gym.spaces.Box(0, 255, (height, width), dtype=np.uint8)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return rgb_to_grey(observation)


def stack_frames(grey: np.ndarray, episode_starts: np.ndarray, stack: int = STACK) -> np.ndarray:
    """Zero-padded frame stacks restarting at each episode start (FrameStackObservation's rule).

    Args:
        grey: (T, H, W) uint8 frames in time order.
        episode_starts: (T,) bool, True at each episode's first frame (frame 0 always is one).
        stack: frames per stack.

    Returns:
        (T, stack, H, W) uint8; slot ``stack - 1`` is frame t, slot ``k`` frame
        ``t - (stack - 1 - k)``, or zeros where that frame lies before the episode's start.
    """
    n = len(grey)
    starts = np.asarray(episode_starts, dtype=bool).copy()
    if starts.shape != (n,):
        raise DataError(
            f"episode_starts has shape {starts.shape}, expected ({n},)",
            "demoflow.tasks.atari",
            "pass one bool per frame, True at each episode's first frame",
        )
    if n:
        starts[0] = True
    steps = np.arange(n)
    first = np.maximum.accumulate(np.where(starts, steps, 0))  # index of the episode's first frame
    out = np.zeros((n, stack, *grey.shape[1:]), dtype=np.uint8)
    for slot in range(stack):
        source = steps - (stack - 1 - slot)
        valid = source >= first
        out[valid, slot] = grey[source[valid]]
    return out


_RECORD_SPACE = gym.spaces.Box(0, 255, (FRAME_SIZE, FRAME_SIZE, 3), dtype=np.uint8)


@dataclass(frozen=True, eq=False)
class AtariTask(Task):
    """An ALE game: RGB 84×84 record frames, grey 4-stacks for the learner."""

    family: str = "atari"
    modality: str = "image"
    has_lives: bool = True
    fps: int = 60 // FRAME_SKIP
    make_kwargs: dict[str, Any] = field(
        default_factory=lambda: {"frameskip": 1, "repeat_action_probability": 0.0}
    )

    def _gym_make(self, **kwargs: Any) -> gym.Env:
        import ale_py

        gym.register_envs(ale_py)
        return gym.make(self.env_id, **kwargs)

    def _wrap_record(self, env: gym.Env) -> gym.Env:
        return gym.wrappers.AtariPreprocessing(
            env,
            noop_max=NOOP_MAX,
            frame_skip=FRAME_SKIP,
            screen_size=FRAME_SIZE,
            terminal_on_life_loss=False,
            grayscale_obs=False,
        )

    def _wrap_learning(self, env: gym.Env) -> gym.Env:
        return gym.wrappers.FrameStackObservation(GreyObservation(env), STACK, padding_type="zero")

    def _record_space_of(self, learner_env: gym.Env) -> gym.Space:
        return _RECORD_SPACE

    def learning_obs(self, record_obs: np.ndarray, episode_starts: np.ndarray | None = None) -> np.ndarray:
        """Grey 4-frame stacks from stored RGB frames.

        Args:
            record_obs: (T, 84, 84, 3) uint8 RGB frames, episodes back to back.
            episode_starts: (T,) bool, True at each episode's first frame (None: one episode).

        Returns:
            (T, 4, 84, 84) uint8, equal to what the learner env returned for the same frames.
        """
        record_obs = self._check_record_obs(record_obs)
        if episode_starts is None:
            episode_starts = np.zeros(len(record_obs), dtype=bool)
        return stack_frames(rgb_to_grey(record_obs), episode_starts)


# (registry name, ALE game, expert, one-life demo, random, what the game is)
# expert / demo: seed 000 Table 2 (Table 13 for Krull and TimePilot), a PPO agent trained 10M
# steps on the true reward and its one-life demonstration. random: Mnih et al. 2015 (DQN,
# Extended Data Table 2), a different protocol (up to 30 no-ops, 5-minute episodes): indicative.
_GAMES: list[tuple[str, float, float, float, str]] = [
    ("KungFuMaster", 23434.8, 6500.0, 258.5, "walk a corridor fighting henchmen with punches and kicks"),
    ("BattleZone", 18137.5, 7000.0, 2360.0, "drive a tank across a battlefield destroying enemy tanks and saucers"),
    ("Centipede", 4069.4, 360.0, 2090.9, "shoot a centipede winding down through a mushroom field"),
    ("Seaquest", 1744.5, 440.0, 68.4, "pilot a submarine, shoot sharks and subs, rescue divers and surface for air"),
    ("Qbert", 13441.5, 8150.0, 163.9, "hop on a pyramid of cubes changing their colour while avoiding enemies"),
    ("Breakout", 346.4, 305.0, 1.7, "bounce a ball off a paddle to break a wall of bricks"),
    ("BeamRider", 2447.7, 1332.0, 363.9, "move between beams shooting enemy ships and the sector sentinel"),
    ("SpaceInvaders", 734.1, 600.0, 148.0, "shoot rows of descending aliens from behind shields"),
    ("Krull", 8262.0, 2826.0, 1598.0, "a multi-stage quest: fight slayers, ride fire mares, rescue the princess"),
    ("TimePilot", 4200.0, 100.0, 3568.0, "fly a fighter through five eras shooting enemy aircraft"),
]


def _card(game: str, what: str, expert: float, demo: float) -> str:
    return (
        f"**{game}** (Atari 2600 through ale-py, `ALE/{game}-v5`): {what}. Frames are 84×84 RGB after "
        "up to 30 no-ops, a frame skip of 4 with a max over the last two frames and an area resize; "
        "sticky actions are off and the game continues after a life is lost (`lives` is recorded, "
        "so one-life demonstrations can be cut at the first life lost). Learners see grey frames "
        f"stacked four deep. Seed 000's PPO expert scores {expert:,.1f} and its one-life "
        f"demonstration {demo:,.1f}."
    )


for _game, _expert, _demo, _random, _what in _GAMES:
    TASKS.add(
        f"{_game}-v5",
        AtariTask(
            name=f"{_game}-v5",
            env_id=f"ALE/{_game}-v5",
            # 30 evaluation games as in the Atari literature; "solved" = demonstration level.
            eval=EvalProtocol(episodes=30, horizon=MAX_STEPS, threshold=_demo, deterministic=False),
            reference=ReferenceScores(
                random=_random,
                demo=_demo,
                expert=_expert,
                source="seed 000 Table 2/13 (expert: PPO 10M steps; demo: one-life); random: Mnih et al. 2015",
            ),
            card=_card(_game, _what, _expert, _demo),
        ),
    )
