#!/usr/bin/python3
"""Checks results_schema/config.schema.json: it is a valid draft 2020-12 schema, every
key is described (type, description, default, no additional properties), every
configs/*.json passes it, and known-bad configs are rejected.

Usage: check_config_schema.py PROJECT_SOURCE_DIR
"""
import copy
import json
import pathlib
import sys

import jsonschema


def walk_objects(node, path, problems):
    """Every object schema must forbid additional properties; every property needs a
    description, and a type (or a oneOf of typed forms)."""
    if not isinstance(node, dict):
        return
    if node.get("type") == "object" or "properties" in node:
        if node.get("additionalProperties") is not False:
            problems.append(f"{path or '/'}: additionalProperties is not false")
        for key, sub in node.get("properties", {}).items():
            where = f"{path}.{key}" if path else key
            if "description" not in sub:
                problems.append(f"{where}: no description")
            if "type" not in sub and "oneOf" not in sub:
                problems.append(f"{where}: no type")
            # grid axes are required; the linspace/logspace keys of an axis form (under a
            # oneOf) belong to the form, not to the config: no defaults either
            required = where == "grid" or where.startswith("grid.") or "(oneOf" in where
            if not required and "default" not in sub:
                problems.append(f"{where}: no default")
            walk_objects(sub, where, problems)
    for key in ("oneOf", "prefixItems"):
        for i, sub in enumerate(node.get(key, [])):
            walk_objects(sub, f"{path}({key}[{i}])", problems)
    if isinstance(node.get("items"), dict):
        walk_objects(node["items"], f"{path}[]", problems)


def bad_configs(base):
    """(name, config) pairs that the schema must reject."""
    def edit(name, change):
        c = copy.deepcopy(base)
        change(c)
        return name, c

    return [
        edit("unknown top-level key", lambda c: c.update(sead=1)),
        edit("unknown scene key", lambda c: c["scene"].update(restitutoin=0.9)),
        edit("unknown run key", lambda c: c["run"].update(prodution=10)),
        edit("restitution > 1", lambda c: c["scene"].update(restitution=1.5)),
        edit("restitution 0", lambda c: c["scene"].update(restitution=0)),
        edit("negative friction", lambda c: c["scene"].update(friction=-0.3)),
        edit("unknown contact law", lambda c: c["scene"].update(contact_law="hooke")),
        edit("contact law not a string", lambda c: c["scene"].update(contact_law=1)),
        edit("dispersity width > 1", lambda c: c["scene"].update(dispersity={"width": 1.5})),
        edit("dispersity unknown distribution", lambda c: c["scene"].update(dispersity={"distribution": "lognormal", "width": 0.2})),
        edit("dispersity as a number", lambda c: c["scene"].update(dispersity=0.2)),
        edit("dispersity unknown key", lambda c: c["scene"].update(dispersity={"widht": 0.2})),
        edit("tangential_stiffness 0", lambda c: c["scene"].update(friction=0.3, tangential_stiffness=0)),
        edit("particles 0", lambda c: c["scene"].update(particles=0)),
        edit("particles not integer", lambda c: c["scene"].update(particles=10.5)),
        edit("wall_cells odd ny", lambda c: c["scene"].update(wall_cells=[6, 3])),
        edit("wall_cells three values", lambda c: c["scene"].update(wall_cells=[6, 4, 2])),
        edit("dt_fraction too large", lambda c: c["scene"].update(dt_fraction=0.5)),
        edit("production as a string", lambda c: c["run"].update(production="300")),
        edit("production 0", lambda c: c["run"].update(production=0)),
        edit("negative target_error", lambda c: c["run"].update(target_error=-0.1)),
        edit("max_production without target_error", lambda c: c["run"].update(max_production=100)),
        edit("max_production 0", lambda c: c["run"].update(target_error=0.01, max_production=0)),
        edit("no grid", lambda c: c.pop("grid")),
        edit("no amplitude axis", lambda c: c["grid"].pop("amplitude")),
        edit("empty pressure list", lambda c: c["grid"].update(pressure=[])),
        edit("negative pressure", lambda c: c["grid"].update(pressure=[-1, 4])),
        edit("logspace n 0", lambda c: c["grid"].update(pressure={"logspace": [1, 100, 0]})),
        edit("logspace a 0", lambda c: c["grid"].update(frequency={"logspace": [0, 1, 3]})),
        edit("linspace two values", lambda c: c["grid"].update(pressure={"linspace": [1, 100]})),
        edit("axis with an extra key", lambda c: c["grid"].update(pressure={"linspace": [1, 2, 2], "n": 2})),
        edit("misspelt space", lambda c: c["grid"].update(pressure={"linspsce": [1, 2, 2]})),
        edit("negative seed", lambda c: c.update(seed=-1)),
        edit("seed too large", lambda c: c.update(seed=2 ** 64)),
        edit("resamples below 10", lambda c: c.update(bootstrap={"resamples": 5})),
        edit("confidence 1", lambda c: c.update(bootstrap={"confidence": 1})),
        edit("efficiency 0", lambda c: c.update(analysis={"efficiency": 0})),
        edit("time_series as a string", lambda c: c.update(output={"time_series": "yes"})),
        edit("negative snapshot time", lambda c: c.update(output={"snapshots": [-1]})),
    ]


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
    schema = json.loads((root / "results_schema" / "config.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    failures = []

    walk_objects(schema, "", failures)

    configs = sorted((root / "configs").glob("*.json"))
    if not configs:
        failures.append("no configs/*.json found")
    for path in configs:
        for error in validator.iter_errors(json.loads(path.read_text())):
            failures.append(f"{path.name}: {'.'.join(map(str, error.absolute_path))}: {error.message}")

    base = json.loads((root / "configs" / "tiny.json").read_text())
    if not validator.is_valid({"grid": base["grid"]}):
        failures.append("a config with only a grid is rejected")
    for name, config in bad_configs(base):
        if validator.is_valid(config):
            failures.append(f"bad config accepted: {name}")

    for f in failures:
        print("FAIL:", f)
    print(f"checked {len(configs)} configs and the schema: {'FAILED' if failures else 'ok'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
