"""Draws assets/icon.png, the window icon: a room corner (floor, ceiling, two walls in
the viewer's plane colours) with its wireframe lines and junctions. Run from the repo root:
python3 tools/make_icon.py (needs Pillow)."""
import colorsys

from PIL import Image, ImageDraw

SIZE = 256
SCALE = 4  # drawn at 4x, then downsampled for smooth edges


def cluster_rgb(i):
    """The viewer's wall cluster colours (src/render/style.rs: cluster_rgb)."""
    hue = (i * 0.61803398875 + 0.08) % 1.0
    return tuple(round(255 * c) for c in colorsys.hsv_to_rgb(hue, 0.75, 0.95))


def main():
    s = SIZE * SCALE
    img = Image.new("RGBA", (s, s), (0, 0, 0, 0))
    d = ImageDraw.Draw(img)
    d.rounded_rectangle([0, 0, s - 1, s - 1], radius=s // 6, fill=(28, 31, 38, 255))
    p = lambda x, y: (x * s / 256, y * s / 256)
    top_c, bot_c = p(128, 70), p(128, 170)
    top_l, bot_l = p(34, 40), p(34, 214)
    top_r, bot_r = p(222, 40), p(222, 214)
    d.polygon([top_l, top_c, bot_c, bot_l], fill=cluster_rgb(0))
    d.polygon([top_c, top_r, bot_r, bot_c], fill=cluster_rgb(1))
    d.polygon([bot_l, bot_c, bot_r, p(222, 232), p(34, 232)], fill=(176, 122, 74))
    d.polygon([top_l, top_c, top_r, p(222, 24), p(34, 24)], fill=(120, 170, 230))
    white = (255, 255, 255, 255)
    w = int(6 * SCALE)
    for a, b in [(top_l, top_c), (top_c, top_r), (bot_l, bot_c), (bot_c, bot_r), (top_c, bot_c)]:
        d.line([a, b], fill=white, width=w)
    r = 11 * SCALE
    for c in (top_c, bot_c):
        d.ellipse([c[0] - r, c[1] - r, c[0] + r, c[1] + r], fill=(255, 220, 60, 255), outline=white, width=3 * SCALE)
    img.resize((SIZE, SIZE), Image.LANCZOS).save("assets/icon.png", optimize=True)


if __name__ == "__main__":
    main()
