"""Goals from plain text: a deterministic, grammar-based parser (no LLM).

``parse_goal("take the cup out of the drawer, then shut it", vocabulary)`` gives
``on(cup_1, table) ∧ closed(drawer_1)``. The text is lower-cased, contractions are expanded
("don't" → "do not"), loosely written names are fixed ("cup 1", "cup #1", "cup number 1" →
``cup_1``) and politeness ("please", "could you", "for me", "thanks") is dropped. It is then cut
into clauses at sentence punctuation, at ordering words ("then", "after that", "finally", "also")
and at "and" / "," / "but" when a new clause (a verb, a negation, "make sure", "the drawer shut")
follows; each clause is one of the forms of :data:`ACCEPTED_FORMS`. The goal is the set of the
clauses' facts: ordering words only join clauses, since a goal is a conjunction of facts that hold
together at the end, not a sequence.

Rules the parser applies (each is tested):

* Delivery surface. Fetching ("bring me X", "retrieve X", "get X out of the bowl") means
  ``on(X, table)``: the table is where the robot hands things over. That fact is a default: an
  explicit placement of X elsewhere in the text ("take X out of the bowl and put it in the bin")
  replaces it; two explicit placements of one object are an error.
* Shelf rule. "the shelf" (and "shelves", "cupboard") is the lowest shelf when the scene has
  several: it is the packing surface of the benchmark, and ``shelf_high`` is the ceiling above it
  that constrains what fits. "high / top / upper shelf" names the other one.
* Containers. A placement onto a container (a bin, a drawer, a bowl: the problem's ``container``
  facts) is ``inside``, as the domain's Place gives; onto another surface it is ``on``; onto a
  movable object that is not a container it is an error. "throw away X" goes into the bin.
* Colours. An object's colour is the palette name nearest to its RGB (alpha ignored): a name's
  distance is the CIE76 difference (Euclidean in CIELAB, D65) to the nearest of its prototype
  shades (:data:`PALETTE`). "the red cup" matches the cups whose nearest name is red; when none
  is, the cups whose second-nearest name is red (people name muted colours differently).
* References. Names ("cup_1"), classes ("the cup"; "the cups" = every cup), generic words
  ("everything", "all", "objects", "things", "items") for every movable object, colours, sizes
  ("the small cup"), positions ("the box at the back", "the cup on the left"), counts ("both
  boxes", "the two cups") and "except". Classes are kept exact: a mug is not a cup. A singular
  reference that matches several objects, or a count that does not match, is an error naming the
  candidates.
* Descriptive extras. Where an object is ("the box in the bowl", "from the drawer", "off the
  shelf") and what hides it ("behind the cups", "blocked by the mug") narrow a reference, read
  from the scene's geometry; an extra that would leave nothing is ignored, never an error.
* Negation. "don't leave the drawer open" is ``closed(drawer)``; every other negative ("don't put
  anything on the high shelf", "never touch the mug", "nothing on the table") is an error: the
  domain's goals are conjunctions of facts and cannot say what must not be.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Final

from p2p_tamp.sim.environment import environment_parts
from p2p_tamp.sim.geometry import OBJECT_CLASSES
from p2p_tamp.sim.scene import Scene
from p2p_tamp.symbolic.records import Fact, Goal

if TYPE_CHECKING:  # the planner package is slow to import and parsing text does not need it
    from p2p_tamp.planner.problem import PlanningProblem

#: Named colours, each with a few prototypes (sRGB 0..1): the plain, light and dark shades and
#: common kinds (sky blue, steel blue, forest green, lavender, tan...) of the xkcd colour survey.
#: The objects' colours are random and mostly muted: one saturated prototype per name would call
#: most of them grey.
PALETTE: Final[dict[str, tuple[tuple[float, float, float], ...]]] = {
    "red": ((0.898, 0.0, 0.0), (0.518, 0.0, 0.0), (1.0, 0.28, 0.3), (0.75, 0.0, 0.1)),
    "orange": ((0.976, 0.451, 0.024), (0.992, 0.667, 0.282), (0.776, 0.318, 0.008)),
    "yellow": ((1.0, 1.0, 0.078), (1.0, 1.0, 0.478), (0.835, 0.714, 0.039)),
    "green": (
        (0.082, 0.69, 0.102),
        (0.588, 0.976, 0.482),
        (0.012, 0.208, 0.0),
        (0.431, 0.459, 0.055),
        (0.624, 0.996, 0.69),
        (0.325, 0.988, 0.631),
        (0.02, 0.286, 0.027),
        (0.133, 0.545, 0.133),
    ),
    "blue": (
        (0.012, 0.263, 0.875),
        (0.584, 0.816, 0.988),
        (0.459, 0.733, 0.992),
        (0.0, 0.012, 0.357),
        (0.353, 0.49, 0.604),
    ),
    "purple": (
        (0.494, 0.118, 0.612),
        (0.702, 0.435, 0.965),
        (0.78, 0.624, 0.937),
        (0.604, 0.055, 0.918),
        (0.208, 0.024, 0.243),
    ),
    "pink": (
        (1.0, 0.506, 0.753),
        (1.0, 0.82, 0.875),
        (1.0, 0.008, 0.553),
        (0.761, 0.0, 0.471),
        (0.835, 0.541, 0.58),
    ),
    "brown": ((0.396, 0.216, 0.0), (0.678, 0.506, 0.314), (0.204, 0.11, 0.008)),
    "beige": ((0.902, 0.855, 0.651), (0.82, 0.698, 0.435), (0.667, 0.651, 0.384)),
    "white": ((1.0, 1.0, 1.0),),
    "grey": ((0.573, 0.584, 0.569), (0.847, 0.863, 0.839), (0.212, 0.216, 0.216)),
    "black": ((0.0, 0.0, 0.0),),
}
#: Other words for the palette's colours.
COLOUR_SYNONYMS: Final[dict[str, str]] = {
    "gray": "grey",
    "violet": "purple",
    "lilac": "purple",
    "lavender": "purple",
    "magenta": "pink",
    "fuchsia": "pink",
    "crimson": "red",
    "scarlet": "red",
    "navy": "blue",
    "tan": "beige",
    "cream": "beige",
    "gold": "yellow",
    "golden": "yellow",
    "lime": "green",
}

#: Examples of every form the parser reads; error messages list them.
ACCEPTED_FORMS: Final = (
    "put <objects> on|in <place>: 'put all the cups on the low shelf', 'put the mug in the bowl'",
    "bring|get|fetch|retrieve|hand me <objects>: 'fetch the red cup', 'get the box out of the bowl'",
    "throw away <objects>: 'throw the mug in the bin'",
    "open|close <drawer>: 'close the drawer', 'leave the drawer open', "
    "'don't leave the drawer open'",
    "empty <container>: 'empty the bowl onto the table'",
    "<objects> should be on|in <place>: 'everything should be on the bottom shelf'",
    "clauses joined by 'and', ',', 'then': 'take the cup out of the drawer, then close it'",
)


def _words(text: str) -> frozenset[str]:
    return frozenset(text.split())


def _alternatives(text: str) -> tuple[str, ...]:
    return tuple(text.split("|"))


def _phrases(text: str) -> tuple[tuple[str, ...], ...]:
    """ "a b|c" → (("a", "b"), ("c",))."""
    return tuple(tuple(p.split()) for p in text.split("|"))


_STATES: Final = {"closed": "closed", "shut": "closed", "open": "opened", "opened": "opened"}
_OTHER_STATE: Final = {"closed": "opened", "opened": "closed"}

# Verbs by what they ask for (base forms; _base_verb undoes inflection).
_PLACE_VERBS: Final = _words(
    "put place set move pack store stack stow arrange shelve load transfer deposit position "
    "relocate drop leave lay stand return keep insert tuck slot"
)
_FETCH_VERBS: Final = _words(
    "take bring get carry fetch retrieve grab hand give pass remove extract pull lift pick "
    "collect deliver"
)
_TOSS_VERBS: Final = _words("throw toss chuck dump discard trash bin junk")
_DRAWER_VERBS: Final = {"open": "opened", "close": "closed", "shut": "closed"}
_STATE_VERBS: Final = _words("leave keep have get push pull slide make let")
_EMPTY_VERBS: Final = frozenset({"empty", "unload"})
_ALL_VERBS: Final = (
    _PLACE_VERBS | _FETCH_VERBS | _TOSS_VERBS | set(_DRAWER_VERBS) | _STATE_VERBS | _EMPTY_VERBS
)
_MULTIWORD_VERBS: Final = (
    (("get", "rid", "of"), "discard"),
    (("dispose", "of"), "discard"),
    (("pick", "up"), "pick"),
    (("clear", "out"), "empty"),
    (("i", "would", "like"), "want"),
    (("i", "would", "love"), "want"),
    (("i", "want"), "want"),
    (("i", "need"), "want"),
    (("i", "will", "have"), "want"),
    (("can", "i", "have"), "want"),
    (("could", "i", "have"), "want"),
    (("may", "i", "have"), "want"),
)
_IRREGULAR: Final = {
    "took": "take",
    "taken": "take",
    "got": "get",
    "gotten": "get",
    "brought": "bring",
    "threw": "throw",
    "thrown": "throw",
    "kept": "keep",
    "gave": "give",
    "given": "give",
}
_PARTICLES: Final = frozenset({"up", "out", "down", "back", "over", "away"})
#: Words of a passive or state clause between its subject and its place ("needs to go", "moved").
_AUX: Final = _words(
    "is are be being been should must will would can could need needs has have had to end ends "
    "up stay stays remain remains go goes belong belongs come comes down back get gets left kept "
    "placed put moved brought returned carried taken set stored packed stacked sitting sit sits "
    "lie lies lying rests resting standing stand stands located now all over away out "
    "finally"
)

_LEAD_FILLERS: Final = _phrases(
    "please|kindly|now|first|firstly|then|next|finally|lastly|also|and|so|ok|okay|hey|"
    "robot|just|go ahead and|would you mind|could you|can you|would you|will you|"
    "you should|you need to|you must|i want you to|i would like you to|i need you to|"
    "i would like to ask you to|try to|make sure to|be sure to|remember to|"
    "do not forget to|to start|to begin|start by|begin by|your task is to|the task is to|"
    "let us|lets|before anything else|first of all|to begin with|go and|go"
)
_ANYWHERE_FILLERS: Final = _phrases(
    "please|thanks|thank you|for me|to me|over here|right here|here|right now|now|"
    "at the end|in the end|when you are done|when you are finished|when done|"
    "when finished|once done|once finished|behind you|as well|too|again|carefully|gently|"
    "quickly|afterwards|afterward|if you can|if possible|for now|straight away|right away|"
    "at once"
)
_BOUNDARIES: Final = _phrases(
    "and then|then|and after that|after that|after which|and finally|finally|and lastly|"
    "lastly|and also|also|once that is done|when that is done"
)
_SOFT_JOINS: Final = frozenset({",", "and", "&", "but", "while", "with", "plus"})
_MAKE_SURE: Final = _phrases(
    "make sure that|make sure|ensure that|ensure|see that|check that|be sure that"
)
_NEGATIONS: Final = frozenset({"not", "never", "avoid", "without", "dont"})
_NEGATIVE_REFS: Final = frozenset({"nothing", "none", "no", "neither", "nor"})

# Prepositions that introduce a destination: directional ones for verbs whose object may instead
# be described by where it is ("get the cup in the bowl"), all of them for placing verbs.
_DIRECTIONAL: Final = _phrases("on top of|on to|in to|onto|into|to")
_ALL_PREPS: Final = (*_DIRECTIONAL, *_phrases("inside of|inside|within|atop|on|in"))

_DETERMINERS: Final = _words("the a an my your our this that these those some any of whole")
_NUMBERS: Final = {
    **{w: n for n, w in enumerate(("one", "two", "three", "four", "five", "six"), 1)},
    **{str(n): n for n in range(1, 9)},
}
_TONES: Final = _words("dark light pale bright deep medium coloured colored vivid pastel shiny")
_SIZES: Final = {
    **dict.fromkeys(("small", "smaller", "smallest", "little", "tiny"), "small"),
    **dict.fromkeys(("big", "bigger", "biggest", "large", "larger", "largest", "huge"), "big"),
    **dict.fromkeys(("tall", "taller", "tallest"), "tall"),
    **dict.fromkeys(("short", "shorter", "shortest"), "short"),
}
#: Heads that stand for any movable object, to whether they are plural.
_GENERIC_HEADS: Final = {
    **dict.fromkeys(("object", "thing", "item", "one"), False),
    **dict.fromkeys(("objects", "things", "items", "ones"), True),
}
_WHOLE: Final = frozenset({"everything", "anything", "all", "stuff", "others", "rest"})
#: Pronouns for the objects named last, to the count they imply.
_PRONOUNS: Final[dict[tuple[str, ...], int | None]] = {
    **dict.fromkeys(_phrases("it|them|they|those|these|this|that|all of them|them all"), None),
    ("each", "of", "them"): None,
    **dict.fromkeys(_phrases("both of them|both"), 2),
}
_EXCEPT: Final = _phrases(
    "except for|except|excluding|but|other than|apart from|aside from|besides|not including"
)
_LIST_JOINS: Final = _phrases("as well as|along with|together with|,|and|&|plus")
#: Words inside a reference's description that carry nothing ("the box that is sitting in ...").
_QUALIFIER_SKIP: Final = _words(
    "that which is are currently sitting lying resting located placed standing kept stored right "
    "just there now still out"
)
_LOCATION_PREPS: Final = _phrases(
    "out of|out from|from inside of|from inside|from within|from on top of|from on|"
    "from in|from|off of|off|inside of|inside|within|in|on top of|on|atop"
)
#: "behind X" (x is farther from the camera than every X) and "in front of X".
_RELATIONS: Final = (
    *(
        (p, 1.0)
        for p in _phrases(
            "out from behind|from behind|hidden behind|hidden by|stuck behind|trapped behind|"
            "blocked in by|blocked by|obstructed by|covered by|in back of|behind"
        )
    ),
    *((p, -1.0) for p in _phrases("in front of|blocking")),
)
#: Positions that pick the extreme candidate: (phrase, axis, sign); the camera looks along +y.
_EXTREMES: Final = tuple(
    (tuple(p.split()), axis, sign)
    for group, axis, sign in (
        (
            "at the very back|at the back|in the back|at the rear|in the rear|furthest back|"
            "farthest back|furthest away|farthest away|furthest|farthest|at back|in back",
            1,
            1.0,
        ),
        (
            "at the very front|at the front|in the front|in front|nearest to you|closest to you|"
            "nearest to me|closest to me|nearest|closest|at front",
            1,
            -1.0,
        ),
        (
            "on the far left|on the left|to the left|at the left|furthest left|farthest left",
            0,
            -1.0,
        ),
        (
            "on the far right|on the right|to the right|at the right|furthest right|farthest right",
            0,
            1.0,
        ),
    )
    for p in group.split("|")
)
_EXTREME_ADJECTIVES: Final = {
    "leftmost": (0, -1.0),
    "rightmost": (0, 1.0),
    "frontmost": (1, -1.0),
    "backmost": (1, 1.0),
    "rearmost": (1, 1.0),
}
_BACK_OF: Final = (("the", "very", "back", "of"), ("the", "back", "of"), ("back", "of"))
#: Candidates within this of the extreme one tie (m).
_TIE: Final = 0.01
#: Words dropped from a place's phrase; and what "of the cupboard" may follow.
_PLACE_SKIP: Final = frozenset({"the", "a", "an", "my", "your", "very"})
_CUPBOARD_WORDS: Final = frozenset({"cupboard", "shelves", "shelving", "cabinet", "unit", "rack"})

# Phrases (articles dropped) that name the fixed parts, by class.
_SHELF_WORDS: Final = _alternatives("shelf|shelves|cupboard|shelving|shelf unit|cupboard shelf")
_LOW_SHELF_WORDS: Final = _alternatives(
    "low shelf|lower shelf|lowest shelf|bottom shelf|bottommost shelf|shelf at bottom|"
    "shelf on bottom|bottom"
)
_HIGH_SHELF_WORDS: Final = _alternatives(
    "high shelf|higher shelf|highest shelf|top shelf|topmost shelf|upper shelf|uppermost shelf|"
    "shelf at top|shelf on top|top"
)
_PART_WORDS: Final[dict[str, tuple[str, ...]]] = {
    "table": _alternatives("table|tabletop|table top|counter|countertop|worktop"),
    "drawer": _alternatives("drawer|cabinet drawer|drawer of cabinet|cabinet"),
    "bin": _alternatives(
        "bin|trash|trash can|trashcan|trash bin|garbage|garbage can|garbage bin|rubbish|"
        "rubbish bin|waste bin|wastebasket|waste basket|dustbin|litter bin"
    ),
}

_CONTRACTIONS: Final = (
    (r"\bcan't\b", "can not"),
    (r"\bwon't\b", "will not"),
    (r"\bdont\b", "do not"),
    (r"n't\b", " not"),
    (r"'s\b", " is"),
    (r"'d\b", " would"),
    (r"'ll\b", " will"),
    (r"'re\b", " are"),
    (r"'ve\b", " have"),
    (r"'m\b", " am"),
)
_LOOSE_NAME: Final = re.compile(r"\b([a-z]+)(?:\s*#\s*|\s+(?:number|no\.?|nr\.?)\s*|[\s-]*)(\d+)\b")
_NAME: Final = re.compile(r"[a-z]+_\d+")
_TOKEN: Final = re.compile(r"[a-z][a-z0-9_]*|\d+|[,.;:!?&]")
_HARD_STOPS: Final = frozenset({".", ";", ":", "!", "?"})
#: How far above a surface's top a resting object's bottom may be (m), as the problems' :init.
_SUPPORT_GAP: Final = 0.02
#: How far above a drawer tray's top an object still counts as inside it (m), as the problems'.
_DRAWER_REACH: Final = 0.14


class GoalTextError(ValueError):
    """Text that gives no goal: the message names the phrase and, for a reference, the candidates
    (``candidates``); for a clause it cannot read, it lists :data:`ACCEPTED_FORMS`."""

    def __init__(self, message: str, phrase: str = "", candidates: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.phrase = phrase
        self.candidates = tuple(candidates)

    def __reduce__(self) -> tuple[type[GoalTextError], tuple[str, str, tuple[str, ...]]]:
        # Raised in sweep / evaluate workers: the default pickling would drop phrase and candidates.
        return type(self), (str(self), self.phrase, self.candidates)


@dataclass(frozen=True)
class ObjectRef:
    """What a sentence can call one object of the scene.

    ``type`` is the PDDL type (movable, fixed, drawer, bin); ``cls`` the class word (cup, mug,
    box, bowl, shelf, table, drawer, bin...); ``colour`` and ``second_colour`` the nearest and
    next palette names ("" for fixed parts); ``words`` the phrases, articles dropped, that name a
    fixed part ("low shelf", "bottom shelf", "trash can"; a movable object is named by ``name``
    and class). ``container``: placing into it gives ``inside``. ``location``: the part or
    container the object rests on or in, read from the scene ("" if none); ``position`` (centre,
    world, m: the camera looks along +y) and ``size`` serve positions and sizes.
    """

    name: str
    type: str
    cls: str
    colour: str = ""
    words: tuple[str, ...] = ()
    container: bool = False
    location: str = ""
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    second_colour: str = ""

    def describe(self) -> str:
        """ "cup_1 (red cup)", for messages."""
        what = " ".join(w for w in (self.colour, self.cls) if w)
        return f"{self.name} ({what})" if what and what != self.name else self.name


@dataclass(frozen=True)
class SceneVocabulary:
    """The objects a goal's text can name, movable objects and fixed parts."""

    objects: tuple[ObjectRef, ...]

    @classmethod
    def from_problem(cls, problem: PlanningProblem, scene: Scene) -> SceneVocabulary:
        """From the task's objects and types, its ``container`` facts (static, not geometry) and
        `scene`'s objects (classes, colours, poses) and environment parts."""
        types = problem.task.objects()
        containers = {
            f.args[0] for f in problem.static_facts() if f.predicate == "container" and f.args
        }
        containers |= {n for n, t in types.items() if t in ("bin", "drawer")}
        scene_objects = {o.name: o for o in scene.objects}
        parts = {p.name: p for p in environment_parts(scene.environment)}
        locations = scene_locations(scene, containers)
        shelves = sorted(
            (n for n, p in parts.items() if p.cls == "shelf" and n in types),
            key=lambda n: parts[n].origin[2],
        )
        refs = []
        for name, kind in types.items():
            if kind == "movable":
                obj = scene_objects.get(name)
                if obj is None:  # a PDDL object the scene lacks: named, never described
                    refs.append(ObjectRef(name, kind, name.rsplit("_", 1)[0]))
                    continue
                ranked = nearest_colours(obj.color[:3])
                refs.append(
                    ObjectRef(
                        name,
                        kind,
                        obj.cls,
                        colour=ranked[0],
                        container=name in containers,
                        location=locations.get(name, ""),
                        position=obj.position,
                        size=obj.size,
                        second_colour=ranked[1],
                    )
                )
                continue
            part = parts.get(name)
            part_cls = part.cls if part is not None else (kind if kind != "fixed" else name)
            words: tuple[str, ...] = (name, name.replace("_", " "), *_PART_WORDS.get(part_cls, ()))
            if part_cls == "shelf" and len(shelves) > 1:
                if name == shelves[0]:  # the shelf rule: plain "shelf" is the lowest
                    words += _LOW_SHELF_WORDS + _SHELF_WORDS
                elif name == shelves[-1]:
                    words += _HIGH_SHELF_WORDS
            elif part_cls == "shelf":
                words += _SHELF_WORDS
            refs.append(
                ObjectRef(
                    name,
                    kind,
                    part_cls,
                    words=words,
                    container=name in containers,
                    position=part.origin if part is not None else (0.0, 0.0, 0.0),
                    size=part.size if part is not None else (0.0, 0.0, 0.0),
                )
            )
        return cls(tuple(refs))

    def ref(self, name: str) -> ObjectRef:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    @property
    def movables(self) -> tuple[ObjectRef, ...]:
        return tuple(o for o in self.objects if o.type == "movable")

    @property
    def names(self) -> frozenset[str]:
        return frozenset(o.name for o in self.objects)


