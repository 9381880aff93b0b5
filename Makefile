# The two commands a fresh Debian 12 machine needs:
#   make demo   setup + a short TraCo training run on the toll plaza, an FCD export of its
#               policy and the trace's summary (pictures: learning curve, trajectories,
#               time-space diagram)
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
BIN := ./target/release/traco-sumo

demo: build
	rm -rf $(DEMO)
	$(BIN) train --net sumo_nets/tollgate.net.xml --algo traco --steps $(DEMO_STEPS) --out $(DEMO)
	$(BIN) eval --run $(DEMO) --episodes 1
	$(BIN) export-fcd --run $(DEMO) --out $(DEMO)/demo.fcd.xml --episodes 1
	$(BIN) fcd-summary $(DEMO)/demo.fcd.xml --out $(DEMO)/fcd
	@echo
	@echo "learning curve:      $(DEMO)/learning_curve.png"
	@echo "trajectory plot:     $(DEMO)/fcd/trajectories.png"
	@echo "time-space diagram:  $(DEMO)/fcd/time_space.png"
	@echo "FCD trace:           $(DEMO)/demo.fcd.xml (outcomes: $(DEMO)/demo.outcomes.csv)"
	@echo "replay it live:      $(BIN) replay --run $(DEMO)   (headless: xvfb-run -a ... --record DIR)"

fmt:
	$(CARGO) fmt --all

clippy:
	$(CARGO) clippy --all-targets -- -D warnings
