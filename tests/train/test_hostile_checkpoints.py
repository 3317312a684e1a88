"""Checkpoints are untrusted input: crafted ones write nothing outside a private folder,
unreadable ones get a precise one-line message, written files keep the umask."""
import os
import stat
from pathlib import Path

import pytest
import torch

from pmfsm import atomic
from pmfsm.cli import main
from pmfsm.errors import UserError
from pmfsm.train.checkpoint import load_checkpoint, save_checkpoint
from pmfsm.train.resume import check_resume_conflicts
from pmfsm.envs.run_spec import RunSpec, resolve_run

REPO = Path(__file__).resolve().parents[2]
TROT = (REPO / "gaits" / "trot.fsm").read_text()
UPSTAIRS = (REPO / "reflexes" / "upstairs.fsm").read_text()
HOSTILE_NAMES = ["../../victim.fsm", "/tmp/pmfsm-victim.fsm", "a/../../b.fsm", "..\\x.fsm",
                 "-rf .fsm", "$(touch pwned).fsm", "x\n\x00y.fsm", "…ünï.yaml", ".fsm", ""]


def _payload(specs=None, **kw):
    base = {"agent": "pmfsm", "task": "train-flat", "config": {}, "frames": 10,
            "iteration": 1, "seed": 0, "obs_dim": 12, "action_dim": 11,
            "model": {"w": torch.ones(2)}, "optimizer": {},
            "rng": {"torch": torch.get_rng_state()},
            "specs": specs if specs is not None else
            {"gait": {"path": "gaits/trot.fsm", "name": "trot.fsm", "text": TROT},
             "reflexes": [], "gait_arg": None, "reflexes_arg": None}}
    base.update(kw)
    return base


def _model():
    """A real (untrained) actor-critic state for the default config, 12 obs, 11 actions."""
    from pmfsm.train.config import PPOConfig
    from pmfsm.train.networks import ModelBundle, build_modules

    return ModelBundle(*build_modules(PPOConfig(), 12, 11)).state_dict()


def _crafted(tmp_path, name, path="../../victim.fsm"):
    return {"gait": {"path": path, "name": name, "text": TROT},
            "reflexes": [{"path": path, "name": name, "text": UPSTAIRS}],
            "gait_arg": path, "reflexes_arg": [path]}


@pytest.mark.parametrize("name", HOSTILE_NAMES[:8])
def test_restored_specs_are_texts_under_sanitized_names_and_nothing_is_written(
        tmp_path, monkeypatch, name):
    victim = tmp_path / "a" / "victim.fsm"
    victim.parent.mkdir()
    victim.write_text("precious")
    monkeypatch.chdir(tmp_path)
    run = RunSpec.restore(_crafted(tmp_path, name, str(victim)), "pmfsm-reflex")
    assert victim.read_text() == "precious"
    for spec in [run.gait, *run.reflexes]:
        assert spec.name.replace("-", "").replace("_", "").replace(".", "").isalnum()
    assert run.gait.text == TROT and run.reflexes[0].text == UPSTAIRS
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]
    assert not Path("/tmp/pmfsm-victim.fsm").exists()


@pytest.mark.parametrize("name", ["passwd", "x.sh", "trot.fsm/..", None, 7])
def test_a_spec_name_that_is_no_spec_file_is_refused(tmp_path, name):
    specs = {"gait": {"path": "x", "name": name, "text": TROT}, "reflexes": []}
    with pytest.raises(UserError, match="gait spec"):
        RunSpec.restore(specs, "pmfsm")


def test_eval_of_a_crafted_checkpoint_writes_nothing_outside(tmp_path, monkeypatch):
    victim = tmp_path / "victim.fsm"
    victim.write_text("precious")
    monkeypatch.chdir(tmp_path)
    specs = _crafted(tmp_path, "../../../../../../.." + str(victim), str(victim))
    ckpt = save_checkpoint(tmp_path / "evil.pt", _payload(specs=specs, model=_model()))
    from pmfsm.evaluate.episodes import evaluate

    evaluate(ckpt, "vel", episodes=1)
    assert victim.read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["evil.pt", "victim.fsm"]


