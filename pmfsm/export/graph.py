"""The whole controller's control step as one torch module, traced into `controller.onnx`.

`ControllerStep` is one control step of the training env for a batch of B robots, built
from the same objects the env runs (pmfsm/envs/env.py): the observation (the env's
`body_z_axis` of the orientation, the velocities, the target velocity, then the agent's
features in `agent.feature_widths` order), the frozen normaliser and the actor's
deterministic action (`PolicyMean`), a non-finite action replaced by 0 as the env does,
`ActionMap.split` and `ActionMap.hold_for_stand`, the prior's own `transition` (the FSM
executor or the TG: the compiled table and the rate's step counts are constants of the
graph), and `ActionMap.compose`. There is no second implementation of any of it.

Graph inputs, B robots each (float64 readings are cast to float32 where the env casts them):

    quaternion [B, 4] f64       (w, x, y, z) body -> world
    angular_velocity [B, 3] f64 rad/s, body frame
    forward_velocity [B, 1] f64 m/s;  target_velocity [B, 1] f64 m/s
    contacts [B, L] bool;  joint_pos [B, 3L] f64 rad, robot.joints order
    reset [B] bool              start this robot afresh (the state inputs are then ignored)
    state_<dtype> [B, W]        the controller's state, packed per dtype (float32, int64,
                                bool): the feedback, then the prior's (`state_layout`)

Graph outputs: joint_targets [B, 3L] f32 rad, finite [B] bool (action, observation and
targets all finite), active_state [B] i64 (the FSM state index; 0 for the TG),
active_reflex [B] f32 (the active reflex's code, 0: none), observation [B, D] f32, action
[B, 3 + 2L] f32 (raw, in (-1, 1)), then next_<dtype> for every state input.
"""
from __future__ import annotations

import torch
from torch import nn

from pmfsm.envs.env import body_roll_pitch, body_z_axis

SENSOR_INPUTS = (  # name, width per robot (None: [B]), dtype
    ("quaternion", 4, "float64"), ("angular_velocity", 3, "float64"),
    ("forward_velocity", 1, "float64"), ("target_velocity", 1, "float64"),
    ("contacts", "L", "bool"), ("joint_pos", "3L", "float64"), ("reset", None, "bool"),
)
TELEMETRY_OUTPUTS = ("joint_targets", "finite", "active_state", "active_reflex",
                     "observation", "action")
PACKED_DTYPES = ("float32", "int64", "bool")  # the state's tensors, in graph order


