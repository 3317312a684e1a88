"""Reading a bundle folder (`pmfsm export`): the manifest, checked, and its files.

A bundle is refused, with the file and the field named, when the manifest is not a pmfsm
bundle's, a field is missing or of the wrong kind, or a file's sha256 is not the one the
manifest records (a file changed or truncated after export). numpy only.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pmfsm.errors import UserError

BUNDLE_FORMAT = "pmfsm-bundle"
BUNDLE_VERSION = 1
MANIFEST = "manifest.json"


class BundleError(UserError):
    """A bundle that cannot be used: missing, damaged, or of another version."""


@dataclass
class Bundle:
    folder: Path
    manifest: dict
    prior: dict  # fsm.json (a compiled FSM table) or tg.json (a TG spec)

    @property
    def kind(self) -> str:
        return self.manifest["prior"]["kind"]

    def robot_array(self, name: str) -> np.ndarray:
        """[L, 3] float32 from manifest.robot (nominal, lower, upper)."""
        return np.asarray(self.manifest["robot"][name], dtype=np.float32)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _read_json(path: Path, what: str):
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BundleError(f"{path}: missing; a bundle's {what} (is this a `pmfsm export` "
                          "folder?)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BundleError(f"cannot read {path}: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise BundleError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON ({exc.msg})") from None


REQUIRED = {  # manifest field -> the type it must have
    "agent": str, "prior": dict, "policy": dict, "robot": dict, "control": dict,
    "observation": list, "action": list, "feedback_scale": (int, float), "files": dict,
}
ROBOT_REQUIRED = ("legs", "joints", "thigh_length", "calf_length", "nominal", "lower", "upper")


def _check_manifest(path: Path, data) -> None:
    if not isinstance(data, dict) or data.get("format") != BUNDLE_FORMAT:
        raise BundleError(f"{path}: not a pmfsm bundle manifest (no format: {BUNDLE_FORMAT})")
    if data.get("version") != BUNDLE_VERSION:
        raise BundleError(f"{path}: bundle version {data.get('version')!r:.20}; this pmfsm "
                          f"reads version {BUNDLE_VERSION}", hint="re-export the checkpoint")
    for key, kind in REQUIRED.items():
        if not isinstance(data.get(key), kind):
            raise BundleError(f"{path}: field {key!r} is missing or of the wrong type")
    for key in ROBOT_REQUIRED:
        if key not in data["robot"]:
            raise BundleError(f"{path}: field robot.{key} is missing")
    legs = data["robot"]["legs"]
    for key in ("nominal", "lower", "upper"):
        arr = np.asarray(data["robot"][key], dtype=float)
        if arr.shape != (len(legs), 3) or not np.isfinite(arr).all():
            raise BundleError(f"{path}: robot.{key} must be {len(legs)} x 3 finite angles (rad)")
    if len(data["robot"]["joints"]) != 3 * len(legs):
        raise BundleError(f"{path}: robot.joints must name 3 joints per leg")
    if data["prior"].get("kind") not in ("fsm", "tg") or not isinstance(data["prior"].get("file"), str):
        raise BundleError(f"{path}: prior must be {{kind: fsm|tg, file: NAME}}")
    hz = data["control"].get("hz")
    if not isinstance(hz, (int, float)) or not 0 < hz <= 1000:
        raise BundleError(f"{path}: control.hz must be a rate in Hz (0, 1000]")
    stand = data["control"].get("stand_below")  # absent in bundles older than the stand mode
    if stand is not None and (isinstance(stand, bool) or not isinstance(stand, (int, float))
                              or not -10 <= stand <= 10):
        raise BundleError(f"{path}: control.stand_below must be null or a speed in m/s "
                          "[-10, 10]")
    holds = stand_holds(data)
    if (not isinstance(holds, list) or not holds or not all(isinstance(h, str) for h in holds)
            or len(set(holds)) != len(holds) or not set(holds) <= {"amplitude", "feedback"}):
        raise BundleError(f"{path}: control.stand_holds must list amplitude and/or feedback, "
                          "each once")


def stand_holds(manifest: dict) -> list:
    """What the manifest's stand mode holds (control.stand_holds); bundles older than it
    held the amplitude only."""
    return manifest["control"].get("stand_holds", ["amplitude"])


def _check_files(folder: Path, data: dict) -> None:
    for name, digest in data["files"].items():
        if not isinstance(name, str) or "/" in name or "\\" in name or name.startswith("."):
            raise BundleError(f"{folder / MANIFEST}: files lists {name!r:.40}, not a file name "
                              "of this folder")
        path = folder / name
        if not path.is_file():
            raise BundleError(f"{path}: missing (listed in {MANIFEST})")
        if _sha256(path) != digest:
            raise BundleError(f"{path}: its sha256 is not the one {MANIFEST} records; the file "
                              "changed after export", hint="re-export the checkpoint")
    for name in (data["prior"]["file"], data["policy"].get("onnx")):
        if name not in data["files"]:
            raise BundleError(f"{folder / MANIFEST}: {name!r:.40} is not among its files")


def load_bundle(folder: str | Path) -> Bundle:
    folder = Path(folder)
    if not folder.is_dir():
        raise BundleError(f"{folder}: no such bundle folder" if not folder.exists()
                          else f"{folder}: is a file; a bundle is the folder `pmfsm export` wrote")
    path = folder / MANIFEST
    data = _read_json(path, "manifest")
    _check_manifest(path, data)
    _check_files(folder, data)
    prior_path = folder / data["prior"]["file"]
    prior = _read_json(prior_path, "prior table")
    if not isinstance(prior, dict) or list(prior.get("legs", [])) != list(data["robot"]["legs"]):
        raise BundleError(f"{prior_path}: its legs are not the robot's legs "
                          f"{' '.join(data['robot']['legs'])} in that order")
    return Bundle(folder, data, prior)
