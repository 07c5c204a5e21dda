"""The repository explains itself: no tracked text file points at a document or a tracker it does not
hold, and every pointer into the model (its path, a comma and a section) names one of its headings.

A contract outside the repository, or a tracker's item number, means nothing to a reader of
the repository; docs/model.md is where the model is written down, and other files point at its
sections by their headings, so renaming a heading must fail here until its pointers follow.
"""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODEL = "docs/model.md"
# Spelt in two pieces, so that this file does not name them itself.
OUTSIDE_DOCUMENT = re.compile(r"\b" + "S" + "PEC" + r"\b")
TRACKER_NUMBER = re.compile(r"\b[Ii]ssues? #?\d")
POINTER = re.compile(re.escape(MODEL) + r", (?:section )?\"?")


def tracked_text_files() -> dict[str, str]:
    """Every file git tracks that is UTF-8 text without NUL bytes, by its path."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    files = {}
    for name in listed.decode().split("\0"):
        path = ROOT / name
        if not name or not path.is_file():
            continue
        raw = path.read_bytes()
        if b"\0" in raw:
            continue
        try:
            files[name] = raw.decode("utf-8")
        except UnicodeDecodeError:
            continue
    return files


def headings(model: str) -> list[str]:
    """The section names of the model: its Markdown headings."""
    return [m.group(1).strip() for m in re.finditer(r"^#+ (.+)$", model, re.MULTILINE)]


def joined(text: str) -> str:
    """The text with each line break (and a comment's leading #) as one space, so wrapped pointers read whole."""
    return re.sub(r"[ \t]*\n[ \t]*(?:#+[ \t]*)?", " ", text)


def without_model_names(text: str, sections: list[str]) -> str:
    """`text` with docs/model.md's section names taken out, so that a heading may use any word it needs."""
    for name in sorted(sections, key=len, reverse=True):
        text = text.replace(name, "")
    return text


def stray_names(text: str, sections: list[str]) -> list[str]:
    """The outside documents and tracker numbers `text` names, one entry per line that does."""
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        rest = without_model_names(line, sections)
        hits = OUTSIDE_DOCUMENT.findall(rest) + TRACKER_NUMBER.findall(rest)
        if hits:
            found.append(f"line {number}: {line.strip()[:100]}")
    return found


def broken_pointers(text: str, sections: list[str]) -> list[str]:
    """The pointers into the model in `text` (MODEL, a comma, X) whose X starts with none of `sections`."""
    text = joined(text)
    broken = []
    for m in POINTER.finditer(text):
        rest = text[m.end():]
        if not any(rest.startswith(s) and not rest[len(s):len(s) + 1].isalnum() for s in sections):
            broken.append(text[m.start():m.end() + 40])
    return broken


def test_the_scanners_find_what_they_look_for():
    sections = ["The look-ahead", "Equation 1"]
    assert stray_names("a\nas " + "S" + "PEC section 4 says\nb", sections) == ["line 2: as " + "S" + "PEC section 4 says"]
    assert stray_names("the " + "iss" + "ue 12 goal; " + "Iss" + "ues #9", sections) != []
    assert stray_names("spec.py, AgentSpec, an issue of its own, tiss" + "ue 3", sections) == []
    ok = "see (docs/model.md, The look-ahead) and docs/model.md,\n# Equation 1."
    assert broken_pointers(ok, sections) == []
    assert broken_pointers(MODEL + ", The lookahead", sections) == [MODEL + ", The lookahead"]
    assert broken_pointers(MODEL + ", Equation 12", sections) != []


def test_no_tracked_file_names_an_outside_document_or_a_tracker_number():
    files = tracked_text_files()
    sections = headings(files[MODEL])
    found = {name: lines for name, text in files.items() if (lines := stray_names(text, sections))}
    assert not found, found


def test_every_pointer_into_the_model_names_one_of_its_sections():
    files = tracked_text_files()
    sections = headings(files[MODEL])
    assert len(sections) > 10
    broken = {name: found for name, text in files.items() if (found := broken_pointers(text, sections))}
    assert not broken, f"{broken}; the sections are: {sections}"
    # The model's sections are pointed at from the code they describe.
    pointed = {s for text in files.values() for s in sections if f"{MODEL}, {s}" in joined(text)}
    assert {"The episode loop", "The look-ahead", "select_robot", "The battery and the docks", "Equation 1",
            "The evaluation protocol", "The MCAP record schema", "The planners"} <= pointed
