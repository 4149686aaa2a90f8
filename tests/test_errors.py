"""Every error pushjax raises on purpose derives from PushjaxError and keeps its built-in base."""
import importlib

import pytest

from pushjax.errors import PushjaxError, first_line

ERRORS = [("pushjax.config", "ConfigError", ValueError), ("pushjax.scene", "ObjectFileError", ValueError),
          ("pushjax.training.checkpoint", "CheckpointError", RuntimeError),
          ("pushjax.cli_args", "UsageError", ValueError), ("pushjax.evaluation.video", "VideoError", RuntimeError),
          ("pushjax.real.perception", "PerceptionError", RuntimeError),
          ("pushjax.real.controller", "ControllerError", RuntimeError), ("pushjax.real.robot", "RobotError", RuntimeError),
          ("pushjax.real.handeye", "CalibrationError", RuntimeError),
          ("pushjax.real.robot_model", "RobotModelError", ValueError),
          ("pushjax.real.deploy", "RunConfigError", ValueError), ("pushjax.shapes", "ShapeFamilyError", ValueError),
          ("pushjax.ik", "IKError", RuntimeError), ("pushjax.policy", "PolicyMismatchError", RuntimeError)]


@pytest.mark.parametrize("module,name,base", ERRORS)
def test_error_classes_share_the_root(module, name, base):
    cls = getattr(importlib.import_module(module), name)
    assert issubclass(cls, PushjaxError) and issubclass(cls, base)


def test_first_line():
    assert first_line(ValueError("bad value\nmore detail")) == "bad value"
    assert first_line(KeyError()) == "KeyError"
