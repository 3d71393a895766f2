"""Type stubs of safeform's C++ extension (the public names are re-exported by `safeform`)."""

from typing import Optional

import numpy as np

class Error(ValueError):
    """Bad input to safeform: the message says what, and where."""

class ScenarioError(Error):
    """A scenario file or text could not be loaded: "FILE:LINE: FIELD: what is wrong"."""

class Scenario:
    """A scenario: robots, formation, obstacles, sensing and controllers."""

    @staticmethod
    def load(path: str) -> Scenario:
        """Loads a scenario file (docs/scenario-format.md); raises ScenarioError."""
    @staticmethod
    def parse(text: str, source: str = "<string>") -> Scenario:
        """Parses scenario YAML text; errors name `source` as the file."""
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
