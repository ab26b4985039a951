#!/usr/bin/env bash
# test_render.sh PHX [DATA_DIR] - phx render with the reference method, end to end: analytic optical
# depth of gen:warpedbox at the image centre, face models and thread counts agree where
# they must, every output format is written, bad options exit 2 with one line.
set -u
phx=$1 data=${2:-}
tmp=$(mktemp -d) && trap 'rm -rf "$tmp"' EXIT
fails=0 checks=0
check() { checks=$((checks + 1)); if ! eval "$2"; then echo "FAIL: $1"; fails=$((fails + 1)); fi; }
py=/usr/bin/python3
box='gen:warpedbox?n=6&amp=0.25&kappa=2'
cam='--position 0.5,0.5,5 --focal-point 0.5,0.5,0.5 --view-up 0,1,0 --parallel-scale 0.8'
# The defaults are --model tf --method hex; the analytic checks below want the reference
# ray caster's absorption, so they name it.
xref='--model xray --method reference'
# Looking down -z through the unit cube: every ray inside crosses a chord of length 1.
"$phx" render "$box" $xref $cam --size 33x33 --quantity optical-depth -o "$tmp/b.npy" > "$tmp/b.json"
check "render exits 0" "[ $? -eq 0 ]"
check "centre optical depth is kappa x chord = 2" "$py -c \"
import numpy as np; a=np.load('$tmp/b.npy'); assert a.shape==(33,33,1), a.shape
assert abs(a[16,16,0]-2.0)<1e-6, a[16,16,0]
assert abs(a[0,0,0])<1e-6  # corner pixel misses the cube
\""
# The warp keeps the boundary planar: triangles and bilinear faces give the same image.
"$phx" render "$box" $xref $cam --size 33x33 --quantity optical-depth --face-model triangles \
  -o "$tmp/t.npy" > /dev/null
"$phx" compare "$tmp/b.npy" "$tmp/t.npy" > "$tmp/c.json"
check "face models agree on a planar boundary" "$py -c \"import json; d=json.load(open('$tmp/c.json')); assert d['max_abs']<1e-5, d\""
# Threads change nothing.
"$phx" render "$box" $xref $cam --size 33x33 --quantity optical-depth --threads 1 -o "$tmp/one.npy" > /dev/null
"$phx" compare "$tmp/b.npy" "$tmp/one.npy" > "$tmp/c1.json"
check "1 and N threads give the same image" "$py -c \"import json; d=json.load(open('$tmp/c1.json')); assert d['max_abs']==0, d\""
# Intensity is exp(-tau) with the default source 1.
"$phx" render "$box" $xref $cam --size 33x33 -o "$tmp/i.npy" > /dev/null
check "intensity = exp(-optical depth)" "$py -c \"
import numpy as np; t=np.load('$tmp/b.npy'); i=np.load('$tmp/i.npy')
assert np.allclose(i, np.exp(-t), rtol=1e-6, atol=1e-7)
\""
# Every format, and emission on the shell.
for ext in exr pfm npy png; do
  "$phx" render 'gen:shell?twist=30' --model emission --method reference --size 40x30 -o "$tmp/s.$ext" > /dev/null
  check "writes .$ext" "[ -s $tmp/s.$ext ]"
done
"$phx" compare "$tmp/s.exr" "$tmp/s.npy" > "$tmp/c2.json"
check "exr and npy hold the same floats" "$py -c \"import json; d=json.load(open('$tmp/c2.json')); assert d['max_abs']==0, d\""
"$phx" render "$box" $xref --size 8x9 -o "$tmp/small.npy" > /dev/null
"$phx" compare "$tmp/b.npy" "$tmp/small.npy" > /dev/null 2>&1
check "compare exits 1 on a size mismatch" "[ $? -eq 1 ]"
bad() { local what=$1; shift; "$phx" "$@" > "$tmp/out" 2> "$tmp/err"; local rc=$?
  check "$what: exit 2 (got $rc)" "[ $rc -eq 2 ]"
  check "$what: one line" "[ \$(wc -l < $tmp/err) -eq 1 ]"; }
