"""One chat call to an OpenAI-compatible endpoint, with a timeout, bounded retries and
exponential backoff.

The openai client's own retries are off (`max_retries=0`): ours are bounded by
`LlmSettings.retries`, wait `backoff·2^k` s before try k+2 through an injectable `sleep` (tests
pass a recorder), and leave a trace of every failed try in the transcript. Retried: HTTP 429,
5xx, timeouts and connection errors (transient); any other 4xx, or a reply that is not a chat
completion, fails at once (asking again would get the same answer). With a schema, the answer is
asked for as constrained JSON (`language.schemas`): an endpoint that refuses one form of
`response_format` is asked again at once in the next, and the form it took is remembered for
the rest of the run (this process).
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Sequence
from typing import Final

from p2p_tamp.language.endpoint import LlmSettings
from p2p_tamp.language.schemas import FORMS, AnswerSchema
from p2p_tamp.proposers.base import Message


class LlmCallError(RuntimeError):
    """The endpoint gave no usable reply; `str()` is one line, e.g. "http 500 after 4 tries"."""


def _one_line(text: object, limit: int = 200) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 1] + "…"


def _tries(n: int) -> str:
    return f"{n} {'try' if n == 1 else 'tries'}"


def _retryable(status: int) -> bool:
    return status == 429 or status >= 500


def _content(completion: object) -> str:
    """The first choice's text; LlmCallError if `completion` is not a chat completion."""
    try:
        content = completion.choices[0].message.content  # type: ignore[attr-defined]
    except (AttributeError, IndexError, TypeError):
        raise LlmCallError(
            f"the reply is not a chat completion: {_one_line(completion, 80)}"
        ) from None
    if not isinstance(content, str):
        raise LlmCallError("the reply has no message content")
    return content


#: The form each endpoint (base URL, model) last accepted: later calls of the run start there
#: instead of being refused again.
_ACCEPTED: dict[tuple[str, str], str] = {}
#: Words of a 5xx body that refuses the request's response_format rather than failing (e.g.
#: llama-cpp-python's "Input should be 'text' or 'json_object'").
_FORMAT_WORDS: Final = ("response_format", "json_schema", "json_object", "'text'", "schema")


def forms(settings: LlmSettings, schema: AnswerSchema | None) -> tuple[str, ...]:
    """The forms to try, in order: the one asked for, or from the one this endpoint last
    accepted down to free text."""
    if schema is None:
        return ("text",)
    if settings.output != "auto":
        return (settings.output,)
    known = _ACCEPTED.get((settings.base_url, settings.model), FORMS[0])
    return FORMS[FORMS.index(known) :]


def with_hint(messages: list[dict[str, str]], hint: str) -> list[dict[str, str]]:
    """`messages` with `hint` closing the system prompt (one is added first if there is none)."""
    if messages and messages[0]["role"] == "system":
        first = messages[0]
        text = first["content"].rstrip("\n")
        return [{**first, "content": f"{text}\n{hint}"}, *messages[1:]]
    return [{"role": "system", "content": hint}, *messages]


def _refuses_format(status: int, message: str) -> bool:
    text = message.lower()
    return status in (400, 422) or (status >= 500 and any(w in text for w in _FORMAT_WORDS))


def chat(
    settings: LlmSettings,
    messages: Sequence[Message],
    transcript: list[Message],
    sleep: Callable[[float], None] = time.sleep,
    deadline: float | None = None,
    schema: AnswerSchema | None = None,
) -> str:
    """Send `messages` and return the reply's text. Appends the messages, each failed try (role
    "error") and the reply (role "assistant") to `transcript`; raises LlmCallError with a
    one-line reason once no try is left (or at once, for an error that is not transient).
    deadline: a `time.monotonic()` that every try, its wait included, ends by. schema: ask for
    answers constrained to it, in the first form (`forms`) the endpoint accepts; a refusal of
    one form moves to the next at once, without spending a try."""
    import openai  # seconds to import: only the llm proposer pays for it

    transcript.extend(messages)
    plain: list[dict[str, str]] = [{"role": m.role, "content": m.content} for m in messages]
    tries = settings.retries + 1
    options = forms(settings, schema)
    with openai.OpenAI(
        base_url=settings.base_url,
        api_key=settings.api_key,
        timeout=settings.timeout,
        max_retries=0,
    ) as api:
        failure = ""
        k = form_index = 0
        while k < tries:
            form = options[form_index]
            response_format = schema.response_format(form) if schema is not None else None
            payload = plain
            if schema is not None and response_format is not None:  # the shape, in words too
                payload = with_hint(plain, schema.hint())
            timeout = settings.timeout
            if deadline is not None:
                timeout = min(timeout, deadline - time.monotonic())
                if timeout <= 0:
                    raise LlmCallError(f"no time left in the planning timeout ({failure})")
            try:
                completion = api.with_options(timeout=timeout).chat.completions.create(
                    model=settings.model,
                    messages=payload,  # type: ignore[arg-type]
                    temperature=settings.temperature,
                    seed=settings.seed if settings.seed is not None else openai.omit,
                    n=1,
                    # a dict as the endpoint takes it (json_object's "schema" is not OpenAI's)
                    response_format=response_format or openai.omit,  # type: ignore[arg-type]
                )
            except openai.APITimeoutError:
                failure = f"timed out after {round(timeout, 2)} s ({_tries(k + 1)})"
                detail = f"timed out after {round(timeout, 2)} s"
            except openai.APIConnectionError as error:
                cause = error.__cause__ if error.__cause__ is not None else error
                detail = f"cannot reach {settings.base_url}: {_one_line(cause)}"
                failure = f"{detail} ({_tries(k + 1)})"
            except openai.APIStatusError as error:
                message = re.sub(r"^Error code: \d+ - ", "", str(error.message))
                detail = f"http {error.status_code}: {_one_line(message)}"
                refused = response_format is not None and _refuses_format(
                    error.status_code, message
                )
                if refused and form_index + 1 < len(options):
                    form_index += 1
                    transcript.append(
                        Message(
                            "error",
                            f"try {k + 1}/{tries}: {detail}; response_format {form} refused, "
                            f"asking with {options[form_index]}",
                        )
                    )
                    continue  # the next form at once: a refusal is not a failed try
                if not _retryable(error.status_code) or refused:
                    transcript.append(Message("error", f"try {k + 1}/{tries}: {detail}"))
                    raise LlmCallError(detail) from None
                failure = f"http {error.status_code} after {_tries(k + 1)}"
            except openai.APIError as error:  # e.g. a body that is not the expected JSON
                detail = f"bad reply: {_one_line(error.message)}"
                transcript.append(Message("error", f"try {k + 1}/{tries}: {detail}"))
                raise LlmCallError(detail) from None
            else:
                try:
                    content = _content(completion)
                except LlmCallError as error:
                    transcript.append(Message("error", f"try {k + 1}/{tries}: {error}"))
                    raise
                if schema is not None:
                    _ACCEPTED[(settings.base_url, settings.model)] = form
                transcript.append(Message("assistant", content))
                return content
            transcript.append(Message("error", f"try {k + 1}/{tries}: {detail}"))
            k += 1
            if k < tries:  # the backoff before a retry (a refused form is asked again at once)
                sleep(settings.backoff * 2 ** (k - 1))
    raise LlmCallError(failure)
