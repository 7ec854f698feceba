# Fuzz targets (issue 6): one libFuzzer program per decoder that reads
# outside bytes, built with clang under AddressSanitizer + UBSan into
# $(BUILD)/fuzz, and a seed generator per target built with the project's
# own code (the corpora are generated, never committed).
#   make fuzz FUZZ_SECONDS=600      each target for that long (long run)
#   make fuzz FUZZ_RUNS=10000000 FUZZ_SECONDS=7200
#                                   each target until 10 million executions
#                                   (failing a target that gets fewer in 2 h)
#   make fuzz FUZZ_TARGETS="snapshot can" ...   only these targets
#   tests/fuzz/fuzz                  the short run of `make test` (also reruns
#                                   tests/fuzz/regress/<target>/*.hex)
FUZZ_CC  ?= clang
FUZZ_CXX ?= clang++
FUZZ_SECONDS ?= 60
FUZZ_RUNS ?= -1
FUZZ_DIR := $(BUILD)/fuzz
FUZZ_OBJ := $(FUZZ_DIR)/obj
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_INC := $(INCLUDES) -Itests -Itests/fuzz -Iruntime/recognizer -Isim -Itools/dataset $(LCMTYPES_CFLAGS) \
            $(shell pkg-config --cflags tinyobjloader eigen3 2>/dev/null) -D_GNU_SOURCE $(REAL_DEF)
FUZZ_CFLAGS := -O1 -g $(FUZZ_SAN) -fsanitize=fuzzer-no-link $(FUZZ_INC)

$(FUZZ_OBJ)/%.o: %.c | $(LCMTYPES_STAMP)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) -std=c11 $(FUZZ_CFLAGS) -MMD -MP -c $< -o $@

$(FUZZ_OBJ)/%.o: %.cpp | $(LCMTYPES_STAMP)
	@mkdir -p $(dir $@)
	$(FUZZ_CXX) -std=c++17 $(FUZZ_CFLAGS) -MMD -MP -c $< -o $@

# The core as the recognizer-file and request targets link it: ASan and UBSan
# and edge coverage, but no tracing of comparisons, which in the model's
# floating-point loops (replayed teaches) took over half of their time.
FUZZ_QUIET := $(FUZZ_DIR)/obj-quiet
$(FUZZ_QUIET)/%.o: %.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) -std=c11 $(FUZZ_CFLAGS) -fno-sanitize-coverage=trace-cmp -MMD -MP -c $< -o $@

# Instrumented copies of the code under test.
FUZZ_CORE  := $(CORE_SRCS:%.c=$(FUZZ_OBJ)/%.o)
FUZZ_CORE_QUIET := $(CORE_SRCS:%.c=$(FUZZ_QUIET)/%.o)
FUZZ_STORE := $(addprefix $(FUZZ_OBJ)/runtime/recognizer/,journal.o store.o change.o status.o)
FUZZ_REC   := $(REC_SRCS:%.c=$(FUZZ_OBJ)/%.o)
FUZZ_MSG   := $(LCMTYPES_C:%.c=$(FUZZ_OBJ)/%.o)
FUZZ_FEAT  := $(filter-out %/describe.o,$(FEATURES_SRCS:%.cpp=$(FUZZ_OBJ)/%.o))
FUZZ_CAN   := $(FUZZ_OBJ)/runtime/can/can_codec.o $(FUZZ_OBJ)/runtime/can/can_rx.o $(FUZZ_OBJ)/sim/drives.o
FUZZ_MESH  := $(FUZZ_OBJ)/libhdp/sensor/mesh.o
FUZZ_FEAT_LIB := $(FUZZ_DIR)/libhdp_features_fuzz.a

$(FUZZ_FEAT_LIB): $(FUZZ_FEAT)
	@rm -f $@
	$(AR) rcs $@ $^

FUZZ_AUTH  := $(FUZZ_OBJ)/runtime/auth/auth.o
FUZZ_TARGETS := snapshot journal rec_snapshot request lcm can pcd dict obj auth blob
FUZZ_BINS := $(FUZZ_TARGETS:%=$(FUZZ_DIR)/fuzz_%)
FUZZ_GENS := $(addprefix $(FUZZ_DIR)/,gen_snapshot gen_store gen_request gen_lcm gen_can gen_pcd gen_dict gen_obj gen_auth \
    gen_blob)

FUZZ_LINK = $(FUZZ_CXX) $(FUZZ_SAN) -fsanitize=fuzzer -o $@ $(filter %.o %.a,$^)
$(FUZZ_DIR)/fuzz_snapshot: $(FUZZ_OBJ)/tests/fuzz/fuzz_snapshot.o $(FUZZ_CORE)
	$(FUZZ_LINK) -lm
$(FUZZ_DIR)/fuzz_blob: $(FUZZ_OBJ)/tests/fuzz/fuzz_blob.o $(FUZZ_CORE)
	$(FUZZ_LINK) -lm
$(FUZZ_DIR)/fuzz_journal: $(FUZZ_OBJ)/tests/fuzz/fuzz_journal.o $(FUZZ_STORE) $(FUZZ_CORE_QUIET)
	$(FUZZ_LINK) -lz -lm
