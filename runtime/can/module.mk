# CAN codec and transport (SocketCAN or local AF_UNIX datagrams): build/runtime/libhdp_can.a
CAN_SRCS := runtime/can/can_codec.c runtime/can/can_transport.c
CAN_LIB  := $(BUILD)/runtime/libhdp_can.a

$(CAN_LIB): $(CAN_SRCS:%.c=$(BUILD)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(CAN_LIB)

# hdp-can: the codec at the command line (example frames; decoding candump output)
CAN_TOOL := $(BUILD)/runtime/hdp-can
$(CAN_TOOL): $(BUILD)/runtime/can/can_tool.o $(CAN_LIB)
	$(CC) -o $@ $^ -lm

ALL_TARGETS += $(CAN_TOOL)
