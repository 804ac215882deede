"""JSON Schemas (draft 2020-12) of the files intervalsysid writes and reads.

The schemas ship with the package, beside this module, one file per kind:

- ``result``: ``result.json`` of ``identify``, ``run``, ``demo minimast`` and
  ``demo modal`` (one channel and several; ``docs/result-schema.md``);
- ``family``: a family file (``families/NAME.json``, or one entry of ``families`` in
  ``result.json``), SISO or MIMO (``docs/interval.md``);
- ``controller``: a controller file for ``analyze --controller``, SISO or MIMO;
- ``analysis``: ``analysis.json`` of ``analyze``;
- ``orders``: ``orders.json`` of ``orders`` (the stabilisation diagram);
- ``manifest``: the ``.intervalsysid`` file of every output folder (``docs/reliability.md``);
- ``channel_summary``: ``channel_summary.json`` of a run on several channels.

``common.schema.json`` holds the shared definitions (complex pairs, ranges, provenance).
Each schema's ``$id`` is its address in the repository; the files refer to each other by
relative ``$ref``, which :func:`validator` resolves from the files shipped here (nothing
is fetched).  Any draft 2020-12 validator in any language can use them: point it at the
folder (``importlib.resources.files("intervalsysid.schemas")``).

Validation needs the package ``jsonschema`` (``pip install jsonschema``, part of the
``test`` extra), imported on first use; the tool itself never validates what it writes.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

from ..errors import InputError

__all__ = ["KINDS", "schema", "validate", "validator"]

KINDS = ("result", "family", "controller", "analysis", "orders", "manifest", "channel_summary")
"""The documents that have a schema."""

_FILES = (*KINDS, "common")

# A message quotes the offending value: keep it to one readable line.
_MESSAGE_LIMIT = 240


@cache
def _load(name: str) -> dict[str, Any]:
    text = resources.files(__name__).joinpath(f"{name}.schema.json").read_text(encoding="utf-8")
    return json.loads(text)  # type: ignore[no-any-return]


def schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of ``kind`` (one of :data:`KINDS`), as a new dictionary.

    Examples
    --------
    >>> s = schema("family")
    >>> s["$schema"], s["title"]
    ('https://json-schema.org/draft/2020-12/schema', 'intervalsysid family file')
    >>> schema("results")
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: no schema 'results': the kinds are result, family, ...
    """
    if kind not in KINDS:
        raise InputError(f"no schema {kind!r}: the kinds are {', '.join(KINDS)}")
    return json.loads(json.dumps(_load(kind)))  # type: ignore[no-any-return]


def _jsonschema() -> Any:
    try:
        import jsonschema
    except ImportError:
        raise InputError(
            "validating against the schemas needs the package jsonschema, which is not "
            "installed: pip install jsonschema"
        ) from None
    return jsonschema


@cache
def _registry() -> Any:
    from referencing import Registry, Resource

    resources_ = [Resource.from_contents(_load(name)) for name in _FILES]
    return Registry().with_resources((r.id(), r) for r in resources_)


def validator(kind: str) -> Any:
    """A ``jsonschema`` validator of ``kind``, every ``$ref`` resolved from the shipped files.

    For all the problems of a document at once: ``validator(kind).iter_errors(document)``.

    Examples
    --------
    >>> v = validator("controller")
    >>> v.is_valid({"domain": "s", "numerator": [1.0], "denominator": [1.0, 2.0]})
    True
    >>> [e.message for e in v.iter_errors({"domain": "z", "numerator": [1.0],
    ...                                     "denominator": [1.0]})]
    ["'dt' is a required property"]
    """
    jsonschema = _jsonschema()
    if kind not in KINDS:
        schema(kind)  # the error naming the kinds
    return _validator(jsonschema.Draft202012Validator, kind)


@cache
def _validator(cls: Any, kind: str) -> Any:
    # Checked against the metaschema once: that costs more than validating a small file.
    doc = _load(kind)
    cls.check_schema(doc)
    return cls(doc, registry=_registry())


def _where(error: Any) -> str:
    path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path)
    return path.lstrip(".") or "the top level"


def validate(kind: str, document: Any) -> None:
    """Check ``document`` (parsed JSON) against the schema of ``kind``.

    Raises
    ------
    InputError
        One line: where the document first departs from the schema and how (the
        ``jsonschema.ValidationError`` is its ``__cause__``).

    Examples
    --------
    >>> fam = {"domain": "z", "dt": 0.1, "numerator": [1.0], "denominator": [1.0, -0.5]}
    >>> validate("family", fam)
    >>> validate("family", {"domain": "z", "dt": 0.1, "numerator": [1.0]})
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: the family document does not match its schema at the top level: 'denominator' is a required property; fix it there
    """  # noqa: E501
    jsonschema = _jsonschema()
    errors = list(validator(kind).iter_errors(document))
    if not errors:
        return
    # A key left unevaluated is usually the echo of a failure below it (a branch that did
    # not match evaluates nothing): report the failure itself when there is one.
    direct = [e for e in errors if e.validator != "unevaluatedProperties"]
    error = jsonschema.exceptions.best_match(direct or errors)
    # "X is not valid under any of the given schemas" quotes X whole: go down to the form
    # that failed on something other than its type, whose message says what is wrong.
    while error.validator in ("anyOf", "oneOf") and error.context:
        typed = [e for e in error.context if e.validator != "type"]
        if not typed:
            break
        error = jsonschema.exceptions.best_match(typed)
    message = " ".join(str(error.message).split())
    if len(message) > _MESSAGE_LIMIT:
        message = message[: _MESSAGE_LIMIT - 3] + "..."
    raise InputError(
        f"the {kind} document does not match its schema at {_where(error)}: {message}; fix it there"
    ) from error
