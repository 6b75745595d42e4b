"""The Python API's conventions, checked over every public name of `hqp`:
each class, function, method and property has a docstring beyond its
signature, and every keyword argument is snake_case (method and class names
are the C++ ones; a one-letter mathematical name such as A is allowed)."""
import enum
import inspect
import re

import hqp

KEYWORD = re.compile(r"[a-z_][a-z0-9_]*|[A-Z]")


def _doc(obj):
    return (getattr(obj, "__doc__", None) or "").strip()


def _signature_only(doc, name):
    """nanobind puts "name(args) -> result" lines first: nothing else here."""
    lines = [l.strip() for l in doc.split("\n") if l.strip()]
    return all(re.match(re.escape(name) + r"\(.*\)( -> .*)?$", l) or l.startswith("Overloaded")
               or re.match(r"\d+\. ``", l) for l in lines)


def _public():
    """(qualified name, object) for every public name and class member."""
    for name in sorted(dir(hqp)):
        if name.startswith("_"):
            continue
        obj = getattr(hqp, name)
        if inspect.ismodule(obj):
            continue
        yield name, obj
        if inspect.isclass(obj) and not issubclass(obj, (BaseException, enum.Enum)):
            for member, value in vars(obj).items():
                if not member.startswith("_") or member == "__init__":
                    yield f"{name}.{member}", value


def _keywords(qualified, obj):
    """The parameter names of a callable, from its signature lines."""
    short = qualified.split(".")[-1]
    if inspect.isfunction(obj):
        return list(inspect.signature(obj).parameters)
    names = []
    for line in _doc(obj).split("\n"):
        m = re.match(re.escape(short) + r"\((.*)\)( -> .*)?$", line.strip())
        if not m:
            continue
        depth, current, params = 0, "", []
        for ch in m.group(1):
            if ch in "[(":
                depth += 1
            elif ch in "])":
                depth -= 1
            if ch == "," and depth == 0:
                params.append(current)
                current = ""
            else:
                current += ch
        params.append(current)
        for p in params:
            p = p.strip().lstrip("*")
            if p and p not in ("self", "/"):
                names.append(re.split(r"[:=\s]", p)[0])
    return names


def test_every_public_name_has_a_docstring():
    missing = [q for q, obj in _public() if not q.endswith("__init__")
               and (not _doc(obj) or _signature_only(_doc(obj), q.split(".")[-1]))]
    assert missing == [], f"{len(missing)} public names without a docstring: {missing}"


def test_keyword_arguments_are_snake_case():
    checked, wrong = 0, []
    for q, obj in _public():
        if not callable(obj) or inspect.isclass(obj):
            continue
        for k in _keywords(q, obj):
            checked += 1
            if not KEYWORD.fullmatch(k):
                wrong.append(f"{q}({k})")
    assert checked > 200
    assert wrong == [], wrong
