"""Run the push ladder for checkpoints (pooled per agent), print, and plot the curves."""
from __future__ import annotations

from pathlib import Path

import torch

from pmfsm.evaluate.robustness import DIRECTIONS, run_ladder, summarize_ladder


def _checkpoint_run(ckpt, reps: int, seed: int):
    """(agent, rungs, fall rates before and after) of a loaded `Checkpoint`: its
    deterministic policy on the ladder, with its run's stored texts."""
    from tensordict.nn import InteractionType, set_interaction_type

    from pmfsm.evaluate.episodes import load_policy

    actor = load_policy(ckpt)
    run = ckpt.run.spec  # the stored texts, no files
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        rungs, before, after = run_ladder(actor, run.agent, reps, seed, run, run.robot_spec())
    return run.agent, rungs, before, after


def measure(checkpoints, untrained, reps: int, seed: int, progress: bool = False) -> dict:
    """{"runs": [per checkpoint], "agents": {agent: pooled over its checkpoints}}.
    checkpoints: paths, or `Checkpoint`s loaded already. progress: a bar on stderr (a
    terminal only), one tick per checkpoint or agent."""
    from pmfsm import progress as bars
    from pmfsm.train.checkpoint import Checkpoint, load_checkpoint

    torch.set_num_threads(1)
    runs, pooled = [], {}
    jobs = [("ckpt", p) for p in checkpoints] + [("untrained", a) for a in untrained]
    bar = bars.bar(len(jobs), "push ladder", unit="run", show=progress)
    for kind, item in jobs:
        if kind == "ckpt":
            ckpt = item if isinstance(item, Checkpoint) else load_checkpoint(Path(item))
            agent, rungs, before, after = _checkpoint_run(ckpt, reps, seed)
            name, item = agent, ckpt.path
        else:
            agent, name = item, f"{item} (untrained)"
            rungs, before, after = run_ladder(None, item, reps, seed)
        runs.append({"source": str(item), "agent": name,
                     **summarize_ladder(rungs, before, after)})
        r, b, a = pooled.setdefault(name, ([], [], []))
        r.extend(rungs), b.append(before), a.append(after)
        bar.update(1)
    bar.close()
    agents = {name: {**summarize_ladder(r, torch.cat(b), torch.cat(a)), "runs": len(b)}
              for name, (r, b, a) in pooled.items()}
    return {"reps": reps, "seed": seed, "runs": runs, "agents": agents}


def print_report(result: dict) -> None:
    for name, s in result["agents"].items():
        half = ", ".join(f"{d} {'> ladder' if v is None else f'{v:.1f} N·s'}"
                         for d, v in s["half_impulse"].items())
        print(f"{name:24s} ({s['runs']} run(s)): 50 % fall impulse: {half}; "
              f"fell before the push: {s['fell_before_push']}")


def _curve(cells, direction):
    """(impulses, fall rates) for one direction, rungs of equal impulse pooled."""
    by = {}
    for c in cells:
        if c["direction"] == direction and c["n"]:
            n, f = by.get(c["impulse"], (0, 0))
            by[c["impulse"]] = (n + c["n"], f + c["falls"])
    xs = sorted(by)
    return xs, [by[x][1] / by[x][0] for x in xs]


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmfsm import atomic

    fig, axes = plt.subplots(1, len(DIRECTIONS), figsize=(9, 3.6), sharey=True)
    for ax, d in zip(axes, DIRECTIONS):
        for name, s in result["agents"].items():
            xs, ys = _curve(s["cells"], d)
            ax.plot(xs, ys, "o-", ms=3, label=name)
        ax.axhline(0.5, color="0.7", lw=0.8, ls="--")
        ax.set_title(f"{d} pushes", fontsize=10)
        ax.set_xlabel("impulse (N·s)")
    axes[0].set_ylabel("fall rate after the push")
    axes[-1].legend(fontsize=8)
    fig.tight_layout()
    with atomic.replacing(path) as tmp:
        fig.savefig(tmp, dpi=120, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)
