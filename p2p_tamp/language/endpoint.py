"""Where the LLM proposer sends its prompts: any OpenAI-compatible chat endpoint (a hosted model,
vLLM, Ollama, llama.cpp's server), named by flags or the usual environment variables."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Final

from p2p_tamp.language.schemas import FORMS

#: `LlmSettings.output`: one form of the schemas module, or the first the endpoint accepts.
OUTPUTS: Final = ("auto", *FORMS)


class EndpointNotConfigured(ValueError):
    """No base URL or model: the LLM proposer cannot run (the CLI says so and exits 2)."""


@dataclass(frozen=True)
class LlmSettings:
    """An endpoint and how to query it. timeout: seconds per HTTP call; retries: further tries
    after a 429 or 5xx answer (or a timeout), waiting backoff·2^k s before try k+1;
    candidates: task plans asked for (the paper's N); temperature and seed go to the endpoint;
    output: how answers are constrained (`language.schemas.FORMS`: "json_schema",
    "json_object" or "text"), or "auto": the first of them the endpoint accepts."""

    base_url: str
    model: str
    api_key: str = "none"  # local servers take any key; the client insists on one
    timeout: float = 60.0
    retries: int = 3
    backoff: float = 1.0
    candidates: int = 5
    temperature: float = 0.0
    seed: int | None = 0
    output: str = "auto"

    def __post_init__(self) -> None:
        if not self.base_url:
            raise EndpointNotConfigured("llm: no endpoint base URL")
        if not self.model:
            raise EndpointNotConfigured("llm: no model name")
        if self.timeout <= 0:
            raise ValueError(f"llm timeout: must be positive, got {self.timeout}")
        if self.retries < 0:
            raise ValueError(f"llm retries: must be at least 0, got {self.retries}")
        if self.backoff < 0:
            raise ValueError(f"llm backoff: must be at least 0, got {self.backoff}")
        if self.candidates < 1:
            raise ValueError(f"llm candidates: must be at least 1, got {self.candidates}")
        if not 0 <= self.temperature <= 2:
            raise ValueError(f"llm temperature: must be in [0, 2], got {self.temperature}")
        if self.output not in OUTPUTS:
            raise ValueError(
                f"llm output: must be one of {', '.join(OUTPUTS)}, got {self.output!r}"
            )

    @classmethod
    def from_env(
        cls,
        base_url: str | None = None,
        model: str | None = None,
        api_key: str | None = None,
        environ: Mapping[str, str] | None = None,
        **options: float | int | str | None,
    ) -> LlmSettings:
        """Flags first, then OPENAI_BASE_URL, P2P_LLM_MODEL (or OPENAI_MODEL) and
        OPENAI_API_KEY. Raises EndpointNotConfigured naming what is missing."""
        env = os.environ if environ is None else environ
        url = base_url or env.get("OPENAI_BASE_URL", "")
        name = model or env.get("P2P_LLM_MODEL") or env.get("OPENAI_MODEL", "")
        missing = [
            what
            for what, value in (
                ("a base URL (--llm-base-url or OPENAI_BASE_URL)", url),
                ("a model (--llm-model or P2P_LLM_MODEL)", name),
            )
            if not value
        ]
        if missing:
            raise EndpointNotConfigured("the llm proposer needs " + " and ".join(missing))
        key = api_key or env.get("OPENAI_API_KEY") or "none"
        return cls(url, name, key, **options)  # type: ignore[arg-type]


def describe_endpoint(settings: LlmSettings, timeout: float = 10.0) -> str:
    """One line for a report: the model asked for, the endpoint, and the models it lists (with
    their owner, which names the server: "me" for llama-cpp-python, "vllm", "library" for
    Ollama), or why it listed none."""
    import openai

    where = f"llm: model {settings.model!r} at {settings.base_url}"
    try:
        with openai.OpenAI(
            base_url=settings.base_url, api_key=settings.api_key, timeout=timeout, max_retries=0
        ) as api:
            listed = [f"{m.id} (owned by {m.owned_by})" for m in api.models.list()]
    except openai.OpenAIError as error:
        return f"{where}; it did not list its models: {' '.join(str(error).split())[:160]}"
    return f"{where}, which lists {', '.join(listed) or 'no model'}"
