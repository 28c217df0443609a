"""The campaign's result JSON: where it goes, checked writable before any motion, saved
atomically (a reader sees the old file or the new one, never half of one)."""

from __future__ import annotations

import json
import os


def result_path(result_file: str, bag_dir: str) -> str:
    return result_file or os.path.normpath(bag_dir) + '_result.json'


def check_writable(path: str) -> str:
    """'' if the result file can be written at `path`, else why not (checked by writing and
    removing its temporary file; the nearest existing folder when the folder is still to be
    made with the bag)."""
    path = os.path.abspath(path)
    if os.path.isdir(path):
        return f'result_file {path} is a directory; give a file name'
    folder = os.path.dirname(path)
    if not os.path.isdir(folder):
        parent = folder
        while parent and not os.path.isdir(parent):
            parent = os.path.dirname(parent)
        if os.path.exists(folder) or not os.access(parent, os.W_OK | os.X_OK):
            return f'cannot create the folder {folder} for the result file {path}'
        return ''
    tmp = path + '.tmp'
    try:
        with open(tmp, 'w', encoding='utf-8') as f:
            f.write('{}\n')
        os.unlink(tmp)
    except OSError as error:
        return f'cannot write the result file {path}: {error.strerror}'
    if os.path.exists(path) and not os.access(path, os.W_OK):
        return f'cannot write the result file {path}: it exists and is read-only'
    return ''


def save_atomically(path: str, data: dict):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + '.tmp'
    try:
        with open(tmp, 'w', encoding='utf-8') as f:
            json.dump(data, f, indent=2, allow_nan=False, default=str)
            f.write('\n')
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
