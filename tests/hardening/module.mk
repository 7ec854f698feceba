# Hardening (issue 6): the unit tests under ASan + UBSan in $(BUILD)/asan,
# valgrind memcheck over the core tests, and fault injection across the
# recognizer, the controller and the sim. Each is a script run by make test.
TEST_PROGS += tests/hardening/asan tests/hardening/valgrind tests/hardening/faults
# what the fault-injection test starts
test-only: $(REC_BIN) $(SIM_BIN) $(CTL_BIN) $(LCMTYPES_STAMP)
