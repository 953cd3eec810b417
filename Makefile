# The two commands of the README:
#   make run   set up, build, render the default scene offscreen (lavapipe)
#   make test  set up, build, run the whole test suite (CTest)
BUILD ?= build
JOBS  ?= $(shell nproc)

.PHONY: setup build run test results stress clean
setup:
	@./scripts/setup.sh

$(BUILD)/build.ninja: CMakeLists.txt
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo

build: setup $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS)

run: build
	./$(BUILD)/beamcast render -o out/default.png --exr out/default.exr --stats out/default.json

test: build
	cd $(BUILD) && ctest --output-on-failure -j 1

# The benchmark (not for newcomers: minutes of CPU). results: the quick
# suite's JSON, CSV, charts and report into bench/results/ (not tracked), and
# its page docs/results.md with the charts it shows in docs/charts/.
# stress: where each method fails, bench/results/stress_report.md.
results: build
	./$(BUILD)/beamcast bench --suite quick --results-md docs/results.md

stress: build
	./$(BUILD)/beamcast bench --suite stress

clean:
	rm -rf $(BUILD)
