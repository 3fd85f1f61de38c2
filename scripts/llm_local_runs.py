"""Plan the shipped 3-object problem of each family with `p2p plan --proposer llm --execute`
against an OpenAI-compatible endpoint, and print per problem what the model's answers gave:
the answers parsed, the candidates that passed validation, the proposer that planned, the
fallbacks (never silent) and the wall time. Writes OUT/summary.json. Used by llm-local.sh."""

from __future__ import annotations

import argparse
import json
import subprocess
import time
from pathlib import Path

FAMILIES = ("packing", "retrieval", "drawer", "multi-retrieval")


def replies(transcript: list[dict[str, str]]) -> list[tuple[str, str]]:
    """(call, the model's answer) per call that was answered: a call starts at its system
    prompt, and is answered when it holds one assistant message more than its few-shot pairs."""
    calls: list[list[dict[str, str]]] = []
    for message in transcript:
        if message["role"] == "system":
            calls.append([])
        if calls:
            calls[-1].append(message)
    found = []
    for call in calls:
        roles = [m["role"] for m in call]
        if roles.count("assistant") == roles.count("user") and roles[-1] == "assistant":
            kind = "goals" if "Goals: List" in call[0]["content"] else "plans"
            found.append((kind, call[-1]["content"]))
    return found


def parsed(kind: str, text: str) -> str:
    """How many lists the answer holds, read as the proposer reads it, or why it cannot be read."""
    from p2p_tamp.language import answers

    try:
        lists = answers.parse_goals(text) if kind == "goals" else answers.parse_plans(text)
    except answers.AnswerError as error:
        return f"{kind}: unreadable ({error})"
    return f"{kind}: {len(lists)} read"


def run(p2p: str, problem: Path, base_url: str, model: str, out: Path) -> dict[str, object]:
    command = [p2p, "plan", str(problem), "--proposer", "llm", "--llm-base-url", base_url,
               "--llm-model", model, "--llm-retries", "1", "--execute", "--json", "--out", str(out)]  # fmt: skip
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    payload = json.loads(done.stdout) if done.stdout.strip() else {}
    plan = payload.get("plan", {})
    transcript = json.loads((out / "messages.json").read_text()) if (out / "messages.json").exists() else []  # fmt: skip
    answers = replies(transcript)
    dropped = plan.get("proposer_log", {}).get("dropped", [])
    offered = [a for a in plan.get("attempts", []) if a["proposer"] == "llm"]
    execution = payload.get("execution") or {}
    return {
        "problem": problem.stem,
        "exit": done.returncode,
        "status": payload.get("status", "no output"),
        "answers": len(answers),
        "parsed": [parsed(kind, text) for kind, text in answers],
        "answers_text": [text for _, text in answers],
        "unparseable": sum(
            "cannot" in f["reason"] and "read" in f["reason"] for f in payload.get("fallbacks", [])
        ),
        "dropped": [f"{d['candidate']}: {d['reason']}" for d in dropped if d["proposer"] == "llm"],
        "passed_validation": len(offered),
        "planned_by": plan.get("proposer", ""),
        "fallbacks": [f"{f['proposer']}: {f['reason']}" for f in payload.get("fallbacks", [])],
        "executed": execution.get("success"),
        "planning_seconds": plan.get("seconds", {}).get("total"),
        "wall_seconds": round(seconds, 2),
        "stderr": done.stderr.strip().splitlines()[-3:],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--base-url", required=True)
    parser.add_argument("--model", required=True)
    parser.add_argument("--p2p", default="p2p")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    rows = []
    for family in FAMILIES:
        problem = Path("problems/test") / family / f"{family}-3-0.pddl"
        row = run(args.p2p, problem, args.base_url, args.model, args.out / problem.stem)
        rows.append(row)
        print(
            f"{row['problem']}: {row['answers']} answers ({'; '.join(row['parsed'])}), "  # type: ignore[arg-type]
            f"{row['passed_validation']} candidates "
            f"passed validation, {len(row['dropped'])} dropped; planned by "
            f"{row['planned_by'] or 'none'} ({row['status']}, executed: {row['executed']}); "
            f"{row['wall_seconds']} s wall"
        )
        for line in (*row["dropped"], *row["fallbacks"]):  # type: ignore[misc]
            print(f"    {line}")
    (args.out / "summary.json").write_text(json.dumps({"base_url": args.base_url, "model": args.model, "runs": rows}, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
