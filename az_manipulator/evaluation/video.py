"""Episode videos from the task's third-person camera, captioned with the policy's state."""
from __future__ import annotations

from pathlib import Path

import numpy as np

FPS = 20  # the policy's rate: one frame per env step


def frame_from_env(env) -> np.ndarray:
    """(H, W, 3) uint8 from ``render_rgb_array()`` (a (1, H, W, 3) tensor or array)."""
    frame = env.unwrapped.render_rgb_array()
    if hasattr(frame, "cpu"):
        frame = frame.cpu().numpy()
    frame = np.asarray(frame)
    if frame.ndim == 4:
        frame = frame[0]
    return np.ascontiguousarray(frame[..., :3], dtype=np.uint8)


def caption(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    size = max(10, frame.shape[0] // 28)
    font = ImageFont.load_default(size=size)
    y = 4
    for line in lines:
        box = draw.textbbox((6, y), line, font=font)
        draw.rectangle((box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2), fill=(0, 0, 0))
        draw.text((6, y), line, fill=(255, 255, 255), font=font)
        y = box[3] + 5
    return np.asarray(img)


class EpisodeVideo:
    def __init__(self, path: Path):
        import imageio.v2 as imageio

        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        # macro_block_size=1: the render camera's size need not be a multiple of 16.
        self._writer = imageio.get_writer(str(path), fps=FPS, codec="libx264", quality=6,
                                          macro_block_size=1, ffmpeg_log_level="error")

    def add(self, frame: np.ndarray, lines: list[str]) -> None:
        self._writer.append_data(caption(frame, lines))

    def close(self) -> None:
        self._writer.close()
