# vigil's two commands: `make demo` runs the daemon's main job on the synthetic camera,
# `make test` passes every test. Both install missing prerequisites first (.ci/ensure-deps).

CARGO ?= cargo
DEMO_SCENE ?= mixed-traffic
DEMO_LISTEN ?= 127.0.0.1:8080

.PHONY: all build demo test test-v4l2 lint bench deps-build deps-test eval-real

all: build

deps-build:
	@.ci/ensure-deps build

deps-test:
	@.ci/ensure-deps test

build: deps-build
	$(CARGO) build --release

demo: build
	@echo "vigil: the daemon on the synthetic camera (scene $(DEMO_SCENE)); Ctrl-C stops it"
	./target/release/vigil run --config config/vigil.toml --source synthetic:$(DEMO_SCENE) --listen $(DEMO_LISTEN)

test: deps-test
	$(CARGO) test --all-targets

# vigil on real V4L2 drivers (vivid, v4l2loopback) in a qemu VM; needs root on Debian 12.
test-v4l2: deps-test
	tests/v4l2-vm/run.sh

lint:
	$(CARGO) fmt --check
	$(CARGO) clippy --all-targets -- -D warnings

bench: deps-build
	$(CARGO) bench

# Accuracy on the real clips in ../shared/data (skipped where absent) and on held-out
# synthetic seeds, both core modes, as a markdown table (docs/results.md has the last one).
eval-real: deps-test
	$(CARGO) build
	tests/support/eval-real.sh target/debug/vigil
