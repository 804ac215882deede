"""The JSON Schemas shipped with the package (intervalsysid.schemas) and docs/result-schema.md.

The runs of other test files validate what they write (test_cli, test_analysis_pipeline,
test_multichannel); here: the schemas themselves, records that must fail, the helper's
messages, and the documentation's key tables against the schema.
"""

from __future__ import annotations

import json
import re
import sys
from importlib import resources
from pathlib import Path

import pytest

from intervalsysid import schemas
from intervalsysid.errors import InputError
from intervalsysid.interval.examples import minimast_standin

jsonschema = pytest.importorskip("jsonschema")

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "result-schema.md"
EXAMPLES = ROOT / "docs" / "examples"


@pytest.fixture(scope="module")
def identify_record(tmp_path_factory) -> dict:
    """The result.json of an 'identify' run (the smallest record the tool writes)."""
    from intervalsysid.examples import minimast
    from intervalsysid.pipeline import identify
    from intervalsysid.run_folder import RunSettings, write_run
    from intervalsysid.settings import DataSettings, IdentifySettings

    res = identify(minimast.generate(seed=0).data, IdentifySettings(6))
    out = tmp_path_factory.mktemp("schemas") / "id"
    write_run(out, res, RunSettings(IdentifySettings(6), data=DataSettings("d.csv")))
    return json.loads((out / "result.json").read_text())


def test_every_schema_is_valid_draft_2020_12_and_its_references_resolve() -> None:
    shipped = sorted(p.name for p in resources.files("intervalsysid.schemas").iterdir())
    assert [n for n in shipped if n.endswith(".json")] == [
        f"{k}.schema.json" for k in sorted((*schemas.KINDS, "common"))
    ]
    for kind in schemas.KINDS:
        doc = schemas.schema(kind)
        assert doc["$schema"] == "https://json-schema.org/draft/2020-12/schema"
        jsonschema.Draft202012Validator.check_schema(doc)
        refs = re.findall(r'"\$ref": "([^"]+)"', json.dumps(doc))
        resolver = schemas.validator(kind)._resolver
        for target in set(refs):
            resolver.lookup(target)  # raises when a reference points nowhere


def test_the_example_files_and_a_family_of_the_library_validate() -> None:
    schemas.validate("family", json.loads((EXAMPLES / "mimo_family.json").read_text()))
    schemas.validate("controller", json.loads((EXAMPLES / "mimo_controller.json").read_text()))
    schemas.validate("family", minimast_standin().to_dict())
    schemas.validate(
        "controller", {"domain": "z", "dt": 0.02, "numerator": [1], "denominator": [1]}
    )


def test_a_record_without_a_required_key_fails(identify_record: dict) -> None:
    schemas.validate("result", identify_record)
    for key in schemas.schema("result")["required"]:
        broken = {k: v for k, v in identify_record.items() if k != key}
        with pytest.raises(InputError, match=f"'{key}' is a required property"):
            schemas.validate("result", broken)
    broken = json.loads(json.dumps(identify_record))
    del broken["nominal"]["modes"][0]["damping_ratio"]
    with pytest.raises(InputError, match=r"at nominal\.modes\[0\]: 'damping_ratio' is a required"):
        schemas.validate("result", broken)
    # a key the tool does not write, and a run's section in an 'identify' record
    for extra in ("nominal_model", "families"):
        with pytest.raises(InputError, match=f"'{extra}' was unexpected"):
            schemas.validate("result", {**identify_record, extra: {}})
    with pytest.raises(InputError, match="at nominal.order: 'six' is not of type 'integer'"):
        schemas.validate(
            "result", {**identify_record, "nominal": {**broken["nominal"], "order": "six"}}
        )


@pytest.mark.parametrize(
    ("kind", "change", "message"),
    [
        ("family", lambda f: f.pop("denominator"), "'denominator' is a required property"),
        ("family", lambda f: f.update(denominater=[1.0]), "'denominater' was unexpected"),
        ("family", lambda f: f.update(domain="s"), "at dt: 0.02 is not of type 'null'"),
        ("family", lambda f: f.pop("dt"), "'dt' is a required property"),
        ("family", lambda f: f["numerator"].pop("lower"), "'lower' is a dependency of 'basis'"),
        ("family", lambda f: f.update(inputs=["u"]), "'outputs' is a required property"),
        ("controller", lambda c: c.update(numerator=[]), r"at numerator: \[\] should be non-empty"),
    ],
)
def test_hand_written_files_that_fail(kind, change, message) -> None:
    doc = minimast_standin().to_dict()
    if kind == "controller":
        doc = {"domain": "s", "numerator": [1.0], "denominator": [1.0, 2.0]}
    change(doc)
    with pytest.raises(InputError, match=message) as info:
        schemas.validate(kind, doc)
    assert "\n" not in str(info.value)


