"""Reading a bundle folder (`pmfsm export`): the files, size-capped and digested, and the
manifest, every field checked (pmfsm.deploy.schema).

A bundle is refused, with the file and the field named, when a file is larger than its
cap, the folder holds a file the manifest does not list (or lacks one it lists), a file's
sha256 is not the one the manifest records, the manifest's own digest (over every other
field) does not match, the JSON is not strict (NaN, Infinity, a key given twice, nesting
too deep), or any field fails its check. numpy is not needed here.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from pmfsm.deploy.schema import (BUNDLE_FORMAT, BUNDLE_VERSION, MAX_CONTROL_HZ, BundleError,
                                 Checker, check_manifest)

__all__ = ["BUNDLE_FORMAT", "BUNDLE_VERSION", "MAX_CONTROL_HZ", "Bundle", "BundleError",
           "load_bundle", "manifest_digest", "sha256_file"]

MANIFEST = "manifest.json"
MAX_BYTES = {MANIFEST: 1 << 20, "graph": 64 << 20}  # 1 MiB; 64 MiB (the graph is ~0.1 MiB)
MAX_FILES = 8


@dataclass
class Bundle:
    folder: Path
    manifest: dict

    @property
    def kind(self) -> str:
        return self.manifest["prior"]["kind"]

    @property
    def graph_path(self) -> Path:
        return self.folder / self.manifest["graph"]["file"]


def sha256_file(path: Path, limit: int | None = None) -> str:
    """The file's sha256, read in blocks; a BundleError past `limit` bytes."""
    h, size = hashlib.sha256(), 0
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            size += len(block)
            if limit is not None and size > limit:
                raise BundleError(f"{path}: larger than {limit >> 20} MiB, the cap of a "
                                  "bundle's file; refusing to read it")
            h.update(block)
    return h.hexdigest()


def manifest_digest(data: dict) -> str:
    """sha256 of the manifest's fields other than `digest`, as canonical JSON."""
    body = {k: v for k, v in data.items() if k != "digest"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False)
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def _strict_object(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"the key {key[:40]!r} is given twice")
        out[key] = value
    return out


def _no_constant(name):
    raise ValueError(f"{name} is not a JSON number (non-finite values are refused)")


def _read_manifest(path: Path):
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_BYTES[MANIFEST] + 1)
    except FileNotFoundError:
        raise BundleError(f"{path}: missing; a bundle's manifest (is this a `pmfsm export` "
                          "folder?)") from None
    except OSError as exc:
        raise BundleError(f"cannot read {path}: {exc.strerror or exc}") from None
    if len(raw) > MAX_BYTES[MANIFEST]:
        raise BundleError(f"{path}: larger than {MAX_BYTES[MANIFEST] >> 20} MiB, the cap of a "
                          "manifest; refusing to read it")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise BundleError(f"{path}: not UTF-8 text") from None
    try:
        return json.loads(text, object_pairs_hook=_strict_object, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise BundleError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON ({exc.msg})") from None
    except ValueError as exc:
        raise BundleError(f"{path}: not strict JSON: {exc}") from None
    except RecursionError:
        raise BundleError(f"{path}: nested too deeply to be a manifest") from None


def _check_files(folder: Path, data: dict) -> None:
    """Exactly the listed files beside the manifest, each within its cap and digest."""
    c = Checker(folder / MANIFEST)
    files = data["files"]
    if not isinstance(files, dict) or not 1 <= len(files) <= MAX_FILES:
        c.fail("files", f"must map 1 to {MAX_FILES} file names to their sha256")
    for name, digest in files.items():
        if not isinstance(name, str) or "/" in name or "\\" in name or name.startswith(".") \
                or name == MANIFEST or len(name) > 128:
            c.fail("files", f"lists {name!r:.40}, not a file name of this folder")
        if not isinstance(digest, str) or len(digest) != 64:
            c.fail(f"files.{name}", "must be a sha256 (64 hex digits)")
    present = sorted(p.name for p in folder.iterdir() if p.name != MANIFEST)
    for name in present:
        if name not in files:
            raise BundleError(f"{folder / name}: not listed in {MANIFEST}'s files; a bundle "
                              "holds only the files its manifest digests",
                              hint="remove it, or re-export the checkpoint")
    for name, digest in files.items():
        path = folder / name
        if not path.is_file():
            raise BundleError(f"{path}: missing (listed in {MANIFEST})")
        if sha256_file(path, MAX_BYTES["graph"]) != digest:
            raise BundleError(f"{path}: its sha256 is not the one {MANIFEST} records "
                              f"(field files.{name}); the file changed after export",
                              hint="re-export the checkpoint")


def load_bundle(folder: str | Path) -> Bundle:
    """The bundle in `folder`, every file and field checked (see the module docstring)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BundleError(f"{folder}: no such bundle folder" if not folder.exists()
                          else f"{folder}: is a file; a bundle is the folder `pmfsm export` wrote")
    path = folder / MANIFEST
    data = _read_manifest(path)
    check_manifest(path, data)
    if manifest_digest(data) != data["digest"]:
        raise BundleError(f"{path}: field digest: not the digest of the manifest's other "
                          "fields; the manifest changed after export",
                          hint="re-export the checkpoint")
    _check_files(folder, data)
    return Bundle(folder, data)


def stand_holds(manifest: dict) -> list:
    """What the manifest's stand mode holds (control.stand_holds)."""
    return manifest["control"]["stand_holds"]
