#!/usr/bin/python3
"""Checks schemas/job.schema.json with Debian's python3-jsonschema (Draft 2020-12).

Usage: /usr/bin/python3 tests/schema/test_schema.py REPO_ROOT

- the schema is a valid 2020-12 schema;
- every jobs/*.json and the valid test manifests (tests/data/manifests/*.json) are valid;
- every broken manifest in tests/data/manifests/broken/ that is not marked "semantic" in
  expected_pointers.json is refused, either when read as strict JSON (truncated, not UTF-8, NaN
  literal, duplicate key: what the C++ reader refuses as well) or by the schema, and the schema
  refuses it at the expected pointer or at an object above it;
- every "semantic" one is valid for the schema (so the C++ cross-field check is what refuses it).

Prints one line per failure and a closing "N passed, M failed"; exits 1 on any failure.
"""

import json
import pathlib
import sys

import jsonschema


class StrictJsonError(ValueError):
    pass


def _refuse_constant(name):
    raise StrictJsonError(f"{name} is not JSON")


def _no_duplicates(pairs):
    keys = [k for k, _ in pairs]
    for k in keys:
        if keys.count(k) > 1:
            raise StrictJsonError(f"duplicate key {k!r}")
    return dict(pairs)


def load_strict(path):
    """JSON as the C++ reader takes it: UTF-8, no NaN/Infinity literals, no duplicate keys."""
    text = path.read_bytes().decode("utf-8")  # UnicodeDecodeError for non-UTF-8 bytes
    return json.loads(text, parse_constant=_refuse_constant, object_pairs_hook=_no_duplicates)


def pointer_of(error):
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in error.absolute_path)


def is_prefix(prefix, pointer):
    return pointer == prefix or pointer.startswith(prefix + "/")


def main(root):
    root = pathlib.Path(root)
    passed = 0
    failed = 0

    def check(ok, what):
        nonlocal passed, failed
        if ok:
            passed += 1
        else:
            failed += 1
            print("FAIL:", what)

    schema = json.loads((root / "schemas" / "job.schema.json").read_text(encoding="utf-8"))
    try:
        jsonschema.Draft202012Validator.check_schema(schema)
        check(True, "")
    except jsonschema.exceptions.SchemaError as e:
        check(False, f"schema is not a valid 2020-12 schema: {e.message}")
        return 1
    check(schema.get("$schema") == "https://json-schema.org/draft/2020-12/schema",
          "schema declares draft 2020-12")
    check(bool(schema.get("$id")), "schema has an $id")
    validator = jsonschema.Draft202012Validator(schema)

    valid = sorted((root / "jobs").glob("*.json"))
    check(len(valid) >= 6, f"jobs/ holds the six jobs (found {len(valid)})")
    valid += sorted((root / "tests" / "data" / "manifests").glob("*.json"))
    for path in valid:
        errors = sorted(validator.iter_errors(load_strict(path)), key=lambda e: list(e.path))
        check(not errors, f"{path.relative_to(root)} is valid: " +
              "; ".join(f"{pointer_of(e) or '(document)'}: {e.message}" for e in errors[:3]))

    broken_dir = root / "tests" / "data" / "manifests" / "broken"
    expected = json.loads((broken_dir / "expected_pointers.json").read_text(encoding="utf-8"))
    files = sorted(p.name for p in broken_dir.glob("*.json") if p.name != "expected_pointers.json")
    check(files == sorted(expected), "expected_pointers.json lists exactly the corpus files: " +
          f"unlisted {sorted(set(files) - set(expected))}, missing {sorted(set(expected) - set(files))}")
    check(len(files) >= 20, f"corpus has at least 20 files (found {len(files)})")
    for name in files:
        entry = expected.get(name, {})
        want = entry.get("pointer", "")
        try:
            doc = load_strict(broken_dir / name)
        except (ValueError, UnicodeDecodeError) as e:  # JSONDecodeError is a ValueError
            # Not JSON at all: refused before any schema, like the C++ reader does ("" pointer),
            # except a duplicate key, which C++ names by its pointer.
            check(not entry.get("semantic"), f"{name}: semantic case must be valid JSON ({e})")
            continue
        errors = list(validator.iter_errors(doc))
        if entry.get("semantic"):
            check(not errors, f"{name}: a semantic case must satisfy the schema, got " +
                  "; ".join(f"{pointer_of(e)}: {e.message}" for e in errors[:3]))
            continue
        check(bool(errors), f"{name}: the schema must refuse it ({entry.get('note', '')})")
        if errors:
            where = [pointer_of(e) for e in errors]
            check(any(is_prefix(w, want) for w in where),
                  f"{name}: the schema should refuse it at {want or '(document)'} or above, "
                  f"refused at {where}")

    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
