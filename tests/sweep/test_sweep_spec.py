"""The sweep's grid: flags and YAML files, typed (unknown keys refused with file:line:col)."""
import pytest

from pmfsm.errors import UsageError
from pmfsm.sweep.spec import Run, grid, load_spec, parse_seeds, parse_set_flags, split_alternatives
from pmfsm.typed_yaml import TypedYAMLError


def test_seeds_as_lists_ranges_and_mixes():
    assert parse_seeds("0,1") == (0, 1)
    assert parse_seeds("0-4") == (0, 1, 2, 3, 4)
    assert parse_seeds("0-2,7,1") == (0, 1, 2, 7)
    assert parse_seeds([3, 1]) == (1, 3)
    with pytest.raises(ValueError, match="bad seed 'x'"):
        parse_seeds("0,x")



@pytest.mark.parametrize("seeds", ["-1", "3-1", "0--2", [-1], [True], [1.5], str(2**63)])
def test_negative_descending_or_non_integer_seeds_are_refused(seeds):
    with pytest.raises(ValueError, match="bad seed"):
        parse_seeds(seeds)


def test_a_seed_beyond_32_bits_is_refused():
    assert parse_seeds("4294967295") == (2**32 - 1,)
    with pytest.raises(ValueError, match="0 to 4294967295"):
        parse_seeds("4294967296")


def test_a_huge_seed_range_is_refused_before_it_is_planned():
    assert len(parse_seeds("0-9999")) == 10_000
    with pytest.raises(ValueError, match="more than 10000 seeds"):
        parse_seeds("0-99999999")  # within the 32-bit seeds: refused by count


def test_set_flags_are_typed_alternatives():
    got = parse_set_flags(["learning_rate=3e-4,1e-4", "actor_hidden=[64,64],[128,64]",
                           "anneal_lr=false", "reflex.file=a.fsm+b.fsm"])
    assert got["learning_rate"] == [3e-4, 1e-4]  # floats, though YAML 1.1 reads 3e-4 as text
    assert got["actor_hidden"] == [[64, 64], [128, 64]]
    assert got["anneal_lr"] == [False]
    assert got["reflex.file"] == ["a.fsm+b.fsm"]
    assert split_alternatives("[1,2],3") == ["[1,2]", "3"]
    with pytest.raises(UsageError, match="expected KEY=VALUE"):
        parse_set_flags(["learning_rate"])


def test_grid_is_the_cross_product_with_folder_names():
    spec = load_spec(None, {"agents": ["pmfsm", "pmtg"], "tasks": ["train-flat"], "seeds": "0,1",
                            "set": {"learning_rate": [3e-4, 1e-4]}})
    runs = grid(spec)
    assert len(runs) == 2 * 2 * 2
    names = {r.name for r in runs}
    assert len(names) == 8  # the two learning rates get two hashes
    r = runs[0]
    assert r.name.startswith("train-flat/pmfsm/s0-") and len(r.variant) == 8
    assert Run("pmtg", "envs/train-stairs.yaml", 3).name == "train-stairs/pmtg/s3"  # no overrides


def test_flag_errors_name_the_flag():
    with pytest.raises(UsageError, match="--agents") as info:
        load_spec(None, {"agents": ["walker"], "tasks": ["train-flat"]})
    assert str(info.value).endswith("or 'pmfsm-reflex', not 'walker'")  # once, naming it
    with pytest.raises(UsageError, match="unknown config key 'learnin_rate'.*learning_rate"):
        load_spec(None, {"agents": ["pmfsm"], "tasks": ["train-flat"],
                         "set": {"learnin_rate": [1e-4]}})


def test_yaml_spec_unknown_key_has_file_line_col(tmp_path):
    f = tmp_path / "sweep.yaml"
    f.write_text("agents: [pmfsm]\ntasks: [train-flat]\nseeds: 0-2\n  \nepisodez: 3\n")
    with pytest.raises(TypedYAMLError) as err:
        load_spec(f, {})
    assert err.value.problems == [(5, 1, "unknown key 'episodez'")]
    text = err.value.render()
    assert f"{f}:5:1" in text and "did you mean 'episodes'?" in text


def test_yaml_spec_with_flags_replacing_its_values(tmp_path):
    f = tmp_path / "sweep.yaml"
    f.write_text("agents: [pmfsm, pmtg]\ntasks: [train-flat]\nseeds: [0, 1]\n"
                 "set: {learning_rate: [3.0e-4]}\ntests: {train-flat: [vel]}\nepisodes: 2\n")
    spec = load_spec(f, {"seeds": "5", "episodes": None})
    assert spec.seeds == (5,) and spec.episodes == 2 and spec.tests == {"train-flat": ("vel",)}
    assert spec.overrides == {"learning_rate": (3e-4,)}


def test_the_agents_a_sweep_accepts_are_the_trainers():
    import typing

    from pmfsm.sweep.spec import SweepSpec
    from pmfsm.train.config import AGENTS

    (literal,) = typing.get_args(SweepSpec.model_fields["agents"].annotation)[:1]
    assert typing.get_args(literal) == AGENTS


def test_grid_puts_seeds_outermost_so_a_stopped_sweep_fills_cells_evenly():
    spec = load_spec(None, {"agents": ["pmtg", "pmfsm"], "tasks": ["train-stairs"], "seeds": "0-2"})
    assert [r.name for r in grid(spec)][:4] == [
        "train-stairs/pmtg/s0", "train-stairs/pmfsm/s0",
        "train-stairs/pmtg/s1", "train-stairs/pmfsm/s1"]
