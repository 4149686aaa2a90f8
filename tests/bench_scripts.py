"""The bench/ scripts their tests import (bench/ is not a package), and the shipped evaluation
report those tests edit (its real layout)."""
import importlib.util
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SHIPPED_REPORT = ROOT / "docs" / "generalization" / "cpu20-broad-bc10_e05_table1phys_200" / "report.json.gz"


def load_script(name: str):
    """bench/NAME.py as a module, registered as NAME (dataclasses need it; a script importing
    another by name, as pooled_success imports paired_success, then shares this copy)."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
