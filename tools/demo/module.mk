# The robot demo (issue 5): build/tools/demo/hdp_demo, the scripted user, and
# tools/demo/run_demo, which runs sim, recognizer, scene and controller in a
# private network namespace around it. `make demo` runs $(DEMO_CMD).
DEMO_BIN := $(BUILD)/tools/demo/hdp_demo
$(BUILD)/tools/demo/demo.o: CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(BUILD)/tools/demo/demo.o: $(BUILD)/libhdpmsg.a

$(DEMO_BIN): $(BUILD)/tools/demo/demo.o $(BUILD)/libhdpmsg.a $(AUTH_LIB)
	$(CC) -o $@ $^ $(AUTH_LIBS) $(LCM_LIBS) -lm

DEMO_CMD := $(MAKE) --no-print-directory $(ROBOT_PROCS) && BUILD=$(BUILD) tools/demo/run_demo

ALL_TARGETS += $(DEMO_BIN)

# The fleet demo (issue 31): two cells in their own namespaces, a broker between them.
.PHONY: demo-fleet
demo-fleet: all
	@$(MAKE) --no-print-directory $(ROBOT_PROCS) && BUILD=$(BUILD) tools/demo/run_demo_fleet $(DEMO_FLEET_ARGS)
