# Projected Hexahedra: the two front-door commands (see README.md).
#   make demo   install what is missing, build, and run the main job
#   make test   the same set-up, then every test through CTest (plain, ASan+UBSan, fuzz)
#   make test-fresh   both of them in a throwaway fresh Debian root (tools/fresh-root.sh)
# Both are idempotent and quick when nothing changed.

JOBS    ?= $(shell nproc)
BUILD   ?= build
ASAN    ?= build-asan
FUZZ    ?= build-fuzz
VTK91   ?= build-vtk91
VTK91_PREFIX ?= $(CURDIR)/.vtk91
# VTK rendering tests need an X server (Debian's VTK has GLX only): one Xvfb per run.
# -noreset: an X server resets when its last client leaves, and a client that connects
# during the reset fails ("bad X server connection"); tests that start several X clients
# at once (MPI ranks, pvserver + pvpython) hit that window now and then.
XVFB    := xvfb-run -a -s "-screen 0 1280x1024x24 -noreset"
FUZZ_SECONDS ?= 60
OUT     ?= out

# Debian bookworm packages: compilers and CMake, the VTK readers (ParaView 5.11's VTK 9.2,
# whose CMake config needs the MPI and HDF5 development files), clang's libFuzzer runtime,
# and what the rendering issues use (OSMesa, OpenEXR, Xvfb).
PACKAGES := build-essential cmake clang libclang-rt-14-dev zlib1g-dev libpng-dev libcjson-dev python3-numpy \
            paraview-dev python3-paraview mpi-default-dev mpi-default-bin libhdf5-mpi-dev \
            libosmesa6-dev libgl-dev libglew-dev libopenexr-dev xvfb xauth \
            jupyter-nbconvert python3-ipykernel python3-matplotlib paraview python3-pil valgrind

SUDO := $(shell [ "$$(id -u)" -eq 0 ] || echo sudo)

.PHONY: all deps deps-fresh build demo test test-plain test-vtk91 test-asan test-fuzz test-fresh bench bench-vtk bench-scale bench-trade bench-tf-integration bench-paraview bench-distributed format clean

all: build

# Installs only the packages of a list that are missing (one dpkg query when all are present).
define apt_install
	@missing=$$(dpkg-query -W -f='$${db:Status-Abbrev} $${Package}\n' $(1) 2>/dev/null \
	  | awk '$$1 == "ii" { print $$2 }' | sort > .deps-present; \
	  for p in $(1); do grep -qx "$$p" .deps-present || echo $$p; done); \
	rm -f .deps-present; \
	if [ -n "$$missing" ]; then \
	  echo "make: installing" $$missing; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi
endef

deps:
	$(call apt_install,$(PACKAGES))

# What make test-fresh needs on the host: it builds its root with mmdebstrap.
FRESH_PACKAGES := mmdebstrap
deps-fresh:
	$(call apt_install,$(FRESH_PACKAGES))

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

