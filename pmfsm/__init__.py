"""pmfsm: Policies Modulating Finite State Machines for robust legged locomotion.

`import pmfsm` is light (no torch, no mujoco); `pmfsm.make_env` imports the simulation
stack on first use.
"""
from __future__ import annotations

__version__ = "0.1.0"
__all__ = ["make_env", "__version__"]


def __getattr__(name: str):
    if name == "make_env":
        from pmfsm.envs import make_env

        return make_env
    raise AttributeError(f"module 'pmfsm' has no attribute {name!r}")
