"""Exceptions raised by gyro_sim_ros.

All errors derive from :class:`GyroSimError`, so a caller can catch one type.
"""


class GyroSimError(Exception):
    """Base class of every error raised by this package."""


class ParameterError(GyroSimError, ValueError):
    """A device, model or solver parameter is invalid (names the field)."""


class InputError(GyroSimError, ValueError):
    """A base-motion sample, time stamp or array has an invalid value or shape."""


def parse_problem(exc: BaseException) -> str:
    """Return a file parser's error on one line: a YAML error's problem and where it is.

    ``yaml.YAMLError`` prints the offending line and a caret over several lines; this
    keeps ``line L, column C: problem``. Any other exception: its message, whitespace folded.
    """
    problem = getattr(exc, "problem", None)
    if not problem:
        return " ".join(str(exc).split())
    mark = getattr(exc, "problem_mark", None)
    return problem if mark is None else f"line {mark.line + 1}, column {mark.column + 1}: {problem}"
