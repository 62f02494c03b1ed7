# The README's quick start: `make demo` runs the main job, `make test` runs the tests. Both install
# what is missing (Debian packages via scripts/install-deps) and build in Release.
BUILD_DIR ?= build
JOBS ?= 2
CMAKE_FLAGS ?=

.PHONY: demo test build deps bench clean

deps:
	scripts/install-deps

$(BUILD_DIR)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: deps $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j$(JOBS)

# Main job: the Box and Blocks Test (40 cubes, 120 s of robot time) with the heuristic and with the
# learned `single` policy on the shipped manipulation model; then four actions predicted ahead from one
# image with the shipped transition model, compared with the true images (picture: predict-sequence.png).
demo: build
	$(BUILD_DIR)/src/cli/pickahead run --policy heuristic --objects blocks --count 40 --seed 1 --duration 120
	@if [ -f models/manipulation.pt ]; then \
	  $(BUILD_DIR)/src/cli/pickahead run --policy single --model models/manipulation.pt --objects blocks --count 40 --seed 1 --duration 120; \
	fi
	@if [ -f models/manipulation.pt ] && [ -f models/transition-bicycle.pt ]; then \
	  $(BUILD_DIR)/src/cli/pickahead predict --model models/manipulation.pt --transition models/transition-bicycle.pt \
	    --objects mixed --count 25 --seed 1 --steps 4 --out predict-sequence.png; \
	fi

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

bench: build
	$(BUILD_DIR)/bench/pickahead_bench

clean:
	rm -rf $(BUILD_DIR)
