from ._native import InfeasibleError as InfeasibleError
from ._native import KinoretimeError as KinoretimeError
from ._native import Path as Path
from ._native import Retimed as Retimed
from ._native import Retimer as Retimer
from ._native import Robot as Robot
from ._native import UrdfError as UrdfError

__version__: str
