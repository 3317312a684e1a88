"""`pmfsm train --device`: a device this machine lacks, or one that is no torch device, is
refused before anything is written; the learner lives on the env's device."""
import pytest
import torch

from pmfsm.cli import main


def _train(tmp_path, *extra):
    out = tmp_path / "run"
    code = main(["train", "--agent", "pmfsm", "--task", "train-flat", "--config", "smoke",
                 "--frames", "64", "--num-envs", "4", "--out", str(out), "--no-progress", *extra])
    return code, out


@pytest.mark.parametrize("device, message", [
    ("gpu7", "is not a torch device"),
    ("mps", "only cpu and cuda devices"),
])
def test_bad_devices_are_refused_before_anything_is_written(tmp_path, capsys, device, message):
    code, out = _train(tmp_path, "--device", device)
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a CUDA device")
def test_cuda_without_a_cuda_device_is_refused(tmp_path, capsys):
    code, out = _train(tmp_path, "--device", "cuda:0")
    err = capsys.readouterr().err
    assert code == 2 and "no CUDA device" in err and "--device cpu" in err
    assert not out.exists()


def test_explicit_cpu_device_trains_and_the_learner_follows_the_env(tmp_path, capsys):
    from pmfsm.train.config import load_config
    from pmfsm.train.resolved import ResolvedRun
    from pmfsm.train.run import open_run

    code, out = _train(tmp_path, "--device", "cpu")
    assert code == 0, capsys.readouterr().err
    assert (out / "latest.pt").is_file()
    run = open_run(ResolvedRun.resolve("pmfsm", "train-flat", load_config("smoke")),
                   tmp_path / "other")
    assert run.device == "cpu" and run.make.device == "cpu"
    assert run.make(1, 0).device == torch.device("cpu")
