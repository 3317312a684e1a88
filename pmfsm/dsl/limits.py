"""The limits every input file is held to (specs and typed YAML alike), in one place.

A spec, a task or a config is shared between people, so it is untrusted input: each limit
below turns what would otherwise exhaust memory, the stack or the physics into one located
diagnostic. docs/spec-language.md ("Limits") lists them.
"""
from __future__ import annotations

import math

# the largest seed (training and scenario): torch's CPU generator (mt19937) keeps the low 32
# bits of a seed, so 2**32 + 1 would silently run seed 1; larger seeds are refused. Here, not
# in train.config, so the CLI's flags need no pydantic (`compile --check` stays light)
SEED_MAX = 2**32 - 1
MAX_FILE_BYTES = 64 << 10  # 64 KiB: the stock specs and tasks are 1-3 kB; parsing time stays < 1 s
MAX_YAML_NODES = 50_000  # YAML values once every alias is expanded ("billion laughs")
MAX_SHOWN = 200  # diagnostics rendered as text per run; the rest are counted (all in JSON)
MAX_YAML_DEPTH = 100  # nested YAML lists / mappings
MAX_EXPRESSION_DEPTH = 100  # nested (...), calls, unary signs and powers in an expression
MAX_INT_DIGITS = 40  # an integer literal longer than this is beyond float32 (39 digits)
FLOAT32_MAX = 3.4028234663852886e38  # largest finite float32
FLOAT32_TINY = 1.1754943508222875e-38  # smallest normal float32; below it precision is lost

# sizes that allocate (configs, tasks, flags, checkpoints): far beyond any real run, far
# below what would exhaust the machine's memory or hang it
MAX_ROBOTS = 65_536  # robots in one batched env (num_envs, --episodes, --reps)
MAX_LAYER_WIDTH = 8_192  # units in one hidden layer of the actor or the critic
MAX_LAYERS = 16  # hidden layers of one network
MAX_BATCH_FRAMES = 1 << 24  # frames in one PPO batch (num_envs x steps_per_env): 16.8 M
MAX_THREADS = 1_024  # torch intra-op threads, collector processes, Ray collectors
MAX_STAIR_STEPS = 2_000  # steps (one box geom each) in a stairs course
MAX_PUSHES = 1_000  # pushes in one episode
MAX_EPISODE_SECONDS = 3_600.0  # 1 h: 144 000 control steps at 40 Hz
MIN_PHYSICS_DT = 1e-4  # s: 250 MuJoCo substeps per 40 Hz control step
MIN_V_MAX = 0.01  # m/s: the reward divides by v_max^2


def unrepresentable(value: float | int) -> str | None:
    """Why `value` is no number a float32 tensor holds faithfully, or None if it is one."""
    too_big = f"is too large (beyond ±{FLOAT32_MAX:.4g}, the float32 range)"
    if isinstance(value, int):  # compared exactly: float(10**400) would overflow
        return too_big if abs(value) > FLOAT32_MAX else None
    if math.isnan(value):
        return "is not a number (NaN)"
    if math.isinf(value):
        return "is infinite"
    if abs(value) > FLOAT32_MAX:
        return too_big
    if value != 0 and abs(value) < FLOAT32_TINY:
        return f"is too small (nonzero but below {FLOAT32_TINY:.4g}, the float32 range)"
    return None


def too_large(size: int, what: str) -> str | None:
    """A message if a file of `size` bytes exceeds MAX_FILE_BYTES."""
    if size <= MAX_FILE_BYTES:
        return None
    return (f"{what} is {size} bytes; files are limited to {MAX_FILE_BYTES} bytes "
            f"({MAX_FILE_BYTES >> 10} KiB)")


def integer(text: str) -> int:
    """The integer a decimal literal (sign and `_` allowed) writes. Beyond MAX_INT_DIGITS
    digits it is beyond every limit anyway, so a stand-in of MAX_INT_DIGITS + 1 digits
    (with its sign) is returned, which `unrepresentable` refuses as too large: Python's
    int() would raise past 4300 digits (its guard against quadratic-time conversion)."""
    digits = text.lstrip("+-").replace("_", "")
    if len(digits) > MAX_INT_DIGITS:
        return (-1 if text.startswith("-") else 1) * 10 ** MAX_INT_DIGITS
    return int(text.replace("_", ""))


def shown(text: str, keep: int = 24) -> str:
    """`text` for a message: a number thousands of digits long is shortened to its first
    digits, an ellipsis and its length."""
    text = str(text)
    if len(text) <= 2 * keep:
        return text
    return f"{text[:keep]}...({len(text)} characters)"
