# ulna — the two commands: `make demo` and `make test`. Everything else is a step of theirs.
BUILD    ?= build
TYPE     ?= Release
JOBS     ?= $(shell nproc)
ULNA     := $(BUILD)/bin/ulna
CMAKE_FLAGS ?=

.PHONY: all setup configure build test bench demo install clean

all: build

setup:  ## install the Debian packages ulna needs (apt-get; idempotent)
	@scripts/setup.sh

$(BUILD)/build.ninja:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(TYPE) $(CMAKE_FLAGS)

configure: setup $(BUILD)/build.ninja

build: configure  ## build the library, the CLI, tests and benchmarks
	cmake --build $(BUILD) -j $(JOBS)

test: build  ## build and run the whole test suite
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

bench: build  ## run the benchmarks against peer libraries
	$(ULNA) bench ik
	$(BUILD)/bench/ulna_bench

demo: build  ## IK on the bundled tracker poses, the simulated robot holding a pose, a stereo snapshot
	@echo "== ulna demo: elbow-first IK on data/samples/reach_right.jsonl (401 tracker poses) =="
	$(ULNA) ik --upper-arm 0.30 --forearm 0.25 --side right --summary \
	    < data/samples/reach_right.jsonl > $(BUILD)/demo_ik.jsonl
	@echo "first and middle solutions (full output in $(BUILD)/demo_ik.jsonl):"
	@sed -n '1p;200p' $(BUILD)/demo_ik.jsonl
	$(ULNA) bench ik --solves 200000 --kdl-solves 500
	@echo "== the simulated robot (MuJoCo, models/scene.xml): hold the ready pose for 3 s =="
	$(ULNA) sim --model models/scene.xml --duration 3
	$(ULNA) snapshot --model models/scene.xml --out $(BUILD)/demo_snapshot
	@echo "stereo camera images in $(BUILD)/demo_snapshot/ (left, right, stereo, anaglyph, overview)"

install: build
	cmake --install $(BUILD)

clean:
	rm -rf $(BUILD)