def test_analysis_json_of_one_family_and_of_several() -> None:
    # The layout of run_folder.write_analysis without its figures (test_analysis_pipeline
    # validates what 'analyze' writes).
    from intervalsysid.interval import analyze_family
    from intervalsysid.record import provenance_record

    analysis = analyze_family(minimast_standin(), frequency_hz=[0.1, 1.0, 5.0]).to_dict()
    head = {"schema": "intervalsysid.analysis/1"}
    head["provenance"] = provenance_record({"family_path": "/x/f.json"})
    one = {**head, "family": "f", **analysis, "figures": ["envelope"]}
    schemas.validate("analysis", one)
    several = {"a": {**analysis, "figures": ["a_envelope"]}, "b": {**analysis, "figures": ["b"]}}
    schemas.validate("analysis", {**head, "families": several})
    del one["stability"]["margin"]
    with pytest.raises(InputError, match="at stability: 'margin' is a required property"):
        schemas.validate("analysis", one)
    with pytest.raises(InputError, match="at families.a: 'figures' is a required property"):
        several["a"].pop("figures")
        schemas.validate("analysis", {**head, "families": several})


def test_the_helper_names_the_kinds_and_the_missing_package(monkeypatch) -> None:
    with pytest.raises(InputError, match="no schema 'results': the kinds are result, family"):
        schemas.schema("results")
    monkeypatch.setitem(sys.modules, "jsonschema", None)
    with pytest.raises(InputError, match="needs the package jsonschema.*: pip install jsonschema"):
        schemas.validate("family", {})


# ---------------------------------------------------------------- docs/result-schema.md
def _table_keys(section: str) -> dict[str, set[str]]:
    """The keys of the first table under a heading, by prefix: ``{"": top-level keys,
    "nominal": keys given as nominal.X or .X}``."""
    text = DOC.read_text()
    start = text.index(section)
    table = re.search(r"\n(\|.*\|\n)+", text[start:])
    assert table, section
    keys: dict[str, set[str]] = {}
    for row in table.group(0).strip().splitlines()[2:]:
        prefix = ""
        for name in re.findall(r"`([^`]+)`", row.split("|")[1]):
            name = name.removesuffix("[]")
            if name.startswith("."):
                name = prefix + name
            head, _, tail = name.partition(".")
            prefix = head
            keys.setdefault("", set()).add(head)
            if tail:
                keys.setdefault(head, set()).add(tail)
    return keys


def _properties(node: dict, defs: dict) -> set[str]:
    if "$ref" in node:
        node = defs[node["$ref"].rsplit("/", 1)[1]]
    return set(node.get("properties", {}))


def test_the_documented_keys_are_the_schema_keys() -> None:
    result = schemas.schema("result")
    defs = result["$defs"]
    common = set(result["properties"])
    single = _table_keys("# `result.json`")
    assert single[""] == common | set(defs["single_channel_run"]["properties"])
    assert single["nominal"] == _properties(defs["nominal"], defs)
    multi = _table_keys("## Several channels")
    assert multi[""] == set(defs["multichannel_run"]["properties"])
    same = (
        DOC.read_text().split("writes the same file\nwith the same")[1].split("and these keys")[0]
    )
    assert set(re.findall(r"`(\w+)`", same)) == common
    family = _table_keys("### The family file")[""]
    siso, mimo = (schemas.schema("family")["$defs"][k]["properties"] for k in ("siso", "mimo"))
    assert family == set(siso) | set(mimo)
    assert _table_keys("### The controller file")[""] == set(
        schemas.schema("controller")["properties"]
    )
    analysis = schemas.schema("analysis")
    a_defs = analysis["$defs"]
    documented = (
        set(analysis["properties"])
        | set(analysis["then"]["properties"])
        | set(analysis["else"]["properties"])
        | set(a_defs["siso_analysis"]["properties"])
        | set(a_defs["mimo_analysis"]["properties"])
    )
    assert _table_keys("### `analysis.json`")[""] == documented
    assert _table_keys("### `orders.json`")[""] == set(schemas.schema("orders")["properties"])
