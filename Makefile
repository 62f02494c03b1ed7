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

# Main job: picking without looking (paper III-E, Table I). Box and Blocks (40 cubes, 120 s of robot
# time) with the learned `single` policy on the shipped manipulation model, on three seeds, each without
# and with the shipped transition model predicting the images in between: the paired PPH gain and the
# images saved. Then four actions predicted ahead from one image, compared with the true images
# (picture: predict-sequence.png).
demo: build
	$(BUILD_DIR)/src/cli/pickahead run --policy single --model models/manipulation.pt \
	  --transition models/transition-bicycle.pt --paired --objects blocks --count 40 --seed 1000 --repeat 3 --duration 120
	$(BUILD_DIR)/src/cli/pickahead predict --model models/manipulation.pt --transition models/transition-bicycle.pt \
	  --objects mixed --count 25 --seed 1 --steps 4 --out predict-sequence.png

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

bench: build
	$(BUILD_DIR)/bench/pickahead_bench

clean:
	rm -rf $(BUILD_DIR)
