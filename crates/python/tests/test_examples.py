"""Both examples run from a fresh folder; the notebook is stored with its outputs."""

import json
import shutil
import subprocess
import sys

from conftest import ROOT

EXAMPLES = ROOT / "examples"


def test_quickstart_runs(tmp_path):
    p = subprocess.run([sys.executable, str(EXAMPLES / "quickstart.py")], cwd=tmp_path,
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    assert "<aaslip.Gait AASLIP h=0.95" in p.stdout and "<aaslip.Utility" in p.stdout
    assert (tmp_path / "quickstart.sqlite").exists() and (tmp_path / "quickstart.png").exists()


def test_the_notebook_runs_and_is_stored_with_outputs(tmp_path):
    import nbformat
    from nbclient import NotebookClient

    stored = json.loads((EXAMPLES / "explore.ipynb").read_text())
    code = [c for c in stored["cells"] if c["cell_type"] == "code"]
    assert code and all(c["outputs"] for c in code), "every code cell is stored with its output"
    nb = nbformat.read(str(EXAMPLES / "explore.ipynb"), as_version=4)
    shutil.copy(EXAMPLES / "explore.ipynb", tmp_path)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    for c in nb.cells:
        if c.cell_type == "code":
            assert not [o for o in c.outputs if o.output_type == "error"], c.source
    assert (tmp_path / "explore.sqlite").exists()
