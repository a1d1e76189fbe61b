"""Draw the book's favicon, ``_static/favicon.png`` (set in ``_config.yml``, ``html: favicon``).

A circular object held by the two compliant two-link fingers of the paper's gripper, seen
from above the robot's face. Drawn large with Pillow and scaled down (anti-aliased); the
committed PNG is the output, rerun this only to change the picture::

    .venv/bin/python tools/make_favicon.py
"""

from __future__ import annotations

import math
from pathlib import Path

from PIL import Image, ImageDraw

SIZE = 64  # pixels of the committed icon
SCALE = 8  # drawn at SIZE * SCALE, then reduced
OUT = Path(__file__).resolve().parent.parent / "_static" / "favicon.png"
#: the same picture as /favicon.ico at the root of the build (html_extra_path: _extra), for
#: what browsers ask for on a page that links no icon (the root index.html only redirects)
ICO = Path(__file__).resolve().parent.parent / "_extra" / "favicon.ico"

OBJECT = (226, 141, 48, 255)  # the circle
LINK = (31, 78, 140, 255)  # the fingers and the robot's face
JOINT = (255, 255, 255, 255)


def finger(base: tuple[float, float], phi1: float, phi2: float, lengths: tuple[float, float],
           inward: int) -> list[tuple[float, float]]:
    """Base, joint 2 and tip of one finger (image coordinates, y down). ``phi1``: link 1 from
    the robot's face, ``phi2``: link 2 turned further towards the object (degrees);
    ``inward``: +1 if the object lies to the right of the base, -1 if to the left."""
    q1 = math.radians(phi1)
    q2 = math.radians(phi1 - phi2)
    x0, y0 = base
    x1, y1 = x0 + inward * lengths[0] * math.cos(q1), y0 - lengths[0] * math.sin(q1)
    x2, y2 = x1 + inward * lengths[1] * math.cos(q2), y1 - lengths[1] * math.sin(q2)
    return [(x0, y0), (x1, y1), (x2, y2)]


def draw() -> Image.Image:
    n = SIZE * SCALE
    u = n / 64.0  # drawing unit: the icon is laid out on a 64 x 64 grid
    img = Image.new("RGBA", (n, n), (0, 0, 0, 0))
    d = ImageDraw.Draw(img)
    cx, cy, r = 32 * u, 30 * u, 12 * u
    d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=OBJECT)
    d.rounded_rectangle([2 * u, 55 * u, 62 * u, 62 * u], radius=2 * u, fill=LINK)
    w = round(6 * u)
    for inward, bx in ((1, 12 * u), (-1, 52 * u)):
        pts = finger((bx, 56 * u), 95, 39, (20 * u, 14.5 * u), inward)
        d.line(pts, fill=LINK, width=w, joint="curve")
        for x, y in pts[:2]:
            d.ellipse([x - w * 0.8, y - w * 0.8, x + w * 0.8, y + w * 0.8], fill=LINK)
            d.ellipse([x - w * 0.3, y - w * 0.3, x + w * 0.3, y + w * 0.3], fill=JOINT)
        x, y = pts[2]
        d.ellipse([x - w / 2, y - w / 2, x + w / 2, y + w / 2], fill=LINK)
    return img.resize((SIZE, SIZE), Image.LANCZOS)


if __name__ == "__main__":
    OUT.parent.mkdir(exist_ok=True)
    ICO.parent.mkdir(exist_ok=True)
    picture = draw()
    picture.save(OUT, optimize=True)
    picture.save(ICO, sizes=[(32, 32), (64, 64)])
    for path in (OUT, ICO):
        print(f"{path} ({path.stat().st_size} bytes)")
