#!/usr/bin/env bash
# test_cli.sh PHX DATA_DIR - the phx tool's contract: JSON whose counts add up, and one-line
# errors with exit status 2 for bad usage and bad files.
set -u
phx=$1 data=$2
tmp=$(mktemp -d) && trap 'rm -rf "$tmp"' EXIT
fails=0 checks=0
check() { # description, condition (a command)
  checks=$((checks + 1))
  if ! eval "$2"; then echo "FAIL: $1"; fails=$((fails + 1)); fi
}
# JSON: the case counts add up to total, all keys present.
sums_up='/usr/bin/python3 -c "
import json,sys
s=json.load(open(sys.argv[1]))
keys=[\"degenerate\",\"nonconvex\",\"standard\",\"alt_a\",\"alt_b\",\"alt_c\",\"alt_d\",\"count2\",\"count4\",\"count0\",\"unclassified\"]
need=keys+[\"total\",\"tets_emitted\",\"seconds\",\"cells_per_second\"]
assert all(k in s for k in need), [k for k in need if k not in s]
assert sum(s[k] for k in keys)==s[\"total\"]
assert s[\"total\"]==int(sys.argv[2]), (s[\"total\"], sys.argv[2])
"'
"$phx" stats --random 20000 --seed 3 --mode perturbed > "$tmp/r.json"; rc=$?
check "stats --random exits 0" "[ $rc -eq 0 ]"
check "stats --random counts add up" "$sums_up $tmp/r.json 20000"
"$phx" stats --random 5000 --mode planar --threads 1 > "$tmp/p.json"
check "planar cells are never rejected" "/usr/bin/python3 -c \"import json; s=json.load(open('$tmp/p.json')); assert s['nonconvex']==0 and s['unclassified']==0\""
if [ -f "$data/combustor/combxyz.bin" ]; then
  "$phx" stats "$data/combustor/combxyz.bin" --q "$data/combustor/combq.bin" \
    --position 0,0,80 --focal-point 8,0,30 --view-up 0,1,0 --view-angle 25 > "$tmp/c.json"; rc=$?
  check "stats on the combustor exits 0" "[ $rc -eq 0 ]"
  check "combustor counts add up" "$sums_up $tmp/c.json 43008"
  "$phx" stats "$data/combustor/combxyz.bin" --parallel-scale 10 > "$tmp/cp.json"
  check "parallel camera recorded" "/usr/bin/python3 -c \"import json; assert json.load(open('$tmp/cp.json'))['camera']['parallel'] is True\""
fi
# Bad usage and bad input: exit status 2 and exactly one line on stderr.
bad() { # description, args...
  local what=$1; shift
  "$phx" "$@" > "$tmp/out" 2> "$tmp/err"; local rc=$?
  check "$what: exit status 2 (got $rc)" "[ $rc -eq 2 ]"
  check "$what: one line on stderr" "[ \$(wc -l < $tmp/err) -eq 1 ]"
  check "$what: nothing on stdout" "[ ! -s $tmp/out ]"
}
bad "unknown verb" frobnicate
bad "unknown option" stats --random 10 --bogus
bad "bad count" stats --random -5
bad "--random over its bound (10^9)" stats --random 1000000001
bad "bad mode" stats --random 10 --mode sphere
bad "bad vector" stats --random 10 --position 1,2
bad "bad angle" stats --random 10 --view-angle 200
bad "missing file" stats "$tmp/nope.vts"
printf 'not a grid' > "$tmp/junk.vts"
bad "malformed file" stats "$tmp/junk.vts"
bad "no input" stats
bad "camera at the focal point" stats --random 10 --position 1,1,1 --focal-point 1,1,1
# One check of the loaded points for every verb: a NaN coordinate (legacy binary .vtk, as
# VTK's ASCII reader takes no "nan") is refused by render, stats and sort with one message.
/usr/bin/python3 -c "
import struct, sys
s = b'# vtk DataFile Version 3.0\\nnan\\nBINARY\\nDATASET STRUCTURED_GRID\\nDIMENSIONS 2 2 2\\nPOINTS 8 float\\n'
for k in range(2):
  for j in range(2):
    for i in range(2):
      s += struct.pack('>fff', float('nan') if (i, j, k) == (1, 1, 1) else i, j, k)
open(sys.argv[1], 'wb').write(s + b'\\n')" "$tmp/nan.vtk"
bad "NaN coordinate: render" render "$tmp/nan.vtk" -o "$tmp/nan.png"
cp "$tmp/err" "$tmp/err.render"
bad "NaN coordinate: stats" stats "$tmp/nan.vtk"
cp "$tmp/err" "$tmp/err.stats"
bad "NaN coordinate: sort" sort "$tmp/nan.vtk"
check "NaN coordinate: render, stats and sort say the same" \
  "cmp -s $tmp/err.render $tmp/err.stats && cmp -s $tmp/err.render $tmp/err"
check "NaN coordinate: the message names the point" \
  "grep -q 'block 0 point (1, 1, 1): coordinate 0 is nan (must be finite)' $tmp/err"
# Block numbers count from 0 over the 3D blocks kept: a PLOT3D multi-grid file of a 2D
# block (skipped), a good block and one with a NaN names that one block 1 (not 2, as file
# order or counting from 1 would).
/usr/bin/python3 -c "
import struct, sys
dims = [(2, 2, 1), (2, 2, 2), (2, 2, 2)]
s = struct.pack('<i', 3) + b''.join(struct.pack('<3i', *d) for d in dims)
for n, (a, b, c) in enumerate(dims):
  pts = [(i + 3 * n, j, k) for k in range(c) for j in range(b) for i in range(a)]
  x = [p[0] for p in pts]
  if n == 2: x[7] = float('nan')
  s += struct.pack('<%df' % (3 * len(pts)), *(x + [p[1] for p in pts] + [p[2] for p in pts]))
open(sys.argv[1], 'wb').write(s)" "$tmp/blocks.xyz"
bad "NaN in the second 3D block" stats "$tmp/blocks.xyz"
check "NaN in the second 3D block: named block 1" \
  "grep -q 'block 1 point (1, 1, 1): coordinate 0 is nan' $tmp/err"
# Coordinates of 1e300: the default camera's bounding sphere overflows; the error names the
# grid's extent, not the camera. With a finite camera the reference method refuses them.
{ printf '# vtk DataFile Version 3.0\nbig\nASCII\nDATASET STRUCTURED_GRID\nDIMENSIONS 2 2 2\n'
  printf 'POINTS 8 double\n'
  for k in 0 1e300; do for j in 0 1e300; do for i in 0 1e300; do echo "$i $j $k"; done; done; done
} > "$tmp/big.vtk"
for verb in render stats sort; do
  if [ $verb = render ]; then bad "1e300 extent: $verb" $verb "$tmp/big.vtk" -o "$tmp/big.png"
  else bad "1e300 extent: $verb" $verb "$tmp/big.vtk"; fi
  check "1e300 extent: $verb names the extent" \
    "grep -q \"the grid's extent (x 0..1e+300, y 0..1e+300, z 0..1e+300) is too large\" $tmp/err"
  check "1e300 extent: $verb does not blame the camera" "! grep -q 'invalid camera' $tmp/err"
done
bad "1e300 coordinates, finite camera: reference" render "$tmp/big.vtk" -o "$tmp/big.png" \
  --model xray --method reference --position 0,0,10 --focal-point 0,0,0 --parallel-scale 1
check "1e300 coordinates, finite camera: the point is named" \
  "grep -q 'block 0 point (1, 0, 0): coordinate 0 is 1e+300' $tmp/err"
# A legacy header with binary garbage: VTK's reader quotes the bytes; phx prints one line of
# printable ASCII (others as \xNN), at most 200 characters of the reader's text.
/usr/bin/python3 -c "
import sys
junk = (bytes(range(0x7f, 256)) + b'\\x1b[2J\\x07') * 30
open(sys.argv[1], 'wb').write(b'# vtk DataFile Version 3.0\\nx\\nBINARY\\nDATASET STRUCTURED_GRID\\n'
  b'DIMENSIONS 2 2 2\\nPOINTS 8 ' + junk + b'\\n')" "$tmp/garbage.vtk"
bad "garbage in a legacy header" stats "$tmp/garbage.vtk"
check "garbage in a legacy header: printable ASCII only" "! LC_ALL=C grep -q '[^ -~]' $tmp/err"
check "garbage in a legacy header: bytes shown as \\xNN" "grep -qF '\\x7f\\x80' $tmp/err"
check "garbage in a legacy header: the reader's text cut to 200 characters" \
  "[ \$(wc -c < $tmp/err) -le \$((200 + \${#tmp} + 20)) ] && grep -q '\\.\\.\\.\$' $tmp/err"
# The reference says when it knows its frame is approximate: walks broken on tangled cells
# give one warning line whose ray count is the JSON's; --quiet and valid grids give none.
ref_render() { # out-prefix, grid, options...
  local out=$1 grid=$2; shift 2
  "$phx" render "$grid" --method reference --model xray --size 48x48 -o "$tmp/$out.pfm" "$@" \
    > "$tmp/$out.json" 2> "$tmp/$out.err"
}
ref_render tangled 'gen:random?n=6&sigma=0.9&seed=2'
check "tangled reference render: one warning line on stderr" \
  "[ \$(wc -l < $tmp/tangled.err) -eq 1 ] && grep -q '^phx: warning: .* rays miss part' $tmp/tangled.err"
check "tangled reference render: the warning's count is the JSON's broken_rays" \
  "/usr/bin/python3 -c \"import json,re; s=json.load(open('$tmp/tangled.json')); n=int(re.search(r'(\\\\d+) of (\\\\d+) rays', open('$tmp/tangled.err').read()).group(1)); assert s['broken_rays']==n>0 and s['broken_walks']>=n, (s, n)\""
ref_render tangledq 'gen:random?n=6&sigma=0.9&seed=2' --quiet
check "tangled reference render with --quiet: stderr empty" "[ ! -s $tmp/tangledq.err ]"
ref_render eye 'gen:warpedbox?amp=0&n=4' --position 0.5,0.5,0.5 --focal-point 0.8,0.6,0.1 \
  --view-angle 100
check "reference render from an eye on an interior vertex: no warning, no broken walk" \
  "[ ! -s $tmp/eye.err ] && /usr/bin/python3 -c \"import json; s=json.load(open('$tmp/eye.json')); assert s['broken_walks']==s['broken_rays']==s['long_walks']==0, s\""
# A grid smaller than a pixel (1/40 of one here, seen at an angle) is no limit for the GPU
# methods: its cells are drawn by the pixel centres they hold, decided exactly, so the
# image is the reference's, with no warning (their triangles, snapped to 1/256 pixel, gave
# transmittance errors of 0.05 to 0.47 here).
gpu_render() { # out-prefix, options...
  local out=$1; shift
  "$phx" render 'gen:warpedbox?amp=0&n=2' --model xray --size 9x9 -o "$tmp/$out.npy" "$@" \
    > "$tmp/$out.json" 2> "$tmp/$out.err"
}
tiny="--position 2.3,1.9,3.1 --focal-point 0.45,0.55,0.5 --parallel-scale 400"
gpu_render tinyref $tiny --method reference --quiet
for m in hex exact tets; do
  gpu_render tiny$m $tiny --method $m
  "$phx" compare "$tmp/tinyref.npy" "$tmp/tiny$m.npy" > "$tmp/tiny$m.cmp"
  check "GPU render ($m) of a sub-pixel grid: the reference's image, no warning" \
    "[ ! -s $tmp/tiny$m.err ] && /usr/bin/python3 -c \"import json; d=json.load(open('$tmp/tiny$m.cmp')); assert d['max_abs']<1e-6 and d['rmse']<1e-7, d\""
done
gpu_render framed --method hex --quiet
check "GPU render of a framed grid: no warning" "[ ! -s $tmp/framed.err ]"
"$phx" stats "$tmp/nope.vts" 2> "$tmp/err"
check "the error names the file" "grep -q 'nope.vts' $tmp/err"
echo "$checks checks, $fails failed"
[ $fails -eq 0 ]