def _lab(rgb: Sequence[float]) -> tuple[float, float, float]:
    """CIELAB (D65) of an sRGB colour with channels in 0..1."""

    def linear(c: float) -> float:
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4

    r, g, b = (linear(min(max(float(c), 0.0), 1.0)) for c in rgb[:3])
    x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047
    y = 0.2126 * r + 0.7152 * g + 0.0722 * b
    z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883

    def f(t: float) -> float:
        return t ** (1 / 3) if t > (6 / 29) ** 3 else t / (3 * (6 / 29) ** 2) + 4 / 29

    fx, fy, fz = f(x), f(y), f(z)
    return (116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz))


_PALETTE_LAB: Final = {name: tuple(_lab(c) for c in shades) for name, shades in PALETTE.items()}


def nearest_colours(rgb: Sequence[float]) -> tuple[str, ...]:
    """Palette names by distance from ``rgb``, nearest first: a name's distance is the CIE76
    colour difference (Euclidean in CIELAB, D65) to the nearest of its prototypes."""
    lab = _lab(rgb)
    distance = {n: min(math.dist(lab, c) for c in shades) for n, shades in _PALETTE_LAB.items()}
    return tuple(sorted(distance, key=lambda n: distance[n]))


def scene_locations(scene: Scene, containers: Iterable[str]) -> dict[str, str]:
    """For each movable object, the container object, drawer or surface it is in or on ("" if
    none), from the scene's poses by the benchmark's own tests: inside a container object when
    its centre is over the container's footprint and its bottom between the container's bottom and
    top; inside the drawer when over the (opened) tray and its bottom within the tray's height plus
    14 cm; on a shelf or the table when over it and its bottom within 2 cm of its top."""
    containers = set(containers)
    env = scene.environment
    opening = env.cabinet.opening if env.cabinet is not None else 0.0
    parts = [p for p in environment_parts(env) if p.cls in ("table", "shelf", "drawer")]
    # Drawers first: an object in the drawer is also above the table.
    parts.sort(key=lambda p: p.cls != "drawer")
    out: dict[str, str] = {}
    for o in scene.objects:
        x, y, z = o.position
        bottom = z - o.size[2] / 2
        where = ""
        for c in scene.objects:
            if c.name == o.name or c.name not in containers:
                continue
            r = max(c.size[:2]) / 2
            c_bottom = c.position[2] - c.size[2] / 2
            over = abs(x - c.position[0]) <= r and abs(y - c.position[1]) <= r
            if over and c_bottom - 0.01 <= bottom <= c_bottom + c.size[2]:
                where = c.name
        for p in () if where else parts:
            px, py, pz = p.origin
            if p.cls == "drawer":
                py -= opening  # the tray slides towards -y as the drawer opens
            if abs(x - px) > p.size[0] / 2 or abs(y - py) > p.size[1] / 2:
                continue
            top = pz + p.size[2] / 2
            if p.cls == "drawer":
                held = pz - p.size[2] / 2 - 0.01 <= bottom <= top + _DRAWER_REACH
            else:
                held = abs(bottom - top) <= _SUPPORT_GAP
            if held:
                where = p.name
                break
        out[o.name] = where
    return out


