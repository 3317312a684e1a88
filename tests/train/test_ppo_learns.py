"""PPO actually learns: the project's learner (`build_learner`), collector
(`build_collector`) and update (`ppo_update`: GAE, clipped loss, minibatches, the
observation normaliser) on a tiny TorchRL task, where a broken variant visibly fails.

The task (`Reach`, below): each step a robot sees a context z ~ N(0, 1)^4 as the raw
observation 100 + z (a large offset, a small spread: only a working observation
normaliser makes z visible to the tanh MLPs), and is paid -mean((a - 0.8 tanh(z[:2]))^2)
for its action a in [-1, 1]^2; episodes last 4 steps. The score is the mean reward of the
deterministic policy (tanh of the Gaussian mean) on 512 fresh contexts: 0 is perfect,
about -0.25 is what the best constant action gets (the target's variance).

What each variant scored after UPDATES = 8 updates of 1024 frames (seed 0; the commands
below print the same numbers: `python -c "import tests.train.test_ppo_learns as t;
print(t.train(), t.train(t._frozen_normaliser))"`):

    the initial policy                  -0.253
    the real code                       -0.006
    no gradient (optimizer.step no-op)  -0.253   (the initial policy)
    gradient ascent (every loss negated) -1.297
    frozen normaliser (never updated)   -0.240   (a constant action, z unseen)

so the bar, a score above -0.08 and at least 0.15 above the initial one, is met by the
real code with a wide margin and missed by every broken variant, which
`test_a_broken_variant_misses_the_bar` checks. About 5-10 s per training on one core.
"""
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import InteractionType, set_interaction_type
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from pmfsm.train.config import PPOConfig
from pmfsm.train.run import build_collector
from pmfsm.train.update import build_learner, learning_rate, ppo_update

OBS, ACT, STEPS = 4, 2, 4
OFFSET, SCALE = 100.0, 1.0  # raw observation = OFFSET + SCALE * z
UPDATES = 8
BAR = -0.08  # the trained score must beat this ...
GAIN = 0.15  # ... and the initial score by this much


class Reach(EnvBase):
    """A batch of robots [N], each acting on a fresh context every step (a contextual
    bandit with 16-step episodes). Observation [N, 4], action [N, 2] in [-1, 1]."""

    batch_locked = True

    def __init__(self, n: int, seed: int = 0):
        super().__init__(batch_size=torch.Size([n]))
        col = (n, 1)
        self.observation_spec = Composite(observation=Unbounded((n, OBS)), shape=(n,))
        self.action_spec = Bounded(-1.0, 1.0, (n, ACT))
        self.reward_spec = Unbounded(col)
        self.done_spec = Composite({k: Categorical(2, col, dtype=torch.bool)
                                    for k in ("done", "terminated", "truncated")}, shape=(n,))
        self._z = torch.zeros(n, OBS)
        self._t = torch.zeros(n, dtype=torch.long)
        self._set_seed(seed)

    def _draw(self, mask: torch.Tensor) -> None:
        z = torch.randn(self._z.shape, generator=self._gen)
        self._z = torch.where(mask[:, None], z, self._z)

    def _out(self, **extra) -> TensorDict:
        done = (self._t >= STEPS)[:, None]
        return TensorDict({"observation": OFFSET + SCALE * self._z, "done": done,
                           "terminated": torch.zeros_like(done), "truncated": done, **extra},
                          batch_size=self.batch_size)

    def _reset(self, td=None) -> TensorDict:
        mask = torch.ones(self.batch_size, dtype=torch.bool)
        if td is not None and "_reset" in td.keys():
            mask = td["_reset"].reshape(-1)
        self._t = torch.where(mask, 0, self._t)
        self._draw(mask)
        return self._out()

    def _step(self, td) -> TensorDict:
        target = 0.8 * torch.tanh(self._z[:, :ACT])
        reward = -((td["action"] - target) ** 2).mean(-1, keepdim=True)
        self._t = self._t + 1
        self._draw(torch.ones(self.batch_size, dtype=torch.bool))
        return self._out(reward=reward)

    def _set_seed(self, seed) -> None:
        self._gen = torch.Generator().manual_seed(int(seed or 0))


CFG = PPOConfig(frames=UPDATES * 256 * STEPS, num_envs=256, steps_per_env=STEPS, epochs=4,
                minibatch_size=512, learning_rate=3e-3, anneal_lr=False, gamma=0.9,
                actor_hidden=(64, 64), critic_hidden=(64, 64))


def score(actor, n: int = 512) -> float:
    """Mean reward of the deterministic policy on n fresh contexts (0 is perfect)."""
    env = Reach(n, seed=12345)
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        td = actor(env.reset())
        return float(env.step(td)["next", "reward"].mean())


def train(break_it=None) -> tuple[float, float]:
    """(initial score, score after UPDATES updates) of the real learner and update."""
    torch.manual_seed(0)
    learner = build_learner(CFG, OBS, ACT, CFG.init_log_std)
    if break_it is not None:
        break_it(learner)
    before = score(learner.actor)
    collector = build_collector(CFG, lambda n, seed: Reach(n, seed), learner.actor,
                                CFG.frames, seed=0)
    frames = 0
    try:
        for batch in collector:
            ppo_update(learner, batch, CFG, learning_rate(CFG, frames))
            collector.update_policy_weights_()
            frames += batch.numel()
    finally:
        collector.shutdown()
    return before, score(learner.actor)


def test_ppo_learns_a_small_task():
    before, after = train()
    assert after > BAR and after > before + GAIN, (before, after)


def _no_gradient(learner):
    learner.optimizer.step = lambda *a, **k: None


def _ascent(learner):
    loss = learner.loss

    class Negated(torch.nn.Module):  # the same terms, the opposite sign
        tensor_keys = loss.tensor_keys

        def forward(self, td):
            out = loss(td)
            return out.apply(lambda v: -v if v.requires_grad else v)

    learner.loss = Negated()


def _frozen_normaliser(learner):
    learner.normalizer.update = lambda obs: None


@pytest.mark.parametrize("break_it", [_no_gradient, _ascent, _frozen_normaliser],
                         ids=["no-gradient", "ascent", "frozen-normaliser"])
def test_a_broken_variant_misses_the_bar(break_it):
    before, after = train(break_it)
    assert not (after > BAR and after > before + GAIN), (before, after)
