# voltex: set-up, build, test, render. Every target that needs the system packages runs
# `setup` first, which installs only what is missing (tools/setup.sh).

export XDG_RUNTIME_DIR ?= /tmp
CARGO ?= cargo
OUT ?= voltex.png

.PHONY: setup data build release test render demo bench bench-peers lint clean

setup:
	bash tools/setup.sh

# The real head CT and MRI into data/ (never committed; checksummed).
data:
	bash tools/fetch-data.sh

build: setup
	$(CARGO) build

release: setup
	$(CARGO) build --release

# The whole suite on lavapipe with the Khronos validation layer required. The real-data
# tests need the head CT and MRI: `data` fetches them first (a no-op once they are there).
test: setup data
	$(CARGO) test

# The embedded default: hydrogen 64^3, IOS, lit post-classification, 512x512, 256 samples.
render: release
	$(CARGO) run --release --quiet -- render --frames 5 -o $(OUT)

# The windowed demo on the embedded default (needs a display; see README "The windowed demo").
demo: release
	$(CARGO) run --release --quiet --bin voltex-demo

# Benchmarks (timings and error tables; not tests). Figures name the device and driver.
bench: setup
	$(CARGO) bench --bench classification
	$(CARGO) bench --bench oop
	$(CARGO) bench --bench skipping
	$(CARGO) bench --bench iom

# voltex against VTK (FixedPoint CPU and GPU ray casters) and pygfx on one volume, TF and view,
# each renderer timed once the machine is idle (issue 21; README "Against the peers"). Installs
# VTK and pygfx into target/peers-venv (never a dependency of the crate). PEERS_ARGS passes
# options, e.g. make bench-peers PEERS_ARGS="--size 64 --viewport 128 --allow-load".
PEERS_ARGS ?=
bench-peers: release
	bash tools/bench/peers/run.sh $(PEERS_ARGS)

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings

clean:
	$(CARGO) clean
