# The two README commands, plus the pieces they are made of.
#   make run    set up, build, render the default scene (the lecture's shaded paved ground)
#   make test   set up, then the whole test suite under the Vulkan validation layer, on the
#               pinned lavapipe (Mesa 25.0.7 in target/lavapipe, fetched by scripts/lavapipe.sh)
#   make check  the inner loop: fmt, clippy, and every test but the slow ones (SLOW below; no doc tests)
#   make bless  re-render every golden on the pinned driver (then look at each: git diff --stat)
# Everything builds once, in the `ci` profile (optimised, with debug assertions and overflow
# checks; Cargo.toml): the suite, its goldens and `make run`'s binary are one build.
.PHONY: setup build run test check bless slowest gpu-check bench fmt lint ci

CARGO ?= cargo
PROFILE ?= ci
OUT ?= target/paved_ground.png
BUILD_FLAGS ?=
# Selects the pinned lavapipe for the command after it; a no-op where it could not be fetched
# (the suite then says which driver it is on).
PINNED = eval "$$(sh scripts/lavapipe.sh --env)" &&
# The slow tests make check leaves to make test: the GPU suite's sweeps, soaks, goldens and model
# views, the binary's installed-binary, window, determinism and accuracy runs, and the two
# resident-memory processes. Every other test of every crate runs; filtering by name keeps the
# build make test's (the whole workspace's features), so neither rebuilds for the other.
SLOW = --skip crack_sweep:: --skip soak:: --skip watertight_seams:: --skip large_worlds:: \
	--skip subdivide:: --skip fuzz:: --skip embed:: --skip golden:: --skip gltf_view:: \
	--skip install:: --skip show:: --skip determinism:: --skip accuracy:: --skip bake_reach:: \
	--skip host_memory_stays_flat --skip preparing_an_8192

setup:
	@sh scripts/setup.sh

build: setup
	$(CARGO) test --profile $(PROFILE) --workspace --no-run $(BUILD_FLAGS)

# make run uses the system's Vulkan driver, as an installed tessera does.
run: setup
	$(CARGO) run --profile $(PROFILE) -p tessera-cli -- render assets/scenes/paved_ground.toml -o $(OUT) --stats target/paved_ground.stats.json

# Validation is forced on inside the test harness too; TESSERA_VALIDATION covers the CLI tests.
test: setup
	$(PINNED) TESSERA_VALIDATION=1 $(CARGO) test --profile $(PROFILE) --workspace --no-fail-fast

check: setup
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --profile $(PROFILE) --workspace --all-targets -- -D warnings
	$(PINNED) TESSERA_VALIDATION=1 $(CARGO) test --profile $(PROFILE) --workspace --lib --bins --tests -- $(SLOW)

bless: setup
	$(PINNED) TESSERA_BLESS=1 TESSERA_VALIDATION=1 $(CARGO) test --profile $(PROFILE) --workspace --no-fail-fast || true
	@git status --short tests/golden

# The 15 slowest tests of a real run, written into docs/testing.md.
slowest: setup
	sh scripts/slowest-tests.sh

gpu-check:
	sh scripts/gpu-check

bench:
	@BENCH=1 sh scripts/setup.sh
	$(CARGO) bench --workspace

fmt:
	$(CARGO) fmt --all

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --profile $(PROFILE) --workspace --all-targets -- -D warnings

ci:
	sh .ci/run
