#!/usr/bin/env bash
# Regenerate every image the docs show (README.md, docs/doom-look.md, docs/light.md), from the
# release tools, Freedoom, the shared Quake maps and Chocolate Doom. The images are committed
# (a doc that links an untracked file is broken in every clone) as 8-bit palette PNGs.
#
#   cargo build --release && bash docs/images.sh        # about two minutes on two cores
#
# Needs: freedoom, chocolate-doom, xvfb, imagemagick, python3; ../shared/quake3d beside the clone
# (or SIGHTLINE_SHARED=DIR/quake3d).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release
shared=${SIGHTLINE_SHARED:-../shared/quake3d}
wads=/usr/share/games/doom
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p docs/doom-look docs/light

# An 8-bit palette PNG of at most 256 colours: the frames are palette art already (Doom's and
# Quake's), so this loses little and keeps each image small.
palette_png() { convert "$1" -dither None -colors 256 -define png:exclude-chunks=date,time "PNG8:$2"; }

# The README's screenshot: the built-in default map, as `cargo run --release` opens it.
"$bin/vischeck" render maps/courtyard.ron --camera start --size 640x400 -o "$tmp/courtyard.png" >/dev/null
palette_png "$tmp/courtyard.png" docs/doom-look/courtyard.png

# Freedoom 2 MAP12 at its start.
"$bin/vischeck" render "$wads/freedoom2.wad" --map MAP12 --camera start --size 640x400 -o "$tmp/map12.png" >/dev/null
palette_png "$tmp/map12.png" docs/doom-look/freedoom2-map12.png

# Chocolate Doom's start view against ours (the accuracy metric of docs/doom-look.md), 2x.
for spec in "MAP29 29 worst-map29" "MAP01 1 map01"; do
  set -- $spec
  bash ../shared/tools/doom_view_compare.sh "$bin" "$wads/freedoom2.wad" "$1" "$2" "$tmp/cmp" >/dev/null
  convert "$tmp/cmp/$1-choco.png" "$tmp/cmp/$1-ours.png" +append -scale 200% "$tmp/$3.png"
  palette_png "$tmp/$3.png" "docs/doom-look/$3-chocolate-vs-ours.png"
done

# LibreQuake e1m5 with its WAD2 textures, lit: textured, then the light alone.
"$bin/mapc" build "$shared/maps/lq_e1m5.map" --wad-path "$shared/textures" --vis fast -o "$tmp/e1m5.lvl" >/dev/null 2>&1
"$bin/vischeck" render "$tmp/e1m5.lvl" --camera start --size 640x400 -o "$tmp/e1m5.png" >/dev/null
palette_png "$tmp/e1m5.png" docs/doom-look/lq_e1m5.png
"$bin/vischeck" render "$tmp/e1m5.lvl" --camera start --size 480x300 -o "$tmp/e1m5-lit.png" >/dev/null
"$bin/vischeck" render "$tmp/e1m5.lvl" --camera start --size 480x300 --light lightmap -o "$tmp/e1m5-lm.png" >/dev/null
convert "$tmp/e1m5-lit.png" "$tmp/e1m5-lm.png" +append "$tmp/e1m5-pair.png"
palette_png "$tmp/e1m5-pair.png" docs/light/lq_e1m5-lit-and-lightmap.png

# lq_start: direct light (top) and with one bounce (bottom).
for b in direct bounce; do
  flag=""; [ "$b" = bounce ] && flag="--bounce"
  "$bin/mapc" build "$shared/maps/lq_start.map" --wad-path "$shared/textures" --vis fast $flag -o "$tmp/start-$b.lvl" >/dev/null 2>&1
  "$bin/vischeck" render "$tmp/start-$b.lvl" --camera start --size 480x300 -o "$tmp/start-$b.png" >/dev/null
done
convert "$tmp/start-direct.png" "$tmp/start-bounce.png" -append "$tmp/start-pair.png"
palette_png "$tmp/start-pair.png" docs/light/lq_start-direct-vs-bounce.png

# The LOD showcase's props at a coarse LOD (tau 8): flat, Gouraud, Phong.
for s in flat gouraud phong; do
  "$bin/vischeck" render maps/lod-showcase.ron --camera start --size 320x200 --lod-tau 8 --prop-shading "$s" -o "$tmp/show-$s.png" >/dev/null
done
convert "$tmp/show-flat.png" "$tmp/show-gouraud.png" "$tmp/show-phong.png" +append "$tmp/show.png"
palette_png "$tmp/show.png" docs/light/showcase-flat-gouraud-phong.png

du -ch docs/doom-look/*.png docs/light/*.png | tail -1
