"""MuJoCo (v5) tasks: the inverted pendulums of seed 000 and Hopper of seed 001.

Seed 000 used the PyBullet versions of the pendulums; demoflow uses gymnasium's MuJoCo v5 ones
(PyBullet is not installable here), so its returns are comparable in scale (1,000 and ~9,350 for
a perfect 1,000-step episode) but not identical. MuJoCo observations are float64; the record env
casts them to float32, the dtype a dataset stores.
"""

from __future__ import annotations

from demoflow.tasks.base import TASKS, EvalProtocol, ReferenceScores, Task

_SEED0_T4 = "seed 000 Table 4 (one demo of length 1,000; PyBullet version)"

TASKS.add(
    "InvertedPendulum-v5",
    Task(
        name="InvertedPendulum-v5",
        env_id="InvertedPendulum-v5",
        family="mujoco",
        fps=25,
        obs_names=("cart_position", "pole_angle", "cart_velocity", "pole_angular_velocity"),
        action_names=("cart_force",),
        eval=EvalProtocol(episodes=100, horizon=1000, success_threshold=950.0),
        reference=ReferenceScores(
            random=5.0,
            demo=1000.0,
            expert=1000.0,
            source=f"{_SEED0_T4}: demo 1,000 (vPERL 1,000, GIRIL 993.2, VAIL 520.1, GAIL 572.2, VIN 21.0); "
            "random measured by demoflow (scripted expert random, 100 episodes on the eval seeds)",
        ),
        card=(
            "**InvertedPendulum-v5** (gymnasium MuJoCo). Keep a pole upright on a cart by pushing the "
            "cart with a force in [-3, 3]; +1 per step while the pole is within 0.2 rad, at most 1,000 "
            "steps. Observation: cart position, pole angle and their velocities (4 floats). Seed 000 "
            "learns from ONE demonstration of length 1,000 (PyBullet version there)."
        ),
    ),
)

TASKS.add(
    "InvertedDoublePendulum-v5",
    Task(
        name="InvertedDoublePendulum-v5",
        env_id="InvertedDoublePendulum-v5",
        family="mujoco",
        fps=20,
        obs_names=(
            "cart_position",
            "sin_hinge1",
            "sin_hinge2",
            "cos_hinge1",
            "cos_hinge2",
            "cart_velocity",
            "hinge1_angular_velocity",
            "hinge2_angular_velocity",
            "cart_constraint_force",
        ),
        action_names=("cart_force",),
        eval=EvalProtocol(episodes=100, horizon=1000, success_threshold=9100.0),
        reference=ReferenceScores(
            random=48.5,
            demo=9355.1,
            expert=9355.1,
            source=f"{_SEED0_T4}: demo 9,355.1 (vPERL 9,357.8, GIRIL 9,184.5, VAIL 539.8, GAIL 519.6, "
            "VIN 181.1); random measured by demoflow (scripted expert random, 100 episodes on the eval seeds)",
        ),
        card=(
            "**InvertedDoublePendulum-v5** (gymnasium MuJoCo). Balance two poles stacked on a cart; "
            "the reward is an alive bonus of 10 minus distance and velocity penalties, and the episode "
            "ends when the tip drops below 1 m, after at most 1,000 steps (≈9,350 for a perfect run). "
            "Observation: cart position, sines and cosines of both hinges, velocities and the cart's "
            "constraint force (9 floats). Seed 000 learns from ONE demonstration of length 1,000."
        ),
    ),
)

TASKS.add(
    "Hopper-v5",
    Task(
        name="Hopper-v5",
        env_id="Hopper-v5",
        family="mujoco",
        fps=125,
        obs_names=(
            "torso_z",
            "torso_angle",
            "thigh_angle",
            "leg_angle",
            "foot_angle",
            "torso_x_velocity",
            "torso_z_velocity",
            "torso_angular_velocity",
            "thigh_angular_velocity",
            "leg_angular_velocity",
            "foot_angular_velocity",
        ),
        action_names=("thigh_torque", "leg_torque", "foot_torque"),
        eval=EvalProtocol(episodes=100, horizon=1000, success_threshold=3800.0),
        reference=ReferenceScores(
            random=19.3,
            source="seed 001 Table 4.8 (Hopper-v2, GAIL 1e6 steps; no score given); gymnasium "
            "reward_threshold 3,800; random measured by demoflow (scripted expert random, 100 episodes on the eval seeds)",
        ),
        card=(
            "**Hopper-v5** (gymnasium MuJoCo). A one-legged 2-D robot hops forward; torques on the "
            "thigh, leg and foot joints in [-1, 1]; the reward is forward velocity plus a healthy "
            "bonus of 1 minus a control cost, and the episode ends when it falls, after at most 1,000 "
            "steps. Observation: joint positions (without x) and velocities (11 floats). Seed 001 "
            "trains GAIL on it (as v2) from SAC expert demonstrations."
        ),
    ),
)
