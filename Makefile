# slung: `make demo` and `make test` are the whole set-up on a fresh Debian 12 machine (root).
# Each installs the Debian packages that are missing, configures and builds.

BUILD     ?= build
PRESET    ?= default
JOBS      ?= $(shell nproc)
PACKAGES  := build-essential cmake ninja-build libeigen3-dev libyaml-cpp-dev libcli11-dev \
             nlohmann-json3-dev libgtest-dev libbenchmark-dev python3-sympy python3-numpy python3-scipy \
             python3-matplotlib python3-yaml libmatio-dev chromium libmujoco-dev \
             libopenmpi-dev openmpi-bin nodejs valgrind pybind11-dev python3-dev \
             libzstd-dev liblz4-dev python3-zstandard python3-lz4 zstd lz4
SUDO      := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: all deps configure build demo figures test bench clean

all: build

deps:
	@missing=""; for p in $(PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	fi
	@# npm packages (tools/web/package-lock.json): three.js for the replay page, the tests' MCAP, ULog and CDR
	@# readers and Chromium driver
	@cmp -s tools/web/package-lock.json tools/web/node_modules/.slung-installed || \
	  { npm ci --prefix tools/web --no-audit --no-fund --loglevel=error && \
	    cp tools/web/package-lock.json tools/web/node_modules/.slung-installed; }

configure: deps
	@[ -f $(BUILD)/build.ninja ] || cmake --preset $(PRESET) -DSLUNG_WERROR=ON

build: configure
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(BUILD)/slung run scenarios/step.yaml scenarios/step_paper20hz.yaml --out results
	$(BUILD)/slung compare scenarios/step_damped.yaml --modes none,zv,zvd,ei,df,zv+df,zv+df+sigmoid --out results/step_damped
	$(BUILD)/slung compare scenarios/figure8.yaml --modes none,zv,df,zv+df,zv+df+sigmoid --out results/figure8
	$(BUILD)/slung compare scenarios/step_flight.yaml --modes none,zv+df+sigmoid --out results/step_flight
	$(BUILD)/slung compare scenarios/figure8_flight.yaml --modes none,zv+df+sigmoid --out results/figure8_flight
	$(BUILD)/slung sweep scenarios/robustness.yaml --runs 140 --seed 1 --resume \
	  --vary 'load.length=uniform(3.4,5.0)' --vary 'load.mass=uniform(0.2,0.3)' \
	  --vary 'wind.velocity=uniform([0,0,0],[2.83,2.83,0])' \
	  --vary 'damping.mode=choice(none,zv,zvd,ei,df,zv+df,zv+df+sigmoid)' --out results/robustness
	$(BUILD)/slung plot results
	@echo "open results/index.html"

# the figures shown in README.md, regenerated from the demo's results
figures: demo
	mkdir -p docs/figures
	cp results/step_damped/figures/compare_fig08_load_angles.png docs/figures/step_load_angles.png
	cp results/step_damped/figures/compare_fig05_distance.png docs/figures/step_distance.png
	cp results/figure8/figures/compare_fig19_path_ne.png docs/figures/figure8_path.png
	@# the replay page in headless Chromium at t = 62 s (tests/validation/replay_check.cjs)
	node tests/validation/replay_check.cjs tools/web results/figure8_flight/figures/replay.html docs/figures 62 >/dev/null
	mv docs/figures/replay_t62.png docs/figures/replay_figure8_flight.png

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

bench: build
	$(BUILD)/bench/slung_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

clean:
	rm -rf $(BUILD) results
