"""Load the compiled binding of a generated folder: a Python controller, or a model-only folder's model."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from .. import naming
from ..errors import BindingError, SmcgenError
from ..status import BITS
from .compile import compile_folder, extension_path, is_current

# manifest "precision" -> numpy dtype of the C real type
DTYPES = {"double": np.float64, "float": np.float32}


class Params:
    """Named, writable numpy views into the C params struct of one controller.

    `ctl.params.K` is a live (n,) view; `ctl.params.K = [1, 2]` writes through.
    """

    def __init__(self, owner: Any, layout: list[dict[str, Any]], dtype: Any = np.float64) -> None:
        # The memoryview does not own the C struct: keep its owner alive with the views.
        object.__setattr__(self, "_owner", owner)
        flat = np.frombuffer(owner.params_memory(), dtype=dtype)
        views = {f["name"]: flat[f["offset"] : f["offset"] + f["size"]] for f in layout}
        object.__setattr__(self, "_views", views)
        object.__setattr__(self, "_flat", flat)

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self._views[name]
        except KeyError:
            raise AttributeError(f"no parameter {name!r}; parameters are {list(self._views)}") from None

    def __setattr__(self, name: str, value: Any) -> None:
        view = self.__getattr__(name)
        view[:] = np.broadcast_to(np.asarray(value, dtype=float), view.shape)  # rounds for float builds

    def __dir__(self) -> list[str]:
        return list(self._views)

    def names(self) -> list[str]:
        return list(self._views)

    def as_dict(self) -> dict[str, np.ndarray]:
        """A copy of every field."""
        return {k: v.copy() for k, v in self._views.items()}

    def __repr__(self) -> str:
        return "Params(" + ", ".join(f"{k}={v.tolist()}" for k, v in self._views.items()) + ")"


class Controller:
    """The generated C controller, stepped from Python with the same semantics as the C step.

    y (ny,) and ref (nref,) in, u (n,) out; `status`, `s`, `u_raw` after each step.
    """

    def __init__(self, module: ModuleType, manifest: dict[str, Any], folder: Path) -> None:
        self.folder = folder
        self.module = module
        self.manifest = manifest
        self._c = module.Controller()
        # step(y (ny,), ref (nref,)) -> saturated command u (n,): the bound C method itself,
        # so a call costs no Python frame.
        self.step = self._c.step
        self.precision: str = manifest.get("precision", "double")
        self.params = Params(self._c, manifest["params"], DTYPES[self.precision])
        self.n: int = manifest["n"]
        self.ny: int = manifest["ny"]
        self.nref: int = manifest["nref"]
        self.sample_time: float = manifest["sample_time"]
        self.joint_names: list[str] = manifest["joint_names"]
        # Position-only controllers carry the observer of docs/equations.md §4 (nx = 3n), measured
        # [q, tau] ones the estimator of docs/estimator.md (nx = 4n, kind "estimator"), else None.
        self.observer: dict[str, Any] | None = manifest.get("observer")
        self.nx: int = self.observer["nx"] if self.observer else 0

    def reset(self, xhat0: np.ndarray | None = None) -> None:
        """Clear the state (held command, outputs, status); parameters are kept.

        With an observer the estimate restarts from the first measurement, (q, 0, 0), or from
        xhat0 (3n,) = (q, qd, qdd)-hat at the time of the next step when given (the estimator of
        measured [q, tau]: (4n,) = (q, qd, qdd, d)-hat, restarting from (q, 0, 0, 0)).
        """
        if xhat0 is not None and self.observer is None:
            raise BindingError("xhat0 given, but this controller has no observer (measured is the full state)")
        self._c.reset()
        if xhat0 is not None:
            try:
                self._c.set_xhat(np.asarray(xhat0, dtype=float).reshape(-1))
            except ValueError as err:
                raise BindingError(f"xhat0: {err}") from None

    @property
    def xhat(self) -> np.ndarray:
        """The observer's estimate (q, qd, qdd)-hat (3n,), or the estimator's (q, qd, qdd, d)-hat (4n,),
        after the last step."""
        if self.observer is None:
            raise AttributeError("this controller has no observer (measured is the full state)")
        return self._c.xhat

    @property
    def w(self) -> np.ndarray:
        """Super-twisting's integral state w (n,) after the last step (docs/equations.md §6.2)."""
        if "law_state" not in self.manifest:
            raise AttributeError(f"switching {self.manifest['switching']!r} has no state w (super_twisting has)")
        return self._c.w

    def init(self) -> None:
        """Parameters back to the robot file's values, then reset."""
        self._c.init()

    @property
    def status(self) -> int:
        return self._c.status

    @property
    def s(self) -> np.ndarray:
        return self._c.s

    @property
    def u_raw(self) -> np.ndarray:
        return self._c.u_raw

    @property
    def u(self) -> np.ndarray:
        return self._c.u


