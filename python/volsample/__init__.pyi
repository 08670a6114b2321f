# Type stubs for volsample (the extension module volsample._core re-exported).
from os import PathLike
from typing import Any, Callable, Mapping, Optional, Sequence, Tuple, Union, overload, Literal

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, bytes, PathLike[str]]
_Scene = Union[Mapping[str, Any], str, PathLike[str]]
_Region = Union[Tuple[Tuple[int, int, int], Tuple[int, int, int]], Sequence[Sequence[int]], Sequence[int]]
_Progress = Callable[[float, str], Any]
_Model = Literal["distance", "paper", "exact", "point"]
_DType = Literal["uint8", "uint16", "float32"]
_Kernel = Literal["bartlett", "box", "gaussian", "cell"]
_Reconstruction = Literal["trilinear", "cubic", "distance", "creases"]

class Error(ValueError):
    """Bad input; str(e) is the command line's one-line message."""

class Volume:
    """A dense volume: a grid and its voxels (see help(volsample.Volume))."""

    @property
    def data(self) -> np.ndarray:
        """The stored voxels, no copy: shape (nx, ny, nz), data[i, j, k], dtype uint8/uint16/float32."""
    def density(self) -> npt.NDArray[np.float32]:
        """D as a new float32 array of the same shape."""
    @property
    def affine(self) -> npt.NDArray[np.float64]:
        """(4, 4): world = affine @ [i, j, k, 1]."""
    @property
    def labels(self) -> Optional[np.ndarray]:
        """voxelize(labels=True): (nx, ny, nz) uint8/uint16, 1 + object index where its density >= 0.5, else 0."""
    @property
    def fractions(self) -> Optional[np.ndarray]:
        """voxelize(fractions=True): (nx, ny, nz, objects), each object's densities."""
    @property
    def metadata(self) -> dict[str, str]: ...
    @metadata.setter
    def metadata(self, value: Mapping[str, Any]) -> None: ...
    @property
    def shape(self) -> Tuple[int, int, int]: ...
    @property
    def dtype(self) -> np.dtype[Any]: ...
    @property
    def origin(self) -> Tuple[float, float, float]: ...
    @property
    def spacing(self) -> Tuple[float, float, float]: ...
    @property
    def nbytes(self) -> int: ...
    @property
    def stats(self) -> Optional[dict[str, Any]]: ...
    @staticmethod
    def from_array(
        array: npt.ArrayLike,
        affine: Optional[npt.ArrayLike] = None,
        *,
        origin: Optional[Sequence[float]] = None,
        spacing: Union[None, float, Sequence[float]] = None,
        metadata: Optional[Mapping[str, Any]] = None,
    ) -> Volume: ...
    def __array__(self, dtype: Any = None) -> np.ndarray: ...

def voxelize(
    scene: _Scene,
    *,
    model: Optional[_Model] = None,
    dtype: Optional[_DType] = None,
    filter: Optional[_Kernel] = None,
    radius: Optional[float] = None,
    sigma: Optional[float] = None,
    threads: int = 0,
    region: Optional[_Region] = None,
    progress: Optional[_Progress] = None,
    labels: bool = False,
    fractions: bool = False,
    levels: Optional[int] = None,
) -> Any: ...  # a Volume, or with levels=N a list of N Volumes (an OME-Zarr pyramid's levels)

def voxelize_mesh(
    mesh: Union[_Path, Tuple[npt.ArrayLike, npt.ArrayLike], Any],
    *,
    res: Optional[int] = None,
    spacing: Optional[float] = None,
    model: Optional[_Model] = None,
    dtype: Optional[_DType] = None,
    filter: Optional[_Kernel] = None,
    radius: Optional[float] = None,
    sigma: Optional[float] = None,
    solid: Union[bool, Literal["auto", "true", "false"]] = "auto",
    thickness: Optional[float] = None,
    threads: int = 0,
    region: Optional[_Region] = None,
    progress: Optional[_Progress] = None,
) -> Volume: ...

def load(path: _Path, *, region: Optional[_Region] = None, level: Optional[int] = None) -> Volume: ...

def save(
    volume: Union[Volume, Sequence[Volume]],
    path: _Path,
    *,
    encoding: Literal["gzip", "raw"] = "gzip",
    compression: Union[Literal["fast", "default", "best"], int, None] = None,
    chunks: Union[int, Tuple[int, int, int], None] = None,
) -> None: ...

