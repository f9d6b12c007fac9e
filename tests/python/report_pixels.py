"""Counts the pixels of a screenshot that are neither white nor near-white.

Usage: report_pixels.py SHOT.png  → prints {"width", "height", "inked", "colored"} as JSON.
"inked" counts non-background pixels; "colored" counts saturated ones (plot lines).
"""
import json
import sys

from PIL import Image

img = Image.open(sys.argv[1]).convert("RGB")
w, h = img.size
inked = colored = 0
for r, g, b in img.getdata():
    if min(r, g, b) < 235:
        inked += 1
    if max(r, g, b) - min(r, g, b) > 60:
        colored += 1
print(json.dumps({"width": w, "height": h, "inked": inked, "colored": colored}))
