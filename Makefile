# libhdp: one non-recursive Makefile. Each part of the tree adds its targets in
# its own module.mk (found anywhere under libhdp/, runtime/, sim/, tools/,
# tests/, bench/, bindings/); this file holds only what they share.
#
#   make            build everything (build/)
#   make test       install missing dependencies, build, run every test
#   make bench      run every benchmark (BENCHES), then fail listing those that missed a budget
#   make demo       the end-to-end demo
#   make install    PREFIX=/usr/local: headers, libhdp.a, hdp.pc
#   make clean

PREFIX ?= /usr/local
BUILD  ?= build
REAL   ?= double
CC     ?= cc
CXX    ?= c++

ifeq ($(REAL),float)
REAL_DEF := -DHDP_REAL_FLOAT=1
else
REAL_DEF :=
endif

WARN     := -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wconversion -Wno-sign-conversion
CFLAGS   ?= -O3 -g -fno-math-errno
CXXFLAGS ?= -O2 -g
# include/: what make install installs; runtime/include/robot/: the robot's
# headers (CAN, arm, collision, scene, work cell, LCM URLs); libhdp/sensor/:
# the depth sensor model shared by the dataset builder and the sim.
INCLUDES     := -Iinclude -Iruntime/include -Ilibhdp/sensor
CFLAGS_ALL   = -std=c11 $(WARN) $(REAL_DEF) $(INCLUDES) $(CFLAGS)
CXXFLAGS_ALL = -std=c++17 -Wall -Wextra $(REAL_DEF) $(INCLUDES) $(CXXFLAGS)

# Filled in by the modules.
ALL_TARGETS :=
TEST_PROGS  :=
BENCH_PROGS :=
BENCHES     := # the bench-* targets make bench runs

.PHONY: all test test-only deps bench demo install clean
all:

# Each benchmark runs even when one before it misses a budget; then one table
# of every budget (bench/budgets.py over bench/out/*.json), and make bench
# fails when a benchmark failed or a budget is missed.
bench: deps
	@missed=""; for b in $(BENCHES); do \
	    echo "== $$b"; $(MAKE) --no-print-directory $$b || missed="$$missed $$b"; done; \
	echo "== every budget"; bench/budgets.py bench/out || missed="$$missed (budgets)"; \
	if [ -n "$$missed" ]; then echo "bench: failed or missed a budget:$$missed"; exit 1; fi; \
	echo "bench: every budget met ($(BENCHES))"

# Every module.mk in the tree, libraries before their users: a module may use
# the variables (LIBHDP, ...) of the modules listed before it.
find_modules = $(sort $(shell find $(1) -name module.mk 2>/dev/null))
MODULES := libhdp/module.mk $(filter-out libhdp/module.mk,$(call find_modules,libhdp)) \
           $(call find_modules,runtime sim tools bindings) tests/module.mk \
           $(filter-out tests/module.mk,$(call find_modules,tests)) $(call find_modules,bench)
include $(MODULES)

all: $(ALL_TARGETS)

# The robot's module sets DEMO_CMD to the end-to-end robot demo; until then the
# best end-to-end job is the open-ended demo on real rendered views.
DEMO_CMD ?= tools/demo-open-ended.sh
demo: deps
	@$(MAKE) --no-print-directory all
	@$(if $(filter tools/demo-open-ended.sh,$(DEMO_CMD)),echo "demo: the robot demo is not built yet; running the open-ended demo on real views")
	@$(DEMO_CMD)

.PHONY: demo-open-ended
demo-open-ended: all
	tools/demo-open-ended.sh

deps:
	@tools/install-deps

test: deps
	@$(MAKE) --no-print-directory test-only

test-only: all $(TEST_PROGS)
	@tests/run $(TEST_PROGS)

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -MMD -MP -c $< -o $@

$(BUILD)/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS_ALL) -MMD -MP -c $< -o $@

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
