# ulna — the two commands: `make demo` and `make test`. Everything else is a step of theirs.
BUILD    ?= build
TYPE     ?= Release
JOBS     ?= $(shell nproc)
ULNA     := $(BUILD)/bin/ulna
CMAKE_FLAGS ?=

.PHONY: all setup configure build test bench demo install clean sanitize fuzz soak ci

all: build

setup:  ## install the Debian packages ulna needs (apt-get; idempotent)
	@scripts/setup.sh

$(BUILD)/build.ninja:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(TYPE) $(CMAKE_FLAGS)

configure: setup $(BUILD)/build.ninja

build: configure  ## build the library, the CLI, tests and benchmarks
	cmake --build $(BUILD) -j $(JOBS)

test: build  ## build and run the whole test suite: the unit label first, then the rest
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS) -L '^unit$$'
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS) -LE '^unit$$'

bench: build  ## run the benchmarks against peer libraries
	$(ULNA) bench ik
	$(ULNA) bench sim
	$(ULNA) bench geometry
	$(ULNA) bench cycle
	$(BUILD)/bench/ulna_bench
	@if [ -x $(BUILD)/bench/ulna_bench_dds ]; then $(BUILD)/bench/ulna_bench_dds 5000; fi
	@if [ -x $(BUILD)/bin/ulna_linkem ]; then scripts/bench-nodes.sh $(BUILD); fi

demo: build  ## teleoperate the simulated robot in real time from the recorded operator
	@echo "== ulna demo: the simulated robot (models/scene.xml) follows a recorded operator in real time =="
	@echo "   (data/sessions/reach_noisy.jsonl: both arms reach over the table; tracker noise 1 mm, 0.5 deg)"
	@echo "   open the live viewer at the URL printed below: the robot moves for 6.5 s, then the page shows"
	@echo "   the finished run and its summary until you press Ctrl-C"
	$(ULNA) run --session data/sessions/reach_noisy.jsonl --report $(BUILD)/demo_report.json --serve 127.0.0.1:8080
	@echo "== the same loop, headless: the operator crosses the forearms; avoidance keeps the robot apart =="
	$(ULNA) run --headless --scenario cross-arms --report $(BUILD)/demo_cross_arms.json
	$(ULNA) report $(BUILD)/demo_cross_arms.json --html $(BUILD)/demo_cross_arms.html
	@echo "== and the right hand grasps the cube, lifts it and puts it back =="
	$(ULNA) run --headless --quiet --scenario grasp --report $(BUILD)/demo_grasp.json
	@python3 -c "import json; r = json.load(open('$(BUILD)/demo_grasp.json')); print('   cube lifted %.3f m, held %.1f s; feedback right thumb %.1f N, middle %.1f N' % (r['objects']['cube']['max_lift_m'], r['objects']['cube']['held_s'], r['feedback']['right']['thumb'], r['feedback']['right']['middle']))" 2>/dev/null || true
	$(ULNA) snapshot --model models/scene.xml --out $(BUILD)/demo_snapshot
	@echo "reports: $(BUILD)/demo_report.json, $(BUILD)/demo_cross_arms.html; stereo camera images: $(BUILD)/demo_snapshot/"

sanitize: setup  ## ASan + UBSan build running the unit and CLI tests; TSan on the threaded parts
	scripts/sanitize.sh all

fuzz: setup  ## every reader's libFuzzer target, FUZZ_SECONDS each (default 300)
	scripts/fuzz.sh $(or $(FUZZ_SECONDS),300)

soak: build  ## the real-time loop with the viewer, a client and the recorder for SOAK_SECONDS (default 3600)
	scripts/soak.sh $(or $(SOAK_SECONDS),3600) $(BUILD)

ci: test  ## what CI runs (.ci/run): the tests, the sanitizer builds, 20 s of each fuzzer
	scripts/sanitize.sh all
	scripts/fuzz.sh 20

install: build
	cmake --install $(BUILD)

clean:
	rm -rf $(BUILD)
