"""Fewer ops in the traced controller graph, the same values (pmfsm.export.graph).

ONNX Runtime pays ~0.2-0.3 us per op (~0.9 us per Where) on the tiny tensors of one control
step, whatever the op computes (results/bench/deploy.txt), and its own optimiser (constant
folding, fusions) leaves most of the tracer's bookkeeping ops in place. Rewrites that it
does not do:

* `Not(Not(x))` is x.
* `x.all(dim)`, which the tracer writes as Not, Cast, ReduceSum, Greater, Not (the count
  of false values is 0), is the minimum of x as integers: Cast, ReduceMin, Cast.
* A Concat read only by a Concat along the same axis is spliced into it.
* A Reshape to (-1, the input's own other sizes), or a Split into one part, is its input.
* Per-robot scalars travel as [B, 1] columns instead of [B] vectors: the tracer turns a
  column `x[:, k]` into a [B] vector (Squeeze or Gather), does elementwise arithmetic on
  it, then turns the result back into a column (Unsqueeze) to concatenate it. Where a
  region of elementwise ops reads only such vectors and single-value constants, it runs
  on the columns themselves: the same values, the entry and exit ops gone (a [B] value
  that something else reads is re-derived by one Squeeze, counted against the gain).

Each pass leaves the graph in topological order; `pmfsm.export.bundle` then checks the
rewritten graph against torch (every output, random sensors, many steps).
"""
from __future__ import annotations

import numpy as np
import onnx
from onnx import helper, numpy_helper

ELEMENTWISE = frozenset((  # ops whose output is the broadcast of their inputs, elementwise
    "Abs", "Acos", "Add", "And", "Asin", "Atan", "Cast", "Ceil", "Clip", "Cos", "Div", "Equal",
    "Exp", "Floor", "Greater", "GreaterOrEqual", "Identity", "IsInf", "IsNaN", "Less",
    "LessOrEqual", "Log", "Max", "Min", "Mod", "Mul", "Neg", "Not", "Or", "Pow", "Reciprocal",
    "Round", "Sign", "Sin", "Sqrt", "Sub", "Tan", "Tanh", "Where", "Xor"))


def simplify(model: onnx.ModelProto) -> onnx.ModelProto:
    """The model with the rewrites of the module docstring applied (in place)."""
    del model.graph.value_info[:]  # (shapes change; the checker infers them again)
    _drop_double_not(model.graph)
    _all_as_min(model.graph)
    _drop_unused(model.graph)
    ranks = _ranks(model)
    _columns(model)
    _join_concats(model.graph, ranks)
    _drop_noop_reshapes(model)
    _drop_unused(model.graph)
    return model


def _constants(graph) -> dict[str, np.ndarray]:
    out = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
    for node in graph.node:
        if node.op_type == "Constant" and node.attribute[0].name == "value":
            out[node.output[0]] = numpy_helper.to_array(node.attribute[0].t)
    return out


def _consumers(graph) -> dict[str, list]:
    users: dict[str, list] = {}
    for node in graph.node:
        for name in node.input:
            users.setdefault(name, []).append(node)
    return users


def _rename_input(node, old: str, new: str) -> None:
    for i, name in enumerate(node.input):
        if name == old:
            node.input[i] = new


def _drop_double_not(graph) -> None:
    """Readers of Not(Not(x)) read x (the Nots go when nothing else reads them)."""
    producer = {o: n for n in graph.node for o in n.output}
    outputs = {o.name for o in graph.output}
    for node in graph.node:
        for i, name in enumerate(node.input):
            inner = producer.get(name)
            if inner is None or inner.op_type != "Not" or name in outputs:
                continue
            source = producer.get(inner.input[0])
            if source is not None and source.op_type == "Not":
                node.input[i] = source.input[0]


def _all_as_min(graph) -> None:
    """Not(Greater(ReduceSum(Cast(Not(x), int), axes), 0)) -> Cast(ReduceMin(Cast(x, int32),
    axes), bool): 3 ops for 5, the same flags (an empty reduction is true in both)."""
    consts, producer = _constants(graph), {o: n for n in graph.node for o in n.output}
    nodes = []
    for node in graph.node:
        chain = [node]
        for op in ("Greater", "ReduceSum", "Cast", "Not"):
            prev = producer.get(chain[-1].input[0]) if chain[-1].input else None
            chain.append(prev if prev is not None and prev.op_type == op else None)
            if chain[-1] is None:
                break
        if node.op_type != "Not" or chain[-1] is None:
            nodes.append(node)
            continue
        _, greater, total, _, inner = chain
        zero, axes = consts.get(greater.input[1]), consts.get(total.input[1]) \
            if len(total.input) > 1 else None
        if zero is None or zero.size != 1 or zero.reshape(-1)[0] != 0 or axes is None:
            nodes.append(node)
            continue
        x, name = inner.input[0], node.output[0]
        nodes += [helper.make_node("Cast", [x], [f"{name}_i32"], to=onnx.TensorProto.INT32,
                                   name=f"{node.name}_cast"),
                  helper.make_node("ReduceMin", [f"{name}_i32"], [f"{name}_min"],
                                   axes=[int(a) for a in axes.reshape(-1)],
                                   keepdims=_attr(total, "keepdims", 1), name=f"{node.name}_min"),
                  helper.make_node("Cast", [f"{name}_min"], [name], to=onnx.TensorProto.BOOL,
                                   name=node.name)]
    del graph.node[:]
    graph.node.extend(nodes)  # (the old chain's ops go with _drop_unused if unread)


