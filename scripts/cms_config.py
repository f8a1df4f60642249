"""Reading the project's config files (configs/*.cfg: `key = a, b, c  # comment`) from the scripts."""
import sys

import numpy as np


def read_config(path, keys, program):
    """The numeric vectors of `keys` in the config file `path`; exits 2 naming `program`, the file and
    the missing keys if one is not there."""
    values = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if "=" not in line:
                continue
            key, value = (part.strip() for part in line.split("=", 1))
            if key in keys:
                values[key] = np.array([float(x) for x in value.split(",")])
    missing = [k for k in keys if k not in values]
    if missing:
        print(f"{program}: {path}: no key {', '.join(missing)}", file=sys.stderr)
        sys.exit(2)
    return values
