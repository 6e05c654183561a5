"""The sweep spec: grid parsing, seeded samples, validation of every point before any work."""

from __future__ import annotations

import numpy as np
import pytest

from sweep.fakekind import fake_source
from uavgames.core.registry import validate
from uavgames.errors import NoSeedFieldError, ScenarioError, SweepError
from uavgames.sweep.spec import build_spec, parse_grid, row_key, sample_seeds, split_values

TINY = ["sim.t_final=0.2"]


def test_split_values_keeps_brackets_and_quotes():
    assert split_values("1,[1,2],'a,b',{x: 1, y: 2}") == ["1", "[1,2]", "'a,b'", "{x: 1, y: 2}"]


def test_grid_values_are_yaml_and_typed():
    axes = parse_grid(["a.b=1,2", "c=0.5,1", "d=true,false", "e=x,y", "f=[1,2],[3,4]", "g=1,x"])
    assert [a.values for a in axes[:3]] == [(1, 2), (0.5, 1), (True, False)]
    assert axes[4].values == ([1, 2], [3, 4])
    assert [a.column_type for a in axes] == ["int64", "float64", "bool", "string", "json", "json"]
    assert [a.numeric for a in axes] == [True, True, False, False, False, False]


def test_cartesian_product_order_and_keys(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path), ["x=1,2,3", "label=a,b"])
    assert [dict(p.params) for p in spec.points[:3]] == [{"x": 1, "label": "a"}, {"x": 1, "label": "b"},
                                                          {"x": 2, "label": "a"}]
    assert len(spec.points) == 6 and [p.index for p in spec.points] == list(range(6))
    assert len({p.key for p in spec.points}) == 6
    again = build_spec(fake_source(tmp_path), ["x=1,2,3", "label=a,b"])
    assert [p.key for p in again.points] == [p.key for p in spec.points]
    assert again.spec_hash == spec.spec_hash
    for other in (build_spec(fake_source(tmp_path), ["x=1,2"]),
                  build_spec(fake_source(tmp_path), ["x=1,2,3", "label=a,b"], set_=["n=4"]),
                  build_spec(fake_source(tmp_path), ["x=1,2,3", "label=a,b"], samples=2)):
        assert other.spec_hash != spec.spec_hash
    assert row_key((("x", 1),), 0, 5) != row_key((("x", 1),), 0, 6)


def test_samples_get_seedsequence_seeds_in_the_seed_field(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path), ["x=1,2"], samples=3, seed=7)
    want = [int(c.generate_state(1, dtype=np.uint32)[0]) for c in np.random.SeedSequence(7).spawn(3)]
    assert sample_seeds(7, 3) == want
    assert [p.seed for p in spec.points] == want * 2  # the same seeds at every grid point
    assert [p.sample for p in spec.points] == [0, 1, 2] * 2
    assert [validate(p.data).seed for p in spec.points] == want * 2
    assert build_spec(fake_source(tmp_path), ["x=1"], samples=3, seed=8).points[0].seed != want[0]


def test_formation_samples_set_links_seed():
    spec = build_spec("formation-directed-loss", ["links.loss.p=0.1,0.2"], samples=2, set_=TINY)
    scns = [validate(p.data) for p in spec.points]
    assert spec.seed_field == "links.seed"
    assert [s.links.seed for s in scns] == [p.seed for p in spec.points] == sample_seeds(0, 2) * 2
    assert [s.links.loss.p for s in scns] == [0.1, 0.1, 0.2, 0.2]


def test_without_samples_the_scenario_keeps_its_seed(tmp_path, fake_kinds):
    spec = build_spec(fake_source(tmp_path, seed=11), ["x=1,2"])
    assert [p.seed for p in spec.points] == [11, 11] and spec.samples is None


def test_kind_without_seed_field():
    with pytest.raises(NoSeedFieldError, match="kind 'single' have no seed field"):
        build_spec("single-circle", ["initial.position=[0,0,1]"], samples=2, set_=TINY)
    spec = build_spec("single-circle", ["initial.position=[0,0,1]"], samples=1, set_=TINY)
    assert [p.seed for p in spec.points] == [None]


@pytest.mark.parametrize("grid, samples, set_, match", [
    (["sim.t_finall=1"], None, [], r"sim.t_finall=1: .*unknown field"),
    (["sim.t_final=1,-1"], None, [], r"grid point sim.t_final=-1: .*field 'sim.t_final'"),
    (["sim.t_final="], None, [], "the value list is empty"),
    (["sim.t_final=1,,2"], None, [], "an empty value"),
    (["sim.t_final=1,1"], None, [], "listed twice"),
    (["sim.t_final=1", "sim.t_final=2"], None, [], "given 2 times"),
    (["sim=1", "sim.t_final=2"], None, [], "overlap"),
    (["sim.t_final"], None, [], "has no '='"),
    (["kind=single"], None, [], "one scenario kind"),
    (["sim.t_final=1"], None, ["sim.t_final=2"], "set the same field"),
    (["sim.t_final=1"], 0, [], "at least 1"),
])
def test_bad_input_is_a_named_error(grid, samples, set_, match):
    with pytest.raises(SweepError, match=match):
        build_spec("single-circle", grid, samples, set_=set_)


def test_seed_field_in_the_grid_with_samples(tmp_path, fake_kinds):
    with pytest.raises(SweepError, match="seed field"):
        build_spec(fake_source(tmp_path), ["seed=1,2"], samples=2)


def test_a_bad_set_or_source_is_a_scenario_error():
    with pytest.raises(ScenarioError, match="sim.t_final"):
        build_spec("single-circle", ["initial.position=[0,0,1]"], set_=["sim.t_final=-1"])
    with pytest.raises(ScenarioError, match="neither a file nor a built-in"):
        build_spec("no-such-scenario", [])
