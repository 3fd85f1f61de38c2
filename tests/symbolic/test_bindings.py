from pathlib import Path

import pytest
from unified_planning.model import Problem

from p2p_tamp.symbolic.bindings import BindingsError, bindings_path_for, load_bindings
from p2p_tamp.symbolic.pddl import parse_domain
from p2p_tamp.symbolic.records import GroundAction, Skeleton
from tests.conftest import KITCHEN

KITCHEN_BINDINGS = bindings_path_for(KITCHEN)


@pytest.fixture(scope="module")
def kitchen_domain() -> Problem:
    return parse_domain(KITCHEN)


def test_kitchen_bindings_load(kitchen_domain: Problem) -> None:
    bindings = load_bindings(KITCHEN_BINDINGS, kitchen_domain)
    assert set(bindings.actions) == {"pick", "place", "toss", "open", "close"}
    place = bindings.actions["place"]
    assert place.primitive == "pick_and_place" and place.pairs_with == "pick"
    assert [p.name for p in place.parameters] == ["x", "y"]
    assert all(p.low < p.high and p.unit == "m" for p in place.parameters)


def test_pick_place_pairs_merge_into_one_primitive(kitchen_domain: Problem) -> None:
    bindings = load_bindings(KITCHEN_BINDINGS, kitchen_domain)
    skeleton = Skeleton(
        (
            GroundAction("open", ("drawer_1",)),
            GroundAction("pick", ("cup_1", "drawer_1")),
            GroundAction("place", ("cup_1", "table")),
            GroundAction("pick", ("box_1", "table")),
            GroundAction("toss", ("box_1", "bin_1")),
            GroundAction("close", ("drawer_1",)),
        )
    )
    steps = bindings.to_primitives(skeleton)
    assert [str(s) for s in steps] == [
        "open(drawer_1)",
        "pick_and_place(cup_1, table)",
        "pick_and_toss(box_1, bin_1)",
        "close(drawer_1)",
    ]
    assert steps[1].actions == skeleton.actions[1:3]


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        ((("pick", ("cup_1", "table")),), "ends the plan"),
        ((("place", ("cup_1", "table")),), "not preceded by pick"),
        ((("pick", ("cup_1", "table")), ("place", ("box_1", "shelf"))), "another object"),
        ((("pick", ("cup_1", "table")), ("open", ("drawer_1",))), "not by its place/toss"),
    ],
)
def test_unpaired_actions_are_refused(
    kitchen_domain: Problem, actions: tuple[tuple[str, tuple[str, ...]], ...], message: str
) -> None:
    bindings = load_bindings(KITCHEN_BINDINGS, kitchen_domain)
    skeleton = Skeleton(tuple(GroundAction(n, a) for n, a in actions))
    with pytest.raises(ValueError, match=message):
        bindings.to_primitives(skeleton)


BAD_EDITS = {
    "unknown action": ("[actions.close]", "[actions.shut]", "actions.shut: unknown action"),
    "unknown argument": (
        'object = "d"\nparameters.displacement = { low = 0.05, high = 0.3, unit = "m", frame = "object" }\n\n[actions.close]',
        'object = "q"\nparameters.displacement = { low = 0.05, high = 0.3, unit = "m", frame = "object" }\n\n[actions.close]',
        "actions.open.object: 'q' is not an argument",
    ),
    "bad bounds": (
        "parameters.x = { low = -0.25, high = 0.25",
        "parameters.x = { low = 0.25, high = -0.25",
        "actions.place.parameters.x: low (0.25) must be below high",
    ),
    "non-numeric bound": (
        "parameters.x = { low = -0.1, high = 0.1",
        'parameters.x = { low = "a", high = 0.1',
        "actions.toss.parameters.x: low and high must be finite",
    ),
    "unknown primitive": (
        'primitive = "open"',
        'primitive = "teleport"',
        "actions.open.primitive: 'teleport' is not one of",
    ),
    "wrong parameters": (
        "parameters.y = { low = -0.25",
        "parameters.z = { low = -0.25",
        "pick_and_place takes parameters (x, y), got (x, z)",
    ),
    "syntax": ("[actions.pick]", "[actions.pick", "TOML syntax error"),
}


@pytest.mark.parametrize("case", sorted(BAD_EDITS))
def test_bad_bindings_name_file_line_and_key(
    tmp_path: Path, kitchen_domain: Problem, case: str
) -> None:
    old, new, message = BAD_EDITS[case]
    text = KITCHEN_BINDINGS.read_text()
    assert old in text
    path = tmp_path / "kitchen.bindings.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(BindingsError) as info:
        load_bindings(path, kitchen_domain)
    assert str(info.value).startswith(f"{path}:")
    assert message in str(info.value)
    assert info.value.line is not None
    assert "\n" not in str(info.value)


def test_unbound_action_is_reported(tmp_path: Path, kitchen_domain: Problem) -> None:
    text = KITCHEN_BINDINGS.read_text()
    path = tmp_path / "kitchen.bindings.toml"
    path.write_text(text[: text.index("[actions.close]")])
    with pytest.raises(BindingsError, match="actions without a binding: close"):
        load_bindings(path, kitchen_domain)


def test_error_line_is_inside_the_offending_table(tmp_path: Path, kitchen_domain: Problem) -> None:
    text = KITCHEN_BINDINGS.read_text()
    marker = 'primitive = "open"\nobject = "d"'
    assert marker in text
    path = tmp_path / "kitchen.bindings.toml"
    path.write_text(text.replace(marker, 'primitive = "open"\nobject = "q"'))
    with pytest.raises(BindingsError) as info:
        load_bindings(path, kitchen_domain)
    assert info.value.line is not None
    assert path.read_text().splitlines()[info.value.line - 1].strip() == 'object = "q"'
