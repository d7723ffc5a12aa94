"""Every ``docs/spec.md §N`` that the code, tests and docs cite names a section that exists, no
file of the repository points at a file outside it, and the README's guarantees cite real tests."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "docs" / "spec.md"
#: A citation: ``docs/spec.md §3``, ``docs/spec.md §3-§5`` (a range cites both ends).
CITE = re.compile(r"docs/spec\.md (§\d+(?:-§?\d+)?)")
#: The files whose text may cite the spec.
SOURCES = ("*.py", "*.md", "*.toml", "Makefile")


def _files() -> list[Path]:
    skip = {".venv", "runs", ".git", "build", "dist"}
    out = []
    for pattern in SOURCES:
        for p in ROOT.rglob(pattern):
            if not skip.intersection(p.relative_to(ROOT).parts):
                out.append(p)
    return sorted(set(out))


def _sections() -> set[int]:
    return {int(m) for m in re.findall(r"^## §(\d+) ", SPEC.read_text(), flags=re.M)}


def test_the_spec_has_its_seven_sections():
    assert _sections() == set(range(1, 8))


def test_every_cited_section_exists():
    sections = _sections()
    cited: dict[int, list[str]] = {}
    for p in _files():
        for m in CITE.finditer(p.read_text(errors="replace")):
            ends = [int(n) for n in re.findall(r"\d+", m.group(1))]
            for n in range(ends[0], ends[-1] + 1):
                cited.setdefault(n, []).append(str(p.relative_to(ROOT)))
    assert len(cited) >= 5, "the code cites the spec: the pattern no longer finds the citations"
    missing = {n: files for n, files in cited.items() if n not in sections}
    assert not missing, f"cited sections missing from docs/spec.md: {missing}"


def test_no_reference_points_outside_the_repository():
    stale = re.compile(r"\bSPEC §|SPEC\.md|shared/paper|\.\./shared/")
    bad = [
        f"{p.relative_to(ROOT)}:{i}"
        for p in _files()
        if p != Path(__file__).resolve()
        for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
        if stale.search(line)
    ]
    assert not bad, f"references to files outside the repository: {bad}"


def test_every_test_the_readme_guarantees_cite_exists():
    """The README's "Guarantees" table names the test that holds each promise: each file and
    each ``::function`` it names must exist (a renamed test would leave a promise unheld)."""
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Guarantees", 1)[1].split("\n## ", 1)[0]
    cited = re.findall(r"`(tests/[\w/]+\.py)((?:::\w+)?)`", section)
    assert len(cited) >= 10, cited
    for path, func in cited:
        source = (ROOT / path).read_text()
        if func:
            assert f"def {func[2:]}(" in source, f"{path}{func} is cited but missing"
