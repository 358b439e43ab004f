#!/usr/bin/env python3
"""Prints the requirements (PEP 508 strings, or -r FILE) that this Python does not satisfy, one per line.

scripts/setup.sh runs pip only for these: on a machine that has everything, pip's index round trips
(~8 s per call here) are the largest part of the setup after the compile. Markers are honoured;
a requirement that cannot be parsed is printed (so that pip reports it).
"""
import sys
from importlib.metadata import PackageNotFoundError, version

try:
    from packaging.requirements import InvalidRequirement, Requirement
except ImportError:  # a fresh Python has pip's vendored copy
    from pip._vendor.packaging.requirements import InvalidRequirement, Requirement


def requirement_lines(args):
    it = iter(args)
    for arg in it:
        if arg == "-r":
            with open(next(it), encoding="utf-8") as f:
                for line in f:
                    line = line.split("#", 1)[0].strip()
                    if line:
                        yield line
        else:
            yield arg


def satisfied(text):
    try:
        req = Requirement(text)
    except InvalidRequirement:
        return False
    if req.marker is not None and not req.marker.evaluate():
        return True
    try:
        installed = version(req.name)
    except PackageNotFoundError:
        return False
    return req.specifier.contains(installed, prereleases=True)


for line in requirement_lines(sys.argv[1:]):
    if not satisfied(line):
        print(line)
