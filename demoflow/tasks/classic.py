"""Classic-control and Box2D tasks of seed 001: CartPole, Pendulum, LunarLanderContinuous.

Seed 001 (Kalkur, §3.3 and §4.2.1) trains SAC experts on the true reward, rolls out 100 expert
episodes and samples 5/10/20 of them as demonstrations; its evaluation uses 100 episodes.
"""

from __future__ import annotations

from demoflow.tasks.base import TASKS, EvalProtocol, ReferenceScores, Task

_SEED1 = "seed 001 (Kalkur thesis)"

TASKS.add(
    "CartPole-v1",
    Task(
        name="CartPole-v1",
        env_id="CartPole-v1",
        family="classic",
        fps=50,
        obs_names=("cart_position", "cart_velocity", "pole_angle", "pole_angular_velocity"),
        action_names=("action",),
        # gymnasium's reward_threshold is 475; an episode of 475+ steps counts as a success.
        eval=EvalProtocol(episodes=100, horizon=500, success_threshold=475.0),
        reference=ReferenceScores(
            random=21.4,
            demo=402.0,
            expert=500.0,
            source=f"{_SEED1} Table 3.4: suboptimal expert rollouts 402±134 (63/100 successes); "
            "expert = the 500-step maximum; random measured by demoflow (scripted expert random, 100 episodes on the eval seeds)",
        ),
        card=(
            "**CartPole-v1** (gymnasium classic control). A pole is hinged on a cart moving on a "
            "frictionless track; the agent pushes the cart left (0) or right (1) and earns +1 per "
            "step while the pole stays within 12° of upright and the cart within ±2.4 m, for at most "
            "500 steps. Observation: cart position and velocity, pole angle and angular velocity "
            "(4 floats). Solved at a mean return of 475. Seed 001 uses it for GAIL from suboptimal "
            "experts (402 ± 134)."
        ),
    ),
)

TASKS.add(
    "Pendulum-v1",
    Task(
        name="Pendulum-v1",
        env_id="Pendulum-v1",
        family="classic",
        fps=30,
        obs_names=("cos_theta", "sin_theta", "angular_velocity"),
        action_names=("torque",),
        # Seed 001 Table 3.2: "no solved criteria, defined as -200".
        eval=EvalProtocol(episodes=100, horizon=200, success_threshold=-200.0),
        reference=ReferenceScores(
            random=-1166.4,
            demo=None,
            expert=None,
            source=f"{_SEED1} Table 3.2 (solved at -200; expert from SAC, 6e4 steps, RL Zoo settings); "
            "random measured by demoflow (scripted expert random, 100 episodes on the eval seeds)",
        ),
        card=(
            "**Pendulum-v1** (gymnasium classic control). A pendulum starts at a random angle and must "
            "be swung up and held upright with a torque in [-2, 2] N·m; the reward is "
            "−(θ² + 0.1·θ̇² + 0.001·u²) per step over 200 steps. Observation: cos θ, sin θ and θ̇ "
            "(3 floats). Seed 001 treats a return of −200 as solved and finds GAIL matches a SAC "
            "expert with 5 demonstrations."
        ),
    ),
)

TASKS.add(
    "LunarLanderContinuous-v3",
    Task(
        name="LunarLanderContinuous-v3",
        env_id="LunarLanderContinuous-v3",
        family="classic",
        fps=50,
        obs_names=(
            "x",
            "y",
            "x_velocity",
            "y_velocity",
            "angle",
            "angular_velocity",
            "left_leg_contact",
            "right_leg_contact",
        ),
        action_names=("main_engine", "lateral_engine"),
        # Seed 001 Table 4.3: solved at a mean reward of 200 over 100 consecutive episodes.
        eval=EvalProtocol(episodes=100, horizon=1000, success_threshold=200.0),
        reference=ReferenceScores(
            random=-220.7,
            source=f"{_SEED1} Table 4.3 (solved at 200; the seed used v2, Box2D); "
            "random measured by demoflow (scripted expert random, 100 episodes on the eval seeds)",
        ),
        card=(
            "**LunarLanderContinuous-v3** (gymnasium Box2D). Land a rover between the flags with a "
            "main engine and a lateral engine, both throttles in [-1, 1]. Reward: moving to the pad "
            "and slowing down, +10 per leg contact, ±100 for coming to rest or crashing, a small cost "
            "per engine firing; at most 1,000 steps. Observation: position, velocity, angle, "
            "angular velocity and two leg-contact flags (8 floats). Solved at 200. Seed 001 uses it "
            "(as v2) to explain GAIL's hovering on the UAV landing task."
        ),
    ),
)
