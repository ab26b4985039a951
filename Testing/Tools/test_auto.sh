#!/usr/bin/env bash
# test_auto.sh PHX DATA_DIR - phx render --method auto on the combustor (128x128, absorption)
# against the reference with triangle faces: tolerance 1 is the fans' image (up to the order
# of the additions), 0 as accurate as exact (every cell beyond it is drawn as its tets, whose
# faces are its triangle faces; cells within 0 are planar, exact as fans), and 1e-3 adds at
# most 1e-4 of the mean optical depth to exact's RMSE (measured: 7e-5), which the fans alone
# do not (3.5e-4); the JSON counts the cells of each model; bad tolerances exit 2. At 128x128
# nearly every cell is a few pixel centres wide, which every method draws by the exact segment
# at its centres (centre_cells), so the models of auto are tested with --no-centre-cells; and
# without it hex has a fraction of the fans' error.
set -u
phx=$1 data=$2
tmp=$(mktemp -d) && trap 'rm -rf "$tmp"' EXIT
fails=0 checks=0
check() { checks=$((checks + 1)); if ! eval "$2"; then echo "FAIL: $1"; fails=$((fails + 1)); fi; }
py=/usr/bin/python3
grid=$data/combustor/combxyz.bin
[ -f "$grid" ] || { echo "SKIP: no $grid (shared/data)"; exit 77; }
opts="--model xray --quantity optical-depth --size 128x128 --no-centre-cells"
"$phx" render "$grid" $opts --method reference --face-model triangles -o "$tmp/ref.npy" > /dev/null
"$phx" render "$grid" ${opts% --no-centre-cells} --method hex -o "$tmp/centres.npy" > "$tmp/centres.json"
for m in hex exact; do "$phx" render "$grid" $opts --method $m -o "$tmp/$m.npy" > "$tmp/$m.json"; done
for t in 0 1e-3 1; do
  "$phx" render "$grid" $opts --method auto --tolerance $t -o "$tmp/a$t.npy" > "$tmp/a$t.json"
  check "--method auto --tolerance $t exits 0" "[ $? -eq 0 ]"
done
# rmse / mean against the reference, and max |a - b| between two images.
err() { $py -c "import numpy as np; r=np.load('$1')[:,:,0].astype(float); a=np.load('$2')[:,:,0].astype(float); print(np.sqrt(((a-r)**2).mean())/r[r>0].mean())"; }
same() { $py -c "import numpy as np; print(abs(np.load('$1').astype(float)-np.load('$2').astype(float)).max())"; }
check "tolerance 1 keeps every cell as fans: the hex image" "$py -c 'assert $(same "$tmp/hex.npy" "$tmp/a1.npy") <= 1e-5'"
e_exact=$(err "$tmp/ref.npy" "$tmp/exact.npy") e_hex=$(err "$tmp/ref.npy" "$tmp/hex.npy")
e_auto=$(err "$tmp/ref.npy" "$tmp/a1e-3.npy") e_auto0=$(err "$tmp/ref.npy" "$tmp/a0.npy")
check "tolerance 0 is as accurate as exact" "$py -c 'assert $e_auto0 <= $e_exact + 5e-6'"
echo "rmse / mean optical depth: exact $e_exact, hex $e_hex, auto 1e-3 $e_auto"
check "auto 1e-3 is within 1e-4 of exact's error" "$py -c 'assert $e_auto <= $e_exact + 1e-4'"
check "(the fans alone are not: the check can fail)" "$py -c 'assert $e_hex > $e_exact + 1e-4'"
e_centres=$(err "$tmp/ref.npy" "$tmp/centres.npy")
echo "hex by the cells' centres: rmse / mean $e_centres"
# Not as accurate as exact: the few cells centre_cell leaves to the fans (folded ones) keep
# the fans' error, along one column of pixels (measured: 9.5e-5 against the fans' 4.6e-4).
check "hex by the cells' centres has at most a third of the fans' error" "$py -c \"
import json
d = json.load(open('$tmp/centres.json'))
assert d['centre_cells'] > 0.9 * 43008, d['centre_cells']
assert $e_centres <= $e_hex / 3, ($e_centres, $e_hex)
\""
check "the JSON counts the cells per model" "$py -c \"
import json
d = json.load(open('$tmp/a1e-3.json')); a0 = json.load(open('$tmp/a0.json')); a1 = json.load(open('$tmp/a1.json'))
n = d['auto_exact_cells'] + d['auto_fans_cells'] + d['auto_tets_cells']
assert d['method'] == 'auto' and d['tolerance'] == 1e-3, d
# absorption (cell data): the cells beyond the tolerance are drawn as their tets
assert 0 < d['auto_tets_cells'] < n / 3 and d['auto_exact_cells'] == 0, d
assert a0['auto_fans_cells'] == 0 and a1['auto_tets_cells'] == a1['auto_exact_cells'] == 0, (a0, a1)
assert a0['auto_tets_cells'] == a1['auto_fans_cells'] == n, (a0, a1)
h = json.load(open('$tmp/hex.json'))
assert h['auto_exact_cells'] == h['auto_fans_cells'] == h['auto_tets_cells'] == 0, h
assert d['tets_emitted'] >= 5 * d['auto_tets_cells'] + h['tets_emitted'], (d, h)
\""
"$phx" render "$grid" $opts --tolerance 1e-3 -o "$tmp/x.npy" > /dev/null 2> "$tmp/err"
check "--tolerance without --method auto exits 2" "[ $? -eq 2 ] && grep -q 'is for --method auto' $tmp/err"
for bad in -1 2 nan x; do
  "$phx" render "$grid" $opts --method auto --tolerance $bad -o "$tmp/x.npy" > /dev/null 2> "$tmp/err"
  check "--tolerance $bad exits 2 with one line" "[ $? -eq 2 ] && [ \$(wc -l < $tmp/err) -eq 1 ]"
done
echo "$checks checks, $fails failed"
[ $fails -eq 0 ]