def _tokens(text: str, names: frozenset[str]) -> list[str]:
    """Lower-case word and punctuation tokens, contractions expanded, loose names fixed."""
    text = text.lower().replace("’", "'").replace("‘", "'")
    for pattern, replacement in _CONTRACTIONS:
        text = re.sub(pattern, replacement, text)

    def name(match: re.Match[str]) -> str:
        candidate = f"{match[1]}_{match[2]}"
        return candidate if candidate in names else match[0]

    text = _LOOSE_NAME.sub(name, text)
    return _TOKEN.findall(text)


def _at(tokens: Sequence[str], i: int, phrase: Sequence[str]) -> bool:
    return tuple(tokens[i : i + len(phrase)]) == tuple(phrase)


def _match(tokens: Sequence[str], i: int, phrases: Iterable[Sequence[str]]) -> int:
    """Length of the longest of ``phrases`` at ``tokens[i]``, 0 if none."""
    return max((len(p) for p in phrases if _at(tokens, i, p)), default=0)


def _strip_lead(tokens: list[str]) -> list[str]:
    while tokens and (n := _match(tokens, 0, _LEAD_FILLERS)):
        tokens = tokens[n:]
    return tokens


def _remove(tokens: list[str], phrases: Iterable[Sequence[str]]) -> list[str]:
    phrases = tuple(phrases)
    out: list[str] = []
    i = 0
    while i < len(tokens):
        n = _match(tokens, i, phrases)
        if n:
            i += n
        else:
            out.append(tokens[i])
            i += 1
    return out


