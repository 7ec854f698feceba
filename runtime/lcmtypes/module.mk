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

# Hardening of the generated decoders (issue 6, see lcm_checked.h): include
# it first; refuse an array count below 0 or above the bytes left before
# allocating (each element takes at least a byte); zero the message first
# and free what a failed decode allocated (a caller's struct left over from
# an earlier message would otherwise have its stale pointers freed twice).
LCMTYPES_HARDEN := -e '1i \#include "lcm_checked.h"' \
    -e 's/^\( *\)p\[element\]\.\([a-z0-9_]*\) = ([^)]*) lcm_malloc(sizeof([^)]*) \* p\[element\]\.\([a-z0-9_]*\));$$/\1if (p[element].\3 < 0 || p[element].\3 > maxlen - pos) { p[element].\3 = 0; return -1; }\n&/' \
    -e 's/^    thislen = __\(hdpmsg_[a-z0-9_]*\)_decode_array(buf, offset + pos, maxlen - pos, p, 1);$$/    memset(p, 0, sizeof *p);\n&\n    if (thislen < 0) __\1_decode_array_cleanup(p, 1);/'

$(LCMTYPES_STAMP): $(LCMTYPES_DEFS) runtime/lcmtypes/lcm_checked.h runtime/lcmtypes/hdpmsg_channels.h
	@rm -rf $(LCMTYPES_DIR)/python $(LCMTYPES_DIR)/c/*.[ch] && mkdir -p $(LCMTYPES_DIR)/c $(LCMTYPES_DIR)/python
	lcm-gen -c --c-cpath $(LCMTYPES_DIR)/c --c-hpath $(LCMTYPES_DIR)/c $(LCMTYPES_DEFS)
	cp runtime/lcmtypes/lcm_checked.h runtime/lcmtypes/hdpmsg_channels.h $(LCMTYPES_DIR)/c/
	sed -i $(LCMTYPES_HARDEN) $(LCMTYPES_DIR)/c/*.c
	lcm-gen -p --ppath $(LCMTYPES_DIR)/python $(LCMTYPES_DEFS)
	@touch $@

# The empty recipe makes make look at the sources again after the stamp's
# recipe wrote them, so every object is rebuilt from its new source (the
# objects are kept: deleting them under a parallel build raced with the
# archive's link).
$(LCMTYPES_C): $(LCMTYPES_STAMP) ;

# Generated code: compiled without the project's warning set.
$(LCMTYPES_DIR)/c/%.o: $(LCMTYPES_DIR)/c/%.c
	$(CC) -std=c11 -O2 -g $(LCMTYPES_CFLAGS) -c $< -o $@

$(LIBHDPMSG): $(LCMTYPES_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(LIBHDPMSG)

# Java types (lcm-gen -j) in build/lcmtypes/hdpmsg.jar, so that lcm-spy can
# show the messages (docs/runtime.md); built with `all` when a JDK (javac)
# and liblcm-java's lcm.jar are there, else `make lcm-java` says what is missing.
LCM_JAR     ?= /usr/share/java/lcm.jar
LCMTYPES_JAR := $(LCMTYPES_DIR)/hdpmsg.jar
.PHONY: lcm-java
lcm-java: $(LCMTYPES_JAR)
$(LCMTYPES_JAR): $(LCMTYPES_STAMP)
	@command -v javac >/dev/null && [ -f $(LCM_JAR) ] || \
	    { echo "lcm-java: needs javac (a JDK) and $(LCM_JAR) (liblcm-java)"; exit 1; }
	@rm -rf $(LCMTYPES_DIR)/java && mkdir -p $(LCMTYPES_DIR)/java/classes
	lcm-gen -j --jpath $(LCMTYPES_DIR)/java $(LCMTYPES_DEFS)
	javac -nowarn -cp $(LCM_JAR) -d $(LCMTYPES_DIR)/java/classes $$(find $(LCMTYPES_DIR)/java -name '*.java')
	jar cf $@ -C $(LCMTYPES_DIR)/java/classes .
ifneq ($(shell command -v javac 2>/dev/null),)
ifneq ($(wildcard $(LCM_JAR)),)
ALL_TARGETS += $(LCMTYPES_JAR)
endif
endif
