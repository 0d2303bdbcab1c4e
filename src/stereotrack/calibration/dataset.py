"""A folder of calibration pictures: ``NAME.png`` with both robots' joint positions, either in
``NAME.json`` beside it,

    {"q_follower_deg": [A1, .., A6], "q_leader_deg": [A1, .., A6]}

or in one ``joints.csv`` for the folder, with a header
``image,f1,f2,f3,f4,f5,f6,l1,l2,l3,l4,l5,l6`` (the picture's file name, the follower's then the
leader's joints in degrees). Pictures are read with OpenCV (any format it reads: .png, .jpg,
.bmp, .tif) in the name order. :func:`write_dataset` writes the JSON form.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from stereotrack.calibration.procedure import Frame
from stereotrack.calibration.render import import_cv2
from stereotrack.errors import InvalidInputError

__all__ = ["read_dataset", "write_dataset"]

_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def _joints(value: object, what: str, n: int) -> np.ndarray:
    if not (isinstance(value, list) and len(value) == n and all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in value)):
        raise InvalidInputError(what, f"{n} finite joint values in degrees", repr(value))
    return np.radians(np.asarray(value, dtype=float))


def read_dataset(folder: Path, n_joints: int = 6) -> list[Frame]:
    """The pictures and joints of a folder (module docstring)."""
    cv2 = import_cv2()
    if not folder.is_dir():
        raise InvalidInputError("--images", "a folder of pictures", f"{folder} (not a folder)")
    images = sorted(p for p in folder.iterdir() if p.suffix.lower() in _IMAGE_SUFFIXES)
    if not images:
        raise InvalidInputError("--images", "a folder with pictures (.png, .jpg, ...)",
                                f"{folder}: none")
    table: dict[str, tuple[list, list]] = {}
    csv_path = folder / "joints.csv"
    if csv_path.is_file():
        with csv_path.open(newline="") as fh:
            for row in csv.DictReader(fh):
                try:
                    f = [float(row[f"f{i}"]) for i in range(1, n_joints + 1)]
                    m = [float(row[f"l{i}"]) for i in range(1, n_joints + 1)]
                except (KeyError, TypeError, ValueError):
                    raise InvalidInputError(str(csv_path), "columns image, f1..f6, l1..l6 with "
                                            "numbers", repr(row)) from None
                table[str(row.get("image", ""))] = (f, m)
    frames = []
    for path in images:
        if path.name in table:
            f, m = table[path.name]
        else:
            meta = path.with_suffix(".json")
            if not meta.is_file():
                raise InvalidInputError(str(path), f"its joints in {meta.name} or in "
                                        f"joints.csv", "neither")
            try:
                data = json.loads(meta.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise InvalidInputError(str(meta), "a JSON object", str(exc)) from None
            if not isinstance(data, dict):
                raise InvalidInputError(str(meta), "a JSON object", type(data).__name__)
            f, m = data.get("q_follower_deg"), data.get("q_leader_deg")
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise InvalidInputError(str(path), "a picture OpenCV can read", "unreadable")
        frames.append(Frame(path.stem, image[..., ::-1].copy(),
                            _joints(f, f"{path.name} q_follower_deg", n_joints),
                            _joints(m, f"{path.name} q_leader_deg", n_joints)))
    return frames


def write_dataset(folder: Path, frames: list[Frame]) -> None:
    """``NAME.png`` and ``NAME.json`` per frame (module docstring)."""
    cv2 = import_cv2()
    folder.mkdir(parents=True, exist_ok=True)
    for f in frames:
        rgb = f.image if f.image.ndim == 3 else np.repeat(f.image[..., None], 3, axis=2)
        cv2.imwrite(str(folder / f"{f.name}.png"), rgb[..., ::-1])
        (folder / f"{f.name}.json").write_text(json.dumps({
            "q_follower_deg": np.degrees(f.q_follower_rad).tolist(),
            "q_leader_deg": np.degrees(f.q_leader_rad).tolist()}, indent=1) + "\n")
