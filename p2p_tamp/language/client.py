"""One chat call to an OpenAI-compatible endpoint, with a timeout, bounded retries and
exponential backoff.

The openai client's own retries are off (`max_retries=0`): ours are bounded by
`LlmSettings.retries`, wait `backoff·2^k` s before try k+2 through an injectable `sleep` (tests
pass a recorder), and leave a trace of every failed try in the transcript. Retried: HTTP 429,
5xx, timeouts and connection errors (transient); any other 4xx, or a reply that is not a chat
completion, fails at once (asking again would get the same answer).
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Sequence

from p2p_tamp.language.endpoint import LlmSettings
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


def chat(
    settings: LlmSettings,
    messages: Sequence[Message],
    transcript: list[Message],
    sleep: Callable[[float], None] = time.sleep,
    deadline: float | None = None,
) -> str:
    """Send `messages` and return the reply's text. Appends the messages, each failed try (role
    "error") and the reply (role "assistant") to `transcript`; raises LlmCallError with a
    one-line reason once no try is left (or at once, for an error that is not transient).
    deadline: a `time.monotonic()` that every try, its wait included, ends by."""
    import openai  # seconds to import: only the llm proposer pays for it

    transcript.extend(messages)
    payload: list[dict[str, str]] = [{"role": m.role, "content": m.content} for m in messages]
    tries = settings.retries + 1
    with openai.OpenAI(
        base_url=settings.base_url,
        api_key=settings.api_key,
        timeout=settings.timeout,
        max_retries=0,
    ) as api:
        failure = ""
        for k in range(tries):
            if k:
                sleep(settings.backoff * 2 ** (k - 1))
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
                if not _retryable(error.status_code):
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
                transcript.append(Message("assistant", content))
                return content
            transcript.append(Message("error", f"try {k + 1}/{tries}: {detail}"))
    raise LlmCallError(failure)
