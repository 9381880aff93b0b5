# The two commands a fresh Debian 12 machine needs:
#   make demo   setup + a short TraCo training run on the toll plaza, an FCD export of its
#               policy and the trace's summary; prints what was trained, the eval line and
#               where the pictures are (learning curve, trajectories, time-space diagram)
#   make test   setup + every test (real SUMO processes included), against Debian's SUMO 1.15
#               and again against SUMO 1.28 from PyPI, and a short run of each fuzz target;
#               make test-slurm: the SLURM submission on a single-node cluster started for it
#   make fuzz   each fuzz target for FUZZ_SECONDS (default 60)
SHELL := /bin/bash
CARGO ?= cargo

.PHONY: setup build test test-sumo-pypi test-slurm fuzz fuzz-tool demo fmt clippy bench

setup:
	bash tools/setup.sh
	bash tools/rust.sh

build: setup
	$(CARGO) build --release

# Every test against Debian's SUMO 1.15, every test again against SUMO 1.28 from PyPI, and a
# short run of each fuzz target; each stage says how long it took.
test: setup
	@start=$$SECONDS; $(CARGO) test && $(CARGO) check --benches --quiet \
	  && echo "test: SUMO 1.15 pass took $$((SECONDS - start)) s"
	@$(MAKE) --no-print-directory test-sumo-pypi
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(CI_FUZZ_SECONDS) FUZZ_PROFILE=--dev

# The tests again with SUMO 1.28's own binary (the ELF file in the eclipse-sumo wheel) as
# SUMO_BINARY and its sumo-gui as SUMO_GUI_BINARY: the second pass of `make test`.
test-sumo-pypi:
	@start=$$SECONDS; bin=$$(bash tools/sumo-pypi.sh) \
	  && SUMO_BINARY=$$bin SUMO_GUI_BINARY=$$(dirname $$bin)/sumo-gui $(CARGO) test \
	  && echo "test: SUMO 1.28 pass took $$((SECONDS - start)) s"

# Fuzzing: each target for FUZZ_SECONDS on its committed seeds (fuzz/seeds/) and the corpus it
# grows (fuzz/corpus/, not committed). A crash stops it, leaving fuzz/artifacts/TARGET/crash-*:
# copy that file into tests/fuzz_regressions/TARGET/ (tests/fuzz_regressions.rs replays it),
# then fix the bug. cargo-fuzz runs on the stable toolchain with RUSTC_BOOTSTRAP=1.
FUZZ_SECONDS ?= 60
CI_FUZZ_SECONDS ?= 20
FUZZ_PROFILE ?=
FUZZ_TARGETS := reply_decoder fcd_reader net_reader
CARGO_FUZZ_VERSION := 0.13.2

fuzz-tool:
	@command -v cargo-fuzz >/dev/null 2>&1 || $(CARGO) install cargo-fuzz --locked --version $(CARGO_FUZZ_VERSION)

fuzz: setup fuzz-tool
	@start=$$SECONDS; cd fuzz && for t in $(FUZZ_TARGETS); do \
	  mkdir -p corpus/$$t; \
	  dict=""; [ "$$t" = reply_decoder ] || dict="-dict=dicts/xml.dict"; \
	  echo "fuzz: $$t for $(FUZZ_SECONDS) s"; \
	  log=target/$$t.log; mkdir -p target; \
	  RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run $(FUZZ_PROFILE) $$t corpus/$$t seeds/$$t -- \
	    -max_total_time=$(FUZZ_SECONDS) -timeout=10 -print_final_stats=1 $$dict > $$log 2>&1; \
	  status=$$?; \
	  grep -E '^Done|^stat::(number_of_executed_units|peak_rss_mb)' $$log; \
	  if [ $$status -ne 0 ]; then \
	    tail -n 40 $$log; \
	    echo "fuzz: $$t FAILED (log: fuzz/$$log); keep a crash's input: cp fuzz/artifacts/$$t/crash-* tests/fuzz_regressions/$$t/"; \
	    exit $$status; \
	  fi; \
	done; echo "fuzz: took $$((SECONDS - start)) s"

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
