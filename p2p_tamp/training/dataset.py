"""Load a generated transition dataset (p2p_tamp.data shards) as one TransitionBatch."""

from __future__ import annotations

from pathlib import Path

from p2p_tamp.data.shards import ShardError, read_dataset
from p2p_tamp.training.batch import TransitionBatch

#: Shard arrays that are bookkeeping, or labels of the extent and interpenetration decoders
#: alone (p2p_tamp.training.extent, .interpenetration), not the RD model's inputs or labels.
_NOT_TRAINED_ON = ("stable", "names", "boxes_t", "boxes_t1", "overlap")


def load_transitions(directory: Path | str, skip_corrupt: bool = False) -> TransitionBatch:
    """All transitions of a `kind = transitions` dataset; ShardError names what does not match."""
    manifest, arrays = read_dataset(directory, skip_corrupt=skip_corrupt)
    if manifest.kind != "transitions":
        raise ShardError(
            f"{directory}: holds {manifest.kind} (horizon {manifest.settings.get('horizon')}); "
            "training needs single-step transitions (p2p generate without --horizon)"
        )
    try:
        return TransitionBatch.from_numpy(
            {k: v for k, v in arrays.items() if k not in _NOT_TRAINED_ON}
        )
    except (ValueError, TypeError) as error:
        raise ShardError(f"{directory}: {error}") from None