class ControllerStep(nn.Module):
    """(sensors, reset, state) -> (targets, telemetry, next state); see the module docstring.
    env: the one-robot env of the run (its agent, action map, task); prior: the run's prior
    built at the bundle's control rate; policy: PolicyMean."""

    def __init__(self, env, prior, policy: nn.Module):
        super().__init__()
        self.policy = policy
        self.prior, self.action_map = prior, env.action_map
        self.feature_widths = tuple(env.agent.feature_widths(env.robot.num_legs))
        self.num_legs = env.robot.num_legs
        velocity = env.task.velocity
        self.stand_below, self.stand_holds = velocity.stand_below, tuple(velocity.stand_holds)
        self.uses_body = bool(getattr(getattr(prior, "poses", None), "uses_body", False))
        self.is_fsm = hasattr(prior, "reflex_row")
        fresh = prior.fresh_state()  # [1, ...] each
        self.prior_state = tuple(fresh)
        self.fresh = {"feedback": torch.zeros(1, self.num_legs, 2), **fresh}
        # the state travels packed, one [B, width] tensor per dtype (a graph input or output
        # costs more than an op in ONNX Runtime): LAYOUT rows (name, dtype, shape, offset);
        # a part of no size (no reflexes: their buffers are [B, 0]) is not carried
        self.layout: list[tuple[str, str, tuple[int, ...], int]] = []
        self.packed_fresh: dict[str, torch.Tensor] = {}
        for dtype in PACKED_DTYPES:
            offset, parts = 0, []
            for name, value in self.fresh.items():
                if _dtype_name(value) == dtype and value.numel() > 0:
                    self.layout.append((name, dtype, tuple(value.shape[1:]), offset))
                    offset += value[0].numel()
                    parts.append(value.reshape(1, -1))
            if parts:
                self.packed_fresh[dtype] = torch.cat(parts, dim=1)
        self.packed = tuple(self.packed_fresh)  # the dtypes of the state inputs, in order

    def state_layout(self) -> list[dict]:
        """[{name, dtype, shape (per robot), offset}]: where each part of the state lies in
        its dtype's packed state tensor."""
        return [{"name": n, "dtype": d, "shape": list(shape), "offset": o}
                for n, d, shape, o in self.layout]

    # (reshapes name no batch size, -1 in its place: the ONNX graph then reshapes to a
    # constant shape, where [B, ...] built each shape from the batch's: Shape, Gather,
    # Unsqueeze, Concat)
    def _unpack(self, packed: dict[str, torch.Tensor], B: int) -> dict[str, torch.Tensor]:
        state = {}
        for dtype in self.packed:  # one split per dtype, then each part to its shape
            rows = [(n, shape) for n, d, shape, _ in self.layout if d == dtype]
            sizes = [int(torch.Size(shape).numel()) for _, shape in rows]
            for (name, shape), part in zip(rows, packed[dtype].split(sizes, dim=1)):
                state[name] = part if len(shape) == 1 else part.reshape(-1, *shape) \
                    if shape else part.squeeze(1)
        for name, value in self.fresh.items():  # the parts of no size
            if name not in state:
                state[name] = value.expand(B, *value.shape[1:])
        return state

    def _pack(self, state: dict[str, torch.Tensor], B: int) -> list[torch.Tensor]:
        def flat(value):  # [B, ...] -> [B, size] (no op for [B, size] itself)
            return value.unsqueeze(1) if value.ndim == 1 else \
                value if value.ndim == 2 else value.flatten(1)

        return [torch.cat([flat(state[n]) for n, d, _, _ in self.layout if d == dtype], dim=1)
                for dtype in self.packed]

    def forward(self, quaternion, angular_velocity, forward_velocity, target_velocity,
                contacts, joint_pos, reset, *packed):
        B, L = quaternion.shape[0], self.num_legs
        packed = {dtype: torch.where(reset[:, None], self.packed_fresh[dtype], value)
                  for dtype, value in zip(self.packed, packed)}
        state = self._unpack(packed, B)
        features = self._features(state)
        # the observation's float64 head (the env's order), cast to float32 once: one op
        # where a cast per reading was four (pmfsm.export.simplify joins the two concats)
        head = torch.cat([body_z_axis(quaternion), forward_velocity, angular_velocity,
                          target_velocity], dim=1).to(torch.float32)
        v_t = head[:, 7:8]  # m/s: after the z axis (3), forward (1), angular (3) velocities
        parts = [head]
        for name, _ in self.feature_widths:
            parts.append(contacts.to(torch.float32) if name == "contacts" else features[name])
        observation = torch.cat(parts, dim=1)
        action = self.policy(observation)
        action_nan = _nan_sum(action)
        action_ok = action_nan == 0.0  # every action finite
        action = torch.where(action_ok[:, None], action, 0.0)  # as the env: 0 for a NaN
        rho, u_fb = self.action_map.split(action)
        if self.stand_below is not None:
            rho, u_fb = self.action_map.hold_for_stand(
                rho, u_fb, v_t[:, 0] <= self.stand_below, self.stand_holds)
        # (in float32: ONNX Runtime has no float64 Atan; the env's float64 angles, rounded,
        # differ by an ulp or so)
        body = body_roll_pitch(quaternion.to(torch.float32)) if self.uses_body else None
        prior_in = {name: state[name] for name in self.prior_state}
        joints = joint_pos.to(torch.float32).view(-1, L, 3)
        prior_next, out = self.prior.transition(prior_in, rho, contacts, joints,
                                                state["feedback"], body)
        ctrl = self.action_map.compose(out.targets, u_fb)  # [B, L, 3]
        feedback = (ctrl - out.targets)[..., 1:3]
        targets = ctrl.reshape(-1, 3 * L)
        # action, observation and targets all finite: one comparison of the three sums
        finite = (action_nan + _nan_sum(observation) + _nan_sum(targets)) == 0.0
        if self.is_fsm:
            active_state = prior_next["state"]
            active_reflex = out.features["reflex"].reshape(-1)
        else:
            active_state = torch.zeros_like(reset, dtype=torch.long)
            active_reflex = torch.zeros_like(reset, dtype=torch.float32)
        nxt = self._pack({"feedback": feedback, **prior_next}, B)
        return (targets, finite, active_state, active_reflex, observation, action, *nxt)

    def _features(self, state: dict) -> dict[str, torch.Tensor]:
        """The prior's observed features [B, width] of the state (what `observe` reports
        after the step that reached it; after a reset: `initial_features`)."""
        B = state["feedback"].shape[0]
        if self.is_fsm:
            code = self.prior._code
            reflex = code.index_select(0, state["reflex_row"]) if code is not None else \
                torch.zeros(B, 1)
            values = {"leg_states": state["sub"].to(torch.float32), "reflex": reflex}
        else:
            phase = state["phase"]
            values = {"phase": torch.stack((torch.cos(phase), torch.sin(phase)), dim=-1)}
        return {name: values[name].reshape(-1, width).to(torch.float32)
                for name, width in self.feature_widths if name != "contacts"}

    def example_inputs(self, batch: int = 2) -> tuple[torch.Tensor, ...]:
        """Inputs of the right shapes and dtypes (a level robot at the home pose, reset)."""
        L = self.num_legs
        nominal = self.prior.kinematics.nominal.reshape(1, 3 * L).to(torch.float64)
        sensors = (torch.tensor([[1.0, 0, 0, 0]], dtype=torch.float64).expand(batch, 4),
                   torch.zeros(batch, 3, dtype=torch.float64),
                   torch.zeros(batch, 1, dtype=torch.float64),
                   torch.full((batch, 1), 0.5, dtype=torch.float64),
                   torch.ones(batch, L, dtype=torch.bool), nominal.expand(batch, 3 * L),
                   torch.ones(batch, dtype=torch.bool))
        state = tuple(v.expand(batch, -1).clone() for v in self.packed_fresh.values())
        return tuple(t.contiguous() for t in sensors) + state

    def names(self) -> tuple[list[str], list[str]]:
        """(input names, output names) of the graph."""
        inputs = [name for name, _, _ in SENSOR_INPUTS] + [f"state_{d}" for d in self.packed]
        outputs = list(TELEMETRY_OUTPUTS) + [f"next_{d}" for d in self.packed]
        return inputs, outputs


