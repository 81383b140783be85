"""Contact sheets: a sweep's images in a labelled grid, the form in which the seeds show parameter sweeps.

`contact_sheet(tiles, labels, columns)` lays 8-bit images out row by row,
each with its label in a strip below it (Pillow's built-in font, so no font
file is needed); a missing tile (a failed job) is a dark box labelled as
such. `write_sheet` writes the grid as a PNG, atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: Pixels between tiles and around the sheet.
GAP = 8
#: Label strip: text height and its padding.
LABEL_SIZE = 14
LABEL_PAD = 4
BACKGROUND = (255, 255, 255)
TEXT = (0, 0, 0)
MISSING_TILE = (64, 64, 64)


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: one bitmap size
        return ImageFont.load_default()


def contact_sheet(tiles: list[np.ndarray | None], labels: list[str], columns: int) -> np.ndarray:
    """(H, W, 3) uint8: the tiles (each (h, w, 3) uint8, or None) in a grid
    of `columns`, every cell as large as the largest tile, the tile centred
    in it, its label centred below."""
    from PIL import Image, ImageDraw

    if len(tiles) != len(labels) or not tiles:
        raise ValueError("contact_sheet needs one label per tile and at least one tile")
    columns = max(1, min(int(columns), len(tiles)))
    rows = -(-len(tiles) // columns)
    present = [t for t in tiles if t is not None]
    cell_h = max((t.shape[0] for t in present), default=64)
    cell_w = max((t.shape[1] for t in present), default=64)
    font = _font(LABEL_SIZE)
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    lines = [_wrap(measure, label if tile is not None else f"{label} (failed)", font, cell_w)
             for tile, label in zip(tiles, labels)]
    strip = max(len(x) for x in lines) * (LABEL_SIZE + LABEL_PAD) + LABEL_PAD
    width = GAP + columns * (cell_w + GAP)
    height = GAP + rows * (cell_h + strip + GAP)
    sheet = Image.new("RGB", (width, height), BACKGROUND)
    draw = ImageDraw.Draw(sheet)
    for i, (tile, text_lines) in enumerate(zip(tiles, lines)):
        r, c = divmod(i, columns)
        x0, y0 = GAP + c * (cell_w + GAP), GAP + r * (cell_h + strip + GAP)
        if tile is None:
            draw.rectangle([x0, y0, x0 + cell_w - 1, y0 + cell_h - 1], fill=MISSING_TILE)
        else:
            t = np.ascontiguousarray(tile[..., :3], dtype=np.uint8)
            sheet.paste(Image.fromarray(t), (x0 + (cell_w - t.shape[1]) // 2, y0 + (cell_h - t.shape[0]) // 2))
        for k, text in enumerate(text_lines):
            text_w = draw.textlength(text, font=font)
            draw.text((x0 + (cell_w - text_w) / 2, y0 + cell_h + LABEL_PAD + k * (LABEL_SIZE + LABEL_PAD)), text,
                      fill=TEXT, font=font)
    return np.asarray(sheet)


#: Label lines at most; what does not fit is shortened with an ellipsis.
MAX_LABEL_LINES = 2


def _wrap(draw, text: str, font, width: int) -> list[str]:
    """`text` in lines of at most `width` pixels, broken at spaces, at most
    MAX_LABEL_LINES (the last shortened with an ellipsis if need be)."""
    lines: list[str] = []
    for word in text.split():
        if lines and draw.textlength(f"{lines[-1]} {word}", font=font) <= width:
            lines[-1] = f"{lines[-1]} {word}"
        else:
            lines.append(word)
    lines = lines or [""]
    if len(lines) > MAX_LABEL_LINES:
        lines = lines[:MAX_LABEL_LINES - 1] + [" ".join(lines[MAX_LABEL_LINES - 1:])]
    return [_fit(draw, line, font, width) for line in lines]


def _fit(draw, text: str, font, width: int) -> str:
    """`text`, shortened with an ellipsis to fit `width` pixels."""
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "...", font=font) > width:
        text = text[:-1]
    return text + "..."


def write_sheet(path, sheet: np.ndarray) -> Path:
    """Write a contact sheet as an 8-bit PNG (atomically: the file is whole or untouched)."""
    from PIL import Image

    from rasterizer.image.write import atomic_write

    image = Image.fromarray(np.ascontiguousarray(sheet, dtype=np.uint8))
    return atomic_write(Path(path), lambda f: image.save(f, format="PNG"))


__all__ = ["contact_sheet", "write_sheet"]
