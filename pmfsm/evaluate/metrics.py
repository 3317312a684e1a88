"""Per-episode scores of a test task, accumulated step by step for a batch of episodes.

Each episode (one robot of a batched env) is counted up to and including its first done
step (a fall, a blow-up or the end of the episode). Per episode:

  distance           D, m along +x at the last counted step
  target_distance    m the target-velocity profile integrates to over the whole episode
  distance_capped    min(D, target_distance): walking past the target earns nothing
  overshoot          max(D - target_distance, 0), m
  fell               the episode ended in a fall
  nonfinite          it ended on a non-finite action, observation or reward (a broken
                     policy; also counted as a fall)
  reached_end        alive at the end and |D - target_distance| <= the task's success margin
  stalled            alive at the end but short of the target by more than the margin
                     (a stall, not a fall)
  overshot           alive at the end but past the target by more than the margin
  velocity_error     E_v on the instantaneous trunk velocity: mean |v_R - v_T| (m/s)
  velocity_error_stride  E_v on velocities averaged over the task's stride window (one
                     ideal gait cycle), which removes each stride's oscillation
  standing_steps     control steps E_v scored with the robot standing still (below)

E_v covers the whole horizon (set_target_profile): an episode that ends early (a fall, a
non-finite policy, a blow-up) is scored from its end to the horizon as if the robot stood
still there, v_R = 0 against the target profile, so a policy cannot earn a small E_v by
falling early (issue 22); an episode that lives to the horizon is scored as before. Without
a profile (set_target_profile never called) E_v covers the counted steps only.
  reflex_firings     {reflex id: firings}; reflex_time_fraction: control steps in any
                     reflex / counted steps (and per id in reflex_time_fraction_by_id)

Shapes: E = episodes; every buffer is a [E] (or [E, W]) tensor, no per-episode loop.
"""
from __future__ import annotations

import torch

from pmfsm.train.progress import action_names


