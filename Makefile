# vigil's two commands: `make demo` runs the daemon's main job on the synthetic camera,
# `make test` passes every test. Both install missing prerequisites first (.ci/ensure-deps).

CARGO ?= cargo
DEMO_DIR ?= target/demo
DEMO_SCENE ?= mixed-traffic

.PHONY: all build demo test lint bench deps-build deps-test eval-real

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
