"""Drake's parser messages about a robot model, said again in the user's terms.

Drake parses an arm from a rewritten copy of its model file: a string (the
URDF without its ``world`` link, which Drake names ``<literal-string>.urdf``)
or a file in the cache (its meshes prepared, :mod:`msea_drake.robots.collision`
and :mod:`msea_drake.robots.visual_meshes`). Its warnings and errors then
name that copy and its line numbers, not the user's file. While a model is
parsed, :class:`ParserMessages` takes Drake's messages of that thread off
the ``drake`` logger and says them again, through this module's logger,
naming the model file (``robot.model``'s path) and, instead of a line of the
copy, the element the line is in (``joint 'joint1'``).

Messages that published arm models give and that change nothing here
(:data:`EXPECTED`: joint friction, gear ratios, transmissions on fixed joints,
ROS-only tags) are said as
one plain sentence per model and kind, naming every element concerned
(a published six-joint arm gave 7 identical friction warnings per parse,
at least two parses a run). Every sentence is said once per process: the arm
is parsed again for the controller's plant, the checks and every run of a
campaign.
"""

import logging
import re
import threading
from pathlib import Path
from typing import NamedTuple

_LOG = logging.getLogger(__name__)
_DRAKE_LOG = logging.getLogger("drake")
#: What this process has said already: (model path, sentence).
_SAID: set = set()

#: A Drake parser message: "<file>:<line>: warning|error: <text>".
_LOCATED = re.compile(
    r"^(?P<file>.+?):(?P<line>\d+): (?P<level>warning|error): (?P<text>.*)$", re.S
)
#: The elements a message is placed in (URDF and SDFormat), by name.
NAMED_ELEMENTS = ("joint", "link", "transmission", "frame", "gazebo")
#: An XML tag, a comment or a declaration, in order through the text.
_TAG = re.compile(
    r"<!--.*?-->|<[?!][^>]*>|<(?P<close>/?)(?P<tag>[\w:.-]+)(?P<attributes>[^>]*?)(?P<empty>/?)>",
    re.S,
)
_NAME = re.compile(r"\bname\s*=\s*[\"'](?P<name>[^\"']+)[\"']")


class Expected(NamedTuple):
    """A kind of parser message that is expected and harmless (module doc).

    Attributes:
        pattern: matches Drake's text (named groups fill ``sentence``).
        sentence: what is said instead, once per model; ``{elements}`` is
            the elements concerned ("joints joint1, joint2").
    """

    pattern: re.Pattern
    sentence: str


#: The expected, harmless parser messages and what is said for each.
EXPECTED = (
    Expected(
        re.compile(r"non-zero value for the 'friction' attribute"),
        "Drake does not model joint friction: the <dynamics friction> of {elements} is "
        "left out (their <dynamics damping> is simulated)",
    ),
    Expected(
        re.compile(r"mechanicalReduction element with a value"),
        "Drake leaves out gear ratios: the <mechanicalReduction> of {elements} is ignored "
        "(the controller commands the joints' torques, within the joints' effort limits, "
        "and no motor inertia is reflected to the joints)",
    ),
    Expected(
        re.compile(r"Skipping transmission since it's attached to a fixed joint"),
        "Drake skips a transmission on a fixed joint (nothing there to actuate): "
        "{elements} are left out",
    ),
    Expected(
        re.compile(
            r"The tag '(?P<tag>[^']+)' found as a child of '[^']+' is currently unsupported"
        ),
        "Drake does not read <{tag}> (ROS's settings, not the arm's dynamics): those of "
        "{elements} are ignored",
    ),
)


def enclosing_element(text: str, line: int) -> str | None:
    """The element (``joint 'joint1'``) that a 1-based line of ``text`` is in.

    The outermost open element of :data:`NAMED_ELEMENTS` with a name at
    the start of the line, else one that opens on the line (a line of a
    ``<dynamics>`` inside a joint is the joint's; of a ``<transmission>``'s
    ``<joint>`` child, the transmission's). None between elements.
    """
    lines = text.splitlines(keepends=True)
    if not 1 <= line <= len(lines):
        return None
    line_start = sum(len(item) for item in lines[: line - 1])
    line_end = line_start + len(lines[line - 1])
    stack: list[tuple[str, str | None]] = []
    for match in _TAG.finditer(text, 0, line_end):
        if match["tag"] is None:
            continue  # a comment or a declaration
        tag = match["tag"].rsplit(":", 1)[-1]
        if match.start() >= line_start:
            if match["close"]:
                continue
            named = _NAME.search(match["attributes"])
            stack.append((tag, named["name"] if named else None))
            continue
        if match["close"]:
            while stack and stack.pop()[0] != tag:
                pass
        elif not match["empty"]:
            named = _NAME.search(match["attributes"])
            stack.append((tag, named["name"] if named else None))
    for tag, name in stack:
        if tag in NAMED_ELEMENTS and name:
            return f"{tag} {name!r}"
    return None


