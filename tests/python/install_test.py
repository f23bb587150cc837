#!/usr/bin/python3
"""cmake --install puts a package that imports and runs outside the tree:
install into a fresh prefix, import granbath from there (not from
build/python) in another directory, and solve the default scene in memory:
T_tr is the Langevin value, as the command line's.

Usage: install_test.py CMAKE BUILD_DIR ROOT
"""
import os
import subprocess
import sys
import tempfile

CHECK = """
import granbath, os, sys
assert granbath.__file__.startswith(sys.argv[1]), granbath.__file__
r = granbath.run(os.path.join(sys.argv[2], "parameters", "default.prm"), quiet=True)
assert abs(r["T_tr"] - r["theory"]["T_tr"]) < 1e-9 * r["theory"]["T_tr"], r["T_tr"]
print("installed granbath:", granbath.__file__, "T_tr", r["T_tr"])
"""


def main(cmake, build, root):
    with tempfile.TemporaryDirectory() as prefix:
        subprocess.run([cmake, "--install", build, "--prefix", prefix], check=True,
                       stdout=subprocess.DEVNULL)
        site = os.path.join(prefix, "lib", "python3", "dist-packages")
        assert os.path.exists(os.path.join(site, "granbath", "__init__.py"))
        assert os.path.exists(os.path.join(prefix, "bin", "granbath"))
        env = dict(os.environ, PYTHONPATH=site)
        subprocess.run([sys.executable, "-c", CHECK, site, root], check=True, env=env,
                       cwd=prefix)


if __name__ == "__main__":
    main(*sys.argv[1:4])
