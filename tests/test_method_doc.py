"""``docs/method.md``, the method restated inside the project, and the citations of it.

Conventions the tests rely on (see section 0.4 of the page):

- every section heading is ``## N. Title`` preceded by the anchor ``<a id="section-N"></a>``;
- every displayed equation (``$$ ... $$``) carries one ``\\tag{...}``: the paper's number
  (``\\tag{17}``), or a label of the page for an equation the paper does not number
  (``\\tag{M5}``);
- the code cites the paper's equations as ``Eq. N``, ``Eq. N-M``, ``Eq. N, M``, ``Eq. N / M``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
METHOD = ROOT / "docs" / "method.md"
SRC = ROOT / "src" / "intervalsysid"

SECTIONS = {
    0: "Overview",
    1: "The nominal model: OKID and ERA",
    2: "The transfer-function model and its parameter vector",
    3: "The model-error spectrum",
    4: "Choosing the frequencies",
    5: "One realised model per chosen point",
    6: "Interval models: structures 1, 2 and 3",
    7: r"The nonparametric bound $\Delta G$",
    8: "Continuous time: the bilinear map",
    9: "Analysis of the interval family",
    10: "The paper's example: Mini-Mast",
    11: "Where each equation lives in the code",
    12: "Reading the OCR text",
    13: "References",
}
"""The section list of docs/method.md: code cites "docs/method.md, section N (title)"."""

PAPER_EQUATIONS = set(range(1, 32))
"""The paper numbers its equations 1 to 31; the page restates all of them."""

# Pieces, so that this file does not itself mention what it looks for.
FORBIDDEN = ("ALGORITHM" + ".md", "../" + "shared", "ALG" + ". s.")
SCANNED = ("src", "docs", "tests", "studies", "benchmarks", "README.md")

_NUMBERS = r"\d+(?:\s*[-\u2013]\s*\d+)?(?:\s*(?:,|/|and)\s*\d+(?:\s*[-\u2013]\s*\d+)?)*"
EQ_CITE = re.compile(r"\bEqs?\.\s*(" + _NUMBERS + ")")
SECTION_CITE = re.compile(r"method\.md,?\s*(?:sections?|s\.)\s*(" + _NUMBERS + ")")
LABEL_CITE = re.compile(r"method\.md,?\s*\((M\d+)\)")
HEADING = re.compile(r"^## (\d+)\. (.+)$", re.MULTILINE)
DISPLAY = re.compile(r"\$\$(.*?)\$\$", re.DOTALL)
TAG = re.compile(r"\\tag\{([^}]*)\}")


def _expand(numbers: str) -> list[int]:
    """``"2, 20-22"`` -> ``[2, 20, 21, 22]``."""
    out: list[int] = []
    for part in re.split(r",|/|and", numbers):
        ends = [int(x) for x in re.split(r"[-\u2013]", part.strip())]
        assert ends[0] <= ends[-1], f"descending range {part.strip()!r}"
        out.extend(range(ends[0], ends[-1] + 1))
    return out


def _text() -> str:
    return METHOD.read_text(encoding="utf-8")


def _tags() -> list[str]:
    return [t for block in DISPLAY.findall(_text()) for t in TAG.findall(block)]


def _section(number: int) -> str:
    text = _text()
    start = text.index(f'<a id="section-{number}"></a>')
    end = text.find(f'<a id="section-{number + 1}"></a>', start)
    return text[start : end if end >= 0 else len(text)]


def _files(top: str):
    path = ROOT / top
    candidates = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    for p in candidates:
        parts = p.relative_to(ROOT).parts
        if "__pycache__" in parts or any(x.endswith(".egg-info") for x in parts):
            continue
        if p.suffix == ".pyc":
            continue
        yield p


def test_method_doc_has_the_sections():
    text = _text()
    found = [(int(n), title.strip()) for n, title in HEADING.findall(text)]
    assert found == list(SECTIONS.items())
    for n in SECTIONS:
        anchor = f'<a id="section-{n}"></a>'
        assert text.count(anchor) == 1, f"anchor of section {n} missing or repeated"
        after = text[text.index(anchor) + len(anchor) :].lstrip("\n")
        assert after.startswith(f"## {n}. "), f"anchor of section {n} is not before its heading"


def test_every_display_has_one_label_and_labels_are_unique():
    text = _text()
    blocks = DISPLAY.findall(text)
    assert blocks, "no displayed equations"
    for block in blocks:
        assert len(TAG.findall(block)) == 1, f"display without exactly one label: {block[:60]!r}"
    outside = DISPLAY.sub("", text)
    # Only the prose that explains the convention may show a tag, quoted as code.
    assert {t for t in TAG.findall(outside)} <= {"N", "Mk"}
    tags = _tags()
    assert len(tags) == len(set(tags)), "an equation label is used twice"
    paper = sorted(int(t) for t in tags if t.isdigit())
    assert set(paper) == PAPER_EQUATIONS
    own = [t for t in tags if not t.isdigit()]
    assert all(re.fullmatch(r"M\d+", t) for t in own), own
    assert sorted(int(t[1:]) for t in own) == list(range(1, len(own) + 1))


def test_equations_cited_in_the_code_are_defined_in_method_doc():
    defined = {int(t) for t in _tags() if t.isdigit()}
    cited: dict[int, list[str]] = {}
    for path in sorted(SRC.rglob("*.py")):
        for m in EQ_CITE.finditer(path.read_text(encoding="utf-8")):
            for n in _expand(m.group(1)):
                cited.setdefault(n, []).append(str(path.relative_to(ROOT)))
    assert len(cited) >= 20, "the citation pattern no longer finds the code's citations"
    missing = {n: sorted(set(where)) for n, where in cited.items() if n not in defined}
    assert not missing, f"equations cited in the code but not in docs/method.md: {missing}"


def test_citations_of_method_doc_point_to_its_sections_and_labels():
    labels = set(_tags())
    bad: list[str] = []
    for top in SCANNED:
        for path in _files(top):
            if path.suffix not in (".py", ".md"):
                continue
            text = path.read_text(encoding="utf-8")
            where = str(path.relative_to(ROOT))
            for m in SECTION_CITE.finditer(text):
                bad += [f"{where}: section {n}" for n in _expand(m.group(1)) if n not in SECTIONS]
            for m in LABEL_CITE.finditer(text):
                if m.group(1) not in labels:
                    bad.append(f"{where}: {m.group(1)}")
    assert not bad, f"citations of docs/method.md that it does not define: {bad}"


def _table_rows() -> list[list[str]]:
    rows = []
    for line in _section(11).splitlines():
        if not line.startswith("| ") or line.startswith("|---"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        assert len(cells) == 4, f"table row does not have 4 cells: {line}"
        rows.append(cells)
    assert rows[0][0] == "equation", "the table's header changed"
    return rows[1:]


def _defined(path: Path) -> dict[str, set[str]]:
    """Names a module defines at top level, each with the names its class body defines.

    Read from the source, not imported: a name kept only as a deprecated alias, or imported
    from elsewhere, does not count, and a module being edited elsewhere cannot break this.
    """
    out: dict[str, set[str]] = {}
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            out[node.name] = set()
        elif isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
                elif isinstance(item, ast.Assign):
                    members.update(t.id for t in item.targets if isinstance(t, ast.Name))
            out[node.name] = members
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = set()
        elif isinstance(node, ast.Assign):
            out.update((t.id, set()) for t in node.targets if isinstance(t, ast.Name))
    return out


def _module_files(path: str, eq: str) -> list[Path]:
    """The file of a module, or every file of the package it has become."""
    file = ROOT / path
    if file.is_file():
        return [file]
    package = file.with_suffix("")
    assert (package / "__init__.py").is_file(), f"{path} (for {eq}) does not exist"
    return sorted(package.rglob("*.py"))


def _has(defined: dict[str, set[str]], name: str) -> bool:
    head, _, attr = name.partition(".")
    return head in defined and (not attr or attr in defined[head])


def test_equation_table_names_modules_and_functions_that_exist():
    covered: set[int] = set()
    for eq, _what, paths, names in _table_rows():
        for m in EQ_CITE.finditer(eq):
            covered.update(_expand(m.group(1)))
        files = re.findall(r"`([^`]+\.py)`", paths)
        assert files, f"no module for {eq}"
        defined = [_defined(p) for f in files for p in _module_files(f, eq)]
        for name in re.findall(r"`([^`]+)`", names):
            name = name.split("(")[0]
            assert any(_has(d, name) for d in defined), f"{name} not defined in {files} ({eq})"
    assert covered == PAPER_EQUATIONS, f"equations without a row: {PAPER_EQUATIONS - covered}"


def test_method_doc_and_this_test_point_nowhere_outside_the_project():
    for path in (METHOD, Path(__file__)):
        text = path.read_text(encoding="utf-8")
        for word in FORBIDDEN:
            assert word not in text, f"{path.name} mentions {word!r}"


def test_no_file_cites_the_external_spec():
    hits = []
    for top in SCANNED:
        for path in _files(top):
            data = path.read_bytes()
            hits += [f"{path.relative_to(ROOT)}: {w}" for w in FORBIDDEN if w.encode() in data]
    assert not hits, f"files that point outside the project: {hits}"
