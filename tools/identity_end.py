#!/usr/bin/env python3
"""Names the old episode end in an experiment folder made before commit 7b83058.

Since then a cell's training identity says which episode end it trains with (`[end horizon]` or
`[end reference]`), and `plan.json` records each training cell's end (`end_at_horizon`). An
identity without it is not continued and a plan without it is not run, because commit 7b83058
made the reference's end the default without any config text changing. A folder whose cells were
all trained before 7b83058 trained under the old end (every agent cut at the horizon): this
script appends `[end horizon]` to its state files' training identities and sets
`"end_at_horizon": true` on its plan's training cells, so that a grid whose cells train under
that end (`[env] end_at_horizon = true`, the tollgate's built-in config) continues them.

    python3 tools/identity_end.py EXP [EXP ...]

Only run it on folders you know were trained before 7b83058: it cannot check that (a run's
config.toml leaves `end_at_horizon = false` out, so it reads the same either way).
"""
import json
import pathlib
import sys


def write_json(path, value):
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(value, indent=2, ensure_ascii=False))
    tmp.replace(path)


def main(folders):
    if not folders:
        sys.exit(__doc__)
    for folder in folders:
        states = sorted(pathlib.Path(folder, "state").glob("*.json"))
        plan_path = pathlib.Path(folder, "plan.json")
        if not states:
            sys.exit(f"{folder}: no state/*.json (not an experiment folder)")
        changed = 0
        for path in states:
            state = json.loads(path.read_text())
            identity = state.get("identity")
            if not identity or not identity.startswith("train ") or " [end " in identity:
                continue
            state["identity"] = identity + " [end horizon]"
            write_json(path, state)
            changed += 1
        plan = json.loads(plan_path.read_text()) if plan_path.is_file() else {"cells": []}
        cells = [c for c in plan["cells"] if c["kind"]["kind"] == "train"]
        planned = 0
        for cell in cells:
            if cell["kind"].get("end_at_horizon") is None:
                cell["kind"]["end_at_horizon"] = True
                planned += 1
        if planned:
            write_json(plan_path, plan)
        print(f"{folder}: {changed} of {len(states)} state files and {planned} of {len(cells)} "
              "planned training cells now name the old end")


if __name__ == "__main__":
    main(sys.argv[1:])