bad "no output" render "$box"
bad "bad size" render "$box" --size 0x10 -o "$tmp/x.npy"
bad "bad extension" render "$box" -o "$tmp/x.tiff"
bad "camera at the focal point" render "$box" --position 1,1,1 --focal-point 1,1,1 -o "$tmp/x.npy"
bad "unknown option" render "$box" --frobnicate -o "$tmp/x.npy"
bad "missing array" render "$box" --model xray --extinction-array density -o "$tmp/x.npy"
check "the missing-array error lists the arrays" "grep -q 'kappa, emission' $tmp/err"
# --model tf: a constant scalar field (the cell array kappa of gen:slabs, one value per
# slab) through a one-node preset: each slab is C (1 - (1 - alpha)^(l/u)), so a ray down
# z through both (l = 0.5 each, u = 0.25, alpha = 0.5) gives C (1 - 0.5^4) over the
# background B times 0.5^4.
cat > "$tmp/one.json" <<'JSON'
[{"Name": "flat", "RGBPoints": [0, 0.2, 0.4, 0.8], "Points": [0, 0.5, 0.5, 0.0],
  "ScalarOpacityUnitDistance": 0.25}]
JSON
"$phx" render 'gen:slabs' --model tf --method reference --scalars kappa --tf "$tmp/one.json" --background 0.1,0.2,0.3 \
  $cam --size 9x9 -o "$tmp/tf.npy" > "$tmp/tf.json"
check "tf of a flat preset matches the closed form" "$py -c \"
import numpy as np; a=np.load('$tmp/tf.npy'); T=0.5**4
want=np.array([0.2,0.4,0.8])*(1-T)+np.array([0.1,0.2,0.3])*T
assert np.allclose(a[4,4], want, atol=1e-6), (a[4,4], want)
assert np.allclose(a[0,0], [0.1,0.2,0.3], atol=1e-7), a[0,0]  # misses: the background
\""
check "tf JSON names the scalars and the preset" "$py -c \"import json; d=json.load(open('$tmp/tf.json')); assert d['scalars']=='kappa' and d['tf']=='flat', d\""
"$phx" render 'gen:shell' --model tf --size 24x24 -o "$tmp/tfd.png" > /dev/null
check "tf with the default preset on density writes a PNG" "[ -s $tmp/tfd.png ]"
echo '[{"RGBPoints": [0, 0.2, 0.4]}]' > "$tmp/bad3.json"
bad "tf preset with a broken RGBPoints" render 'gen:shell' --model tf --tf "$tmp/bad3.json" -o "$tmp/x.npy"
check "the preset error names RGBPoints" "grep -q 'RGBPoints' $tmp/err"
echo '{"RGBPoints": [0, 0, 0, 0], "Points": [0, 0.5, 0.3, 0]}' > "$tmp/mid.json"
bad "tf preset with a midpoint" render 'gen:shell' --model tf --tf "$tmp/mid.json" -o "$tmp/x.npy"
echo '{"RGBPoints": [0, 0, 0' > "$tmp/trunc.json"
bad "tf preset that is not JSON" render 'gen:shell' --model tf --tf "$tmp/trunc.json" -o "$tmp/x.npy"
bad "tf preset missing" render 'gen:shell' --model tf --tf "$tmp/none.json" -o "$tmp/x.npy"
bad "tf scalars missing" render 'gen:shell' --model tf --scalars pressure -o "$tmp/x.npy"
check "the missing-scalars error lists the arrays" "grep -q 'density' $tmp/err"
bad "--scalars without --model tf" render 'gen:shell' --model xray --scalars density -o "$tmp/x.npy"
bad "--background for xray" render 'gen:shell' --model xray --background 1 -o "$tmp/x.npy"
bad "--background with 2 values for 3 bands" render 'gen:shell' --model tf --background 1,2 -o "$tmp/x.npy"
# GPU methods (OSMesa, no X server): the same options and outputs as the reference,
# against the reference's triangle faces, from a slightly oblique camera (an axis-aligned
# one puts pixel centres on the lattice planes, where coverage ties are broken differently).
ocam='--position 0.62,0.41,5 --focal-point 0.5,0.5,0.5 --view-up 0,1,0 --parallel-scale 0.8'
"$phx" render "$box" $xref $ocam --size 33x33 --quantity optical-depth --face-model triangles -o "$tmp/t.npy" > /dev/null
for m in hex exact tets; do
  "$phx" render "$box" --model xray $ocam --size 33x33 --quantity optical-depth --method $m -o "$tmp/g$m.npy" > "$tmp/g$m.json"
  check "--method $m exits 0" "[ $? -eq 0 ]"
  "$phx" compare "$tmp/t.npy" "$tmp/g$m.npy" > "$tmp/gc$m.json"
  # hex interpolates over the warped interior (a few % here); exact and tets do not.
  tol=0.005; [ $m = hex ] && tol=0.3
  check "--method $m matches the reference" "$py -c \"import json; d=json.load(open('$tmp/gc$m.json')); assert d['rmse']<$tol/10 and d['max_abs']<$tol, d\""
  check "--method $m reports its phases" "$py -c \"import json; d=json.load(open('$tmp/g$m.json')); assert d['method']=='$m' and d['triangles']>0 and d['fragments']>0 and 'llvmpipe' in d['renderer'] or d['renderer'], d\""
