# Controller: UR5e kinematics and trajectories (C), FCL collision checks (C++),
# and the controller process.
ARM_C_SRCS   := runtime/controller/ur5e_kin.c runtime/controller/ur5e_traj.c
ARM_LIB      := $(BUILD)/runtime/libhdp_arm.a

$(ARM_LIB): $(ARM_C_SRCS:%.c=$(BUILD)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(ARM_LIB)