def _join_concats(graph, ranks: dict) -> None:
    """Concat(a, Concat(b, c), d) -> Concat(a, b, c, d) along the same axis, where nothing
    else reads the inner Concat."""
    users, producer = _consumers(graph), {o: n for n in graph.node for o in n.output}
    outputs = {o.name for o in graph.output}

    def axis(node):
        a, rank = _attr(node, "axis", 0), ranks.get(node.output[0])
        return a if a >= 0 else (a + rank if rank is not None else None)

    for node in graph.node:
        if node.op_type != "Concat" or axis(node) is None:
            continue
        joined = []
        for name in node.input:
            inner = producer.get(name)
            if inner is not None and inner.op_type == "Concat" and axis(inner) == axis(node) \
                    and len(users.get(name, ())) == 1 and name not in outputs:
                joined += list(inner.input)
            else:
                joined.append(name)
        del node.input[:]
        node.input.extend(joined)


def _drop_noop_reshapes(model) -> None:
    """Readers of Reshape(x, (-1, n1, ...)) read x where x is [*, n1, ...] already, and
    readers of a one-part Split read its input."""
    graph = model.graph
    consts, outputs = _constants(graph), {o.name for o in graph.output}
    g = onnx.shape_inference.infer_shapes(model).graph
    dims = {v.name: [d.dim_value if d.HasField("dim_value") else None
                     for d in v.type.tensor_type.shape.dim]
            for v in list(g.value_info) + list(g.input) if v.type.tensor_type.HasField("shape")}
    users = _consumers(graph)
    for node in graph.node:
        if node.op_type == "Split" and len(node.output) == 1 and node.output[0] not in outputs:
            for reader in users.get(node.output[0], ()):
                _rename_input(reader, node.output[0], node.input[0])
        if node.op_type != "Reshape" or node.output[0] in outputs or node.input[1] not in consts:
            continue
        target, have = consts[node.input[1]].tolist(), dims.get(node.input[0])
        if have and len(have) == len(target) >= 2 and target[0] == -1 \
                and all(t == h and h is not None for t, h in zip(target[1:], have[1:])):
            for reader in users.get(node.output[0], ()):
                _rename_input(reader, node.output[0], node.input[0])


def _drop_unused(graph) -> None:
    """Nodes none of whose outputs is read or is a graph output, repeatedly."""
    outputs = {o.name for o in graph.output}
    while True:
        read = {name for n in graph.node for name in n.input} | outputs
        keep = [n for n in graph.node if any(o in read for o in n.output)]
        if len(keep) == len(graph.node):
            return
        del graph.node[:]
        graph.node.extend(keep)


def _ranks(model) -> dict[str, int]:
    inferred = onnx.shape_inference.infer_shapes(model)
    g = inferred.graph
    return {v.name: len(v.type.tensor_type.shape.dim) for v in
            list(g.value_info) + list(g.input) + list(g.output)
            if v.type.tensor_type.HasField("shape")}


def _axis(consts: dict, node) -> int | None:
    """The single axis of a Squeeze/Unsqueeze (opset 13+: an input), else None."""
    if len(node.input) < 2 or node.input[1] not in consts:
        return None
    axes = consts[node.input[1]].reshape(-1)
    return int(axes[0]) if axes.size == 1 else None


