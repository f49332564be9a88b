"""How the tests of tests/tools import the tools: from REPO/tools on PYTHONPATH (CTest sets it,
tests/CMakeLists.txt; by hand: PYTHONPATH=tools /usr/bin/python3 tests/tools/test_<tool>.py BIN .).
tools(repo, name, ...) imports each tool module and checks that it, and the package
spoutdem_analysis it reads through, come from that repository's tools/ (not another checkout's)."""
import importlib
import os
import sys


def tools(repo, *names):
    want = os.path.realpath(os.path.join(repo, "tools"))
    mods = []
    for name in names + ("spoutdem_analysis",):
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as e:
            sys.exit(f"{e}: run with PYTHONPATH={want}")
        where = os.path.realpath(os.path.dirname(mod.__file__))
        if name == "spoutdem_analysis":
            where = os.path.dirname(where)
        if where != want:
            sys.exit(f"{name} imported from {where}, not {want}: run with PYTHONPATH={want}")
        mods.append(mod)
    return mods[:-1] if len(names) != 1 else mods[0]
