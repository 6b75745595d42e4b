# hqp — top-level driver. `make demo` and `make test` install what is missing,
# configure, build (incrementally) and run.
SHELL      := /bin/bash
JOBS       ?= 2
BUILD_TYPE ?= Release
BUILD_DIR  ?= build
VENV       := .venv
PYTHON     := $(VENV)/bin/python
PIP_STAMP  := $(VENV)/.requirements-installed
APT_PKGS   := libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev \
              nlohmann-json3-dev libcli11-dev ccache cmake ninja-build \
              libegl1 libegl-mesa0 libgl1-mesa-dri
CMAKE      := cmake
# ccache: paths relative to the checkout, so a fresh clone (CI) reuses the cache.
export CCACHE_BASEDIR   := $(CURDIR)
export CCACHE_NOHASHDIR := 1

.PHONY: all deps apt-deps fuzz-deps bench-deps format-deps configure build test test-sanitize fuzz demo bench stress scenarios-stress soak format format-check clean

all: build

# Debian packages: ask dpkg first, install only what is missing.
apt-deps:
	@missing=$$(for p in $(APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "[hqp] installing Debian packages:" $$missing; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi

# C++ formatting (.clang-format): `make format` rewrites the tracked C++
# files, `make format-check` (run by .ci/run) fails on any that differ.
CLANG_FORMAT := clang-format-14
FORMAT_FILES  = $$(git ls-files '*.cpp' '*.hpp')
format-deps:
	@dpkg -s $(CLANG_FORMAT) >/dev/null 2>&1 || { echo "[hqp] installing Debian packages: $(CLANG_FORMAT)"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(CLANG_FORMAT); }
format: format-deps
	$(CLANG_FORMAT) -i $(FORMAT_FILES)
format-check: format-deps
	$(CLANG_FORMAT) --dry-run --Werror $(FORMAT_FILES)

# The Python environment: rebuilt only when requirements.txt changes.
$(PIP_STAMP): requirements.txt
	@test -x $(PYTHON) || python3 -m venv $(VENV)
	$(PYTHON) -m pip install -q --upgrade pip
	$(PYTHON) -m pip install -q -r requirements.txt
	@touch $@

deps: apt-deps $(PIP_STAMP)

$(BUILD_DIR)/build.ninja: | deps
	$(CMAKE) -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) \
	  -DCMAKE_PREFIX_PATH="$$($(PYTHON) -m cmeel cmake)" \
	  -DPython_EXECUTABLE=$(abspath $(PYTHON)) \
	  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache

configure: deps $(BUILD_DIR)/build.ninja

build: configure
	$(CMAKE) --build $(BUILD_DIR) -j$(JOBS)
	@pth="$$($(PYTHON) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/hqp-build.pth"; \
	want="$(abspath $(BUILD_DIR))/python"; \
	[ "$$(cat $$pth 2>/dev/null)" = "$$want" ] || echo "$$want" > "$$pth"

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j$(JOBS)
	$(PYTHON) -m pytest -q python/tests

# Every solver on the benchmark cases (Release; a case's solvers tick by
# tick in an order shuffled every tick), the summary table with each
# solver's ratio to native (bench/bench-cases.hpp), then the Python
# binding's overhead per Panda tick (python -m hqp.bench). hqp-bench runs
# the same cases one solver after another as Google Benchmarks.
bench: bench-deps build
	$(BUILD_DIR)/bin/hqp bench
	$(PYTHON) -m hqp.bench --hqp $(BUILD_DIR)/bin/hqp

# TSID for the benchmark's comparison: PyPI has only a source package of
# libtsid 1.10.0 (the C++ library), built here once against the environment's
# Pinocchio (~15 min on 2 cores; pip caches the wheel), then CMake is rerun
# so that hqp-bench compiles the TSID versions of the Panda and humanoid
# ticks (bench/tsid-*.cpp). Not needed by `make test`.
BENCH_STAMP := $(VENV)/.bench-deps-installed
$(BENCH_STAMP): $(PIP_STAMP)
	@echo "[hqp] building TSID (libtsid 1.10.0) from source for the benchmark: once, ~15 min"
	$(PYTHON) -m pip install -q wheel
	CMEEL_JOBS=$(JOBS) $(PYTHON) -m pip install -q --no-build-isolation --no-deps libtsid==1.10.0
	@if [ -f $(BUILD_DIR)/build.ninja ]; then $(CMAKE) -S . -B $(BUILD_DIR) > /dev/null; fi
	@touch $@

# DAQP for the same comparison: the C sources of its PyPI source package
# (pip cannot fetch that without building it), checked against its sha256;
# CMake compiles them into hqp-bench (bench/daqp-hierarchy.cpp).
DAQP_VERSION := 0.11.0
DAQP_SHA256  := 2f27baf18d2acca14186498e651b34e0bed455627e777d3fd8ba655e7e40f920
DAQP_URL     := https://files.pythonhosted.org/packages/c2/5d/6ae925a74c02e68a1356a49261dc42af98fa1cda75c16428e49cb7b1f0f9/daqp-$(DAQP_VERSION).tar.gz
DAQP_SRC     := $(VENV)/daqp-$(DAQP_VERSION)/csrc/src/daqp.c
$(DAQP_SRC): | $(PIP_STAMP)
	@echo "[hqp] fetching DAQP $(DAQP_VERSION)'s C sources for the benchmark"
	curl -fsSL -o $(VENV)/daqp-$(DAQP_VERSION).tar.gz $(DAQP_URL)
	echo "$(DAQP_SHA256)  $(VENV)/daqp-$(DAQP_VERSION).tar.gz" | sha256sum -c -
	tar xzf $(VENV)/daqp-$(DAQP_VERSION).tar.gz -C $(VENV)
	@touch $@
	@if [ -f $(BUILD_DIR)/build.ninja ]; then $(CMAKE) -S . -B $(BUILD_DIR) > /dev/null; fi

bench-deps: $(BENCH_STAMP) $(DAQP_SRC)

# 100 000 random degenerate problems per solver (STRESS_PROBLEMS to change):
# statuses, non-finite answers, dishonest "optimal", worst solve time.
STRESS_PROBLEMS ?= 100000
stress: build
	$(BUILD_DIR)/bin/hqp-stress --problems $(STRESS_PROBLEMS)

# 200 random scenarios through the runner (tests/scenario-stress.cpp; make
# test runs 20): every request done, limits and speeds held, no allocation,
# and the torque-step distribution (SCENARIOS to change the count).
SCENARIOS ?= 200
scenarios-stress: build
	$(BUILD_DIR)/bin/hqp-scenario-stress --scenarios $(SCENARIOS) --quiet

# Ten simulated minutes of the Panda at 2 kHz under random transition
# requests, per solver (tests/test-soak.cpp; make test runs 20 s of it).
soak: build
	HQP_SOAK_SECONDS=600 $(BUILD_DIR)/bin/test-soak

# The C++ suite under AddressSanitizer + UndefinedBehaviorSanitizer (Debug).
# The allocation-counting test is left out there: ASan owns malloc.
SAN_DIR   := build-sanitize
SAN_FLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
# Eigen drops its "glibc malloc is aligned" shortcut under ASan; the wheels'
# libraries (Pinocchio) keep it, and memory crosses between them: keep one ABI.
SAN_CXX   := $(SAN_FLAGS) -DEIGEN_MALLOC_ALREADY_ALIGNED=1
$(SAN_DIR)/build.ninja: | deps
	$(CMAKE) -S . -B $(SAN_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Debug \
	  -DCMAKE_PREFIX_PATH="$$($(PYTHON) -m cmeel cmake)" \
	  -DPython_EXECUTABLE=$(abspath $(PYTHON)) -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
	  -DCMAKE_CXX_FLAGS="$(SAN_CXX)" -DCMAKE_EXE_LINKER_FLAGS="$(SAN_FLAGS)" \
	  -DCMAKE_SHARED_LINKER_FLAGS="$(SAN_FLAGS)" -DHQP_BUILD_PYTHON=OFF -DHQP_ALLOCATION_TESTS=OFF

test-sanitize: $(SAN_DIR)/build.ninja
	$(CMAKE) --build $(SAN_DIR) -j$(JOBS)
	cd $(SAN_DIR) && HQP_FAST_TESTS=1 ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j$(JOBS) -E 'package\.'

# libFuzzer (Debian's clang 14) on the problem-file parser, the scenario
# parser and the solvers (fuzz/): each target for FUZZ_SECONDS, from the seed
# corpus in fuzz/corpus (plus tests/data and scenarios/); what it finds goes
# to build-fuzz/artifacts/ (copy a finding into fuzz/regressions/TARGET/ once
# fixed: `make test` replays it). Instrumented: our code, with ASan + UBSan.
FUZZ_DIR     := build-fuzz
FUZZ_SECONDS ?= 60
# FUZZ_RUNS=1 (CI): instead of FUZZ_SECONDS, a fixed seed and a fixed number
# of inputs per target (~30 s each here), so a run is the same on every
# machine and CI fails only on what a developer can reproduce.
FUZZ_RUNS    ?=
FUZZ_CI_RUNS_problem-file  := 300000
FUZZ_CI_RUNS_scenario-file := 4000
FUZZ_CI_RUNS_solvers       := 3000
FUZZ_TARGETS := problem-file scenario-file solvers
FUZZ_APT     := clang-14 libclang-rt-14-dev libomp-14-dev
FUZZ_FLAGS   := -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
fuzz-deps:
	@missing=$$(for p in $(FUZZ_APT); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "[hqp] installing Debian packages:" $$missing; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi
$(FUZZ_DIR)/build.ninja: | deps fuzz-deps
	$(CMAKE) -S . -B $(FUZZ_DIR) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
	  -DCMAKE_PREFIX_PATH="$$($(PYTHON) -m cmeel cmake)" -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
	  -DPython_EXECUTABLE=$(abspath $(PYTHON)) \
	  -DCMAKE_CXX_FLAGS="$(FUZZ_FLAGS) -DEIGEN_MALLOC_ALREADY_ALIGNED=1" \
	  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DHQP_FUZZ=ON -DHQP_BUILD_TESTS=OFF \
	  -DHQP_BUILD_PYTHON=OFF -DHQP_BUILD_APPS=OFF -DHQP_ALLOCATION_TESTS=OFF
fuzz: $(FUZZ_DIR)/build.ninja
	$(CMAKE) --build $(FUZZ_DIR) -j$(JOBS) $(addprefix --target fuzz-,$(FUZZ_TARGETS))
	@mkdir -p $(FUZZ_DIR)/artifacts
	@set -e; for t in $(FUZZ_TARGETS); do \
	  seeds=fuzz/corpus/$$t; \
	  case $$t in problem-file) seeds="$$seeds tests/data";; scenario-file) seeds="$$seeds scenarios";; esac; \
	  mkdir -p $(FUZZ_DIR)/corpus/$$t; \
	  if [ -n "$(FUZZ_RUNS)" ]; then \
	    case $$t in problem-file) n=$(FUZZ_CI_RUNS_problem-file);; scenario-file) n=$(FUZZ_CI_RUNS_scenario-file);; \
	                solvers) n=$(FUZZ_CI_RUNS_solvers);; esac; \
	    budget="-runs=$$n -seed=1"; rm -rf $(FUZZ_DIR)/corpus/$$t; mkdir -p $(FUZZ_DIR)/corpus/$$t; \
	    echo "== fuzz $$t: $$n inputs, seed 1"; \
	  else budget="-max_total_time=$(FUZZ_SECONDS)"; echo "== fuzz $$t for $(FUZZ_SECONDS) s"; fi; \
	  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  $(FUZZ_DIR)/bin/fuzz-$$t $(FUZZ_DIR)/corpus/$$t $$seeds $$budget -timeout=30 \
	    -rss_limit_mb=4096 -max_len=4096 -print_final_stats=1 -artifact_prefix=$(FUZZ_DIR)/artifacts/$$t- \
	    2>$(FUZZ_DIR)/fuzz-$$t.log || { tail -40 $(FUZZ_DIR)/fuzz-$$t.log; exit 1; }; \
	  grep -E 'stat::number_of_executed_units|stat::new_units_added' $(FUZZ_DIR)/fuzz-$$t.log; \
	done

