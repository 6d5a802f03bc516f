# The two README commands. Both install the missing Debian packages (as root, via
# apt-get), configure and build; `make test` then runs every test, `make demo`
# validates the shipped campaign into out/demo/.
BUILD    ?= build
ASAN     ?= build-asan
FUZZ     ?= build-fuzz
# seconds per libFuzzer harness in the fuzz tier of `make test` (docs/fuzzing.md)
FUZZ_SECONDS ?= 4
JOBS     ?= $(shell nproc)
# where `make install` puts gearbench (docs/library.md, "Installing")
PREFIX   ?= /usr/local
GEARBENCH = $(BUILD)/gearbench

# Everything the build, the tests and the benchmarks' cross-checks need.
DEB_PACKAGES = build-essential cmake pkg-config libfftw3-dev libsndfile1-dev libhdf5-dev \
               libcmocka-dev libgsl-dev libdeflate-dev libsundials-dev liblapacke-dev liblapack-dev \
               libjansson-dev libinih-dev libmatio-dev zlib1g-dev libpng-dev python3 python3-numpy python3-scipy python3-h5py \
               python3-cffi python3-pytest \
               chromium fonts-dejavu-core fonts-liberation \
               clang libclang-rt-14-dev time libopenmpi-dev openmpi-bin

.PHONY: all deps build install test test-fuzz test-asan demo bench bench-memory clean
all: build

deps:
	@missing=$$(for p in $(DEB_PACKAGES); do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  if [ "$$(id -u)" -eq 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

# Headers, libgearbench.so/.a, gearbench.pc, the CMake package, the CLI, its man page and
# the shipped data under PREFIX (GNUInstallDirs layout). The build is configured for
# PREFIX first, so that the data folder compiled in as the last fallback is PREFIX's;
# the tree also works moved elsewhere (the data is found relative to the library and the
# executable). DESTDIR is honoured for packaging.
install: deps $(BUILD)/CMakeCache.txt
	cmake -S . -B $(BUILD) -DCMAKE_INSTALL_PREFIX=$(abspath $(PREFIX))
	cmake --build $(BUILD) -j $(JOBS)
	cmake --install $(BUILD)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)
	$(MAKE) test-fuzz

# The bounded fuzz tier: every harness of fuzz/ built with clang and libFuzzer, run
# FUZZ_SECONDS from its seeds and crash files; a crash fails (docs/fuzzing.md).
test-fuzz: deps
	cmake -S . -B $(FUZZ) -DCMAKE_C_COMPILER=clang -DGB_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build $(FUZZ) -j $(JOBS) --target fuzzers
	fuzz/run_tier.sh $(FUZZ) $(FUZZ_SECONDS)

# The same tests built with AddressSanitizer and UBSan (the second CI tier).
test-asan: deps
	cmake -S . -B $(ASAN) -DCMAKE_BUILD_TYPE=Debug -DGB_SANITIZE=ON
	cmake --build $(ASAN) -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --test-dir $(ASAN) --output-on-failure -j $(JOBS) -LE slow

demo: build
	$(GEARBENCH) validate datasets/campaign/campaign.ini -o out/demo

bench: build
	@for b in $(BUILD)/bench_*; do echo "== $$b"; $$b || exit 1; done
	@echo "== bench/bench_python.py (the chain from Python against the C chain)"; \
	if [ -e $(BUILD)/libgearbench.so ]; then \
	  /usr/bin/python3 bench/bench_python.py --build $(BUILD) || exit 1; \
	else echo "skipped: $(BUILD)/libgearbench.so (the shared library) is not built"; fi
	@echo "== bench/bench_memory.sh (make bench-memory: 2-hour recordings, about 30 min)"

# Peak memory of a 2-hour recording and simulation against 500 MB (bench/bench_memory.sh;
# GB_BENCH_DATA=DIR keeps its 12 GB of recordings, GB_BENCH_SIM_FULL=1 adds the 2-h simulation).
bench-memory: build
	bash bench/bench_memory.sh $(GEARBENCH)

clean:
	rm -rf $(BUILD) $(ASAN) $(FUZZ) out
