# The two commands a fresh Debian 12 machine needs:
#   make demo   setup + the most complete user-facing job (for now: the TraCI benchmark)
#   make test   setup + every test (real SUMO processes included)
SHELL := /bin/bash
CARGO ?= cargo

.PHONY: setup build test demo fmt clippy bench

setup:
	bash tools/setup.sh
	bash tools/rust.sh

build: setup
	$(CARGO) build --release

test: setup
	$(CARGO) test
	$(CARGO) check --benches --quiet

demo: setup
	$(CARGO) run --release -- bench traci

fmt:
	$(CARGO) fmt --all

clippy:
	$(CARGO) clippy --all-targets -- -D warnings
