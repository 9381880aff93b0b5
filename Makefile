# The two commands a fresh Debian 12 machine needs:
#   make demo   setup + a short TraCo training run on the toll plaza, an FCD export of its
#               policy and the trace's summary; prints what was trained, the eval line and
#               where the pictures are (learning curve, trajectories, time-space diagram)
#   make test   setup + every test (real SUMO processes included); make test-slurm: the
#               SLURM submission on a single-node cluster started for it
SHELL := /bin/bash
CARGO ?= cargo

.PHONY: setup build test test-slurm demo fmt clippy bench

setup:
	bash tools/setup.sh
	bash tools/rust.sh

build: setup
	$(CARGO) build --release

test: setup
	$(CARGO) test
	$(CARGO) check --benches --quiet

# `experiment submit --slurm` for real: a single-node SLURM cluster on this machine runs a
# 2-cell grid (tools/slurm_test.sh installs slurm-wlm and munge, and stops what it starts).
test-slurm: setup
	$(CARGO) build --quiet
	bash tools/slurm_test.sh

DEMO ?= runs/demo
DEMO_STEPS ?= 2000
DEMO_VERBOSE ?= 0
BIN := ./target/release/traco-sumo

# tools/demo.sh runs train, eval, export-fcd and fcd-summary and prints a short summary;
# DEMO_VERBOSE=1 also prints each command's full output (kept in $(DEMO)/logs/).
demo: build
	BIN=$(BIN) DEMO=$(DEMO) DEMO_STEPS=$(DEMO_STEPS) DEMO_VERBOSE=$(DEMO_VERBOSE) bash tools/demo.sh

fmt:
	$(CARGO) fmt --all

clippy:
	$(CARGO) clippy --all-targets -- -D warnings