done
# Emission + absorption on the GPU: back to front in the MPVO order. The slabs' answer
# depends on the order (seen from both sides); the twisted shell is non-convex with curved
# faces. Against the reference's triangle faces.
for side in 1 -1; do
  scam="--position 0.6,0.45,$((side * 4)) --focal-point 0.5,0.5,0.5 --view-up 0,1,0 --view-angle 30"
  "$phx" render 'gen:slabs?bands=3' --model emission --method reference $scam --size 40x40 --face-model triangles -o "$tmp/sr.npy" > /dev/null
  for m in hex exact tets; do
    "$phx" render 'gen:slabs?bands=3' --model emission $scam --size 40x40 --method $m -o "$tmp/sg.npy" > "$tmp/sg.json"
    "$phx" compare "$tmp/sr.npy" "$tmp/sg.npy" > "$tmp/sc.json"
    # tets: sliver tets meet the rasteriser's 1/256-pixel vertex snapping at single pixels.
    f=1; [ $m = tets ] && f=3
    check "emission on the slabs from side $side, $m, matches the reference" "$py -c \"import json; d=json.load(open('$tmp/sc.json')); assert d['rmse']<1e-4*$f and d['max_abs']<2e-3*$f, d\""
  done
done
shcam='--position 2,-3,2.5 --focal-point 0,0.25,0.5 --view-up 0,0,1'
"$phx" render 'gen:shell?twist=30' --model emission --method reference $shcam --size 64x64 --face-model triangles -o "$tmp/hr.npy" > /dev/null
for m in exact tets; do
  "$phx" render 'gen:shell?twist=30' --model emission $shcam --size 64x64 --method $m -o "$tmp/hg.npy" > "$tmp/hg.json"
  "$phx" compare "$tmp/hr.npy" "$tmp/hg.npy" > "$tmp/hc.json"
  f=1; [ $m = tets ] && f=3
  check "emission on the twisted shell, $m in the exact order, matches the reference" "$py -c \"import json; d=json.load(open('$tmp/hc.json')); assert d['rmse']<2e-5*$f and d['max_abs']<1e-3*$f, d\""
  check "the JSON reports the sort (auto: exact)" "$py -c \"import json; d=json.load(open('$tmp/hg.json')); s=d['sort']; assert s['mode']=='exact' and s['layers']>1, s\""
