"""The stock files pmfsm ships, and how a name or a path on the command line finds a file.

pmfsm ships stock gaits, trajectory-generator specs, reflexes, tasks, the robot model and
the PPO configs. In a checkout (and an editable install) they are the repository's
top-level folders `gaits/`, `gaits/tg/`, `reflexes/`, `envs/`, `envs/robots/`, `configs/`;
a wheel or an sdist install carries the same folders as `pmfsm/_data/<folder>` (the
`package-dir` mapping in pyproject.toml). Every lookup of a stock file goes through here.

How an argument resolves (`resolve`): a `Path`, or a string with a folder separator or a
file suffix, is a path, relative to the working directory; a bare name (`trot`,
`upstairs`, `vel`, `a1`, `ppo`) is a stock file of that kind; anything else is returned as
a path, for the caller to report as missing. Includes inside a spec resolve from the
spec's own folder first (`pmfsm.dsl.loader.resolve_include`).

No torch and no mujoco here: `pmfsm compile --check` imports this module.
"""
from __future__ import annotations

import functools
from pathlib import Path

from pmfsm.errors import UserError

# kind -> (folder under the data root, suffixes tried for a bare name, in order)
KINDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "gait": ("gaits", (".fsm", ".yaml", ".yml")),
    "tg": ("gaits/tg", (".yaml", ".yml")),
    "reflex": ("reflexes", (".fsm", ".yaml", ".yml")),
    "task": ("envs", (".yaml", ".yml")),
    "robot": ("envs/robots", (".yaml", ".yml")),  # robot files, their MJCF beside them
    "config": ("configs", (".yaml", ".yml")),
}
DESCRIPTIONS = {"gait": "gait spec", "tg": "trajectory generator spec", "reflex": "reflex spec",
                "task": "task", "robot": "robot model", "config": "config"}

STOCK_TASKS = ("vel", "per", "str", "train-flat", "train-stairs")  # envs/<name>.yaml
DEFAULT_GAIT = "trot"  # gaits/trot.fsm: the FSM agents' gait
DEFAULT_TG = "trot"  # gaits/tg/trot.yaml: the PMTG agents' trajectory generator
DEFAULT_REFLEXES = ("upstairs", "downstairs")  # reflexes/*.fsm: pmfsm-reflex's reflexes
DEFAULT_ROBOT = "a1"  # envs/robots/a1.yaml (its model: a1.xml)
DEFAULT_CONFIG = "ppo"  # configs/ppo.yaml


# pip unpacks wheels, so the package (and its installed data) is a real folder: found from
# this file, without importlib.resources (~10 ms of `pmfsm compile --check`'s start-up)
PACKAGE = Path(__file__).resolve().parent


@functools.cache
def checkout_root() -> Path | None:
    """The repository when pmfsm runs from a checkout (or an editable install), else None."""
    installed = PACKAGE / "_data"  # only a wheel or sdist install has it
    return None if installed.is_dir() else PACKAGE.parent


def data_root() -> Path:
    """The folder holding gaits/, reflexes/, envs/ and configs/."""
    return checkout_root() or PACKAGE / "_data"


def folder(kind: str) -> Path:
    """The stock folder of a kind (`gait`, `tg`, `reflex`, `task`, `robot`, `config`)."""
    return data_root() / KINDS[kind][0]


def stock_names(kind: str) -> list[str]:
    """The bare names of the stock files of a kind, sorted."""
    suffixes = KINDS[kind][1]
    return sorted({p.stem for p in folder(kind).iterdir() if p.suffix in suffixes})


def stock(kind: str, name: str) -> Path | None:
    """The stock file called `name` (no suffix), or None."""
    for suffix in KINDS[kind][1]:
        path = folder(kind) / f"{name}{suffix}"
        if path.is_file():
            return path
    return None


def is_bare_name(arg: str | Path) -> bool:
    """True for `trot`, False for a Path, `./trot`, `gaits/trot` or `trot.fsm`."""
    if isinstance(arg, Path):
        return False
    return bool(arg) and "/" not in arg and "\\" not in arg and not Path(arg).suffix


def resolve(arg: str | Path, *kinds: str) -> Path:
    """A path as given, or the first kind's stock file for a bare name (see module doc)."""
    if is_bare_name(arg):
        for kind in kinds:
            found = stock(kind, str(arg))
            if found is not None:
                return found
    return Path(arg)


def find(arg: str | Path, kind: str) -> Path:
    """Like `resolve`, but the file must exist: else a UserError naming the stock choices."""
    path = resolve(arg, kind)
    if path.is_file():
        return path
    what = DESCRIPTIONS[kind]
    choices = ", ".join(STOCK_TASKS if kind == "task" else stock_names(kind))
    if is_bare_name(arg):
        raise UserError(f"unknown {what} {str(arg)!r}",
                        hint=f"a stock {what} ({choices}) or a path to a {what} file")
    raise UserError(f"{what} file not found: {path}",
                    hint=f"paths are relative to the working directory; stock: {choices}")
