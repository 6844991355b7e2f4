#!/usr/bin/python3
"""data/scene.schema.json against every bundled scene and against tests/scenefile/schema_cases.json.

Usage: scene_schema_test.py SOURCE_DIR

Checks that the schema is a valid draft 2020-12 schema, that every data/scenes/*.json
validates, and that each case of scene_schema_cases.json is accepted or rejected as the case
says. The scene loader is held to the same cases by tests/scenefile/schema_cases_test.cpp, so the
schema and the loader cannot drift apart unnoticed. Needs Debian's python3-jsonschema.
"""

import copy
import glob
import json
import os
import sys

try:
    import jsonschema
except ImportError:
    sys.exit("scene_schema_test: python3-jsonschema is missing (apt install python3-jsonschema, "
             "or run scripts/bootstrap.sh)")


def pointer_parent(doc, pointer):
    """The container a JSON pointer (RFC 6901) points into, and the last token."""
    tokens = [t.replace("~1", "/").replace("~0", "~") for t in pointer.split("/")[1:]]
    node = doc
    for t in tokens[:-1]:
        node = node[int(t)] if isinstance(node, list) else node[t]
    last = tokens[-1]
    return node, int(last) if isinstance(node, list) else last


def substitute(value, data_dir):
    if isinstance(value, str) and value.startswith("@DATA@"):
        return data_dir + value[len("@DATA@"):]
    if isinstance(value, list):
        return [substitute(v, data_dir) for v in value]
    if isinstance(value, dict):
        return {k: substitute(v, data_dir) for k, v in value.items()}
    return value


def case_scene(cases, case, data_dir):
    """The base scene with the case's `set` and `remove` applied (set first, as the C++ test)."""
    scene = copy.deepcopy(cases["base"])
    for pointer, value in case.get("set", []):
        node, key = pointer_parent(scene, pointer)
        node[key] = copy.deepcopy(value)
    for pointer in case.get("remove", []):
        node, key = pointer_parent(scene, pointer)
        del node[key]
    return substitute(scene, data_dir)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    src = os.path.abspath(sys.argv[1])
    with open(os.path.join(src, "data", "scene.schema.json")) as f:
        schema = json.load(f)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    failures = []

    scenes = sorted(glob.glob(os.path.join(src, "data", "scenes", "*.json")))
    if not scenes:
        failures.append("no scenes in data/scenes")
    for path in scenes:
        with open(path) as f:
            scene = json.load(f)
        for e in validator.iter_errors(scene):
            failures.append(f"{os.path.relpath(path, src)}: {e.json_path}: {e.message}")

    with open(os.path.join(src, "tests", "scenefile", "schema_cases.json")) as f:
        cases = json.load(f)
    valid_count = 0
    for case in cases["cases"]:
        scene = case_scene(cases, case, os.path.join(src, "data"))
        errors = list(validator.iter_errors(scene))
        if case["valid"]:
            valid_count += 1
            if errors:
                e = errors[0]
                failures.append(f"the schema rejects {case['name']}: {e.json_path}: {e.message}")
        elif not errors:
            failures.append(f"the schema accepts {case['name']}")

    for f in failures:
        print("FAIL:", f)
    print(f"{len(scenes)} bundled scenes, {valid_count} valid and "
          f"{len(cases['cases']) - valid_count} invalid cases, {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
