"""The README's picture from a demo's output folder: Figure 3 (both robots on their paths) beside Figure 5
(the phase plot: the team on the line's zero set, then on the circle's after the switch), one PNG.

    ./spfp demo --embedded --nominal --out runs/readme && ./spfp _sh -c "python tools/readme_figure.py runs/readme"
"""

from __future__ import annotations

import sys
from pathlib import Path

from PIL import Image

OUT = Path(__file__).resolve().parent.parent / "docs" / "images" / "demo.png"


def main(argv: list[str]) -> int:
    if len(argv) != 1 or not (Path(argv[0]) / "figures").is_dir():
        print("usage: readme_figure.py DEMO_OUT (a folder with figures/ from ./spfp demo)", file=sys.stderr)
        return 2
    figs = Path(argv[0]) / "figures"
    a, b = (Image.open(figs / name).convert("RGB") for name in ("fig3_outputs.png", "fig5_phase.png"))
    b = b.resize((round(b.width * a.height / b.height), a.height))
    out = Image.new("RGB", (a.width + b.width, a.height), "white")
    out.paste(a, (0, 0))
    out.paste(b, (a.width, 0))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    out.save(OUT, optimize=True)
    print(f"wrote {OUT} ({out.width} x {out.height})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
