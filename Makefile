# piezoshell: the two commands of the README are `make` and `make test`.
#   make            check/install dependencies, build, run the default case
#   make test       build and run every test not labelled `long`
#   make test-long  the `long` tests
#   make sanitize   build in build-asan with ASan+UBSan and run the tests
#   make deploy | paper | bench | fuzz   (see each target)
BUILD    ?= build
ASAN     ?= build-asan
CASE     ?= meshes/funnel/funnel.yaml
OUT      ?=
JOBS     ?= $(shell nproc 2>/dev/null || echo 2)
PZ       := $(BUILD)/bin/piezoshell
CTEST_ENV := OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

.PHONY: all deps build pipeline test test-long sanitize deploy paper bench fuzz clean

all: build pipeline

deps:
	@if ! scripts/install-deps.sh --check >/dev/null; then \
	  if [ "$$(id -u)" = 0 ]; then scripts/install-deps.sh; \
	  else scripts/install-deps.sh --check; echo "run this once, then make again:"; \
	       scripts/install-deps.sh --print; exit 1; fi; fi

$(BUILD)/build.ninja: | deps
	cmake -S . -B $(BUILD) -G Ninja

build: deps $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS)

pipeline: build
	@if [ ! -f "$(CASE)" ]; then \
	  echo "make: the case $(CASE) does not exist yet (the funnel arrives with the fe issue); no stage run."; \
	  echo "make: built $(PZ); try '$(PZ) --help'."; \
	else \
	  $(PZ) run $(CASE) $(if $(OUT),-o $(OUT)) && \
	  echo "make: results are in $(if $(OUT),$(OUT),out/$$(basename $(CASE) .yaml))/ (see docs/artifacts.md)"; \
	fi

test: build
	cd $(BUILD) && $(CTEST_ENV) ctest -LE long --output-on-failure -j $(JOBS)

test-long: build
	cd $(BUILD) && $(CTEST_ENV) ctest -L long --output-on-failure

sanitize: deps
	cmake -S . -B $(ASAN) -G Ninja -DPIEZOSHELL_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug
	cmake --build $(ASAN) -j $(JOBS)
	cd $(ASAN) && $(CTEST_ENV) ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest -LE long --output-on-failure -j $(JOBS)

# Cross-compile the default case's controller (fixed 32/32, 16/32, float)
# and run its test vectors on Cortex-M4F and M3 under qemu.
deploy: build
	scripts/deploy.sh $(PZ) $(CASE) out/deploy

# The paper's experiments (issue 7): design -> codegen -> sim four times on
# the model of CASE (PAPER_CASE= empty runs them on the synthetic stand-in).
PAPER_CASE ?= $(CASE)
paper: build
	runtime/paper/paper.sh $(PZ) $(PAPER_CASE) out/paper
	@echo "make paper: report in out/paper/report.md"

# Benchmarks against peers (scipy, CalculiX); BENCH_QUICK=1 for small sizes.
bench: build
	scripts/bench.sh $(BUILD)

fuzz:
	FUZZ_SECONDS=$(or $(FUZZ_SECONDS),60) scripts/fuzz.sh

clean:
	rm -rf $(BUILD) $(ASAN)
