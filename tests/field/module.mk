# The field (issue 15): the DBC against the codec (cantools), LCM sessions
# recorded and replayed, and a Debian guest kernel under QEMU (tools/guest)
# for SocketCAN over vcan0 and for power cuts. docs/field.md.
FIELD_DIR := $(BUILD)/tests/field

$(FIELD_DIR)/can_field.o: CFLAGS_ALL += -Iruntime/controller -Isim -Itests
$(FIELD_DIR)/can_field: $(FIELD_DIR)/can_field.o $(CTL_LIB) $(SIM_LIB) $(ARM_LIB) $(CAN_LIB) $(AUTH_LIB)
	$(CXX) -o $@ $^ $(SIM_LIBS) $(ARM_LIBS) $(AUTH_LIBS)

$(FIELD_DIR)/power_teacher.o: CFLAGS_ALL += $(REC_CFLAGS) $(TEACHER_CFLAGS)
$(FIELD_DIR)/power_teacher.o: | $(LCMTYPES_STAMP)
$(FIELD_DIR)/power_teacher: $(FIELD_DIR)/power_teacher.o $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB)
	$(CXX) -o $@ $< $(LIBTEACHER) $(REC_LIBS)

# The user and the eyes of the guest's pick by hdp_sim and hdp_controller.
$(FIELD_DIR)/guest_pick.o: CFLAGS_ALL += $(LCMTYPES_CFLAGS) -Itests
$(FIELD_DIR)/guest_pick.o: $(LIBHDPMSG)
$(FIELD_DIR)/guest_pick: $(FIELD_DIR)/guest_pick.o $(LIBHDPMSG) $(AUTH_LIB)
	$(CC) -o $@ $^ $(AUTH_LIBS) $(LCM_LIBS) -lm

FIELD_GUEST_BINS := $(FIELD_DIR)/can_field $(FIELD_DIR)/power_teacher $(FIELD_DIR)/guest_pick $(CAN_TOOL) $(REC_BIN) \
                    $(TEACHER_BIN) $(BUILD)/tests/robot/test_can $(SIM_BIN) $(BUILD)/runtime/hdp_controller \
                    $(BUILD)/bench/security/can_attacker
ALL_TARGETS += $(FIELD_DIR)/can_field $(FIELD_DIR)/power_teacher $(FIELD_DIR)/guest_pick

TEST_PROGS += tests/field/test_dbc.sh tests/field/test_lcm_replay.sh tests/field/test_guest.sh

# make bench-power: POWER_CUTS (at least 20) power cuts, figures into
# bench/out/reliability.json (bench/reliability/report.py); make test runs 3.
POWER_CUTS ?= 20
.PHONY: bench-power
bench-power: deps all
	python3 tests/field/power_cuts.py $(BUILD) --cuts $(POWER_CUTS) --json $(BUILD)/field/power-cuts.json; p=$$?; \
	bench/reliability/report.py $(BUILD) bench/out/reliability.json && [ $$p -eq 0 ]
BENCHES += bench-power
