"""Fuzz every subcommand in-process through `pmfsm.cli.main`: random flag values and random
input files (garbage, mutated stock tasks/configs/specs, crafted checkpoints). Whatever
comes in, the outcome is an exit code in {0, 1, 2, 130} and no traceback.

To keep each example cheap, a command that gets as far as stepping a real environment
stops there (`_Reached`, raised from the env's reset): everything before it (flags, output
paths, task and robot files, spec compilation, checkpoint loading, env construction) runs
for real. The commands run in a scratch folder, so nothing lands in the repository.
"""
from __future__ import annotations

import atexit
import io
import shutil
import tempfile
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pmfsm.cli import main

REPO = Path(__file__).resolve().parents[2]
STOCK_TEXTS = [(REPO / p).read_text() for p in (
    "envs/train-flat.yaml", "envs/str.yaml", "configs/smoke.yaml", "gaits/trot.fsm",
    "gaits/trot.yaml", "reflexes/upstairs.fsm", "gaits/tg/trot.yaml")]
HOSTILE = ["", "x", "-", ":", "nan", "inf", "1e309", "-1", "0", "\n", "[", "{", "&a", "*a",
           "  ", "\t", "..", "/", "\x00", "é", "'", '"', "#", "!!python/object:os.system"]
INTS = ["0", "-1", "1", "2", "7", str(2**64), "1e3", "nan", "", "abc", "9" * 30]
FLOATS = ["nan", "inf", "-inf", "-1", "0", "0.05", "0.1", "1e309", "1e-320", "x", ""]
ALLOWED = {0, 1, 2, 130}
SCRATCH = Path(tempfile.mkdtemp(prefix="pmfsm-fuzz-"))
atexit.register(shutil.rmtree, SCRATCH, True)
FUZZ = settings(max_examples=30, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


class _Reached(BaseException):
    """The command got as far as running an environment: the inputs were accepted."""


@pytest.fixture(autouse=True)
def _stop_at_the_first_env_reset(monkeypatch):
    from pmfsm.envs.env import A1Env

    def reached(self, *args, **kwargs):
        raise _Reached

    monkeypatch.setattr(A1Env, "_reset", reached)
    monkeypatch.delenv("PMFSM_DEBUG", raising=False)
    monkeypatch.chdir(SCRATCH)


@st.composite
def mutated_stock(draw) -> str:
    text = draw(st.sampled_from(STOCK_TEXTS))
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 12))
        text = text[:at] + draw(st.sampled_from(HOSTILE)) + text[at + cut:]
    return text


def _valid_checkpoint() -> dict:
    from pmfsm.train.config import PPOConfig
    from pmfsm.train.networks import ModelBundle, build_modules

    return {"format": "pmfsm-checkpoint", "version": 1, "agent": "pmfsm",
            "task": "train-flat", "config": {}, "frames": 64, "iteration": 1, "seed": 0,
            "obs_dim": 12, "action_dim": 11,
            "model": ModelBundle(*build_modules(PPOConfig(), 12, 11)).state_dict(),
            "optimizer": {"state": {}, "param_groups": []},
            "rng": {"torch": torch.get_rng_state()},
            "specs": {"gait": {"path": "../../x.fsm", "name": "../../x.fsm",
                               "text": STOCK_TEXTS[3]},
                      "reflexes": [], "gait_arg": None, "reflexes_arg": None}}


CHECKPOINT = _valid_checkpoint()
ODD_VALUES = [None, -1, 0, 2**70, "x", "../../etc/passwd", [], {}, [1, "a"], 1.5, True,
              torch.zeros(2), {"path": "/etc/passwd", "name": "/etc/passwd", "text": "x"}]


@st.composite
def checkpoint_bytes(draw) -> bytes:
    data = dict(CHECKPOINT)
    for _ in range(draw(st.integers(0, 3))):
        key = draw(st.sampled_from(sorted(data)))
        if draw(st.booleans()):
            data.pop(key)
        else:
            data[key] = draw(st.sampled_from(ODD_VALUES))
    buf = io.BytesIO()
    torch.save(data, buf)
    raw = buf.getvalue()
    if draw(st.integers(0, 4)) == 0:  # truncated or with a flipped byte
        at = draw(st.integers(0, len(raw) - 1))
        raw = raw[:at] if draw(st.booleans()) else raw[:at] + bytes([raw[at] ^ 0xFF]) + raw[at + 1:]
    return raw


def file_content():  # mostly near-valid files: they get furthest into the code
    return st.one_of(mutated_stock(), mutated_stock(), st.sampled_from(STOCK_TEXTS),
                     st.binary(max_size=200), st.text(max_size=200))