done
# phx sort: the order's counts as JSON; every interior face of the shell is an edge or
# edge-on, and 24x8x4 cells have 2 (24*8 + 8*4 + 24*4) = 640 exterior faces.
"$phx" sort 'gen:shell' $shcam > "$tmp/sort.json"
check "phx sort prints the graph's counts" "$py -c \"
import json; d=json.load(open('$tmp/sort.json'))
interior = 23*8*4 + 24*7*4 + 24*8*3
assert d['cells']==768 and d['exterior_faces']==640 and d['edges']+d['edge_on_faces']<=interior and d['edges']>0.9*interior and d['layers']>1, d
\""
"$phx" sort 'gen:shell?twist=180' $shcam --abuffer 128x128 > "$tmp/asort.json"
check "phx sort (auto: exact on a non-convex block) adds A-buffer edges" "$py -c \"
import json; d=json.load(open('$tmp/asort.json')); assert d['mode']=='exact' and d['abuffer_edges']>0, d
\""
"$phx" sort 'gen:warpedbox' > "$tmp/csort.json"
check "phx sort (auto) is MPVO alone on a convex block" "$py -c \"
import json; d=json.load(open('$tmp/csort.json')); assert d['mode']=='mpvo' and d['boundary_convex'] is True, d
\""
bad "phx sort with a bad --abuffer" sort 'gen:shell' --abuffer 0x10
# Multiblock: the two 8x12x12 blocks cut from the blunt fin share one 11x11 face; the
# 2 * 2 (7*11 + 11*11 + 7*11) = 1100 boundary faces less the matched pairs are exterior.
if [ -n "$data" ] && [ -f "$data/plot3d-multiblock-bluntfin/multi-bin.xyz" ]; then
  "$phx" sort "$data/plot3d-multiblock-bluntfin/multi-bin.xyz" > "$tmp/msort.json"
  check "phx sort matches the blocks' shared faces" "$py -c \"
import json; d=json.load(open('$tmp/msort.json'))
assert d['blocks']==2 and d['matched_block_faces']==121 and d['exterior_faces']==1100-2*121, d
\""
fi
bad "phx sort without input" sort
bad "--sort with a bad mode" render 'gen:shell' --model emission --method hex --sort depth -o "$tmp/x.npy"
"$phx" render 'gen:slabs?kappa0=0&emission0=0' --model xray --method exact --size 32x32 -o "$tmp/cull.npy" > "$tmp/cull.json"
check "empty cells are culled and counted" "$py -c \"import json; d=json.load(open('$tmp/cull.json')); assert d['culled_empty']==32, d\""
"$phx" render 'gen:warpedbox?n=10' --model xray --method hex --size 32x32 --position 0.5,0.5,1.6 --focal-point 0.3,0.3,0.5 \
  --view-angle 20 -o "$tmp/fr.npy" > "$tmp/fr.json"
check "cells outside the view are culled and counted" "$py -c \"import json; d=json.load(open('$tmp/fr.json')); assert d['culled_frustum']>0, d\""
# A camera inside the grid: cells across the eye's plane cannot be projected; exact
# thickness draws them as window covers and measures each ray from the eye itself.
icam='--position 0.45,0.52,0.6 --focal-point 0.5,0.5,-1 --view-up 0,1,0 --view-angle 60'
for q in 'xray --quantity optical-depth' emission; do
  "$phx" render "$box" $icam --model $q --size 48x48 --method reference --face-model triangles -o "$tmp/ir.npy" > /dev/null
  "$phx" render "$box" $icam --model $q --size 48x48 --method exact -o "$tmp/ig.npy" > "$tmp/ig.json"
  "$phx" compare "$tmp/ir.npy" "$tmp/ig.npy" > "$tmp/ic.json"
  check "camera inside the grid, $q, exact matches the reference" "$py -c \"
