"""Episodes: the shipped fixed lists (``lists``), the loop that runs an agent through them
(``runner``) and the reference agents (``oracle``)."""

from __future__ import annotations

from mjnav.episodes.lists import (
    EPISODES_PER_KIND,
    FORMAT,
    SEED,
    Episode,
    generate,
    load,
    path_for,
    save,
)
from mjnav.episodes.oracle import RandomAgent, ShortestPathAgent
from mjnav.episodes.runner import EpisodeRecord, run_episode, run_episodes, spread

__all__ = [
    "EPISODES_PER_KIND",
    "FORMAT",
    "SEED",
    "Episode",
    "EpisodeRecord",
    "RandomAgent",
    "ShortestPathAgent",
    "generate",
    "load",
    "path_for",
    "run_episode",
    "run_episodes",
    "save",
    "spread",
]
