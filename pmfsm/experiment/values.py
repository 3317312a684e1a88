"""The values an experiment names, each read one way (no torch): training seeds ('0-4'),
dotted config keys ('collector.ray.num_collectors'), and a spec file's sha256 (a run's
id hashes its files by it, pmfsm.experiment.runs; `pmfsm prior --json` records it)."""
from __future__ import annotations

import hashlib

from pmfsm.errors import UsageError
from pmfsm.inputs import read_capped
from pmfsm.train.config import SEED_MAX, PPOConfig
from pmfsm.typed_yaml import Strict

MAX_SEEDS = 10_000  # a typo such as '0-99999999' would plan 10^8 runs
# how the removed `pmfsm sweep` named an arm's gait and reflexes, as config keys: an
# experiment refuses them as overrides and names the arm's own keys instead
FILE_KEYS = ("gait.file", "reflex.file")


def parse_seeds(value) -> tuple[int, ...]:
    """'0,1,5' or '0-4' (inclusive) or a mix '0-2,7', or a list of ints -> sorted unique ints."""
    parts = value if isinstance(value, (list, tuple)) else str(value).split(",")
    seeds: list[int] = []
    for part in parts:
        text = str(part).strip()
        lo, sep, hi = text.partition("-")
        try:
            if isinstance(part, bool) or not isinstance(part, (int, str)):
                raise ValueError
            first, last = (int(lo), int(hi)) if sep and lo else (int(text), int(text))
        except ValueError:
            raise ValueError(f"bad seed {text!r}: give integers '0,1,2' or a range '0-4'") from None
        if not 0 <= first <= last <= SEED_MAX:
            raise ValueError(f"bad seed {text!r}: seeds are 0 to {SEED_MAX} (2**32 - 1), a range "
                             "goes up ('0-4')")
        if last - first >= MAX_SEEDS - len(seeds):
            raise ValueError(f"more than {MAX_SEEDS} seeds (each is a training run)")
        seeds += range(first, last + 1)
    if not seeds:
        raise ValueError("no seeds")
    return tuple(sorted(set(seeds)))


def config_keys(model=PPOConfig, prefix: str = "") -> list[str]:
    """Every settable dotted key of the training config, e.g. 'collector.ray.num_collectors'."""
    keys = []
    for name, f in model.model_fields.items():
        sub = f.annotation
        if isinstance(sub, type) and issubclass(sub, Strict):
            keys += config_keys(sub, f"{prefix}{name}.")
        else:
            keys.append(prefix + name)
    return keys


def set_dotted(data: dict, key: str, value) -> None:
    """data['a']['b'] = value for key 'a.b' (the parents made where missing)."""
    *parents, last = key.split(".")
    for p in parents:
        data = data.setdefault(p, {})
    data[last] = value


def sha256(path: str) -> str:
    """The hex sha256 of a spec file's bytes: a regular file no larger than any spec may be."""
    from pmfsm.dsl.limits import MAX_FILE_BYTES

    try:
        data = read_capped(path, MAX_FILE_BYTES)
    except OSError as exc:
        raise UsageError(f"cannot read {path}: {exc.strerror}") from None
    if len(data) > MAX_FILE_BYTES:
        raise UsageError(f"{path} is larger than a spec file may be ({MAX_FILE_BYTES >> 10} KiB)")
    return hashlib.sha256(data).hexdigest()
