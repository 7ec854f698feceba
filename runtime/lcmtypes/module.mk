# LCM message types (issue 4): runtime/lcmtypes/*.lcm compiled by lcm-gen at
# build time into build/lcmtypes/c (C, archived as build/libhdpmsg.a) and
# build/lcmtypes/python (the hdpmsg package for the Python tools).
LCMTYPES_DEFS  := $(sort $(wildcard runtime/lcmtypes/*.lcm))
LCMTYPES_DIR   := $(BUILD)/lcmtypes
LCMTYPES_STAMP := $(LCMTYPES_DIR)/.generated
LCMTYPES_C     := $(patsubst runtime/lcmtypes/%.lcm,$(LCMTYPES_DIR)/c/hdpmsg_%.c,$(LCMTYPES_DEFS))
LCMTYPES_OBJS  := $(LCMTYPES_C:.c=.o)
LIBHDPMSG      := $(BUILD)/libhdpmsg.a
# What code using the generated types compiles and links with.
LCMTYPES_CFLAGS := -I$(LCMTYPES_DIR)/c
LCM_LIBS        := $(shell pkg-config --libs lcm 2>/dev/null || echo -llcm)

$(LCMTYPES_STAMP): $(LCMTYPES_DEFS)
	@rm -rf $(LCMTYPES_DIR) && mkdir -p $(LCMTYPES_DIR)/c $(LCMTYPES_DIR)/python
	lcm-gen -c --c-cpath $(LCMTYPES_DIR)/c --c-hpath $(LCMTYPES_DIR)/c $(LCMTYPES_DEFS)
	lcm-gen -p --ppath $(LCMTYPES_DIR)/python $(LCMTYPES_DEFS)
	@touch $@

$(LCMTYPES_C): $(LCMTYPES_STAMP)

# Generated code: compiled without the project's warning set.
$(LCMTYPES_DIR)/c/%.o: $(LCMTYPES_DIR)/c/%.c
	$(CC) -std=c11 -O2 -g $(LCMTYPES_CFLAGS) -c $< -o $@

$(LIBHDPMSG): $(LCMTYPES_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(LIBHDPMSG)
