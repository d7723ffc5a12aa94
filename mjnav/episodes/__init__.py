"""Episodes: the shipped fixed lists (``lists``), the loop that runs an agent through them
(``runner``), the reference agents (``oracle``), agents by name (``registry``) and the score of
any agent on a list in the paper's Table 1 layout (``scoring.evaluate_agent``)."""

from __future__ import annotations

from mjnav.episodes.lists import (
    EPISODES_PER_HOUSE,
    EPISODES_PER_KIND,
    FORMAT,
    HOUSE_LISTS,
    SEED,
    Episode,
    generate,
    generate_houses,
    load,
    path_for,
    save,
)
from mjnav.episodes.oracle import RandomAgent, ShortestPathAgent
from mjnav.episodes.registry import make_agent
from mjnav.episodes.runner import EpisodeRecord, run_episode, run_episodes, spread
from mjnav.episodes.scoring import episode_list, evaluate_agent, format_result

__all__ = [
    "EPISODES_PER_HOUSE",
    "EPISODES_PER_KIND",
    "FORMAT",
    "HOUSE_LISTS",
    "SEED",
    "Episode",
    "EpisodeRecord",
    "RandomAgent",
    "ShortestPathAgent",
    "episode_list",
    "evaluate_agent",
    "format_result",
    "generate",
    "generate_houses",
    "load",
    "make_agent",
    "path_for",
    "run_episode",
    "run_episodes",
    "save",
    "spread",
]