# The reach demo, then the paper's four experiments (DESIGN.md §5), each with
# and without transitions (the obstacle one also without its avoidance task),
# their plots, and out/report.md beside the paper's figures; the paper's four
# and the legged ones again with MuJoCo as the plant (out/<scenario>_mujoco...). The runs with
# transitions are also rendered to a video (hqp.video) and a still.
DEMO_SCENARIOS := joint_limit singularity obstacle swap talos_lift_foot go2_lift_leg
DEMO_MUJOCO    := joint_limit singularity obstacle swap talos_lift_foot go2_lift_leg
demo: build
	$(BUILD_DIR)/bin/hqp demo --out out/demo
	@for s in $(DEMO_SCENARIOS); do \
	  echo "== scenario $$s: with transitions, then without"; \
	  $(BUILD_DIR)/bin/hqp run $$s --out out/$$s && \
	  $(BUILD_DIR)/bin/hqp run $$s --out out/$${s}_no_transition --no-transition --no-plots || exit 1; \
	  extra=""; \
	  if [ $$s = obstacle ]; then \
	    $(BUILD_DIR)/bin/hqp run $$s --out out/$${s}_no_avoidance --no-avoidance --no-plots || exit 1; \
	    extra=out/$${s}_no_avoidance; \
	  fi; \
	  $(PYTHON) -m hqp.plot out/$$s out/$${s}_no_transition $$extra || exit 1; \
	done
	@for s in $(DEMO_MUJOCO); do \
	  echo "== scenario $$s on MuJoCo: with transitions, then without"; \
	  $(BUILD_DIR)/bin/hqp run $$s --plant mujoco --out out/$${s}_mujoco && \
	  $(BUILD_DIR)/bin/hqp run $$s --plant mujoco --out out/$${s}_mujoco_no_transition --no-transition --no-plots || exit 1; \
	  extra=""; \
	  if [ $$s = obstacle ]; then \
	    $(BUILD_DIR)/bin/hqp run $$s --plant mujoco --out out/$${s}_mujoco_no_avoidance --no-avoidance --no-plots || exit 1; \
	    extra=out/$${s}_mujoco_no_avoidance; \
	  fi; \
	  $(PYTHON) -m hqp.plot out/$${s}_mujoco out/$${s}_mujoco_no_transition $$extra || exit 1; \
	done
	$(PYTHON) -m hqp.report out

clean:
	rm -rf $(BUILD_DIR)
