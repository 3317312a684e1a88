"""A bundle against its own checkpoint on the same scenarios (`pmfsm eval CHECKPOINT
--bundle DIR`): the per-episode difference of capped D, bundle - checkpoint, with the
statistics of pmfsm.report.stats (its bootstrap: resamples, seed, confidence)."""
from __future__ import annotations

import json
from pathlib import Path

from pmfsm.errors import UserError


def episode_difference(bundle_episodes: list[dict], checkpoint_episodes: list[dict]) -> dict:
    """Capped D (m) of the bundle minus the checkpoint's, episode by episode (episode i of
    both is the same scenario): the mean with its 95 % percentile-bootstrap interval over
    the episodes (pmfsm.report.stats.mean_difference: its resamples and seed), the largest
    |difference| and how many episodes agree within 1 mm. On stairs float32 rounding
    (1e-7 rad per step) grows in the contact simulation until it decides falls, so single
    episodes can differ by metres while the mean difference stays near 0."""
    from pmfsm.report import stats

    if len(bundle_episodes) != len(checkpoint_episodes):
        raise ValueError("the two evaluations ran different numbers of episodes")
    diffs = [b["distance_capped"] - c["distance_capped"]
             for b, c in zip(bundle_episodes, checkpoint_episodes)]
    mean = stats.mean_difference(diffs)
    return {"metric": "distance_capped", "unit": "m", "of": "bundle - checkpoint",
            "per_episode": diffs, "mean": mean["mean"], "ci_low": mean["ci_low"],
            "ci_high": mean["ci_high"], "confidence": stats.CONFIDENCE,
            "interval": f"percentile bootstrap over episodes, {stats.RESAMPLES} resamples",
            "max_abs": max(abs(d) for d in diffs),
            "within_1mm": sum(abs(d) < 1e-3 for d in diffs),
            "falls_bundle": sum(bool(e["fell"]) for e in bundle_episodes),
            "falls_checkpoint": sum(bool(e["fell"]) for e in checkpoint_episodes)}


def compare_with_checkpoint(bundle: str | Path, checkpoint: str | Path, task, episodes: int = 10,
                            seed: int = 0, json_path: str | Path | None = None,
                            progress: bool = False) -> dict:
    """The bundle's result (`evaluate_bundle`) with `checkpoint` (the checkpoint's own
    `pmfsm eval` summary, on the same scenarios) and `difference` (`episode_difference`).
    The checkpoint must be the one the bundle was exported from (its sha256 is in the
    manifest)."""
    from pmfsm.deploy import load_bundle
    from pmfsm.deploy.bundle import sha256_file
    from pmfsm.evaluate.bundle_eval import evaluate_bundle
    from pmfsm.evaluate.episodes import evaluate

    recorded = load_bundle(bundle).manifest.get("source", {}).get("sha256")
    if sha256_file(Path(checkpoint)) != recorded:
        raise UserError(f"{checkpoint}: not the checkpoint {bundle} was exported from (its "
                        "sha256 is not the manifest's source.sha256)",
                        hint="compare a bundle with its own checkpoint, or export it anew")
    ck = evaluate(checkpoint, task, episodes=episodes, seed=seed, progress=progress)
    result = evaluate_bundle(bundle, task, episodes=episodes, seed=seed, progress=progress)
    result["checkpoint"] = {"path": str(checkpoint), "sha256": recorded,
                            "summary": ck["summary"], "episodes": ck["episodes"]}
    result["difference"] = episode_difference(result["episodes"], ck["episodes"])
    if json_path:
        from pmfsm import atomic

        atomic.write_text(Path(json_path), json.dumps(result, indent=2))
    return result