def _import(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise BindingError(f"{path}: cannot be imported as a Python extension")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check_status_bits(module: ModuleType, folder: Path) -> None:
    """The binding's STATUS_* constants (the header's macros) against smcgen.status."""
    wrong = [b.name for b in BITS
             if getattr(module, f"STATUS_{b.name}", b.value if b.observer_only else None) != b.value]
    if wrong:
        raise BindingError(f"{folder}: its status bits {wrong} are not those of this smcgen (smcgen.status); "
                           "rebuild it with smcgen build")


class Model:
    """The compiled model of a model-only folder: its functions with the robot file's values.

    ``model.M(q)`` (n, n), ``C(q, qd)``, ``G(q)``, ``Fv(qd)``, their time derivatives, ``nle``,
    ``tau``, ``MCG(q, qd)`` (the tuple (M, C, G)): the functions of the header, through the same C (manifest
    "functions" lists them).
    """

    def __init__(self, module: ModuleType, manifest: dict[str, Any], folder: Path) -> None:
        self.folder = folder
        self.module = module
        self.manifest = manifest
        self.n: int = manifest["n"]
        self.joint_names: list[str] = manifest["joint_names"]
        self.functions: list[str] = list(manifest["functions"])

    def __getattr__(self, name: str) -> Any:
        if name in self.__dict__.get("functions", ()):
            return getattr(self.module, name)
        raise AttributeError(f"no model function {name!r}; the folder has {self.__dict__.get('functions')}")


def _manifest(folder: Path) -> dict[str, Any]:
    try:
        return json.loads((folder / naming.MANIFEST).read_text())
    except (OSError, ValueError) as err:
        raise BindingError(f"{folder}: not a generated smcgen folder ({naming.MANIFEST}: {err})") from None


def _module(folder: Path, manifest: dict[str, Any]) -> ModuleType:
    """The folder's extension, compiled first if missing or stale."""
    robot = manifest["robot"]
    if not is_current(folder, robot):
        try:
            compile_folder(folder, robot, python=True)
        except SmcgenError as err:
            raise BindingError(f"{folder}: {err}") from None
    return _import(extension_path(folder, robot), manifest["extension_module"])


def _model_only(manifest: dict[str, Any]) -> bool:
    return "controller" in manifest and manifest["controller"] is None


def load_controller(folder: str | Path) -> Controller:
    """Import the binding of a generated folder, compiling it first if missing or stale."""
    folder = Path(folder)
    manifest = _manifest(folder)
    if _model_only(manifest):
        raise BindingError(f"{folder}: a model-only folder (its robot file has no controller section): "
                           "no step; load its model with smcgen.load_model")
    module = _module(folder, manifest)
    _check_status_bits(module, folder)
    return Controller(module, manifest, folder)


def load_model(folder: str | Path) -> Model:
    """Import the binding of a model-only folder (smcgen build of a file without a controller)."""
    folder = Path(folder)
    manifest = _manifest(folder)
    if not _model_only(manifest):
        raise BindingError(f"{folder}: a controller's folder, not a model-only one: use smcgen.load_controller "
                           "(its binding has the same model functions)")
    return Model(_module(folder, manifest), manifest, folder)
