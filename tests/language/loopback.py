"""A real OpenAI-compatible chat endpoint on 127.0.0.1 with scripted replies, for tests.

    with Loopback([Reply("Goals: [...]"), Reply(status=500)]) as server:
        settings = LlmSettings(server.url, "scripted")
        ...
        server.requests  # the JSON bodies received, in order

`POST /v1/chat/completions` answers with the next scripted Reply (then `default`, if given,
else a 500 saying the script ran out): a chat.completion JSON object wrapping `content`, or
an OpenAI-style error body for other statuses, or `body` / `raw` as given, after `delay`
seconds. Runs a stdlib ThreadingHTTPServer on port 0 in a daemon thread.
"""

from __future__ import annotations

import itertools
import json
import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from types import TracebackType
from typing import Any

CHAT_PATH = "/v1/chat/completions"
MODELS_PATH = "/v1/models"


@dataclass(frozen=True)
class Reply:
    """One scripted answer. content: the assistant's text (status 200); body: a JSON value sent
    instead; raw: a text body sent as is; delay: seconds to wait before answering."""

    content: str = ""
    status: int = 200
    body: Any = None
    raw: str | None = None
    delay: float = 0.0


def completion(content: str, model: str, number: int) -> dict[str, Any]:
    """A chat.completion object as OpenAI's API returns it."""
    prompt_tokens, completion_tokens = 10, max(1, len(content.split()))
    return {
        "id": f"chatcmpl-loopback-{number}",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": model,
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": content},
                "finish_reason": "stop",
                "logprobs": None,
            }
        ],
        "usage": {
            "prompt_tokens": prompt_tokens,
            "completion_tokens": completion_tokens,
            "total_tokens": prompt_tokens + completion_tokens,
        },
    }


def error_body(status: int, message: str) -> dict[str, Any]:
    kind = "rate_limit_error" if status == 429 else "server_error" if status >= 500 else "invalid"
    return {"error": {"message": message, "type": kind, "param": None, "code": None}}


class Loopback:
    """The server; a context manager (start on enter, stop on exit)."""

    def __init__(self, replies: Iterable[Reply] = (), default: Reply | None = None) -> None:
        self.default = default
        self.requests: list[dict[str, Any]] = []
        self.paths: list[str] = []
        self._replies: deque[Reply] = deque(replies)
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._numbers = itertools.count(1)
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), self._handler())
        self._server.daemon_threads = True
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)

    @property
    def url(self) -> str:
        """The base URL an OpenAI client is given (it appends /chat/completions)."""
        host, port = self._server.server_address[:2]
        return f"http://{host!s}:{port}/v1"

    def script(self, *replies: Reply) -> None:
        """Queue more replies."""
        with self._lock:
            self._replies.extend(replies)

    def _next(self, body: dict[str, Any], path: str) -> Reply:
        with self._lock:
            self.requests.append(body)
            self.paths.append(path)
            if self._replies:
                return self._replies.popleft()
        if self.default is not None:
            return self.default
        return Reply(status=500, body=error_body(500, "loopback: no scripted reply left"))

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, format: str, *args: Any) -> None:
                pass  # no request log on stderr

            def _send(self, status: int, data: bytes, kind: str) -> None:
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", kind)
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (timed out) before the delayed reply

            def do_GET(self) -> None:  # the model list, as OpenAI's API gives it
                if self.path.rstrip("/") != MODELS_PATH:
                    data = json.dumps(error_body(404, f"no route {self.path}")).encode()
                    self._send(404, data, "application/json")
                    return
                entry = {"id": "scripted", "object": "model", "created": 0, "owned_by": "loopback"}
                data = json.dumps({"object": "list", "data": [entry]}).encode()
                self._send(200, data, "application/json")

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length") or 0)
                text = self.rfile.read(length).decode("utf-8", "replace")
                try:
                    body = json.loads(text)
                except json.JSONDecodeError:
                    body = {"_raw": text}
                if self.path.rstrip("/") != CHAT_PATH:
                    data = json.dumps(error_body(404, f"no route {self.path}")).encode()
                    self._send(404, data, "application/json")
                    return
                reply = server._next(body, self.path)
                if reply.delay and server._stopping.wait(reply.delay):
                    return  # shutting down
                if reply.raw is not None:
                    self._send(reply.status, reply.raw.encode(), "text/plain")
                    return
                value = reply.body
                if value is None:
                    model = str(body.get("model", "scripted"))
                    value = (
                        completion(reply.content, model, next(server._numbers))
                        if reply.status == 200
                        else error_body(reply.status, f"scripted http {reply.status}")
                    )
                self._send(reply.status, json.dumps(value).encode(), "application/json")

        return Handler

    def __enter__(self) -> Loopback:
        self._thread.start()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self._stopping.set()
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)