class EpisodeScore:
    """Scores of E episodes. update() takes a step's ("next", "info") and ("next", "done")."""

    def __init__(self, episodes: int, dt: float, stride_seconds: float = 0.5,
                 success_margin: float = 0.5, reflex_ids: tuple[str, ...] = ()):
        E = episodes
        self.dt, self.margin, self.reflex_ids = float(dt), float(success_margin), reflex_ids
        self.window = max(1, round(stride_seconds / dt))  # control steps per stride average
        self.alive = torch.ones(E, dtype=torch.bool)
        self._t = 0  # control steps seen
        self.steps = torch.zeros(E)
        self.abs_err_sum = torch.zeros(E)  # m/s summed over counted steps
        self.stride_err_sum = torch.zeros(E)
        self.stride_count = torch.zeros(E)
        self._v_robot = torch.zeros(E, self.window)  # ring buffers of the last W velocities
        self._v_target = torch.zeros(E, self.window)
        self.distance = torch.zeros(E)
        self.fell = torch.zeros(E, dtype=torch.bool)
        self.nonfinite = torch.zeros(E, dtype=torch.bool)
        self.truncated_alive = torch.zeros(E, dtype=torch.bool)  # reached the episode's end
        self.target_distance = torch.zeros(E)
        self.profile: torch.Tensor | None = None  # [T, E] m/s target after each step
        self.standing = torch.zeros(E)  # steps scored standing still after an early end
        self.firings = torch.zeros(E, len(reflex_ids))
        self.reflex_steps = torch.zeros(E, len(reflex_ids))

    def set_target_distance(self, target_distance: torch.Tensor) -> None:
        """[E] m: what the target profile integrates to over the full episode."""
        self.target_distance = target_distance.detach().float().cpu().view(-1)

    def set_target_profile(self, v_target: torch.Tensor) -> None:
        """[T, E] m/s: each episode's target velocity after each of the T control steps of
        the horizon; E_v then covers all T steps (the module doc)."""
        self.profile = v_target.detach().float().cpu().reshape(-1, len(self.steps))

    def _score_velocity(self, v_r: torch.Tensor, v_t: torch.Tensor, alive: torch.Tensor):
        """One step of both E_v sums. v_r, v_t [E] m/s as measured; episodes no longer
        alive stand still against the profile while the horizon lasts."""
        scored = alive
        if self.profile is not None and self._t < len(self.profile):
            v_r = torch.where(alive, v_r, 0.0)
            v_t = torch.where(alive, v_t, self.profile[self._t])
            scored = torch.ones_like(alive)
            self.standing += (~alive).float()
        self.abs_err_sum += torch.where(scored, (v_r - v_t).abs(), 0.0)
        # every episode starts at step 0, so one step counter indexes all ring buffers
        slot, self._t = self._t % self.window, self._t + 1
        self._v_robot[:, slot], self._v_target[:, slot] = v_r, v_t
        full = torch.tensor(self._t >= self.window)  # a whole window of steps is in
        stride = (self._v_robot.mean(1) - self._v_target.mean(1)).abs()
        self.stride_err_sum += torch.where(scored & full, stride, 0.0)
        self.stride_count += (scored & full).float()

    def update(self, info, done, terminated=None) -> None:
        alive = self.alive
        self._score_velocity(info["forward_velocity"].view(-1),
                             info["target_velocity"].view(-1), alive)
        self.steps += alive.float()
        self.distance = torch.where(alive, info["distance"].view(-1), self.distance)
        fell = info["fell"].view(-1) > 0.5
        done = done.view(-1)
        self.fell = torch.where(alive, fell, self.fell)
        if "nonfinite" in info.keys():
            self.nonfinite |= alive & (info["nonfinite"].view(-1) > 0.5)
        self.truncated_alive = torch.where(alive, done & ~fell, self.truncated_alive)
        if self.reflex_ids:
            for key, buf in (("reflex_firings", self.firings), ("reflex_steps", self.reflex_steps)):
                now = torch.cat([info[key, r].view(-1, 1) for r in self.reflex_ids], dim=1)
                buf.copy_(torch.where(alive.unsqueeze(-1), now, buf))
        self.alive = alive & ~done

    def finish(self) -> None:
        """After the last update: score the rest of the horizon (every episode has ended),
        each robot standing still. [E]-wide steps, at most T of them."""
        if self.profile is None:
            return
        ended, still = torch.zeros_like(self.alive), torch.zeros(len(self.steps))
        while self._t < len(self.profile):
            self._score_velocity(still, still, ended)

    # ---- results ------------------------------------------------------------------------
    def velocity_error(self) -> torch.Tensor:
        return self.abs_err_sum / (self.steps + self.standing).clamp_min(1)

    def velocity_error_stride(self) -> torch.Tensor:
        # episodes shorter than one window fall back to the instantaneous error
        return torch.where(self.stride_count > 0,
                           self.stride_err_sum / self.stride_count.clamp_min(1),
                           self.velocity_error())

    def episodes(self) -> list[dict]:
        """One dict per episode, in the `eval --json` contract (docs/training.md)."""
        capped = torch.minimum(self.distance, self.target_distance)
        over = (self.distance - self.target_distance).clamp_min(0.0)
        near = (self.distance - self.target_distance).abs() <= self.margin
        reached = self.truncated_alive & ~self.fell & near
        short = self.distance < self.target_distance  # where a non-success ended (outcome_counts)
        in_reflex = self.reflex_steps.sum(1) / self.steps.clamp_min(1)
        v_err, v_stride = self.velocity_error(), self.velocity_error_stride()
        out = []
        for i in range(len(self.steps)):
            out.append({
                "distance": float(self.distance[i]), "distance_capped": float(capped[i]),
                "target_distance": float(self.target_distance[i]),
                "overshoot": float(over[i]), "fell": bool(self.fell[i]),
                "nonfinite": bool(self.nonfinite[i]),
                "reached_end": bool(reached[i]),
                "stalled": bool(~self.fell[i] & ~reached[i] & short[i]),
                "overshot": bool(~self.fell[i] & ~reached[i] & ~short[i]),
                "steps": int(self.steps[i]), "standing_steps": int(self.standing[i]),
                "velocity_error": float(v_err[i]), "velocity_error_stride": float(v_stride[i]),
                "reflex_firings": {r: int(self.firings[i, j]) for j, r in enumerate(self.reflex_ids)},
                "reflex_time_fraction": float(in_reflex[i]),
                "reflex_time_fraction_by_id": {
                    r: float(self.reflex_steps[i, j] / max(float(self.steps[i]), 1.0))
                    for j, r in enumerate(self.reflex_ids)},
            })
        return out


def outcome_counts(episodes: list[dict]) -> dict:
    """Episodes neither fallen nor successful, split by the side of the target they ended on:
    `stalls` short of it, `overshoots` past it. Counted from distance and target_distance,
    which every eval JSON has, so older JSONs (whose "stalled" meant either) count alike."""
    open_ended = [e for e in episodes if not e["fell"] and not e["reached_end"]]
    return {"stalls": sum(e["distance"] < e["target_distance"] for e in open_ended),
            "overshoots": sum(e["distance"] >= e["target_distance"] for e in open_ended)}


# the per-episode value each metric kind's headline is the mean of
HEADLINE = {"distance": "distance_capped", "velocity_error": "velocity_error_stride"}