class Scene:
    """A scene parsed once, voxelized block by block (volsample.distributed ships it)."""

    def __init__(self, scene: _Scene) -> None: ...
    @staticmethod
    def from_mesh(
        mesh: _Path,
        *,
        res: Optional[int] = None,
        spacing: Optional[float] = None,
        filter: Optional[_Kernel] = None,
        radius: Optional[float] = None,
        sigma: Optional[float] = None,
        solid: Union[bool, Literal["auto", "true", "false"]] = "auto",
        thickness: Optional[float] = None,
    ) -> Scene: ...
    @property
    def shape(self) -> Tuple[int, int, int]: ...
    @property
    def affine(self) -> npt.NDArray[np.float64]: ...
    @property
    def dtype(self) -> np.dtype[Any]: ...
    @property
    def model(self) -> str: ...
    @property
    def object_count(self) -> int: ...
    @property
    def name(self) -> str: ...
    def reach(
        self,
        *,
        model: Optional[_Model] = None,
        filter: Optional[_Kernel] = None,
        radius: Optional[float] = None,
        sigma: Optional[float] = None,
        level: int = 0,
    ) -> npt.NDArray[np.int64]:
        """(n, 2, 3): each top-level object's block [lo, hi) of the grid."""
    def voxelize(
        self,
        *,
        region: Optional[_Region] = None,
        objects: Optional[Sequence[int]] = None,
        model: Optional[_Model] = None,
        dtype: Optional[_DType] = None,
        filter: Optional[_Kernel] = None,
        radius: Optional[float] = None,
        sigma: Optional[float] = None,
        threads: int = 0,
        level: int = 0,
    ) -> Volume: ...
    def metadata(
        self,
        *,
        model: Optional[_Model] = None,
        dtype: Optional[_DType] = None,
        filter: Optional[_Kernel] = None,
        radius: Optional[float] = None,
        sigma: Optional[float] = None,
        level: int = 0,
    ) -> dict[str, str]: ...

@overload
def render(
    scene: _Scene,
    width: Optional[int] = None,
    height: Optional[int] = None,
    *,
    volume: Optional[Volume] = None,
    model: Optional[_Model] = None,
    dtype: Optional[_DType] = None,
    filter: Optional[_Kernel] = None,
    radius: Optional[float] = None,
    sigma: Optional[float] = None,
    threads: int = 0,
    tracer: Optional[Literal["discrete", "analytic"]] = None,
    antialias: Optional[Literal["off", "closeness", "coverage"]] = None,
    shading: Optional[Literal["phong", "flat"]] = None,
    normals: Optional[Literal["central", "catmull-rom", "bspline"]] = None,
    spp: Optional[int] = None,
    step: Optional[float] = None,
    threshold: Optional[float] = None,
    max_depth: Optional[int] = None,
    bisection_levels: Optional[int] = None,
    shadows: Optional[bool] = None,
    soft_shadows: Optional[bool] = None,
    reconstruction: Optional[_Reconstruction] = None,
    aovs: Literal[False] = False,
) -> npt.NDArray[np.uint8]: ...
@overload
def render(
    scene: _Scene,
    width: Optional[int] = None,
    height: Optional[int] = None,
    *,
    volume: Optional[Volume] = None,
    model: Optional[_Model] = None,
    dtype: Optional[_DType] = None,
    filter: Optional[_Kernel] = None,
    radius: Optional[float] = None,
    sigma: Optional[float] = None,
    threads: int = 0,
    tracer: Optional[Literal["discrete", "analytic"]] = None,
    antialias: Optional[Literal["off", "closeness", "coverage"]] = None,
    shading: Optional[Literal["phong", "flat"]] = None,
    normals: Optional[Literal["central", "catmull-rom", "bspline"]] = None,
    spp: Optional[int] = None,
    step: Optional[float] = None,
    threshold: Optional[float] = None,
    max_depth: Optional[int] = None,
    bisection_levels: Optional[int] = None,
    shadows: Optional[bool] = None,
    soft_shadows: Optional[bool] = None,
    reconstruction: Optional[_Reconstruction] = None,
    aovs: Literal[True],
) -> Tuple[npt.NDArray[np.uint8], dict[str, npt.NDArray[np.float32]]]: ...
