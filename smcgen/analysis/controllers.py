"""The compiled controller an analysis runs: an existing generated folder, or a fresh build."""

from __future__ import annotations

import json
from pathlib import Path

from .. import naming
from ..errors import AnalysisError


def controller_for(robot_file: Path, robot, folder: Path | None, build_into: Path):
    """load_controller(folder) after checking it was generated from this robot file's input;
    without `folder`, build the controller into `build_into` first."""
    from ..bind.runtime import load_controller
    from ..pipeline import build, input_hash

    # Absolute paths: the compile step runs in other working folders, and Dask workers too.
    if folder is None:
        return load_controller(Path(build(robot_file, out=Path(build_into).resolve())).resolve())
    folder = Path(folder).resolve()
    try:
        manifest = json.loads((folder / naming.MANIFEST).read_text())
    except (OSError, ValueError) as err:
        raise AnalysisError(f"{folder}: not a generated smcgen folder ({err})") from None
    if manifest.get("input_hash") != input_hash(robot.description):
        raise AnalysisError(f"{folder}: generated from a different robot description than {robot_file} "
                            "(rebuild it, or leave out --controller to build one)")
    return load_controller(folder)
