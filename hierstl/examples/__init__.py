"""The paper's scenarios: Example 4.1 and Section V (with our workspace, documented)."""

from .ball_recursion import BallTube, always_ball_tube, ball_predecessor_radius
from .example41 import (
    EpsilonSweepRow,
    Example41Exact,
    example41,
    example41_epsilon_sweep,
    example41_exact,
    example41_systems,
)
from .scenario import Scenario
from .section5 import section5, section5_regions, section5_systems
from .unicycle import (
    Unicycle,
    UnicycleCertificate,
    UnicycleScenario,
    certify_unicycle,
    unicycle,
    unicycle_interface,
    unicycle_scenario,
)

__all__ = [
    "BallTube",
    "EpsilonSweepRow",
    "Example41Exact",
    "Scenario",
    "always_ball_tube",
    "ball_predecessor_radius",
    "example41",
    "example41_epsilon_sweep",
    "example41_exact",
    "example41_systems",
    "section5",
    "section5_regions",
    "section5_systems",
    "Unicycle",
    "UnicycleCertificate",
    "UnicycleScenario",
    "certify_unicycle",
    "unicycle",
    "unicycle_interface",
    "unicycle_scenario",
]
