# The two commands of the README:
#   make run   set up, build, render the default scene offscreen (lavapipe)
#   make test  set up, build, run the whole test suite (CTest), then the
#              CPU-side tests under AddressSanitizer + UBSan (asan-test), then
#              each fuzzer for a bounded time (fuzz)
BUILD ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
JOBS  ?= $(shell nproc)
# Seconds each fuzzer runs in `make test`.
FUZZ_SECONDS ?= 15
FUZZ_TARGETS := formula vm scene command_line
# The tests that need no Vulkan device: parser, DAG, CPU intervals, scene,
# knobs, layering, metrics, the CPU reference and its cache, image I/O, the
# fuzz corpora and the command-line parsing. The device tests are left out:
# under ASan lavapipe reports leaks from Mesa's own code (no symbols to
# suppress by) and runs two to three times slower.
ASAN_TESTS := Cpu*:Dag*:Parser*:Vm*:Scene.*:Scene/SceneBroken.*:SceneModel*:Knobs*:Layering*:Metrics.*:RotateCamera*:Reference.*:ReferenceCull*:ReferenceCache*:CacheDir*:Progress*:ImageIo*:TrigConstants*:FuzzRegressions*:CliUsage*:CliModelUsage*

.PHONY: setup build run test asan-build asan-test fuzz-build fuzz results stress clean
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
	$(MAKE) asan-test
	$(MAKE) fuzz

$(ASAN_BUILD)/build.ninja: CMakeLists.txt
	cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBEAMCAST_SANITIZE=ON -DBEAMCAST_VIEWER=OFF

asan-build: setup $(ASAN_BUILD)/build.ninja
	cmake --build $(ASAN_BUILD) -j $(JOBS) --target beamcast beamcast_tests

# halt_on_error: the first report fails the run; the CLI tests' children
# (the sanitized beamcast) inherit the options.
asan-test: asan-build
	ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 LSAN_OPTIONS=suppressions=$(CURDIR)/fuzz/lsan.supp UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ./$(ASAN_BUILD)/beamcast_tests --gtest_filter='$(ASAN_TESTS)'

$(FUZZ_BUILD)/build.ninja: CMakeLists.txt fuzz/CMakeLists.txt
	cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBEAMCAST_FUZZ=ON \
	  -DCMAKE_CXX_COMPILER=clang++-14

fuzz-build: setup $(FUZZ_BUILD)/build.ninja
	cmake --build $(FUZZ_BUILD) -j $(JOBS)

# Each fuzzer from its seed corpus and its regression cases (read only), with
# a dictionary of its input's words (fuzz/dict/); what
# it adds goes to $(FUZZ_BUILD)/corpus/, a crashing input to
# $(FUZZ_BUILD)/crashes/ (keep it in fuzz/regressions/<target>/). Inputs are
# capped at 2048 bytes, as the targets are (fuzz/fuzz_targets.h).
fuzz: fuzz-build
	@for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t $(FUZZ_BUILD)/crashes/$$t; \
	  echo "fuzz: $$t for $(FUZZ_SECONDS) s"; \
	  ./$(FUZZ_BUILD)/fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -max_len=2048 -rss_limit_mb=2048 -timeout=10 \
	    -print_final_stats=1 -dict=fuzz/dict/$$t.dict -artifact_prefix=$(FUZZ_BUILD)/crashes/$$t/ \
	    $(FUZZ_BUILD)/corpus/$$t fuzz/corpus/$$t fuzz/regressions/$$t 2>$(FUZZ_BUILD)/fuzz_$$t.log \
	  || { tail -60 $(FUZZ_BUILD)/fuzz_$$t.log; echo "fuzz: $$t crashed; the input is in $(FUZZ_BUILD)/crashes/$$t/"; exit 1; }; \
	  grep -E "^stat::number_of_executed_units|^Done" $(FUZZ_BUILD)/fuzz_$$t.log || true; \
	done

# The benchmark (not for newcomers: minutes of CPU). results: the quick
# suite's JSON, CSV, charts and report into bench/results/ (not tracked), and
# its page docs/results.md with the charts it shows in docs/charts/.
# stress: where each method fails, bench/results/stress_report.md.
results: build
	./$(BUILD)/beamcast bench --suite quick --results-md docs/results.md

stress: build
	./$(BUILD)/beamcast bench --suite stress

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD)
