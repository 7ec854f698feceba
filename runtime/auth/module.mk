# Authentication (issue 28): principals, keyrings, the sealed LCM envelope
# (build/runtime/libhdp_auth.a, libsodium) and hdp-keys, the cell's key tool.
AUTH_SRCS := runtime/auth/auth.c runtime/auth/auth_lcm.c
AUTH_LIB  := $(BUILD)/runtime/libhdp_auth.a
# What a program linking libhdp_auth.a needs after it.
AUTH_LIBS := $(AUTH_LIB) $(shell pkg-config --libs libsodium 2>/dev/null || echo -lsodium)

$(AUTH_LIB): $(AUTH_SRCS:%.c=$(BUILD)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

KEYS_BIN := $(BUILD)/runtime/hdp-keys
$(KEYS_BIN): $(BUILD)/runtime/auth/keys_main.o $(AUTH_LIB)
	$(CC) -o $@ $< $(AUTH_LIBS)

ALL_TARGETS += $(AUTH_LIB) $(KEYS_BIN)
