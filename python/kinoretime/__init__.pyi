from ._native import KinoretimeError as KinoretimeError
from ._native import Path as Path
from ._native import Robot as Robot
from ._native import UrdfError as UrdfError

__version__: str
