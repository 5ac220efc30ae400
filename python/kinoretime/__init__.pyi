from ._native import Contact as Contact
from ._native import ContactForces as ContactForces
from ._native import ContactReport as ContactReport
from ._native import ContactSchedule as ContactSchedule
from ._native import ContactSeries as ContactSeries
from ._native import FeedForward as FeedForward
from ._native import InfeasibleError as InfeasibleError
from ._native import KinoretimeError as KinoretimeError
from ._native import Path as Path
from ._native import Retimed as Retimed
from ._native import Retimer as Retimer
from ._native import Robot as Robot
from ._native import RowTable as RowTable
from ._native import StabilityStats as StabilityStats
from ._native import SteppingMotion as SteppingMotion
from ._native import UnboundedError as UnboundedError
from ._native import UrdfError as UrdfError
from ._native import admissible_polygon as admissible_polygon
from ._native import force_model as force_model
from ._native import stepping_motion as stepping_motion
from ._native import walking_motion as walking_motion

__version__: str
