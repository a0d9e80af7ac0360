#!/usr/bin/env python3
"""Writes the editor's two fonts (crates/vap-app/assets/fonts/) from egui's default fonts.

egui's default fonts (Ubuntu Light, Hack: 0.67 MB) were an eighth of the web build. The editor
needs Latin, Greek and the math and arrow symbols of its labels, so it ships:

- Ubuntu Light cut to those ranges, hinting kept (glyphs render exactly as before), renamed
  "Ubuntu Light derivative VAP Studio" as the Ubuntu Font Licence 1.0, 2(c) asks of a modified
  version that is not substantially changed;
- the symbols of those ranges that Ubuntu lacks (arrows, geometric shapes, more math) from
  Hack, unhinted, as a fallback (Hack: MIT + Bitstream Vera licence; the name has neither
  "Bitstream" nor "Vera").

Run with fontTools (pinned in scripts/fonts-requirements.txt):

    python3 -m venv /tmp/ft && /tmp/ft/bin/pip install -r scripts/fonts-requirements.txt
    /tmp/ft/bin/python scripts/subset-fonts.py ~/.cargo/registry/src/*/epaint_default_fonts-0.37.0/fonts

The test `bundled_fonts_cover_the_ui_text` (crates/vap-app/src/fonts.rs) checks that every
character of the UI's strings has a glyph.
"""

import pathlib
import sys

from fontTools import subset
from fontTools.ttLib import TTFont

# Latin (Basic, Latin-1, Extended-A, Romanian comma letters, spacing modifiers, combining
# marks), Greek, general punctuation, super/subscripts, currency, letterlike symbols, number
# forms, arrows, math operators, technical, box drawing, geometric shapes, the replacement
# character.
RANGES = [
    (0x0020, 0x007E), (0x00A0, 0x017F), (0x0218, 0x021B), (0x02C6, 0x02DD), (0x0300, 0x036F),
    (0x0370, 0x03FF), (0x2000, 0x206F), (0x2070, 0x209F), (0x20A0, 0x20CF), (0x2100, 0x214F),
    (0x2150, 0x218F), (0x2190, 0x21FF), (0x2200, 0x22FF), (0x2300, 0x23FF), (0x2500, 0x25FF),
    (0x2600, 0x26FF), (0x2700, 0x27BF), (0xFFFD, 0xFFFD),
]
WANTED = {c for lo, hi in RANGES for c in range(lo, hi + 1)}
# What Hack may add where Ubuntu has no glyph: no box drawing, block elements or circled
# numbers (200 glyphs the UI never shows).
SYMBOLS = WANTED - set(range(0x2500, 0x25A0)) - set(range(0x2780, 0x27C0))


def cut(src, codepoints, hinting):
    options = subset.Options()
    options.layout_features = ["*"]
    options.hinting = hinting
    options.name_IDs = ["*"]
    options.name_languages = ["*"]
    options.notdef_outline = True
    font = TTFont(src)
    subsetter = subset.Subsetter(options)
    subsetter.populate(unicodes=sorted(codepoints))
    subsetter.subset(font)
    return font


def rename(font, family, full, postscript):
    for record in font["name"].names:
        if record.nameID in (1, 16):
            record.string = family
        elif record.nameID in (3, 4):
            record.string = full
        elif record.nameID == 6:
            record.string = postscript


def main():
    src = pathlib.Path(sys.argv[1])
    out = pathlib.Path(__file__).resolve().parent.parent / "crates/vap-app/assets/fonts"
    out.mkdir(parents=True, exist_ok=True)

    ubuntu_src = src / "Ubuntu-Light.ttf"
    ubuntu_has = set(TTFont(ubuntu_src).getBestCmap())
    ubuntu = cut(ubuntu_src, WANTED & ubuntu_has, hinting=True)
    rename(
        ubuntu,
        "Ubuntu Light derivative VAP Studio",
        "Ubuntu Light derivative VAP Studio",
        "UbuntuLight-derivative-VAPStudio",
    )
    ubuntu.save(out / "UbuntuLight-derivative-VAPStudio.ttf")

    hack_src = src / "Hack-Regular.ttf"
    hack_has = set(TTFont(hack_src).getBestCmap())
    symbols = (SYMBOLS - ubuntu_has) & hack_has
    hack = cut(hack_src, symbols, hinting=False)
    rename(hack, "Hack Symbols", "Hack Symbols", "Hack-Symbols")
    hack.save(out / "Hack-Symbols.ttf")

    for src_file, name in ((ubuntu_src, "UFL.txt"), (hack_src, "Hack-Regular.txt")):
        licence = src_file.parent / name
        (out / name).write_bytes(licence.read_bytes())
    for f in sorted(out.glob("*.ttf")):
        print(f"{f.name}: {f.stat().st_size} bytes")


if __name__ == "__main__":
    main()
