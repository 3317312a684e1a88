"""A checkpoint -> a deployable bundle (`pmfsm export`, docs/deploy.md).

Modules: `bundle` (policy.onnx / policy.pt, fsm.json or tg.json), `manifest`
(manifest.json, in the format pmfsm.deploy.bundle reads). The torch side of deployment;
the reader is pmfsm.deploy (numpy only). Nothing heavy is imported here.
"""