def _strip_trailing(tokens: list[str], words: frozenset[str]) -> list[str]:
    while tokens and tokens[-1] in words:
        tokens = tokens[:-1]
    return tokens


def _objects_tail(tokens: list[str]) -> list[str]:
    """Drop what may trail objects before their place ("the box back", "the mug and the mesh
    moved", "the cup up"), but not the ends of positions ("at the back", "on the left")."""
    while tokens and tokens[-1] in _AUX | _PARTICLES:
        if tokens[-1] in ("back", "left") and tokens[-2:-1] in (["the"], ["very"], ["far"]):
            break
        tokens = tokens[:-1]
    return tokens


def _base_verb(word: str) -> str | None:
    """The base form of a verb this parser knows ("putting" → "put", "took" → "take")."""
    if word in _ALL_VERBS:
        return word
    if word in _IRREGULAR:
        return _IRREGULAR[word]
    stems: list[str] = []
    if word.endswith("ing"):
        stems += [word[:-3], word[:-3] + "e", word[:-4]]
    if word.endswith("ed"):
        stems += [word[:-2], word[:-1], word[:-3]]
    if word.endswith("es"):
        stems.append(word[:-2])
    if word.endswith("s"):
        stems.append(word[:-1])
    return next((s for s in stems if s in _ALL_VERBS), None)


def _forms_error(clause: str, why: str = "") -> GoalTextError:
    forms = "\n  ".join(ACCEPTED_FORMS)
    reason = f" ({why})" if why else ""
    return GoalTextError(
        f'cannot read "{clause}" as a goal{reason}; accepted forms:\n  {forms}', clause
    )


def _inexpressible(clause: str, hint: str = "") -> GoalTextError:
    extra = f"; {hint}" if hint else ""
    return GoalTextError(
        f'cannot express "{clause}": the domain\'s goals are conjunctions of facts that must hold '
        f"at the end, so they cannot say what must not be or must not happen{extra}",
        clause,
    )


@dataclass(frozen=True)
class _Filter:
    """A description that narrows a reference: where it is ("in"), what it is behind or in front
    of ("relation", sign +1 behind), or which extreme it is ("extreme", along axis, by sign)."""

    kind: str
    places: frozenset[str] = frozenset()
    refs: tuple[_Spec, ...] = ()
    axis: int = 1
    sign: float = 1.0


@dataclass(frozen=True)
class _Spec:
    """A parsed (not yet resolved) reference to movable objects."""

    phrase: str
    pronoun: bool = False
    name: str = ""
    cls: str = ""  # "" = any movable object
    generic: bool = False  # everything, objects, things, ...
    colours: tuple[str, ...] = ()
    plural: bool = False
    count: int | None = None
    other: bool = False  # "the other cups", "everything else", "the rest"
    size: str = ""
    filters: tuple[_Filter, ...] = ()


