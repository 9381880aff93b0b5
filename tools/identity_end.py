#!/usr/bin/env python3
"""Names the old episode end in the state files of an experiment folder made before commit 7b83058.

Since 7b83058 a cell's training identity says which episode end it trains with (`[end horizon]` or
`[end reference]`); an identity without it is not continued, because the reference's end became the
default then without any config text changing. A folder whose cells were all trained before
7b83058 trained under the old end (every agent cut at the horizon): this script appends
`[end horizon]` to its training identities, so that a grid whose cells train under that end
(`[env] end_at_horizon = true`, the tollgate's built-in config) continues them.

    python3 tools/identity_end.py EXP [EXP ...]

Only run it on folders you know were trained before 7b83058: it cannot check that.
"""
import json
import pathlib
import sys


def main(folders):
    if not folders:
        sys.exit(__doc__)
    for folder in folders:
        states = sorted(pathlib.Path(folder, "state").glob("*.json"))
        if not states:
            sys.exit(f"{folder}: no state/*.json (not an experiment folder)")
        changed = 0
        for path in states:
            text = path.read_text()
            identity = json.loads(text).get("identity")
            if not identity or not identity.startswith("train ") or " [end " in identity:
                continue
            new = text.replace(json.dumps(identity), json.dumps(identity + " [end horizon]"), 1)
            tmp = path.with_suffix(".json.tmp")
            tmp.write_text(new)
            tmp.replace(path)
            changed += 1
        print(f"{folder}: {changed} of {len(states)} state files now name the old end")


if __name__ == "__main__":
    main(sys.argv[1:])
