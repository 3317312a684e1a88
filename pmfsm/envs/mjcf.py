"""A robot's MuJoCo model as one self-contained text: includes resolved, assets stored.

A robot file names its MJCF by a path (`mjcf:`, relative to the robot file). Reading it
is the only place pmfsm opens a model file, and it checks before it reads: every file
(the top one, each `<include>`, each mesh, texture, height field or skin) must be a
regular file (a FIFO or /dev/zero is refused before it is read, `pmfsm.inputs`), within
MAX_MJCF_BYTES (text) or MAX_ASSET_BYTES (all assets together), and the XML must be a
`<mujoco>` model. A file that does not parse is named with what it is, never quoted.

`read_mjcf` returns an `MjcfBundle`: the model's text with every `<include>` replaced by
the included file's elements, every asset's `file` renamed to a key of `assets` (the
file's bytes), and the compiler's meshdir/texturedir/assetdir dropped (the keys are
whole). `MjSpec.from_string(bundle.text, assets=bundle.assets)` then compiles the model
that the files describe, in any working folder and without opening a file: training
compiles the bundle, and a checkpoint stores it (pmfsm.envs.run_spec), so an evaluation
compiles the very same model. A model without includes or asset files keeps its text
byte for byte.

Path rules (MuJoCo 4.2's, as measured): an `<include file>` is relative to the file that
holds it; an asset file of the top file is relative to the model's folder joined with the
compiler's meshdir/texturedir (else assetdir); an asset file named in an included file
of another folder is relative to that file's folder. No mujoco here.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from pmfsm.inputs import NotRegularFile, read_capped

MAX_MJCF_BYTES = 4 << 20  # 4 MiB of XML over every file of one model (a1.xml: 10 kB)
MAX_ASSET_BYTES = 32 << 20  # 32 MiB of meshes, textures, height fields, skins together
MAX_INCLUDE_DEPTH = 8  # nested <include>s

# element -> its file attributes and the compiler folder they resolve in
_ASSET_FILES = {
    "mesh": (("file",), "meshdir"),
    "skin": (("file",), "meshdir"),
    "hfield": (("file",), "assetdir"),
    "texture": (("file", "fileright", "fileleft", "fileup", "filedown", "filefront",
                 "fileback"), "texturedir"),
}
_DIRS = ("meshdir", "texturedir", "assetdir")
_COMMENT = re.compile(rb"<!--.*?-->", re.DOTALL)


class MjcfFileError(Exception):
    """A model file that cannot be read as MJCF: `why` says what it is (never its lines)."""

    def __init__(self, path: Path | str, why: str):
        super().__init__(f"{path}: {why}")
        self.path, self.why = str(path), why


@dataclass(frozen=True)
class MjcfBundle:
    """One model as one text plus the bytes of the files it pulls in (checkpoints store
    both: `pmfsm.envs.run_spec`)."""

    text: str  # the MJCF, includes inlined, asset files renamed to keys of `assets`
    assets: dict[str, bytes] = field(default_factory=dict)  # key -> file bytes
    files: tuple[str, ...] = ()  # every file read (top first), for messages


def read_mjcf(path: str | Path) -> MjcfBundle:
    """The model at `path` as an MjcfBundle; MjcfFileError naming the file at fault."""
    top = Path(path)
    reader = _Reader(top.resolve().parent)
    raw = reader.read(top, MAX_MJCF_BYTES, "model")
    root = reader.parse(top, raw)
    reader.inline(root, top.resolve().parent, depth=0, chain=(top.resolve(),))
    if not reader.included and not reader.has_asset_files(root):
        return MjcfBundle(raw.decode("utf-8"), {}, tuple(reader.files))
    reader.store_assets(root)
    for element in root.iter("compiler"):  # asset keys are whole: no folders to join
        for name in _DIRS:
            element.attrib.pop(name, None)
    return MjcfBundle(ET.tostring(root, encoding="unicode"), reader.assets, tuple(reader.files))


class _Reader:
    def __init__(self, model_dir: Path):
        self.model_dir = model_dir
        self.text_bytes = 0
        self.asset_bytes = 0
        self.files: list[str] = []
        self.assets: dict[str, bytes] = {}
        self.included = False
        self._dirs: dict[str, str] = {}  # compiler folders (the last one given wins)
        self._origin: dict[int, Path] = {}  # id(element) -> folder of the file holding it

    def read(self, path: Path, limit: int, what: str) -> bytes:
        try:
            data = read_capped(path, limit)
        except NotRegularFile:
            raise MjcfFileError(path, f"the {what} is not a regular file (a device, FIFO or "
                                "socket: refused before reading)") from None
        except IsADirectoryError:
            raise MjcfFileError(path, f"the {what} is a folder, not a file") from None
        except FileNotFoundError:
            raise MjcfFileError(path, f"no such file (the {what})") from None
        except OSError as exc:
            raise MjcfFileError(path, f"cannot read the {what} ({exc.strerror})") from None
        if len(data) > limit:
            raise MjcfFileError(path, f"the {what} is larger than {limit >> 20} MiB")
        self.files.append(str(path))
        return data

    def parse(self, path: Path, raw: bytes) -> ET.Element:
        self.text_bytes += len(raw)
        if self.text_bytes > MAX_MJCF_BYTES:
            raise MjcfFileError(path, f"the model's files together exceed {MAX_MJCF_BYTES >> 20} "
                                "MiB of XML")
        head = raw[:4096].lower()
        if b"<!doctype" in head or b"<!entity" in raw.lower():
            raise MjcfFileError(path, "an XML file with a DOCTYPE or entities, not an MJCF model")
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError:
            raise MjcfFileError(path, "not a text file (not UTF-8): not an MJCF model") from None
        # comments blanked (newlines kept, so positions hold): MuJoCo's XML reader accepts
        # `--` inside a comment, which expat refuses (a1.xml has `--contacts` in one)
        blanked = _COMMENT.sub(lambda m: re.sub(rb"[^\n]", b" ", m.group()), raw)
        try:
            root = ET.fromstring(blanked)
        except ET.ParseError as exc:
            line, col = getattr(exc, "position", (0, 0))
            raise MjcfFileError(path, f"not an XML file (it stops parsing at line {line}, "
                                f"column {col + 1}): not an MJCF model") from None
        if root.tag != "mujoco":
            raise MjcfFileError(path, "an XML file whose root element is not <mujoco>: not "
                                "an MJCF model")
        for element in root.iter():
            self._origin[id(element)] = path.resolve().parent
        for element in root.iter("compiler"):
            self._dirs.update({k: v for k, v in element.attrib.items() if k in _DIRS})
        for element in root.iter("model"):
            if "file" in element.attrib:
                raise MjcfFileError(path, "<model file=...> (attaching another model) is not "
                                    "supported: checkpoints could not store it")
        return root

    def inline(self, parent: ET.Element, folder: Path, depth: int, chain: tuple) -> None:
        """Replace every <include> under `parent` by the included file's elements."""
        for index, child in reversed(list(enumerate(parent))):
            if child.tag != "include":
                self.inline(child, self._origin.get(id(child), folder), depth, chain)
                continue
            name = child.attrib.get("file", "")
            where = chain[-1]
            if not name:
                raise MjcfFileError(where, "an <include> without a file")
            if depth + 1 > MAX_INCLUDE_DEPTH:
                raise MjcfFileError(where, f"includes nest deeper than {MAX_INCLUDE_DEPTH}")
            path = (folder / name)
            if path.resolve() in chain:
                raise MjcfFileError(path, "includes itself (an include cycle)")
            raw = self.read(path, MAX_MJCF_BYTES, f"file included by {where.name}")
            root = self.parse(path, raw)
            self.included = True
            self.inline(root, path.resolve().parent, depth + 1, chain + (path.resolve(),))
            parent.remove(child)
            for offset, element in enumerate(list(root)):
                parent.insert(index + offset, element)

    def has_asset_files(self, root: ET.Element) -> bool:
        return any(element.attrib.get(attr)
                   for tag, (attrs, _) in _ASSET_FILES.items() for element in root.iter(tag)
                   for attr in attrs)

    def store_assets(self, root: ET.Element) -> None:
        for tag, (attrs, folder_key) in _ASSET_FILES.items():
            for element in root.iter(tag):
                for attr in attrs:
                    name = element.attrib.get(attr)
                    if name:
                        if attr == "file" and "name" not in element.attrib:
                            # MuJoCo names an unnamed asset after its file's stem
                            element.attrib["name"] = Path(name).stem
                        element.attrib[attr] = self._store(element, name, folder_key)

    def _store(self, element: ET.Element, name: str, folder_key: str) -> str:
        origin = self._origin.get(id(element), self.model_dir)
        if origin == self.model_dir:
            sub = self._dirs.get(folder_key) or self._dirs.get("assetdir", "")
            path = self.model_dir / sub / name
        else:
            path = origin / name
        data = self.read(path, MAX_ASSET_BYTES, f"asset of <{element.tag}>")
        self.asset_bytes += len(data)
        if self.asset_bytes > MAX_ASSET_BYTES:
            raise MjcfFileError(path, f"the model's assets together exceed "
                                f"{MAX_ASSET_BYTES >> 20} MiB: a checkpoint could not store them")
        key = f"pmfsm_asset_{len(self.assets)}_{Path(name).name}"  # keeps the format's suffix
        self.assets[key] = data
        return key
