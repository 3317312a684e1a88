"""pmfsm.deploy: run an exported bundle (`pmfsm export`) on a robot's control computer.

Needs only numpy and onnxruntime (no torch, TorchRL, MuJoCo or pydantic: tests/deploy
checks that none is imported)::

    from pmfsm.deploy import Controller
    controller = Controller.from_bundle("bundle/")            # or robots=64 for a batch
    targets = controller.step(sensors)                         # [12] rad, robot.joints order

The whole controller (observation, policy, action map, FSM or TG) is the bundle's one
ONNX graph; this package reads and checks the bundle (`load_bundle`: every file digested
and size-capped, every manifest field checked) and keeps the graph's state between steps
(`Controller`). docs/deploy.md: the bundle layout, the sensor contract, an example loop.
"""
from __future__ import annotations

from pmfsm.deploy.bundle import Bundle, BundleError, load_bundle
from pmfsm.deploy.controller import Controller, SensorError

__all__ = ["Bundle", "BundleError", "Controller", "SensorError", "load_bundle"]
