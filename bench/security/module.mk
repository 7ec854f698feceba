# The security bench's CAN attacker (issue 28): build/bench/security/can_attacker
# puts forged, replayed and tampered CAN frames on the robot's bus (docs/can-protocol.md).
CAN_ATTACKER := $(BUILD)/bench/security/can_attacker
$(CAN_ATTACKER): $(BUILD)/bench/security/can_attacker.o $(CAN_LIB) $(AUTH_LIB)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $< $(CAN_LIBS) -lm

ALL_TARGETS += $(CAN_ATTACKER)