def _columns(model) -> None:
    """The [B] -> [B, 1] rewrite of the module docstring."""
    graph = model.graph
    consts = _constants(graph)
    ranks = {**_ranks(model), **{name: value.ndim for name, value in consts.items()}}
    outputs = {o.name for o in graph.output}
    users = _consumers(graph)

    def scalar(name):  # a constant of one value and rank <= 1 broadcasts alike on [B] and [B, 1]
        return name in consts and consts[name].size == 1 and consts[name].ndim <= 1

    # lifted: [B] value -> the name of its [B, 1] column; entry: [B] values made from a column
    lifted, entry, region = {}, {}, {}
    for node in graph.node:
        if node.op_type == "Squeeze" and ranks.get(node.input[0]) == 2 \
                and _axis(consts, node) in (1, -1):
            lifted[node.output[0]] = node.input[0]
            entry[node.output[0]] = node
        elif node.op_type == "Gather" and ranks.get(node.input[0]) == 2 \
                and _attr(node, "axis", 0) in (1, -1) and node.input[1] in consts \
                and consts[node.input[1]].ndim == 0:
            lifted[node.output[0]] = node.output[0] + "_col"
            entry[node.output[0]] = node
        elif node.op_type in ELEMENTWISE and node.input[0] and \
                all(x in lifted or scalar(x) for x in node.input if x) and \
                any(x in lifted for x in node.input):
            lifted[node.output[0]] = node.output[0] + "_col"
            region[node.output[0]] = node
        elif node.op_type == "Gather" and _attr(node, "axis", 0) == 0 \
                and ranks.get(node.input[0]) == 1 and node.input[0] not in lifted \
                and node.input[1] in lifted:
            # a table lookup: rank-1 data at [B] indices is [B], at [B, 1] indices [B, 1]
            lifted[node.output[0]] = node.output[0] + "_col"
            region[node.output[0]] = node
    # components: values joined by a region op reading them
    parent = {v: v for v in lifted}

    def root(v):
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for out, node in region.items():
        for x in node.input:
            if x in lifted:
                parent[root(x)] = root(out)
    gain: dict[str, int] = {}
    exits: dict[str, list] = {}  # value -> its Unsqueeze readers that go
    other: dict[str, bool] = {}  # value -> read by something else (needs its [B] form)
    for v in lifted:
        exits[v] = [n for n in users.get(v, ()) if _makes_column(consts, n, v)
                    and n.output[0] not in outputs]
        other[v] = v in outputs or any(n.output[0] not in region and n not in exits[v]
                                       for n in users.get(v, ()))
        g = len(exits[v])
        if v in entry:
            g += (entry[v].op_type == "Squeeze") - other[v]  # the entry op goes, or stays
        else:
            g -= other[v]  # a Squeeze re-derives the [B] value
        gain[root(v)] = gain.get(root(v), 0) + g
    chosen = {v for v in lifted if gain[root(v)] > 0}
    if not chosen:
        return
    nodes = []
    for node in graph.node:
        v = node.output[0] if node.output else None
        if v in chosen and v in entry:
            if node.op_type == "Gather":  # the column itself: a Slice [k, k + 1) of axis 1
                k = int(consts[node.input[1]])
                nodes.append(_slice(graph, node.input[0], lifted[v], k))
            if other[v]:
                nodes.append(node)
        elif v in chosen:
            for x in list(node.input):
                if x in chosen:
                    _rename_input(node, x, lifted[x])
            node.output[0] = lifted[v]
            nodes.append(node)
            if other[v]:
                nodes.append(helper.make_node("Squeeze", [lifted[v], _const_axes(graph, 1)],
                                              [v], name=f"{node.name}_squeeze"))
        elif node.op_type in ("Unsqueeze", "Reshape") and node.input[0] in chosen \
                and node in exits[node.input[0]]:
            for reader in users.get(node.output[0], ()):
                _rename_input(reader, node.output[0], lifted[node.input[0]])
            if node.output[0] in outputs:  # (excluded above; kept for safety)
                nodes.append(node)
        else:
            nodes.append(node)
    del graph.node[:]
    graph.node.extend(nodes)


def _makes_column(consts: dict, node, v: str) -> bool:
    """Whether `node` turns the [B] value v into a [B, 1] column: Unsqueeze on axis 1
    (-1), or Reshape to (-1, 1)."""
    if node.input[0] != v:
        return False
    if node.op_type == "Unsqueeze":
        return _axis(consts, node) in (1, -1)
    return node.op_type == "Reshape" and node.input[1] in consts \
        and consts[node.input[1]].tolist() == [-1, 1]


def _attr(node, name: str, default):
    for a in node.attribute:
        if a.name == name:
            return helper.get_attribute_value(a)
    return default


def _const_axes(graph, axis: int) -> str:
    """The name of an int64 [1] initializer holding `axis` (added once)."""
    name = f"simplify_axes_{axis}"
    if not any(i.name == name for i in graph.initializer):
        graph.initializer.append(numpy_helper.from_array(np.array([axis], np.int64), name))
    return name


def _slice(graph, data: str, out: str, k: int):
    """Slice [k, k + 1) of axis 1 (k = -1: [-1, end))."""
    starts, ends = f"simplify_start_{k}", f"simplify_end_{k}"
    for name, value in ((starts, k), (ends, k + 1 if k != -1 else np.iinfo(np.int64).max)):
        if not any(i.name == name for i in graph.initializer):
            graph.initializer.append(numpy_helper.from_array(np.array([value], np.int64), name))
    return helper.make_node("Slice", [data, starts, ends, _const_axes(graph, 1)], [out],
                            name=f"{out}_slice")
