# The teacher (issue 4): build/libteacher.a (LCM client, the open-ended
# simulated-teacher protocol, its in-process and LCM learners, bag-of-words
# files) and build/runtime/hdp-teacher, the command-line tool.
TEACHER_LIB_SRCS := $(addprefix runtime/teacher/,client.c protocol.c learners.c bowfile.c)
TEACHER_LIB_OBJS := $(TEACHER_LIB_SRCS:%.c=$(BUILD)/%.o)
TEACHER_BIN_OBJS := $(addprefix $(BUILD)/runtime/teacher/,main.o commands.o)
LIBTEACHER  := $(BUILD)/libteacher.a
TEACHER_BIN := $(BUILD)/runtime/hdp-teacher
TEACHER_CFLAGS := -Iruntime/teacher

# The library speaks the messages only; the program also reads the
# recognizer's configuration (its in-process learner is set up from the same
# flags and file as hdp-recognizer), so it alone sees the recognizer.
$(TEACHER_LIB_OBJS): CFLAGS_ALL += -D_GNU_SOURCE $(LCMTYPES_CFLAGS) $(TEACHER_CFLAGS)
$(TEACHER_BIN_OBJS): CFLAGS_ALL += $(REC_CFLAGS) $(TEACHER_CFLAGS)
$(TEACHER_LIB_OBJS) $(TEACHER_BIN_OBJS): | $(LCMTYPES_STAMP)

$(LIBTEACHER): $(TEACHER_LIB_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

$(TEACHER_BIN): $(TEACHER_BIN_OBJS) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $(TEACHER_BIN_OBJS) $(LIBTEACHER) $(REC_LIBS)

ALL_TARGETS += $(LIBTEACHER) $(TEACHER_BIN)
