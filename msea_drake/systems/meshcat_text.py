"""Text in a Meshcat scene: labels and legends drawn onto textured planes.

Meshcat (as served by Drake) has no text primitive, and its control panel is
not part of a ``StaticHtml`` replay. A label is therefore an image rendered by
matplotlib and applied as the texture of a rectangle, shipped to Meshcat as a
self-contained glTF (buffers and image as data URIs, an in-memory
``Mesh``), so it is part of live pages and of offline replays alike.

The rectangle stands upright in Drake's x-z plane and faces -y (the viewer's
default side), its lower-left corner at the node's origin. The material is
unlit (``KHR_materials_unlit``), so the text keeps its colours under any
lighting, and double-sided.
"""

import base64
import functools
import io
import json
import struct

from matplotlib.figure import Figure
from matplotlib.patches import FancyArrow, FancyBboxPatch, Rectangle
from pydrake.common import MemoryFile
from pydrake.geometry import InMemoryMesh, Mesh

#: Texture resolution (pixels per metre of label); 200 keeps 0.1 m text sharp
#: at the default camera distance while the legend's PNG stays < 100 KB.
PIXELS_PER_M = 200.0
_BACKGROUND_RGBA = (1.0, 1.0, 1.0, 0.85)
_EDGE_RGBA = (0.3, 0.3, 0.3, 1.0)


