"""Type stubs of the extension module `airship._airship` (the Rust side of `import airship`)."""

from typing import Callable, Optional, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

class ScenarioError(ValueError):
    """A scenario that cannot be used; the message is the CLI's."""

    file: Optional[str]
    field: Optional[str]
    value: Optional[str]
    allowed: Optional[str]
    line: Optional[int]
    column: Optional[int]

Overrides = Sequence[tuple[str, str]]

def load(source: str, overrides: Overrides = ...) -> tuple[str, str]: ...
def validate(text: str, file: str = "<dict>", overrides: Overrides = ...) -> str: ...
def list_builtins() -> list[str]: ...
def simulate(
    source: Optional[str] = None, text: Optional[str] = None, file: str = "<dict>", overrides: Overrides = ...
) -> Flight: ...
def uq(
    source: Optional[str] = None,
    text: Optional[str] = None,
    file: str = "<dict>",
    overrides: Overrides = ...,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    sampler: Optional[str] = None,
    threads: int = 0,
    lanes: Optional[int] = None,
    keep: Sequence[int] = ...,
    progress: Optional[Callable[[int, int], None]] = None,
) -> StudyResults: ...

class Flight:
    """One flight: every column of timeseries.csv as arrays, its summary and verdicts."""

    t_s: npt.NDArray[np.float64]
    position_m: npt.NDArray[np.float64]
    velocity_m_s: npt.NDArray[np.float64]
    reference_m: npt.NDArray[np.float64]
    attitude_rad: npt.NDArray[np.float64]
    attitude_error_rad: npt.NDArray[np.float64]
    thrust_cmd_n: npt.NDArray[np.float64]
    torque_cmd_nm: npt.NDArray[np.float64]
    lift_n: npt.NDArray[np.float64]
    rotor_speeds_rad_s: npt.NDArray[np.float64]
    wind_m_s: npt.NDArray[np.float64]
    columns: list[str]
    @property
    def summary(self) -> dict: ...
    @property
    def requirements(self) -> list[dict]: ...
    @property
    def passed(self) -> bool: ...
    @property
    def failed(self) -> list[str]: ...
    @property
    def outcome(self) -> str: ...
    def table(self) -> dict[str, npt.NDArray[np.float64]]: ...
    def to_pandas(self): ...
    def __len__(self) -> int: ...

class StudyResults:
    """A study's results (wrapped by airship.Study)."""

    times_s: npt.NDArray[np.float64]
    variables: list[str]
    controllers: list[str]
    seed: int
    sampler: str
    n: int
    input_names: list[str]
    requirement_names: list[str]
    wall_time_s: float
    @property
    def kept(self) -> list[int]: ...
    @property
    def completed(self) -> int: ...
    def mean(self, controller: Optional[str] = None) -> npt.NDArray[np.float64]: ...
    def std(self, controller: Optional[str] = None) -> npt.NDArray[np.float64]: ...
    def min(self, controller: Optional[str] = None) -> npt.NDArray[np.float64]: ...
    def max(self, controller: Optional[str] = None) -> npt.NDArray[np.float64]: ...
    def quantiles(self, levels: Sequence[float], controller: Optional[str] = None) -> npt.NDArray[np.float64]: ...
    def samples(self, controller: Optional[str] = None) -> dict: ...
    def trajectory(self, index: int, controller: Optional[str] = None) -> npt.NDArray[np.float64]: ...
    def ok_count(self, controller: Optional[str] = None) -> int: ...
