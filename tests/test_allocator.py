import subprocess
import sys
import textwrap

import pytest

from p2p_tamp.allocator import keep_freed_memory

# The encoder frees its intermediates after every chunk of clouds; with glibc's defaults the
# next chunk faults much of that memory in again from the OS.
_CHURN = textwrap.dedent(
    """
    import resource, sys, torch
    from p2p_tamp.allocator import keep_freed_memory
    from p2p_tamp.model.config import ModelConfig
    from p2p_tamp.model.encoder import PointConvEncoder
    if sys.argv[1] == "keep":
        assert keep_freed_memory()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    encoder = PointConvEncoder(ModelConfig()).eval()
    points = torch.rand(4 * encoder.chunk_size, 128, 3) * 0.1
    with torch.inference_mode():
        for _ in range(2):
            encoder(points)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(4):
            encoder(points)
    print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
    """
)


def _faults(mode: str) -> int:
    result = subprocess.run(
        [sys.executable, "-c", _CHURN, mode], capture_output=True, text=True, check=True
    )
    return int(result.stdout)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc only")
def test_kept_memory_is_reused_without_page_faults() -> None:
    default, kept = _faults("default"), _faults("keep")
    assert default > 10_000
    assert kept < default / 20


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc only")
def test_keep_freed_memory_applies_on_glibc_and_is_idempotent() -> None:
    assert keep_freed_memory() is True
    assert keep_freed_memory() is True
