# The two README commands, plus the pieces they are made of.
#   make run    set up, build, render the default scene (the lecture's shaded paved ground)
#   make test   set up, then the whole test suite under the Vulkan validation layer
.PHONY: setup run test bench fmt lint ci

CARGO ?= cargo
OUT ?= target/paved_ground.png

setup:
	@sh scripts/setup.sh

run: setup
	$(CARGO) run --release -p tessera-cli -- render assets/scenes/paved_ground.toml -o $(OUT) --stats target/paved_ground.stats.json

# Validation is forced on inside the test harness too; TESSERA_VALIDATION covers the CLI tests.
test: setup
	TESSERA_VALIDATION=1 $(CARGO) test --workspace

bench:
	@BENCH=1 sh scripts/setup.sh
	$(CARGO) bench --workspace

fmt:
	$(CARGO) fmt --all

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

ci: test lint