@st.composite
def input_file(draw, suffix: str, content=None) -> str:
    """A path to a scratch file with random content, or an odd path."""
    kind = draw(st.integers(0, 9))
    if kind == 0:
        return draw(st.sampled_from(["", ".", "/", "missing" + suffix, str(SCRATCH), "/dev/null"]))
    body = draw(content if content is not None else file_content())
    path = Path(tempfile.mkstemp(dir=SCRATCH, suffix=suffix)[1])
    path.write_bytes(body if isinstance(body, bytes) else body.encode("utf-8", "surrogatepass"))
    return str(path)


def output_path(suffix: str):
    return st.sampled_from([str(SCRATCH / f"o{suffix}"), str(SCRATCH), str(SCRATCH / "o.bad"),
                            str(SCRATCH / "new" / f"o{suffix}"), "/proc/nope" + suffix, ""])


def flags(draw, table: dict) -> list[str]:
    """Some of the flags in `table` (flag -> strategy of its value, None: a switch)."""
    argv = []
    for flag in draw(st.lists(st.sampled_from(sorted(table)), max_size=4, unique=True)):
        argv.append(flag)
        if table[flag] is not None:
            argv.append(draw(table[flag]))
    return argv


def run(argv: list[str]) -> tuple[int, str]:
    err, out = io.StringIO(), io.StringIO()
    with redirect_stderr(err), redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse
            code = exit_.code
        except _Reached:
            code = 0
    return code, err.getvalue()


def check(argv: list[str]) -> None:
    code, err = run(argv)
    assert code in ALLOWED and "Traceback" not in err, (argv, code, err[-2000:])


# half the values valid, so that the other flags and the files get looked at too
INT = st.one_of(st.sampled_from(["1", "2", "3"]), st.sampled_from(INTS))
FLOAT = st.one_of(st.sampled_from(["0.05", "0.1"]), st.sampled_from(FLOATS))
TASK = st.one_of(st.sampled_from(["train-flat", "vel", "str", "nope", "a1"]),
                 input_file(".yaml"))
GAIT = st.one_of(st.sampled_from(["trot", "pace", "hexapod_tripod", "nope"]),
                 input_file(".fsm"), input_file(".yaml"))
CONFIG = st.one_of(st.just(str(REPO / "configs" / "smoke.yaml")), input_file(".yaml"))
CKPT = st.one_of(input_file(".pt", checkpoint_bytes()), input_file(".pt", checkpoint_bytes()),
                 input_file(".pt"))
AGENT = st.sampled_from(["pmfsm", "pmfsm-reflex", "pmtg", "pmtg-contact", "bogus"])


@FUZZ
@given(st.data())
def test_fuzz_demo(data):
    check(["demo", *flags(data.draw, {
        "--task": TASK, "--seconds": FLOAT, "--gait": GAIT, "--num-envs": INT, "--scenario-seed": INT,
        "--reflex": input_file(".fsm")})])


@FUZZ
@given(st.data())
def test_fuzz_train(data):
    out = str(SCRATCH / f"run-{data.draw(st.integers(0, 3))}")
    check(["train", "--agent", data.draw(AGENT), "--task", data.draw(TASK), "--out", out,
           "--config", data.draw(CONFIG), "--no-progress", *flags(data.draw, {
               "--frames": INT, "--num-envs": INT, "--seed": INT, "--gait": GAIT,
               "--reflex": input_file(".fsm"), "--resume": None})])


@FUZZ
@given(st.data())
def test_fuzz_eval(data):
    check(["eval", data.draw(CKPT), "--task", data.draw(st.sampled_from(["vel", "per", "x"])),
           *flags(data.draw, {"--episodes": INT, "--scenario-seed": INT, "--json": output_path(".json"),
                              "--plot-feet": output_path(".png"), "--video": output_path(".mp4")})])


@FUZZ
@given(st.data())
def test_fuzz_bench(data):
    check(["bench", "--no-raw", *flags(data.draw, {
        "--num-envs": INT, "--steps": INT, "--nthread": INT, "--profile": INT,
        "--agent": AGENT, "--terrains": st.sampled_from(["flat", "stairs", "moon"])})])


