"""`import viscorough` without its compiled module says how to build it."""

import shutil
import subprocess
import sys
from pathlib import Path

import viscorough

# Runs the import with only the Python files on the path: the editable-install
# finder (scikit-build-core) would otherwise map the package to the build.
IMPORT_ONLY_SOURCES = """
import sys
sys.meta_path = [f for f in sys.meta_path
                 if type(f).__name__ != "ScikitBuildRedirectingFinder"]
sys.path.insert(0, sys.argv[1])
import viscorough
"""


def test_import_without_the_compiled_module_says_how_to_build(tmp_path):
    package = Path(viscorough.__file__).parent
    shutil.copytree(package, tmp_path / "viscorough",
                    ignore=shutil.ignore_patterns("_core*.so", "_core*.pyd",
                                                  "__pycache__"))
    out = subprocess.run([sys.executable, "-c", IMPORT_ONLY_SOURCES, str(tmp_path)],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode != 0
    message = out.stderr.strip().splitlines()[-1]
    assert message.startswith("ImportError: viscorough's compiled module")
    assert "python3 -m pip install ." in message
    assert "libfftw3-dev" in message
