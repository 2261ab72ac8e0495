# vigil's two commands: `make demo` runs the daemon's main job on the synthetic camera,
# `make test` passes every test. Both install missing prerequisites first (.ci/ensure-deps).

CARGO ?= cargo
DEMO_DIR ?= target/demo
DEMO_SCENE ?= mixed-traffic

.PHONY: all build demo test test-v4l2 lint bench deps-build deps-test

all: build

deps-build:
	@.ci/ensure-deps build

deps-test:
	@.ci/ensure-deps test

build: deps-build
	$(CARGO) build --release

demo: build
	./target/release/vigil synth --scene $(DEMO_SCENE) --seed 1 --out $(DEMO_DIR)
	./target/release/vigil replay $(DEMO_DIR)/clip.y4m --mot $(DEMO_DIR)/pred.txt --events $(DEMO_DIR)/events.jsonl --stats
	./target/release/vigil eval --gt $(DEMO_DIR)/gt.txt --pred $(DEMO_DIR)/pred.txt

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