import json; c=json.load(open('$tmp/ic.json')); g=json.load(open('$tmp/ig.json'))
assert c['rmse']<1e-5 and g['eye_plane_covers']>0 and g['behind_eye']>=g['eye_plane_covers'], (c, g['eye_plane_covers'])
\""
done
# Faces seen nearly edge-on: along the axis of a cylindrical shell, 0.003 off it, every
# radial face passes that close to the eye and projects to a sliver, whose fans carry the
# cell's whole range of thickness within a fraction of the rasteriser's snap. Such cells
# are drawn by their pixel centres, decided exactly (sliver_cell): hex, exact and tets
# match the reference to fp32 (the snapped slivers were 19% off at single pixels; tets
# until their sliver cells went to the centres too).
scam='--position 0.003,0,3 --focal-point 0.003,0,0.5 --view-up 0,1,0 --view-angle 40'
sh='gen:shell?twist=0&ni=48&nj=16&nk=16'
"$phx" render "$sh" $scam --model xray --quantity optical-depth --size 128x128 --method reference \
  --face-model triangles -o "$tmp/er.npy" > /dev/null
for m in hex exact tets; do
  "$phx" render "$sh" $scam --model xray --quantity optical-depth --size 128x128 --method $m \
    -o "$tmp/eg.npy" > "$tmp/eg.json"
  "$phx" compare "$tmp/er.npy" "$tmp/eg.npy" > "$tmp/ec.json"
  check "faces seen nearly edge-on, $m matches the reference" "$py -c \"
import json; c=json.load(open('$tmp/ec.json')); g=json.load(open('$tmp/eg.json'))
assert c['rmse']<1e-6 and c['max_abs']<1e-5 and g['centre_cells']>10000, (c, g['centre_cells'])
assert g['sliver_cells']>0 and g['sliver_fan_cells']==0 and g['warning']=='', g
\""
done
# Such cells too large on screen to be drawn by their centres (over 16384 of them) keep
# their fans, and the frame says so.
"$phx" render 'gen:shell?twist=0&ni=6&nj=2&nk=2' $scam --model xray --size 512x512 --method hex \
  -o "$tmp/eg.npy" > "$tmp/eg.json" 2> "$tmp/eg.err"
check "faces seen nearly edge-on in cells too large: counted, and a warning" "$py -c \"
import json; g=json.load(open('$tmp/eg.json')); e=open('$tmp/eg.err').read()
assert g['sliver_fan_cells']>0 and 'seen nearly edge-on' in g['warning'] and 'warning: ' in e, (g, e)
\""
"$phx" render "$box" --method hex --repeat 3 --size 16x16 -o "$tmp/rep.npy" > "$tmp/rep.json"
check "--repeat renders several frames" "$py -c \"import json; d=json.load(open('$tmp/rep.json')); assert d['frames']==3 and 0<d['frame_seconds']<d['seconds'], d\""
# tf on the GPU (--method exact): the flat preset on the slabs' cell scalars has the
# closed form above; point scalars differ from the reference only by the interpolation
# model (linear on the faces' triangles and along the ray, against trilinear), which
# shrinks as the grid is refined.
"$phx" render 'gen:slabs' --model tf --scalars kappa --tf "$tmp/one.json" --background 0.1,0.2,0.3 \
  $cam --size 9x9 --method exact -o "$tmp/tfg.npy" > /dev/null
check "tf on the GPU: flat preset, closed form" "$py -c \"
import numpy as np; a=np.load('$tmp/tfg.npy'); T=0.5**4
want=np.array([0.2,0.4,0.8])*(1-T)+np.array([0.1,0.2,0.3])*T
assert np.allclose(a[4,4], want, atol=1e-5), (a[4,4], want)
\""
# A linear field (gen:...&linear=1) is exact in both scalar models, which isolates the
# integration along the segment: 16 pieces are near exact, partial pre-integration (kappa
# linear between the ends; here kappa = -log(1 - a s) / u is not quite) is close, the
# average scalar is the crudest.
cat > "$tmp/ramp.json" <<'JSON'
{"Name": "ramp", "RGBPoints": [0, 1, 0.25, 0, 1.1, 0, 0.5, 1],
 "Points": [0, 0, 0.5, 0, 1.1, 0.9, 0.5, 0], "ScalarOpacityUnitDistance": 0.25}
