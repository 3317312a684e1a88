"""Arms of Table I: an agent as trained, with the gait and reflex files it ran.

A run trained with the stock gait and reflexes is its agent's arm, named by the agent
("pmfsm-reflex"). A run trained with other spec files (`pmfsm sweep --set gait.file=...`,
`reflex.file=...`, recorded in its params.json) is another arm, named
`<agent>@<gait stem>[+<reflex stem>...]` ("pmfsm-reflex@trot_level+upstairs"): its own
rows, claims and prior in Table I, never pooled with the stock agent's seeds. An open-loop
prior (`pmfsm prior --json`) belongs to the arm its recorded command ran (`--agent`,
`--gait`, `--reflex`), so a prior is matched by what it ran, not by where its file lies.
"""
from __future__ import annotations

import shlex
from pathlib import Path

from pmfsm.train.config import AGENTS  # light: pydantic only

LABEL = {"pmtg": "PMTG", "pmtg-contact": "PMTG-contact", "pmfsm": "PM-FSM",
         "pmfsm-reflex": "PM-FSM-reflex"}
STOCK_GAIT = "stock"  # the gait part of an arm that swapped only its reflexes


def arm_id(agent: str, gait: str | None, reflexes: list[str]) -> str:
    """The arm of `agent` run with the gait and reflex files of these stems (None, []: the
    stock ones)."""
    if gait is None and not reflexes:
        return agent
    return f"{agent}@{gait or STOCK_GAIT}" + "".join(f"+{r}" for r in reflexes)


def parts(arm: str) -> tuple[str, str | None, list[str]]:
    """(agent, gait stem or None, reflex stems) of an arm id (the inverse of arm_id)."""
    agent, _, rest = arm.partition("@")
    if not rest:
        return agent, None, []
    gait, *reflexes = rest.split("+")
    return agent, (None if gait == STOCK_GAIT else gait), reflexes


def of_params(params: dict) -> str:
    """The arm of a run from its params.json (`gait` and `reflexes`: the spec files the
    sweep set, absent or empty for the stock ones)."""
    def stem(entry) -> str | None:  # a damaged entry (no path string) names no file
        path = entry.get("path") if isinstance(entry, dict) else None
        return Path(path).stem if isinstance(path, str) and path else None

    gait = stem(params.get("gait"))
    listed = params.get("reflexes")
    reflexes = [r for r in map(stem, listed if isinstance(listed, list) else []) if r]
    return arm_id(params["agent"], gait, reflexes)


def of_prior(agent: str, prior: dict) -> str:
    """The arm a `pmfsm prior --json` file scored, from its recorded command (files
    without one ran the stock specs); a ValueError if the command is not a command line."""
    command = prior.get("command") or ""
    if not isinstance(command, str):
        raise ValueError(f"its command is a {type(command).__name__}, not a command line")
    words = shlex.split(command)  # ValueError on an unclosed quote
    gait = [Path(v).stem for k, v in zip(words, words[1:]) if k == "--gait"]
    reflexes = [Path(v).stem for k, v in zip(words, words[1:]) if k == "--reflex"]
    return arm_id(agent, gait[-1] if gait else None, reflexes)


def with_agent(arm: str, agent: str) -> str:
    """The same gait and reflexes run by another agent."""
    _, gait, reflexes = parts(arm)
    return arm_id(agent, gait, reflexes)


def label(arm: str) -> str:
    """"PM-FSM-reflex" or "PM-FSM-reflex on trot_level, reflexes upstairs"."""
    agent, gait, reflexes = parts(arm)
    if arm == agent:
        return LABEL.get(agent, agent)
    text = f"{LABEL.get(agent, agent)} on {gait or 'its stock gait'}"
    return text + (f", reflexes {', '.join(reflexes)}" if reflexes else "")


def ordered(arms) -> list[str]:
    """Table I's order: the four agents, then the other arms by agent, then name."""
    rank = {a: i for i, a in enumerate(AGENTS)}
    return sorted(set(arms), key=lambda a: (a not in rank, rank.get(parts(a)[0], len(rank)), a))
