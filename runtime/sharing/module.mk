# The fleet (issue 31), after the recognizer's module (it uses its variables): build/runtime/hdp-fleet-bridge, a cell's HDP_FLEET
# channel to and from an MQTT broker (libmosquitto, TLS). docs/fleet.md
FLEET_BRIDGE_BIN  := $(BUILD)/runtime/hdp-fleet-bridge
FLEET_BRIDGE_OBJS := $(addprefix $(BUILD)/runtime/sharing/,bridge.o bridge_main.o) $(BUILD)/runtime/recognizer/log.o
FLEET_CFLAGS      := -D_GNU_SOURCE -Iruntime/sharing -Iruntime/recognizer $(LCMTYPES_CFLAGS)

$(BUILD)/runtime/sharing/%.o: CFLAGS_ALL += $(FLEET_CFLAGS)
$(BUILD)/runtime/sharing/%.o: | $(LCMTYPES_STAMP)

$(FLEET_BRIDGE_BIN): $(FLEET_BRIDGE_OBJS) $(LIBHDPMSG) $(AUTH_LIB)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $(FLEET_BRIDGE_OBJS) $(LIBHDPMSG) $(AUTH_LIBS) $(LCM_LIBS) -lmosquitto

ALL_TARGETS += $(FLEET_BRIDGE_BIN)