@dataclass
class _Parse:
    """The state of one call of parse_goal (no state outlives it)."""

    vocabulary: SceneVocabulary
    placed: dict[str, Fact] = field(default_factory=dict)  # explicit placements, by object
    delivered: dict[str, Fact] = field(default_factory=dict)  # default on(x, table), by object
    states: dict[str, Fact] = field(default_factory=dict)  # opened/closed, by drawer
    last_objects: tuple[str, ...] = ()
    mentioned: set[str] = field(default_factory=set)
    last_drawer: str = ""
    last_place: ObjectRef | None = None
    clause_place: ObjectRef | None = None  # where the previous clause put objects, if it did

    # ---- classes of words -------------------------------------------------------------------

    def _classes(self) -> dict[str, tuple[str, bool]]:
        """Class words, singular and plural, to (class, plural)."""
        out: dict[str, tuple[str, bool]] = {}
        for c in {*OBJECT_CLASSES, *(o.cls for o in self.vocabulary.movables)}:
            out[c] = (c, False)
            out[c + ("es" if c.endswith(("s", "x", "sh", "ch")) else "s")] = (c, True)
        return out

    # ---- clauses ----------------------------------------------------------------------------

    def clauses(self, tokens: list[str]) -> list[list[str]]:
        chunks: list[list[str]] = [[]]
        i = 0
        while i < len(tokens):
            n = _match(tokens, i, _BOUNDARIES)
            if tokens[i] in _HARD_STOPS or n:
                chunks.append([])
                i += max(n, 1)
                continue
            chunks[-1].append(tokens[i])
            i += 1
        out: list[list[str]] = []
        for chunk in chunks:
            start = 0
            for j, t in enumerate(chunk):
                if j > start and t in _SOFT_JOINS and self._starts_clause(chunk[j + 1 :], t):
                    out.append(chunk[start:j])
                    start = j + 1
            out.append(chunk[start:])
        return [c for c in out if c]

    def _starts_clause(self, tokens: list[str], join: str) -> bool:
        while tokens and tokens[0] in _SOFT_JOINS:
            tokens = tokens[1:]
        rest = _strip_lead(tokens)
        if not rest:
            return False
        if join != "with":
            if rest[0] in ("do", *_NEGATIONS) or _match(rest, 0, _MAKE_SURE):
                return True
            if rest[0] in _ALL_VERBS or _match(rest, 0, [p for p, _ in _MULTIWORD_VERBS]):
                return True
        # "..., and the drawer shut", "with the drawer closed"
        ends = [k for k, t in enumerate(rest) if t in _STATES]
        return any(self._drawer_state(rest[: k + 1], quiet=True) for k in ends)

    def clause(self, tokens: list[str]) -> None:
        place, self.clause_place = self.clause_place, None
        while tokens and tokens[0] in _SOFT_JOINS:
            tokens = tokens[1:]
        while tokens and tokens[-1] in _SOFT_JOINS:
            tokens = tokens[:-1]
        tokens = _remove(_strip_lead(tokens), _ANYWHERE_FILLERS)
        tokens = _strip_trailing(_strip_lead(tokens), _words("after later"))  # "close it after"
        if not tokens:
            return
        text = " ".join(tokens)
        if tokens[:2] == ["do", "not"] or tokens[0] in _NEGATIONS:
            self._negated(tokens[2:] if tokens[0] == "do" else tokens[1:], text)
            return
        if n := _match(tokens, 0, _MAKE_SURE):
            self._statement(tokens[n:], text, None)
            return
        verb, rest = self._verb(tokens)
        if verb is None:
            self._statement(tokens, text, place)
            return
        if verb in _STATE_VERBS and (state := self._drawer_state(rest, quiet=True)):
            self._state(*state)
            return
        if verb == "keep" and ("off" in rest or "away" in rest):
            raise _inexpressible(text, "say where it should be instead")
        if verb in _DRAWER_VERBS:
            self._open_close(verb, rest, text)
        elif verb in _EMPTY_VERBS:
            self._empty(rest, text)
        elif verb in _TOSS_VERBS or verb == "discard":
            self._place(rest, _ALL_PREPS, text, default=("bin",))
        elif verb in _PLACE_VERBS:
            default = ("shelf",) if verb in ("shelve", "pack") else None
            self._place(rest, _ALL_PREPS, text, default=default)
        elif verb == "want":
            self._place(rest, _ALL_PREPS, text, fetch=True)
        else:
            self._place(rest, _DIRECTIONAL, text, fetch=True)

    def _verb(self, tokens: list[str]) -> tuple[str | None, list[str]]:
        """The clause's verb (base form) and what follows it, "me" and particles dropped."""
        verb: str | None = None
        rest = tokens
        for phrase, base in _MULTIWORD_VERBS:
            if _at(tokens, 0, phrase):
                verb, rest = base, tokens[len(phrase) :]
                break
        else:
            verb = _base_verb(tokens[0])
            rest = tokens[1:]
        if verb is None:
            return None, tokens
        if rest[:1] == ["me"]:
            rest = rest[1:]
        while rest and rest[0] in _PARTICLES and rest[1:2] not in (["of"], ["from"]):
            rest = rest[1:]
        return verb, rest

    def _negated(self, rest: list[str], text: str) -> None:
        rest = [t for t in rest if t != "ever"]
        verb, after = self._verb(rest) if rest else (None, rest)
        if verb in ("leave", "keep", "let", "have") and (state := self._drawer_state(after)):
            self._state(state[0], _OTHER_STATE[state[1]])
            return
        hint = ""
        if verb in _DRAWER_VERBS:
            hint = "for an end state say 'leave the drawer open' or 'leave the drawer closed'"
        raise _inexpressible(text, hint)

    def _statement(self, tokens: list[str], text: str, previous: ObjectRef | None) -> None:
        """A clause with no verb of its own: "the drawer should be closed", "everything on the
        low shelf", "the cups need to go onto the bottom shelf", a bare "the red cup" (fetch
        it), or, after a placement, objects that share its place ("put the cups on the shelf,
        then the mugs")."""
        if not tokens:
            raise _forms_error(text)
        if state := self._drawer_state(tokens):
            self._state(*state)
            return
        if previous is not None and not self._groups(tokens, _ALL_PREPS):
            self._put(self._objects(tokens, text, exclude=frozenset({previous.name})), previous)
            self.clause_place = previous
            return
        self._place(tokens, _ALL_PREPS, text, fetch=True)

    # ---- facts ------------------------------------------------------------------------------

    def _state(self, drawer: str, predicate: str) -> None:
        fact = Fact(predicate, (drawer,))
        old = self.states.get(drawer)
        if old is not None and old != fact:
            raise GoalTextError(
                f"{drawer} cannot end both {old.predicate} and {predicate}: the goal's facts "
                "hold together at the end",
                drawer,
            )
        self.states[drawer] = fact

    def _put(self, names: Iterable[str], place: ObjectRef) -> None:
        for name in names:
            fact = self._placement(name, place)
            old = self.placed.get(name)
            if old is not None and old != fact:
                raise GoalTextError(
                    f"{name} cannot end both {old} and {fact}: the goal's facts hold together at "
                    "the end",
                    name,
                )
            self.placed[name] = fact
        self.last_place = place

    def _placement(self, name: str, place: ObjectRef) -> Fact:
        if name == place.name:
            raise GoalTextError(f"cannot put {name} on or in itself", name)
        if place.container:
            return Fact("inside", (name, place.name))
        if place.type == "movable":
            raise GoalTextError(
                f"cannot put {name} on {place.describe()}: it is a movable object, not a surface "
                "or a container",
                place.name,
            )
        return Fact("on", (name, place.name))

    def _deliver(self, names: Iterable[str], text: str) -> None:
        tables = [o for o in self.vocabulary.objects if o.cls == "table"]
        if len(tables) != 1:
            raise GoalTextError(
                f'"{text}" asks for objects to be brought, but the scene has no single table to '
                "bring them to",
                text,
            )
        for name in names:
            self.delivered[name] = self._placement(name, tables[0])

    def goal(self, text: str) -> Goal:
        facts = set(self.placed.values()) | set(self.states.values())
        facts |= {f for n, f in self.delivered.items() if n not in self.placed}
        if not facts:
            raise _forms_error(text, "it asks for nothing")
        for fact in facts:
            self._check(fact)
        return Goal.of(facts)

    def _check(self, fact: Fact) -> None:
        """Every fact must be one the domain can make true (a guard on this module's logic)."""
        refs = [self.vocabulary.ref(a) for a in fact.args]
        if fact.predicate in ("opened", "closed"):
            ok = refs[0].type == "drawer"
        elif fact.predicate == "inside":
            ok = refs[0].type == "movable" and refs[1].container
        else:
            ok = refs[0].type == "movable" and refs[1].type == "fixed" and not refs[1].container
        if not ok:
            raise GoalTextError(f"{fact} is not a fact the domain can make true", str(fact))

    # ---- clause forms -----------------------------------------------------------------------

    def _open_close(self, verb: str, rest: list[str], text: str) -> None:
        rest = [t for t in rest if t != "up"]
        drawer = self._drawer_ref(rest) if rest else self._the_drawer()
        if drawer is None:
            raise GoalTextError(
                f'"{text}": only a drawer opens and closes, and "{" ".join(rest) or verb}" is not '
                "one in this scene",
                " ".join(rest),
            )
        self._state(drawer, _DRAWER_VERBS[verb])

    def _empty(self, rest: list[str], text: str) -> None:
        split = self._split_place(rest, _ALL_PREPS)
        what, dest = split if split is not None else (rest, None)
        container = self._place_ref(what)
        if container is None or not container.container:
            raise _forms_error(text, "only a container can be emptied")
        names = [o.name for o in self.vocabulary.movables if o.location == container.name]
        if not names:
            raise GoalTextError(f'"{text}": nothing is in {container.name}', container.name)
        self.last_objects = tuple(names)
        self.mentioned.update(names)
        if dest is None:
            self._deliver(names, text)
        else:
            self._put(names, dest)

    def _place(
        self,
        tokens: list[str],
        preps: Sequence[Sequence[str]],
        text: str,
        default: tuple[str, ...] | None = None,
        fetch: bool = False,
    ) -> None:
        """Objects to a place ("the cups on the low shelf"), several such groups ("the cups on
        the shelf and the box in the bin"), or, with no place, to ``default`` or (``fetch``) to
        the table."""
        groups = self._groups(tokens, preps)
        if not groups and default is not None:
            place = self._place_ref(list(default))
            if place is not None:
                groups = [(tokens, place)]
        if groups:
            for what, place in groups:
                names = self._objects(what, text, exclude=frozenset({place.name}))
                self._put(names, place)
            self.clause_place = groups[-1][1]
            return
        if not fetch:
            raise _forms_error(text, "it does not say where")
        self._deliver(self._objects(tokens, text), text)

    def _groups(
        self, tokens: list[str], preps: Sequence[Sequence[str]]
    ) -> list[tuple[list[str], ObjectRef]]:
        """Split "A on P, B in Q" into (A, P), (B, Q): a group ends where what was read so far
        ends with a place; objects after the last place share it ("the cup on the shelf and the
        mug")."""
        groups: list[tuple[list[str], ObjectRef]] = []
        current: list[str] = []
        i = 0
        while i < len(tokens):
            n = _match(tokens, i, _LIST_JOINS)
            if n and current:
                split = self._split_place(current, preps, groups[-1][1] if groups else None)
                if split is not None:
                    groups.append(split)
                    current = []
                    i += n
                    continue
            current.extend(tokens[i : i + max(n, 1)])
            i += max(n, 1)
        if current:
            split = self._split_place(current, preps, groups[-1][1] if groups else None)
            if split is not None:
                groups.append(split)
            elif groups:
                what, place = groups[-1]
                groups[-1] = ([*what, "and", *current], place)
        return groups

    def _split_place(
        self, tokens: list[str], preps: Sequence[Sequence[str]], there: ObjectRef | None = None
    ) -> tuple[list[str], ObjectRef] | None:
        """(objects, place) at the rightmost preposition whose tail names a place; "there" is
        ``there`` or the last place named."""
        there = there or self.last_place
        if len(tokens) > 1 and tokens[-1] == "there" and there is not None:
            return tokens[:-1], there
        for i in range(len(tokens) - 1, 0, -1):
            n = _match(tokens, i, preps)
            if n and i + n < len(tokens):
                place = self._place_ref(tokens[i + n :])
                if place is not None:
                    return _objects_tail(tokens[:i]), place
        return None

    # ---- places -----------------------------------------------------------------------------

    def _place_ref(self, tokens: list[str]) -> ObjectRef | None:
        """The one part or object a phrase names as a place, None if it is not a place phrase;
        GoalTextError if it names no object or several."""
        words = [t for t in tokens if t not in _PLACE_SKIP]
        if (
            len(words) > 2
            and words[-2] in ("of", "in", "inside")
            and words[-1] in _CUPBOARD_WORDS
            and words[:-2] != []
        ):
            words = words[:-2]
        if not words:
            return None
        if words == ["there"]:
            return self.last_place
        phrase = " ".join(words)
        parts = [o for o in self.vocabulary.objects if phrase in o.words]
        if len(parts) > 1:
            names = [o.name for o in parts]
            raise GoalTextError(f'"{phrase}" could be {", ".join(names)}: say which', phrase, names)
        if parts:
            place = parts[0]
        else:
            spec = self._parse_ref(tokens)
            if spec is None:
                return None
            found = self._resolve(spec)
            if len(found) != 1:
                raise GoalTextError(
                    f'"{spec.phrase}" is a place for several objects: {", ".join(found)}',
                    spec.phrase,
                    found,
                )
            place = self.vocabulary.ref(found[0])
        if place.type == "drawer":
            self.last_drawer = place.name
        return place

    def _the_drawer(self) -> str | None:
        if self.last_drawer:
            return self.last_drawer
        drawers = [o.name for o in self.vocabulary.objects if o.type == "drawer"]
        return drawers[0] if len(drawers) == 1 else None

    def _drawer_ref(self, tokens: list[str], quiet: bool = False) -> str | None:
        words = [t for t in tokens if t not in _PLACE_SKIP]
        if words in (["it"], ["that"], ["this"]):
            return self._the_drawer()
        try:
            place = self._place_ref(tokens)
        except GoalTextError:
            if quiet:
                return None
            raise
        return place.name if place is not None and place.type == "drawer" else None

    def _drawer_state(self, tokens: list[str], quiet: bool = False) -> tuple[str, str] | None:
        """(drawer, opened|closed) of "the drawer (should be) closed", "it open"."""
        if len(tokens) < 2 or tokens[-1] not in _STATES:
            return None
        head = _strip_trailing(tokens[:-1], _AUX)
        drawer = self._drawer_ref(head, quiet) if head else None
        return (drawer, _STATES[tokens[-1]]) if drawer else None

    # ---- object references ------------------------------------------------------------------

    def _objects(
        self, tokens: list[str], text: str, exclude: frozenset[str] = frozenset()
    ) -> tuple[str, ...]:
        """The movable objects a list names ("the mug and the red cup", "everything except the
        bowl"); ``exclude``: left out of generic words (the place itself)."""
        tokens = _objects_tail(tokens)
        if not tokens:
            raise _forms_error(text, "it does not say which objects")
        if "or" in tokens:
            phrase = " ".join(tokens)
            raise GoalTextError(
                f'cannot express "{phrase}": the domain\'s goals are conjunctions of facts, with '
                'no "or"; name the objects you mean',
                phrase,
            )
        cut = next(
            ((i, n) for i in range(1, len(tokens)) if (n := _match(tokens, i, _EXCEPT))), None
        )
        if cut is not None:
            keep = self._parse_refs(tokens[: cut[0]])
            drop = self._parse_refs(tokens[cut[0] + cut[1] :])
        else:
            keep, drop = self._parse_refs(tokens), []
        if keep is None or drop is None:
            phrase = " ".join(tokens)
            fixed = self._place_ref_quiet(tokens)
            if fixed is not None and fixed.type != "movable":
                raise GoalTextError(
                    f'"{phrase}" is {fixed.name}, a fixed part of the scene: only movable objects '
                    "move",
                    phrase,
                )
            raise _forms_error(text, f'"{phrase}" names no objects this parser can read')
        names: list[str] = []
        for spec in keep:
            names.extend(n for n in self._resolve(spec, exclude=exclude) if n not in names)
        dropped = {n for spec in drop for n in self._resolve(spec)}
        names = [n for n in names if n not in dropped]
        if not names:
            phrase = " ".join(tokens)
            raise GoalTextError(f'"{phrase}" leaves no objects', phrase)
        self.last_objects = tuple(names)
        self.mentioned.update(names)
        return tuple(names)

    def _place_ref_quiet(self, tokens: list[str]) -> ObjectRef | None:
        try:
            return self._place_ref(tokens)
        except GoalTextError:
            return None

    def _parse_refs(self, tokens: list[str]) -> list[_Spec] | None:
        """A list of references; a relation takes the rest of the list as what it relates to
        ("the cup behind the box and the cylinder")."""
        items: list[list[str]] = [[]]
        i = 0
        related = False
        while i < len(tokens):
            related |= any(_at(tokens, i, p) for p, _ in _RELATIONS)
            n = 0 if related else _match(tokens, i, _LIST_JOINS)
            if n:
                items.append([])
                i += n
            else:
                items[-1].append(tokens[i])
                i += 1
        specs = [self._parse_ref(item) for item in items if item]
        if not specs or any(s is None for s in specs):
            return None
        return [s for s in specs if s is not None]

    def _parse_ref(self, tokens: list[str]) -> _Spec | None:
        """One reference, or None if its words are not a reference this parser reads."""
        if not tokens:
            return None
        phrase = " ".join(tokens)
        if tokens[0] in _NEGATIVE_REFS:
            raise _inexpressible(phrase)
        if tuple(tokens) in _PRONOUNS:
            return _Spec(phrase, pronoun=True, count=_PRONOUNS[tuple(tokens)])
        classes = self._classes()
        plural, count, other, generic, quantified = False, None, False, False, False
        i = 0
        while i < len(tokens):
            t = tokens[i]
            if t in _DETERMINERS:
                plural |= t in ("these", "those")
            elif t in ("all", "every", "each"):
                quantified = plural = True
            elif t == "both":
                count, plural = 2, True
            elif t in _NUMBERS and t != "one":  # "one" is a head: "the blue one"
                count = _NUMBERS[t]
                plural = count > 1
            elif t in ("other", "remaining"):
                other = True
            else:
                break
            i += 1
        colours: list[str] = []
        size = ""
        filters: list[_Filter] = []
        while i < len(tokens):
            t = tokens[i]
            if t in PALETTE or t in COLOUR_SYNONYMS:
                colours.append(COLOUR_SYNONYMS.get(t, t))
            elif t in _SIZES:
                size = _SIZES[t]
            elif t in _EXTREME_ADJECTIVES:
                axis, sign = _EXTREME_ADJECTIVES[t]
                filters.append(_Filter("extreme", axis=axis, sign=sign))
            elif t in ("other", "remaining"):
                other = True
            elif t not in _TONES:
                break
            i += 1
        name, cls = "", ""
        head = tokens[i] if i < len(tokens) else None
        if head is None:
            if not (quantified and not colours and count is None):
                return None
            generic = True  # "all"
        elif head in self.vocabulary.names or _NAME.fullmatch(head):
            if head in self.vocabulary.names and self.vocabulary.ref(head).type != "movable":
                return None
            name = head  # an unknown name is an object the scene lacks, not unreadable words
            i += 1
        elif head in classes:
            cls, many = classes[head]
            plural |= many
            i += 1
            if i < len(tokens) and tokens[i] in _GENERIC_HEADS:  # "mesh object"
                plural |= _GENERIC_HEADS[tokens[i]]
                i += 1
        elif head in _GENERIC_HEADS:
            generic = True
            plural |= _GENERIC_HEADS[head]
            i += 1
        elif head in _WHOLE:
            generic = plural = True
            other |= head in ("others", "rest")
            i += 1
        else:
            return None
        if i < len(tokens) and tokens[i] in ("else", "remaining"):
            other = True
            i += 1
        more = self._parse_qualifiers(tokens[i:], colours)
        if more is None:
            return None
        return _Spec(
            phrase,
            name=name,
            cls=cls,
            generic=generic,
            colours=tuple(colours),
            plural=plural or quantified,
            count=count,
            other=other,
            size=size,
            filters=(*filters, *more),
        )

    def _parse_qualifiers(self, tokens: list[str], colours: list[str]) -> list[_Filter] | None:
        """What follows a reference's head: "in the bowl", "behind the cups", "at the back of the
        shelf", "that is red". None if some words are none of these."""
        filters: list[_Filter] = []
        i = 0
        while i < len(tokens):
            t = tokens[i]
            relation = next(((p, s) for p, s in _RELATIONS if _at(tokens, i, p)), None)
            if relation is not None:
                specs = self._parse_refs(tokens[i + len(relation[0]) :])
                if specs is None:
                    return None
                filters.append(_Filter("relation", refs=tuple(specs), sign=relation[1]))
                return filters
            extreme = next(((p, a, s) for p, a, s in _EXTREMES if _at(tokens, i, p)), None)
            if extreme is not None:
                filters.append(_Filter("extreme", axis=extreme[1], sign=extreme[2]))
                i += len(extreme[0])
                if _at(tokens, i, ("of",)):  # "at the back of the shelf"
                    i += 1
                    n = self._location(tokens[i:], filters)
                    if n is None:
                        return None
                    i += n
                continue
            n = _match(tokens, i, _LOCATION_PREPS)
            if n:
                after = tokens[i + n :]
                back = _match(after, 0, _BACK_OF)
                if back:  # "from the back of the bottom shelf"
                    filters.append(_Filter("extreme", axis=1, sign=1.0))
                    after = after[back:]
                    n += back
                m = self._location(after, filters)
                if m is None:
                    return None
                i += n + m
                continue
            if t in PALETTE or t in COLOUR_SYNONYMS:  # "the cup that is red"
                colours.append(COLOUR_SYNONYMS.get(t, t))
            elif t not in _QUALIFIER_SKIP and t not in _TONES:
                return None
            i += 1
        return filters

    def _location(self, tokens: list[str], filters: list[_Filter]) -> int | None:
        """Read the longest leading place of ``tokens`` into an "in" filter; its length."""
        for k in range(len(tokens), 0, -1):
            try:
                place = self._place_ref(tokens[:k])
            except GoalTextError:
                # a place that names nothing or several: a description never fails a reference
                filters.append(_Filter("in"))
                return k
            if place is not None:
                filters.append(_Filter("in", places=frozenset({place.name})))
                return k
        return None

    def _resolve(
        self,
        spec: _Spec,
        exclude: frozenset[str] = frozenset(),
        relative: bool = False,
    ) -> tuple[str, ...]:
        """The objects a reference names; GoalTextError naming the phrase and the candidates
        when it names none, or several where it says one (or a count that does not match)."""
        movables = self.vocabulary.movables
        if spec.pronoun:
            if not self.last_objects:
                raise GoalTextError(f'"{spec.phrase}" refers to nothing named before', spec.phrase)
            found = list(self.last_objects)
        elif spec.name:
            found = [spec.name] if spec.name in self.vocabulary.names else []
        else:
            cands = [o for o in movables if not spec.cls or o.cls == spec.cls]
            if spec.generic:
                cands = [o for o in cands if o.name not in exclude]
            if spec.other:
                # in a relation ("behind the others") each candidate is compared with all the
                # objects but itself; elsewhere "other" means not named before
                cands = [o for o in cands if relative or o.name not in self.mentioned]
            for colour in spec.colours:
                cands = [o for o in cands if o.colour == colour] or [
                    o for o in cands if o.second_colour == colour
                ]
            cands = self._narrow(spec, cands)
            found = [o.name for o in cands]
        if not found:
            scene = ", ".join(o.describe() for o in movables)
            raise GoalTextError(
                f'"{spec.phrase}" matches no object in the scene; its objects are: {scene}',
                spec.phrase,
                [o.name for o in movables],
            )
        described = ", ".join(self.vocabulary.ref(n).describe() for n in found)
        if spec.count is not None and len(found) != spec.count:
            raise GoalTextError(
                f'"{spec.phrase}" says {spec.count} but matches {len(found)}: {described}',
                spec.phrase,
                found,
            )
        if not (spec.plural or spec.generic or spec.pronoun) and len(found) > 1:
            raise GoalTextError(
                f'"{spec.phrase}" is ambiguous: it could be {described}; name one '
                f'(e.g. "{found[0]}") or say its colour',
                spec.phrase,
                found,
            )
        return tuple(found)

    def _narrow(self, spec: _Spec, cands: list[ObjectRef]) -> list[ObjectRef]:
        """Apply a reference's descriptions: where and behind what (leniently: one that would
        leave nothing is ignored), then extremes and sizes (which pick one)."""
        for f in spec.filters:
            if f.kind == "in" and f.places:
                kept = [o for o in cands if o.location in f.places]
            elif f.kind == "relation":
                try:
                    others = [
                        self.vocabulary.ref(n)
                        for s in f.refs
                        for n in self._resolve(s, relative=True)
                    ]
                except GoalTextError:
                    continue
                kept = [
                    o
                    for o in cands
                    if (rivals := [r for r in others if r.name != o.name])
                    and all(f.sign * (o.position[1] - r.position[1]) > 0 for r in rivals)
                ]
            else:
                continue
            cands = kept or cands
        single = not (spec.plural or spec.generic)
        for f in spec.filters:
            if f.kind == "extreme" and single and len(cands) > 1:
                best = max(f.sign * o.position[f.axis] for o in cands)
                cands = [o for o in cands if f.sign * o.position[f.axis] >= best - _TIE]
        if spec.size and len(cands) > 1:
            if not single:
                raise GoalTextError(
                    f'"{spec.phrase}": a size word picks one object, not several', spec.phrase
                )
            key = {
                "small": lambda o: -o.size[0] * o.size[1] * o.size[2],
                "big": lambda o: o.size[0] * o.size[1] * o.size[2],
                "tall": lambda o: o.size[2],
                "short": lambda o: -o.size[2],
            }[spec.size]
            cands = [max(cands, key=key)]
        return cands


