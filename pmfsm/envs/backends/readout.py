"""`TorchReadout`: the joint and foot read-outs of a `Physics`, gathered from its live torch
views, shared by both backends. A backend sets `qpos` [N, nq], `qvel` [N, nv],
`_sensordata` [N, nsensordata] and `_actuator_force` [N, nu] (views of its state), then
calls `_bind_index(index, device)` once.
"""
from __future__ import annotations

import numpy as np
import torch



class TorchReadout:
    def _bind_index(self, index, device) -> None:
        """Address tensors of `index` (a RobotIndex) on `device`, for the gathers below."""
        def as_index(a):
            return torch.as_tensor(np.asarray(a), dtype=torch.long, device=device)

        self._qpos_adr = as_index(index.qpos_adr)
        self._touch_adr, self._actuator_ids = as_index(index.touch_adr), as_index(index.actuator_ids)
        self._contact_force = float(index.contact_force)  # N

    @property
    def joint_pos(self) -> torch.Tensor:  # [N, 3k] rad, robot joint order
        return self.qpos.index_select(1, self._qpos_adr)

    @property
    def joint_torque(self) -> torch.Tensor:  # [N, 3k] N·m, servo output of the last substep
        return self._actuator_force.index_select(1, self._actuator_ids)

    @property
    def foot_force(self) -> torch.Tensor:  # [N, k] N, normal force on each foot
        return self._sensordata.index_select(1, self._touch_adr)

    @property
    def foot_contact(self) -> torch.Tensor:  # [N, k] bool
        return self.foot_force > self._contact_force
