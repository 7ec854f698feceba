# The recognizer (issue 4): build/librecognizer.a (message handling, journal,
# snapshots, config) and build/runtime/hdp-recognizer, a short main over it.
REC_SRCS  := $(filter-out runtime/recognizer/main.c,$(wildcard runtime/recognizer/*.c))
REC_OBJS  := $(REC_SRCS:%.c=$(BUILD)/%.o)
LIBREC    := $(BUILD)/librecognizer.a
REC_BIN   := $(BUILD)/runtime/hdp-recognizer
# What a program linking librecognizer.a needs after it.
REC_LIBS  := $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIBS) $(LCM_LIBS) -linih -lz \
             $(FEATURES_LIBS) -lm
REC_CFLAGS := -D_GNU_SOURCE -Iruntime/recognizer $(LCMTYPES_CFLAGS)

$(REC_OBJS) $(BUILD)/runtime/recognizer/main.o: CFLAGS_ALL += $(REC_CFLAGS)
$(REC_OBJS) $(BUILD)/runtime/recognizer/main.o: | $(LCMTYPES_STAMP)

$(LIBREC): $(REC_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

$(REC_BIN): $(BUILD)/runtime/recognizer/main.o $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB)
	@mkdir -p $(dir $@)
	$(CXX) -o $@ $< $(REC_LIBS)

ALL_TARGETS += $(LIBREC) $(REC_BIN)