def parse_goal(text: str, vocabulary: SceneVocabulary) -> Goal:
    """The goal that ``text`` asks for in the scene of ``vocabulary``; GoalTextError (naming the
    phrase, and the candidates of a reference) when it asks for none, an ambiguous one, or one
    the domain's conjunctive goals cannot express. Deterministic: the same text and vocabulary
    give the same goal."""
    tokens = _tokens(text, vocabulary.names)
    if not any(t not in _HARD_STOPS and t != "," for t in tokens):
        raise GoalTextError("the goal text is empty; " + _forms_error(text).args[0], text)
    parse = _Parse(vocabulary)
    for clause in parse.clauses(tokens):
        parse.clause(clause)
    return parse.goal(text.strip())


@dataclass(frozen=True)
class HeldoutFailure:
    """A phrasing the parser got wrong: ``got`` is the goal it gave, or None with ``error``."""

    text: str
    problem: str
    expected: Goal
    got: Goal | None
    error: str = ""


@dataclass(frozen=True)
class HeldoutReport:
    total: int
    correct: int
    failures: tuple[HeldoutFailure, ...]

    @property
    def accuracy(self) -> float:
        return self.correct / self.total if self.total else 0.0


def _problem_file(problem: str, root: Path) -> Path:
    """An entry's problem: relative to ``root`` or to its parent (``test/...`` under
    ``problems/test``), and a relative root to the working directory or to the repository."""
    repository = Path(__file__).resolve().parents[2]
    roots = [root] if root.is_absolute() else [root, repository / root]
    for base in roots:
        for candidate in (base / problem, base.parent / problem):
            if candidate.exists():
                return candidate
    return roots[0] / problem