def _nan_sum(x: torch.Tensor) -> torch.Tensor:
    """[B, n] -> [B]: 0 where every value of the row is finite, else NaN (x * 0 is 0 for a
    finite x and NaN for an infinite or NaN one, and a sum with a NaN term is NaN), so
    `_nan_sum(x) == 0` is torch.isfinite(x).all(-1) in 3 ONNX ops, not 10."""
    return (x * 0.0).sum(-1)


def _dtype_name(value: torch.Tensor) -> str:
    return str(value.dtype).removeprefix("torch.")


def write_onnx(step: ControllerStep, dest, opset: int) -> None:
    """Trace `step` (the TorchScript-based exporter: a traced graph of plain ONNX ops, the
    batch axis dynamic) into `dest`, with fewer ops (pmfsm.export.simplify), checked by
    onnx.checker."""
    import warnings

    import onnx

    inputs, outputs = step.names()
    example = step.example_inputs()
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")  # the TorchScript-based exporter's notices
        torch.onnx.export(step, example, str(dest), dynamo=False, opset_version=opset,
                          input_names=inputs, output_names=outputs,
                          dynamic_axes={n: {0: "batch"} for n in inputs + outputs})
        produced = step(*example)
    from pmfsm.export.simplify import simplify

    model = simplify(_bool_where_as_logic(onnx.load(str(dest))))
    for value, tensor in zip(model.graph.output, produced):  # per-robot sizes as numbers
        for dim, size in zip(value.type.tensor_type.shape.dim[1:], tensor.shape[1:]):
            dim.Clear()
            dim.dim_value = int(size)
    onnx.checker.check_model(model, full_check=True)
    onnx.save(model, str(dest))


def _bool_where_as_logic(model):
    """ONNX Runtime's CPU provider has no Where kernel for bool tensors (the executor's
    torch.where over flags): each such Where becomes logical ops, the same values:
    b ^ (c & (a ^ b)), or one op where a branch is a constant all true or all false that
    does not widen the result (Where(c, true, b) = c | b, ...)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    inferred = onnx.shape_inference.infer_shapes(model)
    graph = inferred.graph
    types = {v.name: v.type.tensor_type.elem_type
             for v in list(graph.value_info) + list(graph.input) + list(graph.output)}
    dims = {v.name: [d.dim_value or d.dim_param for d in v.type.tensor_type.shape.dim]
            for v in list(graph.value_info) + list(graph.input)}
    consts = {n.output[0]: numpy_helper.to_array(n.attribute[0].t) for n in graph.node
              if n.op_type == "Constant" and n.attribute[0].name == "value"}

    def uniform(name, other):  # True/False: a constant of that one value not wider than other
        value, shape = consts.get(name), dims.get(other)
        if value is None or shape is None or value.ndim > len(shape) or value.size == 0 \
                or not (value.all() or not value.any()):
            return None
        tail = shape[len(shape) - value.ndim:] if value.ndim else []
        return bool(value.flat[0]) if all(v == 1 or v == d for v, d in zip(value.shape, tail)) \
            else None

    nodes = []
    for node in graph.node:
        if node.op_type != "Where" or types.get(node.output[0]) != TensorProto.BOOL:
            nodes.append(node)
            continue
        cond, a, b = node.input
        base = node.name.strip("/").replace("/", "_") or "where"
        out = list(node.output)
        ka, kb = uniform(a, b), uniform(b, a)
        if ka is not None or kb is not None:
            keep, k, first = (b, ka, True) if ka is not None else (a, kb, False)
            # c ? k : keep (first) or c ? keep : k: c | keep, ~c & keep, c & keep, ~c | keep
            negate = (first and not k) or (not first and k)
            c = cond
            if negate:
                nodes.append(helper.make_node("Not", [cond], [f"{base}_not"], name=f"{base}_not"))
                c = f"{base}_not"
            nodes.append(helper.make_node("Or" if k else "And", [c, keep], out, name=node.name))
            continue
        # c ? a : b = b ^ (c & (a ^ b)): three logical ops, no Where (~0.9 us) nor casts
        nodes += [helper.make_node("Xor", [a, b], [f"{base}_diff"], name=f"{base}_diff"),
                  helper.make_node("And", [cond, f"{base}_diff"], [f"{base}_flip"],
                                   name=f"{base}_flip"),
                  helper.make_node("Xor", [b, f"{base}_flip"], out, name=node.name)]
    del model.graph.node[:]
    model.graph.node.extend(nodes)
    return model
