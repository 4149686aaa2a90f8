"""The bench/ scripts their tests import (bench/ is not a package), and the shipped evaluation
report those tests edit (its real layout)."""
import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
SHIPPED_REPORT = ROOT / "docs" / "generalization" / "cpu20-broad-bc10_e05_table1phys_200" / "report.json.gz"


def load_script(name: str):
    """bench/NAME.py as a module."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