def summarize(episodes: list[dict], kind: str, reflex_ids=()) -> dict:
    """Means over episodes, and the headline value of the task's metric kind."""
    n = max(len(episodes), 1)
    mean = lambda key: sum(float(e[key]) for e in episodes) / n  # noqa: E731
    summary = {
        "metric": "E_v" if kind == "velocity_error" else "D",
        "unit": "m/s" if kind == "velocity_error" else "m",
        "distance_mean": mean("distance"), "distance_capped_mean": mean("distance_capped"),
        "target_distance_mean": mean("target_distance"), "overshoot_mean": mean("overshoot"),
        "falls": sum(bool(e["fell"]) for e in episodes), "fall_rate": mean("fell"),
        "nonfinite": sum(bool(e.get("nonfinite")) for e in episodes),
        "success_rate": mean("reached_end"),
        **outcome_counts(episodes),
        "velocity_error_mean": mean("velocity_error"),
        "velocity_error_stride_mean": mean("velocity_error_stride"),
        # how E_v treats an episode that ended early (the module doc); older JSONs lack it
        "velocity_error_after_end": "standing" if episodes and "standing_steps" in episodes[0]
                                    else "not scored",
        "standing_steps_mean": mean("standing_steps") if episodes and
                               "standing_steps" in episodes[0] else 0.0,
        "reflex_firings_per_episode": {
            r: sum(e["reflex_firings"][r] for e in episodes) / n for r in reflex_ids},
        "reflex_time_fraction_mean": mean("reflex_time_fraction"),
    }
    summary["value"] = mean(HEADLINE[kind])
    return summary


def target_distances(scenario, max_steps: int, dt: float) -> torch.Tensor:
    """[N] m: the integral of each robot's target-velocity profile over the whole episode,
    sampled as the env samples it (after each control step)."""
    t = torch.arange(1, max_steps + 1, dtype=torch.float32, device=scenario.v_max.device) * dt
    return (scenario.target_velocity(t.unsqueeze(1)).sum(0) * dt).cpu()  # [S, N] -> [N]


def target_profile(scenario, max_steps: int, dt: float) -> torch.Tensor:
    """[S, N] m/s: each robot's target velocity after each of the S = max_steps control
    steps, sampled as the env samples it."""
    t = torch.arange(1, max_steps + 1, dtype=torch.float32, device=scenario.v_max.device) * dt
    return scenario.target_velocity(t.unsqueeze(1)).cpu()


class ActionUsage:
    """Did the policy use its actions? Per action dimension over the counted steps of every
    episode: mean, mean |.| and std of the raw action (in [-1, 1] after the env's clip; 0 =
    the prior's nominal rho, no feedback), and the mean rho the prior actually applied in
    physical units (f Hz, A rad, h m). rho_of: action [E, A] -> the ρ [E, 3] the prior
    applies (A1Env.applied_rho: ActionMap.split, then the task's stand mode)."""

    def __init__(self, action_dim: int, rho_of=None):
        self.names = action_names(action_dim)
        self.rho_of = rho_of
        self.count = 0.0
        self.sum, self.abs, self.sq = (torch.zeros(action_dim, dtype=torch.float64) for _ in range(3))
        self.rho = torch.zeros(3, dtype=torch.float64)

    def update(self, action: torch.Tensor, alive: torch.Tensor) -> None:
        """action [E, A] as given to the env; alive [E] bool: episodes still counted."""
        a = action.detach().to("cpu", torch.float64).clamp(-1.0, 1.0)
        w = alive.to(torch.float64).unsqueeze(-1)  # [E, 1]
        self.count += float(w.sum())
        self.sum += (a * w).sum(0)
        self.abs += (a.abs() * w).sum(0)
        self.sq += (a * a * w).sum(0)
        if self.rho_of is not None:
            rho = self.rho_of(action.detach())
            self.rho += (rho.to("cpu", torch.float64) * w).sum(0)

    def summary(self) -> dict:
        n = max(self.count, 1.0)
        mean = self.sum / n
        std = (self.sq / n - mean * mean).clamp_min(0.0).sqrt()
        out = {"steps": int(self.count),
               "per_dim": {name: {"mean": round(float(m), 5), "abs": round(float(a), 5),
                                  "std": round(float(sd), 5)}
                           for name, m, a, sd in zip(self.names, mean, self.abs / n, std)},
               "rho_abs_mean": round(float((self.abs / n)[:3].mean()), 5),
               "feedback_abs_mean": round(float((self.abs / n)[3:].mean()), 5)}
        if self.rho_of is not None:
            out["rho_applied"] = dict(zip(("f_hz", "A_rad", "h_m"),
                                          (round(float(v), 5) for v in self.rho / n)))
        return out
