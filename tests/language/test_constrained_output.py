"""Constrained output: the requests carry a JSON schema built from the problem (its typed ground
goal facts and actions as enums), an endpoint that refuses one form of `response_format` is asked
in the next at once (and the form it took is remembered), and free text is the last resort."""

from __future__ import annotations

import json

import pytest

from p2p_tamp.language import client
from p2p_tamp.language.schemas import MAX_ENUM, AnswerSchema, ground_items
from p2p_tamp.proposers.llm import Vocabulary
from tests.conftest import Transitions, task_and_bindings
from tests.language.loopback import Loopback, Reply, error_body
from tests.language.test_llm_proposer import (
    PACKING_1,
    RETRIEVAL_2,
    RETRIEVE,
    Run,
    goals,
    plans,
    settings_for,
    skeleton,
)

#: llama-cpp-python's server (0.3.x) answering a json_schema response_format (measured).
LLAMA_CPP_PYTHON_REFUSAL = Reply(
    status=500,
    body=error_body(500, "[{'type': 'literal_error', 'msg': \"Input should be 'text' or "
                    "'json_object'\", 'loc': ('body', 'response_format', 'type')}]"),
)  # fmt: skip


def enum_of(request: dict[str, object], form: str) -> list[str]:
    response_format = request["response_format"]
    assert isinstance(response_format, dict) and response_format["type"] == form
    schema = response_format["json_schema"]["schema"] if form == "json_schema" else (
        response_format["schema"]
    )  # fmt: skip
    (key,) = schema["properties"]
    items: list[str] = schema["properties"][key]["items"]["items"]["enum"]
    return items


def test_the_requests_carry_the_problems_schema(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(goals(["On(cylinder_1, table)"]), plans(RETRIEVE))
    run = Run(RETRIEVAL_2, transitions_for, settings_for(server))
    assert run.proposals[0].skeleton == skeleton(*RETRIEVE)
    first, second = server.requests
    assert first["response_format"]["json_schema"]["strict"] is True
    facts, actions = enum_of(first, "json_schema"), enum_of(second, "json_schema")
    objects = {"cylinder_1", "box_1", "shelf_low", "shelf_high", "table", "bin_1"}
    for item in (*facts, *actions):
        assert set(item[item.index("(") + 1 : -1].split(", ")) <= objects, item
    assert "On(cylinder_1, table)" in facts and "On(table, cylinder_1)" not in facts  # typed
    assert not any(f.startswith("Blocking(") for f in facts)  # not a goal predicate
    assert set(RETRIEVE) <= set(actions) and "Toss(box_1, bin_1)" in actions
    assert "Toss(box_1, table)" not in actions  # toss's target is a bin
    schema = first["response_format"]["json_schema"]["schema"]
    assert schema["properties"]["goals"]["maxItems"] == 5  # the candidates asked for
    assert (
        second["response_format"]["json_schema"]["schema"]["properties"]["plans"]["maxItems"] == 1
    )
    assert '"goals": [[...], ...]' in first["messages"][0]["content"]  # the shape, in words


def test_a_refused_form_is_asked_again_in_the_next_and_remembered(
    server: Loopback, transitions_for: Transitions
) -> None:
    """llama-cpp-python's refusal of json_schema: json_object at once, with no try spent and no
    backoff; the plan call and the next run start at json_object."""
    answer = json.dumps({"goals": [["On(mug_1, shelf_low)"]]})
    plan = json.dumps({"plans": [["Pick(mug_1, table)", "Place(mug_1, shelf_low)"]]})
    server.script(LLAMA_CPP_PYTHON_REFUSAL, Reply(answer), Reply(plan))
    run = Run(PACKING_1, transitions_for, settings_for(server, retries=0))
    assert [p.skeleton for p in run.proposals] == [
        skeleton("Pick(mug_1, table)", "Place(mug_1, shelf_low)")
    ]
    assert run.sleeps == []
    assert [r["response_format"]["type"] for r in server.requests] == [
        "json_schema",
        "json_object",
        "json_object",
    ]
    assert enum_of(server.requests[1], "json_object") == enum_of(server.requests[0], "json_schema")
    (refused,) = [m.content for m in run.proposer.transcript if m.role == "error"]
    assert refused.startswith("try 1/1: http 500: ") and refused.endswith(
        "response_format json_schema refused, asking with json_object"
    )
    server.script(Reply(answer), Reply(plan))
    Run(PACKING_1, transitions_for, settings_for(server, retries=0))
    assert [r["response_format"]["type"] for r in server.requests[3:]] == ["json_object"] * 2


def test_an_endpoint_without_response_format_gets_free_text(
    server: Loopback, transitions_for: Transitions
) -> None:
    refusal = Reply(status=400, body=error_body(400, "response_format is not supported"))
    server.script(
        refusal,
        refusal,
        goals(["On(mug_1, shelf_low)"]),
        plans(["Pick(mug_1, table)", "Place(mug_1, shelf_low)"]),
    )
    run = Run(PACKING_1, transitions_for, settings_for(server))
    assert len(run.proposals) == 1
    sent = [r.get("response_format", {"type": "none"})["type"] for r in server.requests]
    assert sent == ["json_schema", "json_object", "none", "none"]
    assert "Asked for JSON" not in server.requests[2]["messages"][0]["content"]


def test_a_real_server_error_is_retried_not_taken_for_a_refusal(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(
        Reply(status=503, body=error_body(503, "model is loading")),
        goals(["On(mug_1, shelf_low)"]),
        plans(["Pick(mug_1, table)", "Place(mug_1, shelf_low)"]),
    )
    run = Run(PACKING_1, transitions_for, settings_for(server, retries=1, backoff=0.5))
    assert len(run.proposals) == 1 and run.sleeps == [0.5]
    assert [r["response_format"]["type"] for r in server.requests] == ["json_schema"] * 3


@pytest.mark.parametrize("output", ["json_object", "text"])
def test_a_form_asked_for_is_the_only_one_tried(
    output: str, server: Loopback, transitions_for: Transitions
) -> None:
    server.default = Reply(status=400, body=error_body(400, "no"))
    with pytest.raises(Exception, match="http 400"):
        Run(PACKING_1, transitions_for, settings_for(server, output=output))  # type: ignore[arg-type]
    (request,) = server.requests
    assert request.get("response_format", {"type": "text"})["type"] == output


def test_the_enums_are_bounded() -> None:
    objects = [f"o{i}" for i in range(40)]
    assert len(ground_items("on", [objects, objects])) == 40 * 39  # no object twice
    assert ground_items("stack", [objects, objects, objects]) == []  # past MAX_ENUM: any string
    schema = AnswerSchema("goals", (), 3, 4).json_schema()
    assert schema["properties"]["goals"]["items"]["items"] == {"type": "string"}
    assert MAX_ENUM < 40**3
    task, _ = task_and_bindings(PACKING_1)
    assert "On(mug_1, shelf_low)" in Vocabulary(task).goal_items()


def test_forms_start_where_the_endpoint_was_last_accepted() -> None:
    settings = settings_for(Loopback(), output="auto")  # type: ignore[arg-type]
    schema = AnswerSchema("goals", ("On(a, b)",), 1, 1)
    assert client.forms(settings, schema) == ("json_schema", "json_object", "text")
    assert client.forms(settings, None) == ("text",)
