#!/usr/bin/env bash
# Regenerates the seed corpora in tests/fuzz/corpus/ (committed; run this only to change them).
# Image seeds: tiny files written by OpenImageIO's oiiotool, each prefixed with the selector byte
# of image_load_fuzzer.cc (index into kExtensions: the two lists must agree), plus a truncated
# PNG and a PNG whose header declares 60000 x 60000 px (refused by the input limit).
# Correspondence seeds are the hand-written text files next to the images' directory.
set -euo pipefail
cd "$(dirname "$0")"
out=corpus/image_load
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Selector bytes (image_load_fuzzer.cc, kExtensions).
declare -A sel=([png]=0 [jpg]=1 [tif]=2 [exr]=3 [bmp]=4 [hdr]=5 [tga]=6 [ppm]=7 [gif]=8 [psd]=9
                [dpx]=10 [sgi]=11 [ico]=12 [webp]=13 [bin]=14)

# seed NAME EXT OIIOTOOL-ARGS...: writes $tmp/NAME.EXT with oiiotool, then corpus/NAME.
seed() {
  local name=$1 ext=$2
  shift 2
  oiiotool "$@" -o "$tmp/$name.$ext"
  add "$name" "$ext" "$tmp/$name.$ext"
}
# add NAME EXT FILE: the selector byte of EXT followed by FILE.
add() {
  { printf "\\$(printf '%03o' "${sel[$2]}")"; cat "$3"; } > "$out/$1"
}

rm -rf "$out"
mkdir -p "$out"
ramp='--pattern fill:topleft=0,0,0:topright=1,0,0:bottomleft=0,1,0:bottomright=1,1,1'
seed png_rgb8 png $ramp 8x6 3 -d uint8
seed png_gray16 png $ramp 5x4 1 -d uint16
seed png_rgba8 png $ramp 4x4 4 -d uint8
seed jpg_rgb_orient6 jpg $ramp 16x8 3 -d uint8 --attrib Orientation 6
seed jpg_gray jpg $ramp 8x8 1 -d uint8
seed tif_rgb16 tif $ramp 6x4 3 -d uint16
seed tif_float_orient8 tif $ramp 4x3 3 -d float --attrib Orientation 8
seed tif_tiled_rgba8 tif $ramp 20x18 4 -d uint8 --tile 16 16
seed exr_half exr $ramp 6x5 3 -d half
seed exr_float_rgba exr $ramp 4x4 4 -d float
seed bmp_rgb bmp $ramp 5x3 3 -d uint8
seed hdr_rgb hdr $ramp 4x4 3 -d float
seed tga_rgba tga $ramp 4x3 4 -d uint8
seed ppm_rgb ppm $ramp 4x3 3 -d uint8
seed gif_rgb gif $ramp 6x4 3 -d uint8
seed dpx_rgb16 dpx $ramp 4x4 3 -d uint16
seed sgi_rgb sgi $ramp 4x4 3 -d uint8
seed ico_rgba ico $ramp 16x16 4 -d uint8
seed webp_rgb webp $ramp 8x8 3 -d uint8
# Content sniffing: a PNG behind the extension without a reader.
add bin_png bin "$tmp/png_rgb8.png"
# A PNG cut inside its image data (libpng longjmps; the known OpenImageIO leak, .ci/lsan.supp).
head -c 60 "$tmp/png_rgb8.png" > "$tmp/truncated.png"
add png_truncated png "$tmp/truncated.png"
# A decompression bomb's header: IHDR says 60000 x 60000, CRC fixed up.
python3 - "$tmp/png_rgb8.png" "$tmp/bomb.png" <<'PY'
import struct, sys, zlib
data = bytearray(open(sys.argv[1], "rb").read())
# IHDR: 8-byte signature, 4-byte length, "IHDR", width, height, ..., CRC over type + 13 bytes.
data[16:24] = struct.pack(">II", 60000, 60000)
data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])))
open(sys.argv[2], "wb").write(data)
PY
add png_bomb_header png "$tmp/bomb.png"
ls -l "$out" | awk 'NR > 1 { total += $5 } END { print "image_load corpus: " NR - 1 " files, " total " bytes" }'
