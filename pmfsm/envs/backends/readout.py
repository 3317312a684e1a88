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
        self._joint_map = index.joint_map  # the model's angles <-> pmfsm's (robot_joints)
        self._actuator_ids = as_index(index.actuator_ids)
        # each foot's normal force: one touch sensor, or its contact sensors' slots summed
        self._touch_only = index.touch_only
        self._contact_adr = as_index(index.contact_adr[:, 0] if index.touch_only
                                     else index.contact_adr.reshape(-1))
        self._contact_weight = torch.as_tensor(index.contact_weight, device=device)  # [k, M]
        self._contact_force = float(index.contact_force)  # N

    @property
    def joint_pos(self) -> torch.Tensor:  # [N, 3k] rad, robot joint order, pmfsm's convention
        return self._joint_map.from_model(self.qpos.index_select(1, self._qpos_adr))

    @property
    def joint_torque(self) -> torch.Tensor:  # [N, 3k] N·m, servo output of the last substep
        return self._joint_map.torque_from_model(
            self._actuator_force.index_select(1, self._actuator_ids))

    @property
    def foot_force(self) -> torch.Tensor:  # [N, k] N, normal force on each foot
        values = self._sensordata.index_select(1, self._contact_adr)
        if self._touch_only:
            return values
        weight = self._contact_weight.to(values.dtype)
        return (values.view(values.shape[0], *weight.shape) * weight).sum(-1)

    @property
    def foot_contact(self) -> torch.Tensor:  # [N, k] bool
        return self.foot_force > self._contact_force