JSON
lin='gen:warpedbox?n=6&amp=0.1&linear=1'
pcam='--position 3.2,2.1,2.6 --focal-point 0.5,0.5,0.5 --view-up 0,1,0 --view-angle 30'
"$phx" render "$lin" --model tf --method reference --tf "$tmp/ramp.json" $pcam --size 48x48 --face-model triangles \
  --tf-tolerance 1e-7 --quiet -o "$tmp/lr.npy" > /dev/null
for m in preintegrated average pieces; do
  "$phx" render "$lin" --model tf --tf "$tmp/ramp.json" $pcam --size 48x48 --method exact \
    --tf-integration $m --tf-samples 16 -o "$tmp/lg.npy" > /dev/null
  "$phx" compare "$tmp/lr.npy" "$tmp/lg.npy" > "$tmp/lc_$m.json"
done
"$phx" render "$lin" --model tf --tf "$tmp/ramp.json" $pcam --size 48x48 --method hex \
  --tf-integration pieces --tf-samples 16 -o "$tmp/lh.npy" > /dev/null
"$phx" compare "$tmp/lr.npy" "$tmp/lh.npy" > "$tmp/lc_hex.json"
"$phx" render "$lin" --model tf --tf "$tmp/ramp.json" $pcam --size 48x48 --method tets \
  --tf-integration pieces --tf-samples 16 -o "$tmp/lt.npy" > /dev/null
"$phx" compare "$tmp/lr.npy" "$tmp/lt.npy" > "$tmp/lc_tets.json"
# (sliver tets meet the rasteriser's vertex snapping at single pixels: rmse, not max)
check "tf with tets: each cell's tets back to front (phx_order_tets)" "$py -c \"import json; d=json.load(open('$tmp/lc_tets.json')); assert d['rmse']<2e-4, d\""
check "tf with hex: the fans' thickness, exact scalars" "$py -c \"import json; d=json.load(open('$tmp/lc_hex.json')); assert d['rmse']<1e-3, d\""
check "tf integration on the GPU: pieces < preintegrated < average against the reference" "$py -c \"
import json; r={m: json.load(open('$tmp/lc_%s.json' % m))['rmse'] for m in ('pieces','preintegrated','average')}
assert r['pieces']<5e-5 and r['preintegrated']<1e-3 and r['preintegrated']<0.3*r['average'] and r['average']<5e-3, r
\""
# Auto integration: each segment pre-integrated whole where its estimated error is within
# --tolerance, else cut into pre-integrated pieces: on the ramp (kappa = -log(1 - a s) / u
# is not linear) it beats both fixed modes it chooses between.
"$phx" render "$lin" --model tf --tf "$tmp/ramp.json" $pcam --size 48x48 --method exact \
  --tf-integration auto --tolerance 1e-4 --tf-samples 16 -o "$tmp/la.npy" > "$tmp/la.json"
"$phx" compare "$tmp/lr.npy" "$tmp/la.npy" > "$tmp/lc_auto.json"
check "tf auto integration: within the reference closer than 16 pieces and pre-integration" "$py -c \"
import json; r={m: json.load(open('$tmp/lc_%s.json' % m))['rmse'] for m in ('pieces','preintegrated','auto')}
g=json.load(open('$tmp/la.json'))
assert r['auto']<r['pieces'] and r['auto']<0.05*r['preintegrated'], r
assert g['tf_cut_cells']>0 and g['tf_whole_cells']+g['tf_cut_cells']==216 and g['tolerance']==1e-4, g
\""
# A transfer function whose kappa and colour are linear in the scalar (one opacity, a
# colour ramp): auto keeps every segment whole, pre-integration's image exactly.
cat > "$tmp/flatop.json" <<'JSON'
{"Name": "flat opacity", "RGBPoints": [0, 1, 0.25, 0, 1.1, 0, 0.5, 1],
 "Points": [0, 0.6, 0.5, 0, 1.1, 0.6, 0.5, 0], "ScalarOpacityUnitDistance": 0.25}
