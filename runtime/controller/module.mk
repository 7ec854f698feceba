# Controller: UR5e kinematics and trajectories (C), FCL collision checks (C++),
# and the controller process.
ARM_SRCS := runtime/controller/ur5e_kin.c runtime/controller/ur5e_traj.c \
            runtime/controller/collision.cpp
ARM_OBJS := $(patsubst %.c,$(BUILD)/%.o,$(patsubst %.cpp,$(BUILD)/%.o,$(ARM_SRCS)))
ARM_LIB  := $(BUILD)/runtime/libhdp_arm.a
ARM_LIBS := -lfcl -lccd -lm
EIGEN_CFLAGS := -I/usr/include/eigen3

$(BUILD)/runtime/controller/collision.o: CXXFLAGS_ALL += $(EIGEN_CFLAGS)

$(ARM_LIB): $(ARM_OBJS)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(ARM_LIB)

CTL_SRCS := runtime/controller/ctl_loop.c runtime/controller/plan.c runtime/controller/offcpu.c \
            runtime/controller/task.c
CTL_LIB  := $(BUILD)/runtime/libhdp_ctl.a

$(CTL_LIB): $(CTL_SRCS:%.c=$(BUILD)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(CTL_LIB)

# runtime/lcmtypes/module.mk (the message library) is read after this file:
# name its archive directly, the flags are expanded late.
ROBOT_MSG_LIB := $(BUILD)/libhdpmsg.a
CTL_BIN := $(BUILD)/runtime/hdp_controller
CTL_PROC_OBJS := $(BUILD)/runtime/controller/ctl_proc.o $(BUILD)/runtime/controller/ctl_main.o
$(CTL_PROC_OBJS): CFLAGS_ALL += $(LCMTYPES_CFLAGS)
$(CTL_PROC_OBJS): $(ROBOT_MSG_LIB)

$(CTL_BIN): $(CTL_PROC_OBJS) $(CTL_LIB) $(ARM_LIB) $(CAN_LIB) $(AUTH_LIB) $(ROBOT_MSG_LIB)
	$(CXX) -o $@ $^ $(ARM_LIBS) $(LCM_LIBS) $(AUTH_LIBS) -lpthread

ALL_TARGETS += $(CTL_BIN)
