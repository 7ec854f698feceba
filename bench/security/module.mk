# make bench-security (issue 28): an attacker on the cell's LCM group (and CAN
# bus) while the robot's processes run and a teacher teaches; writes
# bench/out/security.json, budgets in bench/budgets.py. docs/security.md
LCM_ATTACKER := $(BUILD)/bench/security/lcm_attacker
SEC_CLIENT   := $(BUILD)/bench/security/sec_client
$(BUILD)/bench/security/lcm_attacker.o $(BUILD)/bench/security/sec_client.o: CFLAGS_ALL += $(LCMTYPES_CFLAGS) $(TEACHER_CFLAGS)
$(BUILD)/bench/security/lcm_attacker.o $(BUILD)/bench/security/sec_client.o: | $(LCMTYPES_STAMP)
$(LCM_ATTACKER): $(BUILD)/bench/security/lcm_attacker.o $(LIBHDPMSG) $(AUTH_LIB)
	$(CC) -o $@ $< $(LIBHDPMSG) $(AUTH_LIBS) $(LCM_LIBS)

ALL_TARGETS += $(LCM_ATTACKER)
$(SEC_CLIENT): $(BUILD)/bench/security/sec_client.o $(LIBTEACHER) $(LIBHDPMSG) $(AUTH_LIB)
	$(CC) -o $@ $< $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP) $(AUTH_LIBS) $(LCM_LIBS) -lm

ALL_TARGETS += $(SEC_CLIENT)

.PHONY: bench-security
bench-security: $(LCM_ATTACKER) $(SEC_CLIENT) $(ROBOT_PROCS)
	BUILD=$(BUILD) bench/security/run
BENCHES += bench-security

VERIFY_COST := $(BUILD)/bench/security/verify_cost
$(VERIFY_COST): $(BUILD)/bench/security/verify_cost.o $(AUTH_LIB)
	$(CC) -o $@ $< $(AUTH_LIBS)
ALL_TARGETS += $(VERIFY_COST)
bench-security: $(VERIFY_COST)
# The security bench's CAN attacker (issue 28): build/bench/security/can_attacker
# puts forged, replayed and tampered CAN frames on the robot's bus (docs/can-protocol.md).
CAN_ATTACKER := $(BUILD)/bench/security/can_attacker
$(CAN_ATTACKER): $(BUILD)/bench/security/can_attacker.o $(CAN_LIB) $(AUTH_LIB)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $< $(CAN_LIBS) -lm

ALL_TARGETS += $(CAN_ATTACKER)
