"""Type stubs of safeform's C++ extension (the public names are re-exported by `safeform`)."""

from typing import Optional

import numpy as np

class Error(ValueError):
    """Bad input to safeform: the message says what, and where."""

class ScenarioError(Error):
    """A scenario file or text could not be loaded: "FILE:LINE: FIELD: what is wrong"."""

Vector = np.ndarray  # a 2-vector [x, y]

class Team:
    """What every robot of a team knows: its formation slots, the graph and the goal (SI units)."""

    def __init__(
        self,
        formation_offsets_m: np.ndarray,
        formation_edges: list[tuple[int, int]],
        goal_m: Vector,
        robot_radius_m: float = 0.05,
        max_speed_mps: float = 0.2,
        communication_range_m: float = 1.0,
    ) -> None: ...
    formation_edges: list[tuple[int, int]]
    goal_m: Vector
    robot_radius_m: float
    max_speed_mps: float
    communication_range_m: float
    size: int

class ControllerParams:
    """Every controller's parameter block: the defaults, or a scenario's `controllers:`."""

    def __init__(
        self,
        composed: dict = ...,
        distributed_cbf: dict = ...,
        distributed_mpc: dict = ...,
        rigid_elastic: dict = ...,
    ) -> None: ...
    def of(self, controller: str) -> dict: ...

class ObstacleEstimate:
    """An obstacle as a robot perceives it (world frame)."""

    def __init__(
        self,
        polygon_m: np.ndarray,
        velocity_mps: Vector = ...,
        acceleration_mps2: Vector = ...,
        margin_m: float = 0.0,
        confidence: float = 1.0,
    ) -> None: ...
    polygon_m: list[Vector]
    velocity_mps: Vector
    acceleration_mps2: Vector
    margin_m: float
    confidence: float

class NeighborMessage:
    """What a robot sends its graph neighbours each step."""

    sender: int
    stamp_s: float
    position_m: Vector
    velocity_mps: Vector
    payload: list[float]
    escaping: bool
    yielding: bool
    escape_clearance_m: float

class Beacon:
    """What a robot sends every teammate within range each step."""

    @staticmethod
    def of(message: NeighborMessage) -> Beacon: ...
    sender: int
    stamp_s: float
    position_m: Vector
    velocity_mps: Vector
    escaping: bool
    yielding: bool
    escape_clearance_m: float

class AgentInput:
    """Everything one controller step may read."""

    def __init__(
        self,
        robot: int,
        time_s: float,
        position_m: Vector,
        heading_rad: float = 0.0,
        velocity_mps: Vector = ...,
        obstacles: list[ObstacleEstimate] = ...,
        inbox: list[NeighborMessage] = ...,
        beacons: list[Beacon] = ...,
        sensed_robots_m: Optional[np.ndarray] = None,
        scan_points_m: Optional[np.ndarray] = None,
        nominal_mps: Optional[Vector] = None,
    ) -> None: ...

class StepResult:
    """What one controller step returned."""

    command_mps: Vector
    status: str
    mode: str
    outbox: NeighborMessage
    qp_status: str
    qp_rows: int
    safety_slack_m: float

class Controller:
    """One robot's controller, the same object the simulator steps."""

    @staticmethod
    def create(
        name: str, robot: int, team: Team, params: Optional[ControllerParams] = None
    ) -> Controller: ...
    def step(self, input: AgentInput) -> StepResult: ...
    def reset(self) -> None: ...
    name: str
    robot: int
    takes_nominal: bool

class Scenario:
    """A scenario: robots, formation, obstacles, sensing and controllers."""

    @staticmethod
    def load(path: str) -> Scenario:
        """Loads a scenario file (docs/scenario-format.md); raises ScenarioError."""
    @staticmethod
    def parse(text: str, source: str = "<string>") -> Scenario:
        """Parses scenario YAML text; errors name `source` as the file."""
    @staticmethod
    def from_dict(fields: dict, source: str = "<dict>") -> Scenario:
        """A scenario built in code: a dict with the file format's keys; raises ScenarioError."""
    @property
    def name(self) -> str: ...
    @property
    def robots(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def controller(self) -> str: ...
    @property
    def perception(self) -> str: ...
    @property
    def goal_m(self) -> np.ndarray: ...
    @property
    def formation_offsets_m(self) -> np.ndarray: ...
    @property
    def formation_edges(self) -> list[tuple[int, int]]: ...
    @property
    def team(self) -> Team: ...
    @property
    def controller_params(self) -> ControllerParams: ...
    @property
    def sensing_range_m(self) -> float: ...

class _RunArrays:
    t: np.ndarray
    positions: np.ndarray
    headings: np.ndarray
    commands: np.ndarray
    modes: list[list[str]]
    metrics_json: str
    stop_reason: str

def _simulate(
    scenario: Scenario,
    controller: Optional[str],
    perception: Optional[str],
    seed: Optional[int],
    steps: Optional[int],
    threads: int,
) -> _RunArrays: ...
def _signed_distance(polygon: np.ndarray, point: np.ndarray) -> dict: ...
def _solve_qp(
    H: np.ndarray,
    f: np.ndarray,
    A: Optional[np.ndarray],
    b: Optional[np.ndarray],
    lo: Optional[np.ndarray],
    hi: Optional[np.ndarray],
) -> dict: ...
