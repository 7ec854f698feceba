# The C core: libhdp.a (no dependencies beyond libm), and the same objects
# built position-independent for the Python extension (bindings/python).
CORE_SRCS := $(wildcard libhdp/*.c)
CORE_OBJS := $(CORE_SRCS:%.c=$(BUILD)/%.o)
CORE_PIC_OBJS := $(CORE_SRCS:%.c=$(BUILD)/pic/%.o)
LIBHDP    := $(BUILD)/libhdp.a

$(LIBHDP): $(CORE_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

$(BUILD)/pic/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -fPIC -MMD -MP -c $< -o $@

LIBHDP_PIC := $(BUILD)/pic/libhdp.a
$(LIBHDP_PIC): $(CORE_PIC_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(LIBHDP)

# hdp.pc is written at install time, for the PREFIX and real type installed.
install: $(LIBHDP)
	install -d $(DESTDIR)$(PREFIX)/include/hdp $(DESTDIR)$(PREFIX)/lib/pkgconfig
	install -m 644 include/hdp/hdp.h include/hdp/openset.h include/hdp/fuse.h $(DESTDIR)$(PREFIX)/include/hdp/
	install -m 644 $(LIBHDP) $(DESTDIR)$(PREFIX)/lib/
	sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@CFLAGS@|$(REAL_DEF)|g' libhdp/hdp.pc.in \
	    > $(DESTDIR)$(PREFIX)/lib/pkgconfig/hdp.pc
