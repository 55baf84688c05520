"""The finetune algorithms as sequences of phases (seed 002 §4.3; SPEC "BC+PPO, BC+GAIL, ...").

A finetune ``algo`` names a registered sequence of phases:

* ``bc`` - behavioural cloning of the policy on the dataset (``bc_epochs`` epochs; no env steps);
* ``rl`` - the generator (PPO, or TRPO for ``trpo``/``bc+trpo``) on the run's **main reward**: the
  reward model when one is given (an adversarial one is trained online, which makes it GAIL),
  otherwise the TRUE env reward;
* ``gail`` - the generator on an adversarial reward model (GAIL or VAIL), its discriminator
  updated after every rollout;
* ``rl-true`` - the generator on the TRUE env reward (the "+PPO" after GAIL in seed 002's
  BC+GAIL+PPO, where the PPO part fine-tunes on the environment's own reward).

The RL budget ``steps`` is split equally between the RL phases of a sequence (BC+GAIL+PPO:
half GAIL, half PPO, seed 002 §4.3). The sequences are a registry, so a new one is one line.
"""

from __future__ import annotations

from dataclasses import dataclass

from demoflow.registry import Registry

PHASES = ("bc", "rl", "gail", "rl-true")


@dataclass(frozen=True)
class Sequence:
    """One finetune algorithm.

    Attributes:
        name: the ``algo`` value.
        phases: phase kinds in order (see module doc).
        generator: forces the RL class ("trpo"), or None to use the stage's ``generator``.
        doc: one line for docs and errors.
    """

    name: str
    phases: tuple[str, ...]
    generator: str | None = None
    doc: str = ""

    @property
    def needs_demos(self) -> bool:
        return "bc" in self.phases

    @property
    def needs_adversarial(self) -> bool:
        return "gail" in self.phases

    @property
    def rl_phases(self) -> tuple[str, ...]:
        return tuple(p for p in self.phases if p != "bc")


SEQUENCES: Registry[Sequence] = Registry("finetune algo")

for _seq in (
    Sequence("ppo", ("rl",), None, "PPO on the learned reward (GAIL/VAIL: trained online), or on the true reward"),
    Sequence("trpo", ("rl",), "trpo", "sb3-contrib TRPO on the learned reward, or on the true reward"),
    Sequence("bc", ("bc",), None, "behavioural cloning only"),
    Sequence("bc+ppo", ("bc", "rl"), None, "BC warm start, then PPO on the main reward"),
    Sequence("bc+trpo", ("bc", "rl"), "trpo", "BC warm start, then TRPO on the main reward"),
    Sequence("gail", ("gail",), None, "GAIL/VAIL: generator with the discriminator updated every rollout"),
    Sequence("bc+gail", ("bc", "gail"), None, "BC warm start, then GAIL/VAIL"),
    Sequence("gail+ppo", ("gail", "rl-true"), None, "GAIL for half the budget, then PPO on the true reward"),
    Sequence("bc+gail+ppo", ("bc", "gail", "rl-true"), None, "BC, then GAIL and PPO (true reward) on equal halves"),
):
    SEQUENCES.add(_seq.name, _seq)


def split_budget(steps: int, parts: int) -> list[int]:
    """``steps`` split into ``parts`` near-equal integers (the remainder goes to the last)."""
    if parts <= 0:
        return []
    base = steps // parts
    return [base] * (parts - 1) + [steps - base * (parts - 1)]