JSON
for m in preintegrated auto; do
  "$phx" render "$lin" --model tf --tf "$tmp/flatop.json" $pcam --size 48x48 --method hex \
    --tf-integration $m -o "$tmp/lf_$m.npy" > "$tmp/lf_$m.json"
done
check "tf auto integration: linear kappa and colour stay whole (the pre-integrated image)" "$py -c \"
import json, numpy as np; g=json.load(open('$tmp/lf_auto.json'))
a=np.load('$tmp/lf_auto.npy'); b=np.load('$tmp/lf_preintegrated.npy')
assert g['tf_cut_cells']==0 and g['tf_whole_cells']==216 and np.array_equal(a, b), (g['tf_cut_cells'], np.abs(a-b).max())
\""
bad "auto integration needs a tolerance > 0" render "$lin" --model tf --tf "$tmp/ramp.json" \
  --tf-integration auto --tolerance 0 -o "$tmp/x.npy"
# Cells whose scalar range maps to zero opacity are culled, and the image stays right.
cat > "$tmp/half.json" <<'JSON'
{"Name": "upper half", "RGBPoints": [0, 1, 0.25, 0, 1.1, 0, 0.5, 1],
 "Points": [0, 0, 0.5, 0, 0.55, 0, 0.5, 0, 1.1, 0.9, 0.5, 0], "ScalarOpacityUnitDistance": 0.25}
JSON
"$phx" render "$lin" --model tf --method reference --tf "$tmp/half.json" $pcam --size 48x48 --face-model triangles \
  --tf-tolerance 1e-7 --quiet -o "$tmp/hr.npy" > /dev/null
"$phx" render "$lin" --model tf --tf "$tmp/half.json" $pcam --size 48x48 --method exact \
  --tf-integration pieces --tf-samples 16 -o "$tmp/hg.npy" > "$tmp/hg.json"
"$phx" compare "$tmp/hr.npy" "$tmp/hg.npy" > "$tmp/hc.json"
check "tf: cells of zero opacity are culled, the image stays right" "$py -c \"
import json; g=json.load(open('$tmp/hg.json')); c=json.load(open('$tmp/hc.json'))
assert g['culled_empty']>20 and c['rmse']<2e-4, (g['culled_empty'], c)  # the opacity kink at 0.55 costs the 16 pieces some accuracy
\""
for res in 'ni=24&nj=8&nk=4' 'ni=96&nj=32&nk=16'; do
  "$phx" render "gen:shell?twist=30&$res" --model tf --method reference $shcam --size 48x48 --face-model triangles --tf-tolerance 1e-5 -o "$tmp/tr.npy" > /dev/null 2>&1
  "$phx" render "gen:shell?twist=30&$res" --model tf $shcam --size 48x48 --method exact -o "$tmp/tg.npy" > /dev/null
  "$phx" compare "$tmp/tr.npy" "$tmp/tg.npy" > "$tmp/tc_$res.json"
done
check "tf on the GPU converges to the reference under refinement" "$py -c \"
import json; a=json.load(open('$tmp/tc_ni=24&nj=8&nk=4.json')); b=json.load(open('$tmp/tc_ni=96&nj=32&nk=16.json'))
assert a['rmse']<0.02 and b['rmse']<0.3*a['rmse'], (a, b)
\""
bad "bad --method" render "$box" --method splat -o "$tmp/x.npy"
# Progress: plain lines on stderr (not a terminal) once a render takes a second, none with
# --quiet. This render takes a few seconds.
"$phx" render 'gen:random?n=40' $xref --size 1400x1400 --face-model bilinear -o "$tmp/p.npy" \
  > /dev/null 2> "$tmp/progress"
