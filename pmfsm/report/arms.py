"""Arms of Table I: an agent as trained, with the gait and reflex files it ran.

A run trained with the stock gait and reflexes is its agent's arm, named by the agent
("pmfsm-reflex"). A run trained with other spec files (`pmfsm sweep --set gait.file=...`,
`reflex.file=...`, recorded in its params.json) is another arm, named
`<agent>@<gait stem>[+<reflex stem>...]` ("pmfsm-reflex@trot_level+upstairs"): its own
rows, claims and prior in Table I, never pooled with the stock agent's seeds. A file
name that cannot name an arm (other than letters, digits, `_`, `.`, `-`) is an error, and
two different files of one name in one table are an error (`pmfsm.report.table`), so two
arms are never pooled by name. An open-loop prior (`pmfsm prior --json`) belongs to the
arm it ran: its recorded `gait` and `reflexes` (files written since they were recorded),
else its recorded command's `--agent`, `--gait`, `--reflex`; so a prior is matched by what
it ran, not by where its file lies.
"""
from __future__ import annotations

import re
import shlex
from pathlib import Path

from pmfsm.train.config import AGENTS  # light: pydantic only

LABEL = {"pmtg": "PMTG", "pmtg-contact": "PMTG-contact", "pmfsm": "PM-FSM",
         "pmfsm-reflex": "PM-FSM-reflex"}
STOCK_GAIT = "*"  # the gait part of an arm that swapped only its reflexes (no file stem)
STEM = re.compile(r"[\w.-]+")  # a file stem that can name an arm: no '@', '+', '|', space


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


def _stem(path, what: str) -> str:
    """The arm's name for a spec file path; a ValueError if it cannot be one."""
    if not isinstance(path, str) or not path:
        raise ValueError(f"its {what} file is {path!r}, not a path")
    stem = Path(path).stem
    if not STEM.fullmatch(stem):
        raise ValueError(f"its {what} file {path!r} cannot name an arm (a file name of letters, "
                         "digits, '_', '.' and '-' only): rename the file")
    return stem


def recorded_specs(record: dict) -> tuple[dict | None, list[dict]]:
    """The `gait` entry and `reflexes` entries ({path, sha256}) a params.json or prior JSON
    recorded (None, []: the stock ones); a ValueError if they are not of that shape."""
    gait, reflexes = record.get("gait"), record.get("reflexes")
    if gait is not None and not (isinstance(gait, dict) and "path" in gait):
        raise ValueError(f"its gait is {type(gait).__name__} {str(gait)[:60]!r}, not "
                         "{path, sha256}")
    if reflexes is None:
        reflexes = []
    if not isinstance(reflexes, list) or not all(isinstance(r, dict) and "path" in r
                                                 for r in reflexes):
        raise ValueError(f"its reflexes are {str(reflexes)[:60]!r}, not a list of "
                         "{path, sha256}")
    return gait, reflexes


def of_params(params: dict) -> str:
    """The arm of a run from its params.json (`gait` and `reflexes`: the spec files the
    sweep set, absent or empty for the stock ones); a ValueError if they are damaged."""
    gait, reflexes = recorded_specs(params)
    return arm_id(params["agent"], None if gait is None else _stem(gait["path"], "gait"),
                  [_stem(r["path"], "reflex") for r in reflexes])


def _command_specs(command: str, agent: str) -> tuple[str | None, list[str]]:
    """The --gait and --reflex values of a recorded `pmfsm prior` command line."""
    words = shlex.split(command)  # ValueError on an unclosed quote
    if words[:2] != ["pmfsm", "prior"]:
        raise ValueError(f"its command {command[:60]!r} is not a `pmfsm prior` command")
    values: dict[str, list[str]] = {"--agent": [], "--gait": [], "--reflex": []}
    args = iter(words[2:])
    for word in args:
        name, eq, value = word.partition("=")
        if name in values:
            value = value if eq else next(args, None)
            if value is None or (not eq and value.startswith("-")):
                raise ValueError(f"its command gives {name} no value")
            values[name].append(value)
        elif name.startswith("--") and len(name) > 2 and any(
                o.startswith(name) for o in values):  # argparse would take --ga for --gait
            raise ValueError(f"its command abbreviates an option ({name}): write the prior again")
    if values["--agent"] and values["--agent"][-1] != agent:
        raise ValueError(f"its command scored --agent {values['--agent'][-1]}, not {agent}")
    gait = values["--gait"][-1] if values["--gait"] else None
    return gait, values["--reflex"]


def of_prior(agent: str, prior: dict) -> str:
    """The arm a `pmfsm prior --json` file scored: its recorded gait and reflexes, else
    (files written before they were recorded) its command's; a ValueError if damaged."""
    if prior.get("agent", agent) != agent:
        raise ValueError(f"it holds a prior of {prior.get('agent')!r}, not {agent}")
    if "gait" in prior or "reflexes" in prior:  # recorded as a run's params.json records them
        return of_params({"agent": agent, "gait": prior.get("gait"),
                          "reflexes": prior.get("reflexes")})
    command = prior.get("command") or ""
    if not isinstance(command, str):
        raise ValueError(f"its command is a {type(command).__name__}, not a command line")
    gait, reflexes = _command_specs(command, agent) if command else (None, [])
    return arm_id(agent, None if gait is None else _stem(gait, "gait"),
                  [_stem(r, "reflex") for r in reflexes])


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