$(FUZZ_DIR)/fuzz_rec_snapshot: $(FUZZ_OBJ)/tests/fuzz/fuzz_rec_snapshot.o $(FUZZ_STORE) $(FUZZ_CORE_QUIET)
	$(FUZZ_LINK) -lz -lm
# The cloud path needs a dictionary, which the target has not: the feature
# pipeline (PCL) is linked uninstrumented.
$(FUZZ_DIR)/fuzz_request: $(FUZZ_OBJ)/tests/fuzz/fuzz_request.o $(FUZZ_REC) $(FUZZ_MSG) $(FUZZ_CORE_QUIET) \
    $(FUZZ_AUTH) $(FUZZ_OBJ)/runtime/auth/auth_lcm.o $(LIBHDP_FEATURES)
	$(FUZZ_LINK) $(AUTH_LIBS) $(LCM_LIBS) -linih -lz $(FEATURES_LIBS)
$(FUZZ_DIR)/fuzz_lcm: $(FUZZ_OBJ)/tests/fuzz/fuzz_lcm.o $(FUZZ_MSG)
	$(FUZZ_LINK) $(LCM_LIBS)
$(FUZZ_DIR)/fuzz_can: $(FUZZ_OBJ)/tests/fuzz/fuzz_can.o $(FUZZ_CAN)
	$(FUZZ_LINK) -lsodium -lm
$(FUZZ_DIR)/fuzz_auth: $(FUZZ_OBJ)/tests/fuzz/fuzz_auth.o $(FUZZ_AUTH)
	$(FUZZ_LINK) $(AUTH_LIBS)
$(FUZZ_DIR)/fuzz_pcd: $(FUZZ_OBJ)/tests/fuzz/fuzz_pcd.o $(FUZZ_FEAT_LIB)
	$(FUZZ_LINK) -lm
$(FUZZ_DIR)/fuzz_dict: $(FUZZ_OBJ)/tests/fuzz/fuzz_dict.o $(FUZZ_FEAT_LIB)
	$(FUZZ_LINK) -lm
$(FUZZ_DIR)/fuzz_obj: $(FUZZ_OBJ)/tests/fuzz/fuzz_obj.o $(FUZZ_MESH)
	$(FUZZ_LINK) -lm

# Seed generators: the project's normal build of the same code.
FUZZ_GEN_CFLAGS := -Itests/fuzz -Iruntime/recognizer -Itools/dataset $(LCMTYPES_CFLAGS) -D_GNU_SOURCE
$(BUILD)/tests/fuzz/gen_%.o: CFLAGS_ALL += $(FUZZ_GEN_CFLAGS)
$(BUILD)/tests/fuzz/gen_%.o: CXXFLAGS_ALL += $(FUZZ_GEN_CFLAGS) $(shell pkg-config --cflags tinyobjloader 2>/dev/null)
$(BUILD)/tests/fuzz/gen_%.o: | $(LCMTYPES_STAMP)

$(FUZZ_DIR)/gen_snapshot: $(BUILD)/tests/fuzz/gen_snapshot.o $(LIBHDP)
	$(CC) -o $@ $^ -lm
$(FUZZ_DIR)/gen_blob: $(BUILD)/tests/fuzz/gen_blob.o $(LIBHDP)
	$(CC) -o $@ $^ -lm
$(FUZZ_DIR)/gen_store: $(BUILD)/tests/fuzz/gen_store.o $(LIBREC) $(LIBHDP)
	$(CC) -o $@ $^ -lz -lm
$(FUZZ_DIR)/gen_request $(FUZZ_DIR)/gen_lcm: $(FUZZ_DIR)/gen_%: $(BUILD)/tests/fuzz/gen_%.o $(LIBHDPMSG) $(LIBHDP)
	$(CC) -o $@ $^ $(LCM_LIBS) -lm
$(FUZZ_DIR)/gen_can: $(BUILD)/tests/fuzz/gen_can.o $(CAN_LIB) $(AUTH_LIB)
	$(CC) -o $@ $^ $(AUTH_LIBS) -lm
$(FUZZ_DIR)/gen_auth: $(BUILD)/tests/fuzz/gen_auth.o $(AUTH_LIB)
	$(CC) -o $@ $^ $(AUTH_LIBS)
$(FUZZ_DIR)/gen_pcd $(FUZZ_DIR)/gen_dict: $(FUZZ_DIR)/gen_%: $(BUILD)/tests/fuzz/gen_%.o $(LIBHDP_FEATURES)
	$(CXX) -o $@ $^ $(FEATURES_LIBS)
$(FUZZ_DIR)/gen_obj: $(BUILD)/tests/fuzz/gen_obj.o $(BUILD)/libhdp/sensor/mesh.o
	$(CXX) -o $@ $^

.PHONY: fuzz fuzz-build
fuzz-build: $(FUZZ_BINS) $(FUZZ_GENS)
fuzz: fuzz-build
	BUILD=$(BUILD) tests/fuzz/fuzz --seconds $(FUZZ_SECONDS) --runs $(FUZZ_RUNS)

TEST_PROGS += tests/fuzz/fuzz
test-only: fuzz-build