def _unreadable_cases(tmp_path):
    good = save_checkpoint(tmp_path / "good.pt", _payload())
    data = good.read_bytes()
    cases = {
        "folder": (tmp_path / "run", "is a directory"),
        "empty": (tmp_path / "empty.pt", "is empty"),
        "text": (tmp_path / "text.pt", "not a PyTorch checkpoint file"),
        "truncated": (tmp_path / "cut.pt", "not a readable checkpoint (truncated or damaged"),
        "fifo": (tmp_path / "fifo.pt", "not a regular file"),
    }
    (tmp_path / "run").mkdir()
    (tmp_path / "empty.pt").write_bytes(b"")
    (tmp_path / "text.pt").write_text("frames: 10\n")
    (tmp_path / "cut.pt").write_bytes(data[: len(data) // 2])
    os.mkfifo(tmp_path / "fifo.pt")
    return cases


def test_each_unreadable_file_gets_its_own_message(tmp_path):
    for key, (path, message) in _unreadable_cases(tmp_path).items():
        with pytest.raises(UserError) as err:
            load_checkpoint(path)
        assert message in err.value.message, key
        assert "\n" not in err.value.message
        assert ("delete it" in (err.value.hint or "")) == (key == "truncated"), key


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_permission_denied_is_not_called_corrupt(tmp_path):
    p = save_checkpoint(tmp_path / "locked.pt", _payload())
    p.chmod(0)
    with pytest.raises(UserError, match="cannot read checkpoint .*Permission denied"):
        load_checkpoint(p)


def test_permission_denied_message_when_the_open_fails(tmp_path, monkeypatch):
    p = save_checkpoint(tmp_path / "locked.pt", _payload())
    real_open = Path.open

    def denied(self, *a, **kw):
        if self == p:
            raise PermissionError(13, "Permission denied", str(self))
        return real_open(self, *a, **kw)

    monkeypatch.setattr(Path, "open", denied)
    with pytest.raises(UserError) as err:
        load_checkpoint(p)
    assert "Permission denied" in err.value.message and "corrupt" not in err.value.message


class Evil:
    def __reduce__(self):
        return (os.system, ("touch /tmp/pmfsm-pwned",))


@pytest.mark.parametrize("field, value", [
    ("frames", "10"), ("frames", -1), ("seed", 1.5), ("obs_dim", 0), ("obs_dim", True),
    ("model", {"w": "not a tensor"}), ("model", [1, 2]), ("rng", {"torch": torch.zeros(3)}),
    ("specs", {"gait": "trot.fsm"}), ("specs", {"reflexes": [{"text": 3}]}),
    ("agent", 12), ("config", {"frames": -5}), ("config", {"bogus": 1}), ("optimizer", None),
])
def test_wrong_structure_or_types_are_refused(tmp_path, field, value):
    p = save_checkpoint(tmp_path / "x.pt", _payload(**{field: value}))
    with pytest.raises(UserError, match="damaged checkpoint"):
        load_checkpoint(p)


def test_pickled_code_is_never_run(tmp_path):
    p = tmp_path / "evil.pt"
    torch.save({"format": "pmfsm-checkpoint", "payload": Evil()}, p)
    with pytest.raises(UserError, match="refused without running them"):
        load_checkpoint(p)
    assert not Path("/tmp/pmfsm-pwned").exists()


def test_resume_conflicts_name_the_flag(tmp_path):
    state = load_checkpoint(save_checkpoint(tmp_path / "a.pt", _payload(
        seed=3, frames=512, config={"frames": 512})))
    check_resume_conflicts(state, tmp_path, None, None, None, None)  # nothing asked: fine
    check_resume_conflicts(state, tmp_path, 3, str(REPO / "gaits/trot.fsm"), None, 768)
    for kw, flag in [({"seed": 4}, "--seed 4"), ({"gait": str(REPO / "gaits/pace.fsm")}, "--gait"),
                     ({"reflexes": [str(REPO / "reflexes/upstairs.fsm")]}, "--reflex"),
                     ({"frames": 256}, "--frames 256")]:
        args = {"seed": None, "gait": None, "reflexes": None, "frames": None, **kw}
        with pytest.raises(UserError, match="--resume: " + flag.split()[0]
                           if flag != "--seed 4" else "not --seed 4"):
            check_resume_conflicts(state, tmp_path, args["seed"], args["gait"],
                                   args["reflexes"], args["frames"])


def test_reflexes_for_the_plain_pmfsm_agent_are_refused(tmp_path, capsys):
    code = main(["train", "--agent", "pmfsm", "--task", "train-flat", "--reflex",
                 str(REPO / "reflexes/upstairs.fsm"), "--out", str(tmp_path / "r")])
    assert code == 2 and "--reflex needs --agent pmfsm-reflex" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
    with pytest.raises(UserError, match="pmfsm-reflex"):
        resolve_run("pmfsm", "train-flat", None, ["reflexes/upstairs.fsm"])


# ---- pmfsm.atomic: the umask, the mode of an existing file, symlinks, no temp left -----
@pytest.fixture(params=[0o022, 0o002, 0o077])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


def test_every_writer_honours_the_umask(tmp_path, umask):
    atomic.write_text(tmp_path / "a.txt", "x")
    atomic.write_bytes(tmp_path / "sub" / "b.bin", b"x")
    atomic.copy_file(tmp_path / "a.txt", tmp_path / "c.txt")
    with atomic.replacing(tmp_path / "d.png") as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"png")
    save_checkpoint(tmp_path / "e.pt", _payload())
    for name in ("a.txt", "sub/b.bin", "c.txt", "d.png", "e.pt"):
        assert _mode(tmp_path / name) == 0o666 & ~umask, name
    assert not [p for p in tmp_path.rglob("*") if ".tmp" in p.name]


def test_an_existing_file_keeps_its_mode_and_a_symlink_stays(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old")
    target.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    atomic.write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new" and _mode(target) == 0o640


def test_a_failed_write_leaves_the_old_file_and_no_temp(tmp_path):
    p = atomic.write_text(tmp_path / "a.txt", "old")
    with pytest.raises(RuntimeError):
        with atomic.replacing(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError("writer died")
    assert p.read_text() == "old" and [q.name for q in tmp_path.iterdir()] == ["a.txt"]
