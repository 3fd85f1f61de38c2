"""The language tests' loopback endpoint, one per test."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.language.loopback import Loopback


@pytest.fixture
def server() -> Iterator[Loopback]:
    with Loopback() as running:
        yield running
