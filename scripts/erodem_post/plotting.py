"""matplotlib (Agg, no display) and pyvista (off-screen) set-up shared by the figures."""
import os

os.environ.setdefault("MPLBACKEND", "Agg")
# The VTK wheel picks its GL at run time; on a headless Debian only OSMesa works without a
# display and this variable must be set before VTK creates a window (TOOLING.md).
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DPI = 100


def figure(size, nrows=1, ncols=1, **kw):
    """A figure of exactly `size` = (width, height) pixels."""
    w, h = size
    fig, axes = plt.subplots(nrows, ncols, figsize=(w / DPI, h / DPI), dpi=DPI, **kw)
    return fig, axes


def save(fig, path, caption_lines):
    """Writes the PNG at the figure's pixel size, the run caption at the bottom."""
    fig.text(0.5, 0.01, "\n".join(caption_lines), ha="center", va="bottom", fontsize=8, color="0.25")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print(f"wrote {path}")
