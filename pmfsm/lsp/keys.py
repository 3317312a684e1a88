"""The keys of each mapping and their documentation, read from `pmfsm.dsl.schema` (the one
list of keys: what `pmfsm schema` prints and what the compiler accepts), and the `.fsm`
statement words that stand for them."""
from __future__ import annotations

from pmfsm.dsl import ir, schema

# mapping kind -> its schema object
MAPPINGS = {
    "gait": schema.GAIT, "reflex": schema.REFLEX, "trigger": schema.TRIGGER,
    "step": schema.STEP, "action": schema.ACTION,
    "durations": schema.GAIT["properties"]["durations"],
    "modulation": schema.GAIT["properties"]["modulation"],
    "require": schema.GAIT["properties"]["require"],
    "poses": schema.GAIT["properties"]["poses"],
    "pose": schema.GAIT["properties"]["poses"]["properties"]["support"],
}
# `.fsm` statement words -> the YAML key they write
FSM_WORDS = {"const": "constants", "pose": "poses", "group": "groups", "on": "trigger",
             "step": "steps", "until": "exit", "require": "require"}
# `.fsm` top-level statement words of each spec kind (keys written as `key value`, blocks)
FSM_STATEMENTS = {
    "gait": ["gait", "description", "legs", "matrix", "durations", "modulation",
             *schema.GAIT_SCALARS, "const", "pose", "group", "reflexes", "require"],
    "reflex": ["reflex", "description", "code", "on", "step", "resume"],
}
# YAML: the key above a mapping -> the kind of that mapping
CHILD_KIND = {"trigger": "trigger", "durations": "durations", "modulation": "modulation",
              "require": "require", "poses": "poses", "steps": "step", "actions": "action"}
CHILD_KIND.update({state: "pose" for state in ir.SUB_STATES})


def keys(kind: str) -> tuple[str, ...]:
    return tuple(MAPPINGS[kind]["properties"]) if kind in MAPPINGS else ()


def doc(kind: str, key: str) -> str | None:
    """`key`'s documentation in mapping `kind`: its description, type, range and enum."""
    key = FSM_WORDS.get(key, key) if kind in ("gait", "reflex", "step") else key
    prop = MAPPINGS.get(kind, {}).get("properties", {}).get(key)
    if prop is None:
        return None
    parts = [prop.get("description") or key.replace("_", " ")]
    facts = []
    if "enum" in prop:
        facts.append("one of " + ", ".join(f"`{v}`" for v in prop["enum"]))
    if "minimum" in prop or "exclusiveMinimum" in prop:
        low = prop.get("minimum", prop.get("exclusiveMinimum"))
        facts.append(f"{'>=' if 'minimum' in prop else '>'} {low}")
    if "exclusiveMaximum" in prop:
        facts.append(f"< {prop['exclusiveMaximum']}")
    if key in MAPPINGS.get(kind, {}).get("required", ()):
        facts.append("required")
    if facts:
        parts.append("(" + "; ".join(facts) + ")")
    return " ".join(parts)


def kind_of(parents: list[str], top: str) -> str:
    """YAML: the mapping kind at the end of `parents` (the keys above the cursor);
    "free" for a mapping of names (constants, groups)."""
    kind, i = top, 0
    while i < len(parents):
        key = parents[i]
        if key == "pose_overrides":  # pose_overrides: {TARGET: {STATE: pose}}
            kind, i = "poses", i + 2
            continue
        kind = CHILD_KIND.get(key, "free" if key in ("constants", "groups") else kind)
        i += 1
    return kind
