"""Point the ROS wheels' exported CMake targets at this interpreter's headers.

The ros-jazzy-* wheels were built in a manylinux container, so about twenty
``share/<pkg>/cmake/*Export.cmake`` files list include folders of that
machine (``/opt/python/cp3XX-cp3XX/include/python3.XX`` and its numpy
``_core/include``).  CMake refuses a target whose include folder is missing,
so configuring any interface package against the venv fails until they name
this interpreter's Python headers and ``numpy.get_include()`` instead
(platform.md, "control_msgs in a pip venv", step 2).

Only folders that do not exist on this machine are rewritten, so running the
script again changes nothing.

Usage: <venv>/bin/python scripts/_fix_cmake_exports.py [PREFIX]
(PREFIX defaults to sys.prefix, i.e. the venv running the script).
"""

import argparse
import os
import pathlib
import re
import sys
import sysconfig

# INTERFACE_INCLUDE_DIRECTORIES "a;b;c" inside an Export.cmake file.
_INCLUDE_PROPERTY = re.compile(r'(INTERFACE_INCLUDE_DIRECTORIES\s+")([^"]*)(")')
_PYTHON_HEADERS = re.compile(r"/include/python3\.\d+t?/?$")
_NUMPY_HEADERS = re.compile(r"/numpy/(_core|core)/include/?$")


def _replacement(entry, python_include, numpy_include):
    """Return the local folder for a foreign include entry, or the entry unchanged."""
    if not entry or "$" in entry or os.path.isdir(entry):
        return entry
    if _NUMPY_HEADERS.search(entry):
        return numpy_include
    if _PYTHON_HEADERS.search(entry):
        return python_include
    return entry


def fix_exports(prefix):
    """Rewrite the foreign include folders under ``prefix/share``; return the changed files."""
    import numpy  # imported here: only the venv that builds needs it

    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = []
    for path in sorted(pathlib.Path(prefix, "share").glob("*/cmake/*Export.cmake")):
        text = path.read_text()

        def fix(match):
            entries = match.group(2).split(";")
            fixed = [_replacement(e, python_include, numpy_include) for e in entries]
            return match.group(1) + ";".join(fixed) + match.group(3)

        new_text = _INCLUDE_PROPERTY.sub(fix, text)
        if new_text != text:
            path.write_text(new_text)
            changed.append(path)
    return changed


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Rewrite foreign Python/numpy include folders in the ROS wheels' "
        "exported CMake targets so that interface packages configure against this venv.",
        epilog="example: .venv/bin/python scripts/_fix_cmake_exports.py .venv",
    )
    parser.add_argument("prefix", nargs="?", default=sys.prefix,
                        help="install prefix holding share/<pkg>/cmake (default: %(default)s)")
    args = parser.parse_args(argv)
    if not pathlib.Path(args.prefix, "share").is_dir():
        parser.error(f"no share/ folder under {args.prefix}")
    changed = fix_exports(args.prefix)
    print(f"fixed include folders in {len(changed)} exported CMake file(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