def _png(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", transparent=True)
    return buffer.getvalue()


def _canvas(width_m: float, height_m: float, dpi: float):
    # A pyplot-free Figure: no backend is selected (this runs inside notebooks).
    figure = Figure(figsize=(width_m * PIXELS_PER_M / dpi, height_m * PIXELS_PER_M / dpi), dpi=dpi)
    figure.patch.set_alpha(0.0)
    axis = figure.add_axes((0.0, 0.0, 1.0, 1.0))
    axis.set_xlim(0.0, width_m)
    axis.set_ylim(0.0, height_m)
    axis.axis("off")
    axis.add_patch(
        FancyBboxPatch(
            (0.01, 0.01),
            width_m - 0.02,
            height_m - 0.02,
            boxstyle="round,pad=0,rounding_size=0.05",
            facecolor=_BACKGROUND_RGBA,
            edgecolor=_EDGE_RGBA,
            linewidth=1.0,
        )
    )
    return figure, axis


@functools.lru_cache(maxsize=32)
def label_png(text: str, width_m: float, height_m: float) -> bytes:
    """A PNG of ``text`` (matplotlib mathtext allowed), centred on a light card.

    Args:
        text: the label.
        width_m: label width (m); the image has ``PIXELS_PER_M`` per metre.
        height_m: label height (m).

    Returns:
        The PNG bytes.
    """
    dpi = 100.0
    figure, axis = _canvas(width_m, height_m, dpi)
    # Font size in points from the label height: about 55 % of it.
    size_pt = 0.55 * height_m * PIXELS_PER_M * 72.0 / dpi
    axis.text(0.5 * width_m, 0.5 * height_m, text, ha="center", va="center", fontsize=size_pt)
    return _png(figure)


@functools.lru_cache(maxsize=16)
def notice_png(text: str, width_m: float, line_height_m: float = 0.22) -> bytes:
    """A PNG of a warning: ``text`` wrapped into lines, dark red on a light card.

    Args:
        text: the message (wrapped at words).
        width_m: card width (m).
        line_height_m: height of one line (m).

    Returns:
        The PNG bytes.
    """
    import textwrap

    dpi = 100.0
    size_pt = 0.55 * line_height_m * PIXELS_PER_M * 72.0 / dpi
    # Characters per line from the width: a character is about 0.55 em.
    characters = max(int(width_m / (0.55 * 0.55 * line_height_m)) - 2, 10)
    lines = textwrap.wrap(text, characters) or [""]
    height_m = line_height_m * (len(lines) + 0.6)
    figure, axis = _canvas(width_m, height_m, dpi)
    for index, line in enumerate(lines):
        axis.text(
            0.3 * line_height_m,
            height_m - (index + 0.8) * line_height_m,
            line,
            va="center",
            fontsize=size_pt,
            color=(0.65, 0.0, 0.05),
            fontweight="bold",
        )
    return _png(figure)


@functools.lru_cache(maxsize=8)
def legend_png(rows: tuple, width_m: float, row_height_m: float) -> bytes:
    """A PNG legend: rows of (kind, rgb, text) entries on a light card.

    Args:
        rows: a tuple of rows; a row is a tuple of entries ``(kind, rgb,
            text)`` with kind ``"swatch"`` (a translucent square),
            ``"bar"`` (a solid square), ``"arrow"`` (an arrow) or ``"title"``
            (text only); rgb in [0, 1].
        width_m: legend width (m).
        row_height_m: height of one row (m).

    Returns:
        The PNG bytes.
    """
    dpi = 100.0
    height_m = row_height_m * (len(rows) + 0.4)
    figure, axis = _canvas(width_m, height_m, dpi)
    size_pt = 0.45 * row_height_m * PIXELS_PER_M * 72.0 / dpi
    square_m = 0.5 * row_height_m
    for index, row in enumerate(rows):
        y_m = height_m - (index + 0.7) * row_height_m
        x_m = 0.25 * row_height_m
        # Each entry gets room in proportion to its text (plus its symbol).
        weights = [len(text) + 8 for _, _, text in row]
        for (kind, rgb, text), weight in zip(row, weights, strict=True):
            slot_m = (width_m - 0.25 * row_height_m) * weight / sum(weights)
            text_x_m = x_m
            if kind in ("swatch", "bar"):
                alpha = 0.45 if kind == "swatch" else 1.0
                axis.add_patch(
                    Rectangle(
                        (x_m, y_m - 0.5 * square_m),
                        square_m,
                        square_m,
                        facecolor=(*rgb, alpha),
                        edgecolor=(*rgb, 1.0),
                        linewidth=1.5,
                    )
                )
                text_x_m = x_m + 1.3 * square_m
            elif kind == "arrow":
                axis.add_patch(
                    FancyArrow(
                        x_m,
                        y_m,
                        1.6 * square_m,
                        0.0,
                        width=0.12 * square_m,
                        head_width=0.45 * square_m,
                        head_length=0.5 * square_m,
                        length_includes_head=True,
                        color=rgb,
                    )
                )
                text_x_m = x_m + 1.9 * square_m
            weight = "bold" if kind == "title" else "normal"
            axis.text(text_x_m, y_m, text, va="center", fontsize=size_pt, fontweight=weight)
            x_m += slot_m
    return _png(figure)


def png_size_px(png: bytes) -> tuple[int, int]:
    """(width, height) of a PNG, read from its header."""
    width, height = struct.unpack(">II", png[16:24])
    return width, height


def textured_rectangle_gltf(png: bytes, width_m: float, height_m: float) -> bytes:
    """A self-contained glTF 2.0 rectangle showing ``png``.

    glTF is y-up and Drake rotates it to z-up, so a rectangle in glTF's x-y
    plane facing +z arrives upright in Drake's x-z plane facing -y.

    Args:
        png: the texture.
        width_m: extent along Drake x (m).
        height_m: extent along Drake z (m).

    Returns:
        The glTF JSON, UTF-8.
    """
    positions = struct.pack(
        "<12f", 0.0, 0.0, 0.0, width_m, 0.0, 0.0, width_m, height_m, 0.0, 0.0, height_m, 0.0
    )
    texture_coordinates = struct.pack("<8f", 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0)
    indices = struct.pack("<6H", 0, 1, 2, 0, 2, 3)
    blob = positions + texture_coordinates + indices
    blob += b"\0" * (-len(blob) % 4)

    def data_uri(mime: str, data: bytes) -> str:
        return f"data:{mime};base64," + base64.b64encode(data).decode("ascii")

    gltf = {
        "asset": {"version": "2.0", "generator": "msea_drake.systems.meshcat_text"},
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [
            {
                "primitives": [
                    {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}
                ]
            }
        ],
        "materials": [
            {
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": 0},
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                },
                "alphaMode": "BLEND",
                "doubleSided": True,
                "extensions": {"KHR_materials_unlit": {}},
            }
        ],
        "textures": [{"source": 0, "sampler": 0}],
        # Linear filtering (9729) with mipmaps (9987) keeps small text legible.
        "samplers": [{"magFilter": 9729, "minFilter": 9987}],
        "images": [{"uri": data_uri("image/png", png)}],
        "buffers": [{"byteLength": len(blob), "uri": data_uri("application/octet-stream", blob)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48, "target": 34962},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32, "target": 34962},
            {"buffer": 0, "byteOffset": 80, "byteLength": 12, "target": 34963},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 4,
                "type": "VEC3",
                "min": [0.0, 0.0, 0.0],
                "max": [width_m, height_m, 0.0],
            },
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
    }
    return json.dumps(gltf).encode("utf-8")


def image_plane(png: bytes, width_m: float, name: str = "label") -> tuple[Mesh, float]:
    """A Drake Mesh shape showing ``png`` at ``width_m``, keeping its aspect ratio.

    Args:
        png: the image.
        width_m: its width in the scene (m).
        name: a file-name hint for the in-memory glTF.

    Returns:
        (the shape for ``Meshcat.SetObject``, its height in m).
    """
    width_px, height_px = png_size_px(png)
    height_m = width_m * height_px / width_px
    gltf = textured_rectangle_gltf(png, width_m, height_m)
    mesh = Mesh(InMemoryMesh(mesh_file=MemoryFile(gltf, ".gltf", f"{name}.gltf")))
    return mesh, height_m
