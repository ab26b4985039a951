#!/bin/sh
# Cells drawn by their centres against the same cells classified (--no-centre-cells), and
# against their centres drawn as triangles rather than summed on the CPU
# (--no-centre-sums), in alternating runs on one machine: frame, classify and draw
# seconds (warm medians of --repeat 3), fragments, centre cells and summed centres, for
# gen:shell?twist=30 at the camera of make bench-scale.
# Usage: Testing/Benchmarks/ab_centre.sh [PHX] [PAIRS]
PHX=${1:-build/bin/phx}
PAIRS=${2:-2}
CAM="--position 2.3571569072749559,-3.8327155248121434,2.6983206346705271 --focal-point 0,0.25000000000000011,0.5 --view-up 0,0,1 --view-angle 30"
for dims in "ni=354&nj=118&nk=59" "ni=564&nj=188&nk=94"; do
  for method in hex exact; do
    pairs=$PAIRS
    [ "$method" = exact ] && pairs=1
    p=0
    while [ $p -lt $pairs ]; do
      for flag in --no-centre-cells --no-centre-sums ""; do
        $PHX render "gen:shell?twist=30&$dims" -o /tmp/ab_centre.npy --model xray \
          --method $method --size 512x512 --repeat 3 --quiet $CAM $flag |
          /usr/bin/python3 -c "import json, sys; d = json.load(sys.stdin); print('%-22s %-5s %-18s frame %6.2f  classify %5.2f  draw %5.2f  fragments %d  centre_cells %d  summed %d' % ('$dims', '$method', '${flag:-centre sums}', d['frame_seconds'], d['classify_seconds'], d['draw_seconds'], d['fragments'], d['centre_cells'], d['summed_centres']))"
      done
      p=$((p + 1))
    done
  done
done
