"""From clouds to a symbolic state: encode once, decode relations, threshold them into facts."""

from p2p_tamp.detect.detector import Detection, FactDiff, compare_facts, detect

__all__ = ["Detection", "FactDiff", "compare_facts", "detect"]
