# CAN codec and transport (SocketCAN or local AF_UNIX datagrams): build/runtime/libhdp_can.a
CAN_SRCS := runtime/can/can_codec.c runtime/can/can_transport.c
CAN_LIB  := $(BUILD)/runtime/libhdp_can.a

$(CAN_LIB): $(CAN_SRCS:%.c=$(BUILD)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(CAN_LIB)
