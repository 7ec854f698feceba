# make bench-reliability (issue 6): a fuzz run of RELIABILITY_FUZZ_SECONDS per
# target, the fault-injection test, and bench/out/reliability.json from both
# (bench/reliability/report.py). docs/reliability.md explains the figures.
RELIABILITY_FUZZ_SECONDS ?= 30
.PHONY: bench-reliability
bench-reliability: fuzz-build $(REC_BIN) $(SIM_BIN) $(CTL_BIN)
	BUILD=$(BUILD) tests/fuzz/fuzz --seconds $(RELIABILITY_FUZZ_SECONDS); f=$$?; \
	BUILD=$(BUILD) tests/hardening/faults; i=$$?; \
	bench/reliability/report.py $(BUILD) bench/out/reliability.json && [ $$f -eq 0 ] && [ $$i -eq 0 ]
BENCHES += bench-reliability
