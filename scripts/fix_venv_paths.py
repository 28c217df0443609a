"""Rewrite the build-machine paths baked into the PyPI ROS wheels' CMake files.

The `*_rosidl_generator_pyExport.cmake` files under `<venv>/share` name the include
directories of the machine the wheels were built on (a manylinux image's CPython and
numpy). CMake's generate step then fails with "includes non-existent path". This
replaces them with this interpreter's include directory and numpy's. Idempotent.
"""

import pathlib
import re
import sys
import sysconfig

import numpy

BAKED = re.compile(
    r'/opt/python/cp3\d+-cp3\d+/(include/python3\.\d+|lib/python3\.\d+/site-packages/numpy/(_core|core)/include)'
)


def main(venv: str) -> int:
    py_include = sysconfig.get_paths()['include']
    np_include = numpy.get_include()

    def repl(m: re.Match) -> str:
        return py_include if m.group(1).startswith('include') else np_include

    changed = 0
    for path in pathlib.Path(venv, 'share').rglob('*.cmake'):
        text = path.read_text(errors='surrogateescape')
        new = BAKED.sub(repl, text)
        if new != text:
            path.write_text(new, errors='surrogateescape')
            changed += 1
    print(f'[setup] repaired {changed} CMake file(s)', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1]))