def _plural(elements: list[str]) -> str:
    """``joint 'a'`` and ``joint 'b'`` -> ``joints a, b``; mixed kinds listed as they are."""
    kinds = {element.split(" ", 1)[0] for element in elements}
    if len(elements) > 1 and len(kinds) == 1:
        names = ", ".join(element.split(" ", 1)[1].strip("'") for element in elements)
        return f"{kinds.pop()}s {names}"
    return ", ".join(elements)


class ParserMessages:
    """Drake's messages of one parse of a model, said in the model's terms (module doc).

    Use::

        messages = ParserMessages(model_path, parsed_text)
        with messages:
            parser.AddModelsFromString(parsed_text, "urdf")
        # on a RuntimeError: messages.located(str(error)) names the model

    Args:
        model_path: the user's model file (what the messages name).
        parsed_text: the text Drake parses (its line numbers are the
            messages'), or None when it parses ``model_path`` itself.
    """

    def __init__(self, model_path: Path, parsed_text: str | None = None):
        self.model_path = Path(model_path)
        self._text = parsed_text if parsed_text is not None else self.model_path.read_text()
        self._records: list[logging.LogRecord] = []
        self._thread_ids: tuple[int, ...] = ()

    def filter(self, record: logging.LogRecord) -> bool:
        """Takes this thread's messages (False: not logged as Drake's); lets others pass."""
        # pydrake stamps its records with the native thread id.
        if record.thread in self._thread_ids:
            self._records.append(record)
            return False
        return True

    def __enter__(self) -> "ParserMessages":
        self._thread_ids = (threading.get_ident(), threading.get_native_id())
        _DRAKE_LOG.addFilter(self)
        return self

    def __exit__(self, *exc_info) -> None:
        _DRAKE_LOG.removeFilter(self)
        self.say()

    def _where(self, line: int) -> str:
        element = enclosing_element(self._text, line)
        return f" ({element})" if element else ""

    def located(self, message: str) -> str:
        """A message with Drake's "<file>:<line>:" prefixes replaced by the model and element."""

        def replace(match: re.Match) -> str:
            return f"{self.model_path}{self._where(int(match['line']))}: {match['level']}:"

        return re.sub(r"(?m)^\S.*?:(?P<line>\d+): (?P<level>warning|error):", replace, message)

    def sentences(self) -> list[tuple[int, str]]:
        """(logging level, sentence) for the captured messages, expected kinds merged."""
        merged: dict[str, list[str]] = {}
        said = []
        for record in self._records:
            message = record.getMessage()
            located = _LOCATED.match(message)
            text = located["text"].strip() if located else message
            element = enclosing_element(self._text, int(located["line"])) if located else None
            match = next(
                (found for found in (e.pattern.search(text) for e in EXPECTED) if found), None
            )
            if match is None:
                where = f" ({element})" if element else ""
                said.append((record.levelno, f"{self._named}{where}: {text}"))
                continue
            # Left to fill: {elements}, the same for every message of the kind.
            sentence = next(e for e in EXPECTED if e.pattern is match.re).sentence
            sentence = sentence.replace("{tag}", match.groupdict().get("tag") or "")
            elements = merged.setdefault(sentence, [])
            if element and element not in elements:
                elements.append(element)
        for sentence, elements in merged.items():
            listed = _plural(elements) if elements else "some elements"
            said.append((logging.WARNING, f"{self._named}: {sentence.format(elements=listed)}"))
        return said

    @property
    def _named(self) -> str:
        return f"robot.model {str(self.model_path)!r}"

    def say(self) -> None:
        """Logs each sentence that this process has not said yet."""
        for level, sentence in self.sentences():
            key = (str(self.model_path), sentence)
            if key in _SAID:
                continue
            _SAID.add(key)
            _LOG.log(level, sentence)
        self._records.clear()