@FUZZ
@given(st.data())
def test_fuzz_spec_commands(data):
    spec = data.draw(GAIT)
    check(["compile", spec, *flags(data.draw, {"--check": None, "-o": output_path(".json"),
                                               "--reflex": input_file(".fsm"),
                                               "--format": st.sampled_from(["json", "x"])})])
    check(["graph", spec, *flags(data.draw, {"-o": output_path(".md"),
                                             "--format": st.sampled_from(["dot", "x"])})])
    check(["schema", *flags(data.draw, {"-o": output_path(".json"),
                                        "--kind": st.sampled_from(["gait", "x"])})])
    if Path(spec).is_file() and Path(spec).parent == SCRATCH:  # never a stock file
        check(["fmt", "--check", spec])


def test_the_scratch_folder_is_the_only_place_written():
    assert not (REPO / "o.json").exists() and not (REPO / "run-0").exists()


# ---- second round (issue 22): task, config, experiment and robot files and checkpoints, with
# YAML 1.1 numbers, huge integers, byte-order marks and implausible sizes; every command
# returns within a bound (a hang would be a failed example, not a stuck suite)
ROUND2 = ["1:30", "010", "9" * 5000, "-" + "9" * 4400, "1.0e-20", "1.0e+30", "100000000",
          "[0]", "[-1, 64]", "[100000000]", "0", "-0", "1e-6", "\ufeff", "yes", "2024-01-01",
          "[0, 200000000]", "{min: 1.0e-30, max: 1.0}"]
STOCK_FILES = {"task": ["envs/train-flat.yaml", "envs/str.yaml", "envs/vel.yaml"],
               "config": ["configs/smoke.yaml", "configs/ppo.yaml"],
               "robot": ["envs/robots/a1.yaml", "envs/robots/go1.yaml"],
               "experiment": ["experiments/table1.yaml", "experiments/confirm.yaml"]}
BOUND_S = 120  # per command; a fifo, /dev/zero or 10^7 stairs boxes would never return


@st.composite
def hostile_values(draw, kind: str) -> str:
    """A stock file of `kind` with some values replaced by second-round hostile ones."""
    text = (REPO / draw(st.sampled_from(STOCK_FILES[kind]))).read_text()
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(lines) - 1))
        key, sep, _ = lines[i].partition(":")
        if sep and not key.lstrip().startswith("#"):
            lines[i] = f"{key}: {draw(st.sampled_from(ROUND2))}"
    out = "\n".join(lines) + "\n"
    return ("\ufeff" + out) if draw(st.integers(0, 5)) == 0 else out


def special_path():
    return st.sampled_from(["/dev/zero", "/dev/null", str(SCRATCH / "fifo.yaml")])


def hostile_file(kind: str, suffix: str = ".yaml"):
    return st.one_of(input_file(suffix, hostile_values(kind)), input_file(suffix, hostile_values(kind)),
                     special_path())


def bounded_check(argv: list[str]) -> None:
    import signal
    import time

    def expired(signum, frame):
        raise TimeoutError(f"{argv} did not return in {BOUND_S} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(BOUND_S)
    t0 = time.monotonic()
    try:
        code, err = run(argv)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert code in ALLOWED and "Traceback" not in err and "internal error" not in err, (
        argv, code, err[-2000:])
    if code == 1:
        assert err.strip(), argv  # exit 1 always says why
    assert time.monotonic() - t0 < BOUND_S


@pytest.fixture(autouse=True, scope="module")
def _a_fifo():
    import os

    fifo = SCRATCH / "fifo.yaml"
    if not fifo.exists():
        os.mkfifo(fifo)


@FUZZ
@given(st.data())
def test_fuzz_task_and_config_files(data):
    bounded_check(["train", "--agent", data.draw(AGENT), "--task",
                   data.draw(st.one_of(hostile_file("task"), TASK)), "--config",
                   data.draw(st.one_of(hostile_file("config"), CONFIG)), "--out",
                   str(SCRATCH / "r2"), "--no-progress",
                   *flags(data.draw, {"--num-envs": INT, "--frames": INT})])


@FUZZ
@given(st.data())
def test_fuzz_robot_files(data):
    bounded_check(["demo", "--seconds", "0.05", "--robot",
                   data.draw(st.one_of(hostile_file("robot"), input_file(".yaml")))])


@FUZZ
@given(st.data())
def test_fuzz_experiment_files(data):
    bounded_check(["experiment", "status", data.draw(hostile_file("experiment"))])


@FUZZ
@given(st.data())
def test_fuzz_checkpoints_on_resume(data):
    import shutil

    out = SCRATCH / "resume"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir()
    (out / "latest.pt").write_bytes(data.draw(checkpoint_bytes()))
    bounded_check(["train", "--agent", "pmfsm", "--task", "train-flat", "--out", str(out),
                   "--resume", "--no-progress", *flags(data.draw, {
                       "--frames": INT, "--config": CONFIG, "--seed": INT})])
