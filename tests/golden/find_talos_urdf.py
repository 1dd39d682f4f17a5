#!/usr/bin/env python3
"""Prints the absolute path of PAL's TALOS URDF (talos_reduced.urdf) shipped by
the PyPI package example-robot-data (pip install example-robot-data==6.0.0).

The package is a cmeel wheel without a Python module: its files live under
<site-packages>/cmeel.prefix/share/example-robot-data/robots/talos_data/.
The path is looked up in the installed distribution's file list.
Exit status 1 with a message on stderr when the package or the file is missing.
"""

import sys
from importlib import metadata

WANTED = "share/example-robot-data/robots/talos_data/robots/talos_reduced.urdf"
PIP = "pip install example-robot-data==6.0.0"


def main():
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        print(f"error: the Python package example-robot-data is not installed; run: {PIP}", file=sys.stderr)
        return 1
    for f in dist.files or []:
        if str(f).replace("\\", "/").endswith(WANTED):
            path = dist.locate_file(f).resolve()
            if path.is_file():
                print(path)
                return 0
            print(f"error: {path} is listed by example-robot-data {dist.version} but missing; reinstall: {PIP}", file=sys.stderr)
            return 1
    print(f"error: example-robot-data {dist.version} has no {WANTED}; install the known version: {PIP}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
