# CAN codec, SecOC-style authentication and transport (SocketCAN or local
# AF_UNIX datagrams): build/runtime/libhdp_can.a. Its keys come from the
# cell's key files (runtime/auth, read before this module), its MACs from
# libsodium: a program linking it links $(CAN_LIBS).
CAN_SRCS := runtime/can/can_codec.c runtime/can/can_rx.c runtime/can/can_keys.c runtime/can/can_transport.c
CAN_LIB  := $(BUILD)/runtime/libhdp_can.a
CAN_LIBS := $(CAN_LIB) $(AUTH_LIBS)

$(CAN_LIB): $(CAN_SRCS:%.c=$(BUILD)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(CAN_LIB)

# hdp-can: the codec at the command line (example frames; decoding candump
# output; sealing a frame for cansend with a principal's key)
CAN_TOOL := $(BUILD)/runtime/hdp-can
$(CAN_TOOL): $(BUILD)/runtime/can/can_tool.o $(CAN_LIB) $(AUTH_LIB)
	$(CC) -o $@ $< $(CAN_LIBS) -lm

ALL_TARGETS += $(CAN_TOOL)
