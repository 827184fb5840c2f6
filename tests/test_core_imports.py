"""msea_drake.core is plain Python and numpy: importing it loads no pydrake.

The README promises the core can run in a real control loop without Drake;
the Drake-backed pieces (e.g. the Eigen positive-definiteness test and
inverse of the arm's projection) are passed in by the systems layer.
"""

import subprocess
import sys

# Run in a fresh interpreter: the test session itself has pydrake loaded.
_CODE = """
import importlib, pkgutil, sys
import msea_drake.core as core
names = sorted(m.name for m in pkgutil.iter_modules(core.__path__, core.__name__ + "."))
assert len(names) >= 10, names
for name in names:
    importlib.import_module(name)
print(len(names))
print(" ".join(sorted(m for m in sys.modules if m == "pydrake" or m.startswith("pydrake."))))
"""


def test_every_core_module_imports_without_pydrake():
    result = subprocess.run(
        [sys.executable, "-c", _CODE], capture_output=True, text=True, timeout=120, check=False
    )
    assert result.returncode == 0, result.stderr
    count, loaded = [*result.stdout.splitlines(), "", ""][:2]
    assert int(count) >= 10
    assert loaded == "", f"msea_drake.core loads pydrake: {loaded}"
