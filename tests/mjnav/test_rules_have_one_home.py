"""Every rule constant is written once, in ``mjnav/rules.py``: no other module of the env, the
agent or the viewer writes its literal again (comments and docstrings aside). A second copy is how
the field of view once had three homes (``fovy=90`` in the composer, ``tan = 1.0`` in the
visibility test, ``FOV_Y_DEG = 90.0`` in the viewer); changing one would not have moved the
others."""

from __future__ import annotations

import re
import tokenize

import pytest
from testpaths import REPO

#: What writing a rule's value again looks like in code (tokens joined by single spaces).
PATTERNS = {
    "field of view": r"\bfovy = \d|\bFOV\w* = |\btan\w* = 1\.0\b|radians \( (45|90) \)",
    "step length": r"\b(STEP|GRID) = 0\.25\b|\b0\.25 / math \. sqrt",
    "turn and look steps": r"\b(YAW_STEP|PITCH_STEP) = |\b(yaw|pitch)\w* [+-]= (45|30)\b",
    "pitch limits": r"\bPITCH_(MIN|MAX)\b[ ,\w]* = -? ?\d",
    "agent body": r"\b(AGENT_RADIUS|AGENT_HEIGHT|RADIUS) = \d?\.\d|\bEYE_HEIGHT = ",
    "visibility distance": r"\bVISIBILITY\w* = 1\.5|\bvisibility_distance = ",
    "step limits": r"\bDEFAULT_MAX_STEPS\b[^=]*= |\b(max_steps|step_limit|limit) = (100|200)\b",
}
HOME = REPO / "mjnav" / "rules.py"
#: Token types that are not code: comments and strings (f-strings too, from Python 3.12 on).
_TEXT = {tokenize.STRING, tokenize.COMMENT, tokenize.ENCODING} | {
    getattr(tokenize, name)
    for name in ("FSTRING_START", "FSTRING_MIDDLE", "FSTRING_END")
    if hasattr(tokenize, name)
}


def _code_lines(path):
    """The file's code, line by line, without comments and string literals."""
    lines: dict[int, list[str]] = {}
    with open(path, "rb") as f:
        for tok in tokenize.tokenize(f.readline):
            if tok.type in _TEXT:
                continue
            lines.setdefault(tok.start[0], []).append(tok.string)
    return {n: " ".join(t for t in toks if t.strip()) for n, toks in lines.items()}


def _copies(paths):
    found = []
    for path in paths:
        for n, line in _code_lines(path).items():
            found += [(path, n, rule) for rule, pat in PATTERNS.items() if re.search(pat, line)]
    return found


def test_no_rule_constant_is_written_outside_rules_py():
    paths = [p for d in ("mjnav", "agents", "viz") for p in sorted((REPO / d).rglob("*.py"))]
    copies = [(p.relative_to(REPO), n, r) for p, n, r in _copies(paths) if p != HOME]
    assert not copies, f"rule literals outside mjnav/rules.py: {copies}"


@pytest.mark.parametrize("rule", sorted(PATTERNS))
def test_the_home_holds_every_rule_and_the_check_sees_a_copy(tmp_path, rule):
    """The patterns find each rule in rules.py itself (so a copy of that line elsewhere would be
    found too), and the old copies of the field of view."""
    assert any(r == rule for _, _, r in _copies([HOME])), rule
    old = tmp_path / "old.py"
    old.write_text('cam = add("camera", fovy=90)\ntan = 1.0\nFOV_Y_DEG = 90.0\n')
    assert [n for _, n, r in _copies([old]) if r == "field of view"] == [1, 2, 3]