$(ASAN)/CMakeCache.txt:
	cmake -S . -B $(ASAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPHX_SANITIZE=ON -DPHX_WITH_VTK=OFF

$(FUZZ)/CMakeCache.txt:
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DPHX_SANITIZE=ON -DPHX_FUZZ=ON -DPHX_WITH_VTK=OFF -DPHX_FUZZ_SECONDS=$(FUZZ_SECONDS)

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

# The main job: the twisted shell of the paper's figures, its four emission layers (the
# cell array emission) coloured through a transfer function, translucent. Drawn as
# projected hexahedra on the GPU compositor (OSMesa) to EXR (float RGB) and PNG, then by
# the CPU reference ray caster, and compared: the summary line gives the frame time and
# the error against the reference.
DEMO_GRID := gen:shell?twist=30
DEMO_VIEW := --position 2.6,-3.1,2.6 --focal-point 0,0.25,0.5 --view-up 0,0,1 --size 640x480
DEMO_TF   := {"Name": "demo layers", "RGBPoints": [0, 0.15, 0.35, 0.95, 0.333, 0.1, 0.8, 0.55, 0.667, 1.0, 0.78, 0.15, 1, 0.95, 0.2, 0.3], "Points": [0, 0.45, 0.5, 0, 1, 0.6, 0.5, 0], "ScalarOpacityUnitDistance": 0.5}
DEMO_ARGS := --model tf --scalars emission --tf $(OUT)/demo.tf.json --tf-range data --quiet $(DEMO_VIEW)
demo: build
	@mkdir -p $(OUT)
	@echo '$(DEMO_TF)' > $(OUT)/demo.tf.json
	$(BUILD)/bin/phx render '$(DEMO_GRID)' $(DEMO_ARGS) --method hex --repeat 5 -o $(OUT)/demo.exr > $(OUT)/demo.json
	$(BUILD)/bin/phx render '$(DEMO_GRID)' $(DEMO_ARGS) --method hex -o $(OUT)/demo.png > /dev/null
	$(BUILD)/bin/phx render '$(DEMO_GRID)' $(DEMO_ARGS) --method reference -o $(OUT)/demo-reference.exr > $(OUT)/demo-reference.json
	$(BUILD)/bin/phx compare $(OUT)/demo-reference.exr $(OUT)/demo.exr > $(OUT)/demo-compare.json
	@/usr/bin/python3 -c 'import json, sys; g, r, c = (json.load(open(f)) for f in sys.argv[1:4]); \
	  print("demo: hex fans %dx%d in %.3f s a frame (median of %d warm frames, %s); RMSE %.1e (max %.1e) against the reference ray caster (%.2f s)" % \
	  (g["width"], g["height"], g["frame_seconds"], g["frames"] - 1, g["renderer"].split(" (")[0], c["rmse"], c["max_abs"], r["seconds"])); \
	  print("demo: wrote %s/demo.png, %s/demo.exr (32-bit float RGB) and %s/demo-reference.exr" % ((sys.argv[4],) * 3))' \
	  $(OUT)/demo.json $(OUT)/demo-reference.json $(OUT)/demo-compare.json $(OUT)

test-plain: build
	cd $(BUILD) && $(XVFB) ctest --output-on-failure -j 1

# The VTK module against Debian's stock VTK 9.1 as well (DESIGN.md: the module source
# compiles unchanged against both). The 9.1 SDK conflicts with python3-paraview in apt,
# so tools/vtk91-prefix.sh unpacks it into a local prefix; its tests run the mapper's
# C++ and Python tests with the 9.1 vtkmodules.
test-vtk91: deps
	sh tools/vtk91-prefix.sh $(VTK91_PREFIX)
	. $(VTK91_PREFIX)/env.sh && cmake -S . -B $(VTK91) -DCMAKE_BUILD_TYPE=Release \
	  -DVTK_DIR=$$VTK_DIR -DPHX_EXTRA_PYTHONPATH=$$VTK91_PYTHONPATH
	cmake --build $(VTK91) -j $(JOBS)
	cd $(VTK91) && $(XVFB) ctest --output-on-failure -j 1 -R '^(cxx|python)\.'


test-asan: deps $(ASAN)/CMakeCache.txt
	cmake --build $(ASAN) -j $(JOBS)
	cd $(ASAN) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j 1

test-fuzz: deps $(FUZZ)/CMakeCache.txt
	@# Configure first: a tree from before a target existed would not know it yet.
	cmake -S . -B $(FUZZ) > /dev/null
	cmake --build $(FUZZ) -j $(JOBS) --target fuzz_classify fuzz_sort fuzz_io
	cd $(FUZZ) && ctest --output-on-failure -R '^(core\.fuzz(_sort)?|io\.fuzz.*)$$'

test: test-plain test-vtk91 test-asan test-fuzz

# The README's two commands in a throwaway Debian bookworm root that holds only what a new
# machine of this kind has (tools/fresh-root.sh): a package missing from PACKAGES fails
# here even where this machine has it. Tests the committed HEAD. About 19 minutes with a
# warm cache of .debs and base root (measured on 2 cores), 11 more to build the base root.
test-fresh: deps-fresh
	sh tools/fresh-root.sh

bench: build
	@mkdir -p $(OUT)
	$(BUILD)/Testing/Benchmarks/bench_classify --sigma 0.05 --json $(OUT)/bench_classify_mild.json
	$(BUILD)/Testing/Benchmarks/bench_classify --sigma 0.15 --json $(OUT)/bench_classify_harsh.json

# Our mapper against VTK's volume mappers on the same grids, cameras and transfer function
# (Testing/Benchmarks/bench_vtk_mappers.py): the README's speed table.
bench-vtk: build
	@mkdir -p $(OUT)
	PYTHONPATH=$(CURDIR)/$(BUILD)/lib/python3/dist-packages $(XVFB) /usr/bin/python3 \
	  Testing/Benchmarks/bench_vtk_mappers.py --json $(OUT)/bench_vtk.json --markdown $(OUT)/bench_vtk.md

# Time and peak memory of every phx render method against the number of cells, 1e4 to 5e7
# cells of gen:shell (Testing/Benchmarks/bench_scale.py), and vtkProjectedHexahedraMapper
# against vtkProjectedTetrahedraMapper up to 4e5 cells: docs/performance.md's Scale section.
# Runs too large for 60% of the RAM are skipped from the smaller sizes' memory per cell;
# --max-seconds keeps the whole run under about 20 minutes (the larger sizes that would not
# fit are recorded as skipped).
BENCH_SCALE_SECONDS ?= 1080
bench-scale: build
	@mkdir -p $(OUT)/bench-scale
	PYTHONPATH=$(CURDIR)/$(BUILD)/lib/python3/dist-packages $(XVFB) /usr/bin/python3 \
	  Testing/Benchmarks/bench_scale.py --build $(BUILD) --max-seconds $(BENCH_SCALE_SECONDS) \
	  --json $(OUT)/bench-scale/scale.json --markdown $(OUT)/bench-scale/scale.md --plot docs/images/scale.png

# Speed against accuracy (Testing/Benchmarks/bench_trade.py): every phx method, auto at
# 5 tolerances and the mapper's levels of detail on the combustor, the LOX post, the S-duct
# and 5blocks.cgns, errors against the CPU reference; the Pareto plot docs/images/trade.png
# and its numbers docs/images/trade.json (the table of docs/performance.md's "Speed against
# accuracy" and of the notebook). About 9 minutes on 2
# cores; BENCH_TRADE_ARGS cuts it (e.g. --grids combustor --frames 1).
BENCH_TRADE_ARGS ?=
bench-trade: build
	@mkdir -p $(OUT)
	PYTHONPATH=$(CURDIR)/$(BUILD)/lib/python3/dist-packages $(XVFB) /usr/bin/python3 \
	  Testing/Benchmarks/bench_trade.py --phx $(BUILD)/bin/phx --build $(BUILD) $(BENCH_TRADE_ARGS) \
	  --json docs/images/trade.json --markdown $(OUT)/bench_trade.md --plot docs/images/trade.png

bench-tf-integration: build
	@mkdir -p $(OUT)/bench-tf-integration
	/usr/bin/python3 Testing/Benchmarks/bench_tf_integration.py --phx $(BUILD)/bin/phx \
	  --json $(OUT)/bench-tf-integration/tf.json --markdown $(OUT)/bench-tf-integration/tf.md

# The plugin against ParaView's own Volume representation, same grids, cameras and
# transfer functions (Testing/Benchmarks/bench_paraview.py), and ParaView's parallel
# compositing of translucent images, 2 MPI ranks against 1 (bench_parallel.py): the
# README's ParaView tables.
bench-paraview: build
	@mkdir -p $(OUT)
	$(XVFB) /usr/bin/python3 Testing/Benchmarks/bench_paraview.py --build $(BUILD) \
	  --json $(OUT)/bench_paraview.json --markdown $(OUT)/bench_paraview.md
	$(XVFB) /usr/bin/python3 Testing/Benchmarks/bench_parallel.py --build $(BUILD) \
	  --markdown $(OUT)/bench_parallel.md

# MPI ranks (1 to 4, oversubscribed on this machine's cores): frame time and peak memory
# per rank of the distributed exact order, the gather onto one rank and ParaView's own
# Volume, in one run (Testing/Benchmarks/bench_distributed.py): docs/paraview.md's table.
bench-distributed: build
	@mkdir -p $(OUT)/bench-distributed
	$(XVFB) /usr/bin/python3 Testing/Benchmarks/bench_distributed.py --build $(BUILD) \
	  --json $(OUT)/bench-distributed/distributed.json \
	  --markdown $(OUT)/bench-distributed/distributed.md --plot docs/images/distributed.png

format:
	clang-format -i Module/core/*.[ch] tools/*.[ch] tools/*.cxx Testing/Core/*.[ch] \
	  Testing/Tools/*.cxx Testing/Benchmarks/*.c

clean:
	rm -rf $(BUILD) $(ASAN) $(FUZZ) $(VTK91) $(OUT)
