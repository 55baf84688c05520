"""LeRobot dataset helpers: write, read, clean/truncate transforms, cards, and Transitions.

Importing this package is cheap (numpy only); LeRobot is imported where it is used.
"""

from demoflow.data.episode import Episode
from demoflow.data.lerobot_io import (
    DatasetHandle,
    load_episodes,
    load_transitions,
    open_dataset,
    return_stats,
    write_dataset,
)
from demoflow.data.types import Transitions


def card_summary(path):  # noqa: ANN001, ANN201 - thin re-export, see demoflow.data.cards
    """A few plain lines about the dataset at ``path`` (see :func:`demoflow.data.cards.card_summary`)."""
    from demoflow.data.cards import card_summary as _summary

    return _summary(path)


__all__ = [
    "DatasetHandle",
    "Episode",
    "Transitions",
    "card_summary",
    "load_episodes",
    "load_transitions",
    "open_dataset",
    "return_stats",
    "write_dataset",
]