check "progress reaches 100% on stderr" "grep -q 'render 100%' $tmp/progress"
"$phx" render 'gen:random?n=40' $xref --size 300x300 --quiet -o "$tmp/p.npy" > /dev/null 2> "$tmp/progress"
check "--quiet prints nothing" "[ ! -s $tmp/progress ]"
# Grid files: cell arrays by name; a bad kappa names its cell; a point array is not taken.
if [ -n "$data" ] && [ -f "$data/cgns-multi-airfoil/multi.cgns" ]; then
  "$phx" render "$data/cgns-multi-airfoil/multi.cgns" $xref --extinction-array Density --size 48x32 \
    --quantity optical-depth -o "$tmp/m.npy" > /dev/null
  check "CGNS cell array as extinction" "[ $? -eq 0 ] && $py -c \"import numpy as np; a=np.load('$tmp/m.npy'); assert a.max()>0 and np.isfinite(a).all()\""
  bad "negative kappa" render "$data/sample-struct-grid-vtk/SampleStructGrid.vtk" \
    $xref --extinction-array scalars --size 8x8 -o "$tmp/x.npy"
  check "the bad-kappa error names the cell" "grep -q 'cell (' $tmp/err"
  bad "point array as extinction" render "$data/combustor/combxyz.bin" --q "$data/combustor/combq.bin" \
    --model xray --extinction-array Density --size 8x8 -o "$tmp/x.npy"
  check "the error says it is a point array" "grep -q 'point array' $tmp/err"
  bad "tf scalars missing in a file" render "$data/combustor/combxyz.bin" --q "$data/combustor/combq.bin" \
    --model tf --scalars Pressure --size 8x8 -o "$tmp/x.npy"
  check "the error lists the file's arrays" "grep -q 'Density, Momentum' $tmp/err"
fi
# A legacy file whose points disagree with its dimensions (64 points for 5x5x5): refused
# before anything is read, with one line that names both counts (blocks from 0).
{ printf '# vtk DataFile Version 3.0\nshort points\nASCII\nDATASET STRUCTURED_GRID\n'
  printf 'DIMENSIONS 5 5 5\nPOINTS 64 float\n'
  # (Each line padded, so that the file is long enough for the 125 points its header
  # claims: the loader's header check passes and the counting rule decides.)
  for p in $(seq 0 63); do printf '%d %d %d          \n' $((p % 4)) $((p / 4 % 4)) $((p / 16)); done
} > "$tmp/short.vtk"
for verb in render stats sort; do
  if [ $verb = render ]; then set -- -o "$tmp/x.npy"; else set --; fi
  bad "$verb: 64 points for 5x5x5" $verb "$tmp/short.vtk" "$@"
  check "$verb: the error names both counts" \
    "grep -q \"block 0: the points array has 64 points; the grid's 5x5x5 points need 125\" $tmp/err"
done
# phx export writes its data inline, so the file is well-formed XML throughout: VTK 9.1/9.2's
# XML reader fails on an appended section under an expat with reparse deferral (as in
# bookworm's libexpat1 since +deb12u2), and ParaView's reader is VTK's.
"$phx" export 'gen:shell' -o "$tmp/shell.vts"
check "export exits 0" "[ $? -eq 0 ]"
check "export writes no appended section" "! grep -q '<AppendedData' $tmp/shell.vts"
check "the export is well-formed XML" "$py -c \"import xml.dom.minidom as m; m.parse('$tmp/shell.vts')\""
check "the export reads back: 24x8x4 cells" "\"$phx\" stats $tmp/shell.vts | $py -c \"import json,sys; d=json.load(sys.stdin); assert d['total']==768, d['total']\""
echo "$checks checks, $fails failed"
[ $fails -eq 0 ]
