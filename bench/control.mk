# The robot benchmark (issue 5): bench/control_bench writes bench/out/control.json.
# Included from tests/robot/module.mk (the top Makefile reads only module.mk files).
CONTROL_PROBE := $(BUILD)/bench/control_probe
$(BUILD)/bench/control_probe.o: CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(BUILD)/bench/control_probe.o: $(BUILD)/libhdpmsg.a
$(CONTROL_PROBE): $(BUILD)/bench/control_probe.o $(BUILD)/libhdpmsg.a
	$(CC) -o $@ $^ $(LCM_LIBS)

ALL_TARGETS += $(CONTROL_PROBE)
.PHONY: bench-control
bench-control: $(CONTROL_PROBE) $(ROBOT_PROCS)
	BUILD=$(BUILD) bench/control_bench
bench: bench-control
