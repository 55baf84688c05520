"""Exact unit tests of the Atari grey conversion and frame stacking (no emulator)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from demoflow.errors import DataError
from demoflow.tasks import get_task, rgb_to_grey
from demoflow.tasks.atari import stack_frames


def test_rgb_to_grey_bt601_fixed_point():
    frames = np.array([[[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]]], dtype=np.uint8)
    grey = rgb_to_grey(frames)
    # (4899 R + 9617 G + 1868 B + 8192) >> 14
    assert grey.tolist() == [[[76, 150], [29, 255]]]
    assert grey.dtype == np.uint8


def test_rgb_to_grey_is_close_to_float_luma_and_keeps_leading_dims():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(3, 2, 84, 84, 3), dtype=np.uint8)
    grey = rgb_to_grey(frames)
    assert grey.shape == (3, 2, 84, 84)
    luma = frames.astype(np.float64) @ np.array([0.299, 0.587, 0.114])
    assert np.abs(grey - luma).max() <= 1.0


def test_rgb_to_grey_refuses_grey_input():
    with pytest.raises(DataError):
        rgb_to_grey(np.zeros((84, 84), dtype=np.uint8))


def test_stack_frames_zero_pads_and_restarts_at_episode_starts():
    grey = np.arange(1, 7, dtype=np.uint8).reshape(6, 1, 1)  # frames 1..6
    starts = np.array([True, False, False, True, False, False])
    stacks = stack_frames(grey, starts)[..., 0, 0]
    assert stacks.tolist() == [[0, 0, 0, 1], [0, 0, 1, 2], [0, 1, 2, 3], [0, 0, 0, 4], [0, 0, 4, 5], [0, 4, 5, 6]]


def test_stack_matches_gymnasium_framestack_on_a_fake_env():
    """The rebuild follows FrameStackObservation(padding_type="zero") exactly, over resets."""

    class Counter(gym.Env):
        observation_space = gym.spaces.Box(0, 255, (2, 2), np.uint8)
        action_space = gym.spaces.Discrete(1)

        def reset(self, *, seed=None, options=None):
            self.t = 10 * (seed or 0)
            return np.full((2, 2), self.t, np.uint8), {}

        def step(self, action):
            self.t += 1
            return np.full((2, 2), self.t, np.uint8), 0.0, False, False, {}

    env = gym.wrappers.FrameStackObservation(Counter(), 4, padding_type="zero")
    frames, stacks, starts = [], [], []
    for seed, length in [(1, 3), (2, 6)]:
        stack, _ = env.reset(seed=seed)
        frames.append(stack[-1]), stacks.append(stack), starts.append(True)
        for _ in range(length - 1):
            stack, *_ = env.step(0)
            frames.append(stack[-1]), stacks.append(stack), starts.append(False)
    np.testing.assert_array_equal(stack_frames(np.stack(frames), np.array(starts)), np.stack(stacks))


def test_learning_obs_rejects_wrong_shapes():
    task = get_task("Breakout-v5")
    with pytest.raises(DataError):
        task.learning_obs(np.zeros((3, 84, 84), dtype=np.uint8), np.array([True, False, False]))
    with pytest.raises(DataError):
        task.learning_obs(np.zeros((3, 84, 84, 3), dtype=np.uint8), np.array([True, False]))
