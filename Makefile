# The README's quick start: `make demo` runs the main job, `make test` runs the tests. Both install
# what is missing (Debian packages via scripts/install-deps) and build in Release.
BUILD_DIR ?= build
JOBS ?= 2
CMAKE_FLAGS ?=

QUICK ?= 0
PICKAHEAD = $(BUILD_DIR)/src/cli/pickahead

.PHONY: demo test build deps bench clean reproduce

deps:
	scripts/install-deps

$(BUILD_DIR)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: deps $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j$(JOBS)

# Main job: picking without looking (paper III-E, Table I). Box and Blocks (40 cubes, 120 s of robot
# time) with the learned `single` policy on the shipped models, on three fresh seeds, without and with
# the transition model predicting the images in between: the paired PPH gain and the images saved. Then
# four actions predicted ahead from one image against the true images, and a report of both
# (runs/demo/report/index.html). A few minutes on 2 cores.
demo: build
	rm -rf runs/demo
	$(PICKAHEAD) experiment box-and-blocks --rows '^single(-prediction)?$$' --seed 1000 --episodes 3 \
	  --out runs/demo/box-and-blocks
	$(PICKAHEAD) predict --objects mixed --count 25 --seed 1 --steps 4 --sequences 1 --out-dir runs/demo/predictions
	$(PICKAHEAD) report --in runs/demo --out runs/demo/report --title "pickahead demo: picking without looking"
	@echo "demo: open runs/demo/report/index.html in a browser"

# The paper from nothing: collect, train M and T, every experiment, the report (scripts/reproduce; 104 min
# measured on 2 cores, resumable). QUICK=1: the same at toy sizes in a few minutes.
reproduce: build
	QUICK=$(QUICK) PICKAHEAD=$(PICKAHEAD) scripts/reproduce

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

bench: build
	$(BUILD_DIR)/bench/pickahead_bench

clean:
	rm -rf $(BUILD_DIR)
