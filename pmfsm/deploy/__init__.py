"""pmfsm.deploy: run an exported bundle (`pmfsm export`) on a robot's control computer.

Needs only numpy and onnxruntime (no torch, TorchRL, MuJoCo or pydantic: tests/deploy
checks that none is imported)::

    from pmfsm.deploy import Controller
    controller = Controller.from_bundle("bundle/")            # or control_hz=20
    targets = controller.step(sensors)                         # [12] rad, robot.joints order

The FSM (gait + reflexes) or the TG runs here from the bundle's table, the policy through
ONNX Runtime. docs/deploy.md: the bundle layout, the sensor contract, an example loop.
"""
from __future__ import annotations

from pmfsm.deploy.bundle import Bundle, BundleError, load_bundle
from pmfsm.deploy.controller import Controller, SensorError, body_z_axis

__all__ = ["Bundle", "BundleError", "Controller", "SensorError", "body_z_axis", "load_bundle"]
