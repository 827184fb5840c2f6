"""Marked blocks of the docs: the text between ``<!-- name:start -->`` and ``<!-- name:end -->``.

The generated tables of README.md and docs/ live in such blocks. The table
generators (``msea_drake.doc_tables``, ``msea_drake.robot_tables``) read and
rewrite them with these two functions; plain text, no import of the package.
"""

import re


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:start -->", f"<!-- {name}:end -->"


def marked_block(text: str, name: str) -> str:
    """The text between ``<!-- name:start -->`` and ``<!-- name:end -->`` (stripped).

    Raises:
        ValueError: if the markers are missing.
    """
    start, end = _markers(name)
    match = re.search(re.escape(start) + r"\n(.*?)\n?" + re.escape(end), text, re.DOTALL)
    if match is None:
        raise ValueError(f"no block {name!r}: the markers {start} ... {end} are missing")
    return match.group(1).strip("\n")


def replace_marked_block(text: str, name: str, block: str) -> str:
    """``text`` with the named block replaced by ``block``.

    Raises:
        ValueError: if the markers are missing.
    """
    marked_block(text, name)  # raises without markers
    start, end = _markers(name)
    pattern = re.escape(start) + r".*?" + re.escape(end)
    return re.sub(pattern, lambda _: f"{start}\n{block}\n{end}", text, count=1, flags=re.DOTALL)