def heldout_accuracy(
    path: Path | str, problems_root: Path | str = "problems/test"
) -> HeldoutReport:
    """Parse every phrasing of a held-out JSON file (a list of ``{"problem": "test/<family>/
    <name>.pddl", "text": ..., "goal": ["(on cup_1 table)", ...]}``, problem paths relative to
    ``problems/``) and count those whose goal is exactly the expected one."""
    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.planner.problem import load_planning_problem

    entries = json.loads(Path(path).read_text())
    root = Path(problems_root)
    failures: list[HeldoutFailure] = []
    vocabularies: dict[str, SceneVocabulary] = {}
    for entry in entries:
        problem = str(entry["problem"])
        if problem not in vocabularies:
            path = _problem_file(problem, root)
            vocabularies[problem] = SceneVocabulary.from_problem(
                load_planning_problem(path), load_problem_scene(path)
            )
        expected = Goal.of(Fact.parse(f) for f in entry["goal"])
        text = str(entry["text"])
        try:
            got = parse_goal(text, vocabularies[problem])
        except GoalTextError as error:
            failures.append(HeldoutFailure(text, problem, expected, None, str(error)))
            continue
        if got != expected:
            failures.append(HeldoutFailure(text, problem, expected, got))
    return HeldoutReport(len(entries), len(entries) - len(failures), tuple(failures))
